"""`mavquad.Vehicle`: `mavquad run` in a child process on free loopback ports, for a test or
a script that talks to it over real sockets with any client (pymavlink, MAVSDK, MAVProxy,
DroneKit, a ground station).

Why a child process and not a thread of the caller's process:

- the GIL: the vehicle's loop runs a 1 kHz physics tick paced on the wall clock (25 us per
  tick at --speed 40); in a thread it would share one interpreter lock with the caller's
  test code and clients (MAVSDK's callbacks, pymavlink parsing), and every stretch of
  Python they run would make ticks late, the vehicle slip, and the run depend on the test;
- isolation: the loop prepares the process for real time (gc.freeze, Linux timer slack)
  and installs SIGINT/SIGTERM handlers; none of that belongs in the caller's process;
- crash containment: a vehicle that fails or hangs is a process the caller kills, and its
  exit status and stderr are the report; the caller's process is unaffected;
- it is what users deploy: the same `mavquad run` command, the same ports and bytes.

For a vehicle inside the caller's process, deterministic and faster than real time, use
the lockstep connection, `mavquad.connect()`.

Ports are never guessed: the child binds port 0 and reports what it bound on its banner
(host/run_process.py).  Three links are opened: a TCP server for clients
(`connection_string()`), a UDP port for clients that prefer UDP (`transport="udp"`), and a
TCP server used only by `truth`, which reads the vehicle's own telemetry there (it never
sends, so the vehicle does not count it as a ground station).
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
import threading
import time
from collections.abc import Mapping, Sequence

from mavquad.api.options import CLIENTS, check_home, check_profile, check_sensors, check_speed
from mavquad.api.truth import Truth

TRANSPORTS = ("tcp", "udp")


class VehicleError(RuntimeError):
    """The vehicle could not start, or stopped; the message carries its stderr."""


class _Served:
    """What a vehicle on loopback offers its clients: its ports, connection strings and
    truth.  Subclasses give `_port_of(i)` (link i of tcp-client, udp-client, truth),
    `alive` and `stderr`."""

    _observer: "_Observer | None"
    _lock: threading.Lock
    _tlog_prefix = "mavquad: tlog "

    def _port_of(self, i: int) -> int:
        raise NotImplementedError

    def port(self, transport: str = "tcp") -> int:
        """The loopback port clients use: "tcp" (a TCP server) or "udp" (udpin)."""
        if transport not in TRANSPORTS:
            raise ValueError(f"transport {transport!r}: choose from {', '.join(TRANSPORTS)}")
        return self._port_of(0 if transport == "tcp" else 1)

    @property
    def tlog_path(self) -> str | None:
        """The .tlog the vehicle writes (log_dir given), from its banner."""
        prefix = self._tlog_prefix
        for line in self._running().stderr_lines:
            if line.startswith(prefix):
                return line[len(prefix):]
        return None

    def connection_string(self, client: str = "pymavlink", transport: str = "tcp") -> str:
        """The address `client` connects with:

        - "pymavlink" / "dronekit": `mavutil.mavlink_connection(s)`, `dronekit.connect(s)`;
          tcp -> "tcp:127.0.0.1:P", udp -> "udpout:127.0.0.1:P" (over UDP the client must
          send first, e.g. a HEARTBEAT, before the vehicle knows it)
        - "mavsdk": `System().connect(system_address=s)`; "tcpout://127.0.0.1:P" or
          "udpout://127.0.0.1:P"
        - "mavproxy": `mavproxy.py --master s`; "tcp:127.0.0.1:P" or "udpout:127.0.0.1:P"
        """
        if client not in CLIENTS:
            raise ValueError(f"client {client!r}: choose from {', '.join(CLIENTS)}")
        port = self.port(transport)
        if client == "mavsdk":
            return f"{transport}out://127.0.0.1:{port}"
        return f"tcp:127.0.0.1:{port}" if transport == "tcp" else f"udpout:127.0.0.1:{port}"

    # --- truth, from the vehicle's own telemetry ------------------------------------------
    @property
    def truth(self) -> Truth:
        """The latest state the vehicle reported (source "telemetry"): LOCAL_POSITION_NED,
        ATTITUDE, GLOBAL_POSITION_INT and EXTENDED_SYS_STATE (on_ground) read on a side
        link of its own, at the stream rates (by default 5, 10, 5 and 1 Hz of vehicle
        time; `t_s` is LOCAL_POSITION_NED's time_boot_ms); float32 on the wire: the
        estimate on realistic sensors (run's default), else (sensors="ideal") equal to the
        plant's state.  The first call waits (up to 5 s of wall time) for all four."""
        with self._lock:
            if self._observer is None:
                self._observer = _Observer(self._port_of(2))
            obs = self._observer
        return obs.truth(timeout_s=5.0, alive=self.alive, stderr=lambda: self.stderr)


class Vehicle(_Served):
    """One `mavquad run` child on loopback; a context manager (`with Vehicle() as v:`).

    profile: "ardupilot" or "px4".  speed: the pace, times real time (every timeout of
    the vehicle counts in vehicle time; see docs/TESTING.md).  seed: the plant's noise.
    home: (lat_deg, lon_deg, alt_m AMSL); None is PX4 SITL's Zurich home.
    params: a parameter file (.parm or QGC .params: loaded, saved on change, as
    `mavquad run --params`), or a {name: value} mapping written to a .parm of this
    vehicle's own (names as in a --params file, docs/PARAMS.md).
    log_dir: write a .tlog there (`tlog_path`).  mission: a mission file loaded at start.
    sysid: the vehicle's MAVLink system id.  sensors: "ideal" or "realistic" (`mavquad run
    --sensors`; None: run's default, realistic, unless `params` holds SIM_SENSORS).
    extra_args: more `mavquad run` options.
    start: False to construct without starting (call `start()`)."""

    def __init__(self, profile: str = "ardupilot", speed: float = 1.0, seed: int = 0,
                 home: Sequence[float] | None = None,
                 params: str | os.PathLike | Mapping[str, float] | None = None, *,
                 sysid: int = 1, log_dir: str | os.PathLike | None = None,
                 mission: str | os.PathLike | None = None, sensors: str | None = None,
                 extra_args: Sequence[str] = (),
                 start_timeout_s: float = 20.0, start: bool = True) -> None:
        self.profile = check_profile(profile)
        self.sensors = check_sensors(sensors)
        self.speed = check_speed(speed)
        self.seed = int(seed)
        self.home = check_home(home)
        if not (1 <= int(sysid) <= 254):
            raise ValueError(f"sysid {sysid!r} out of range 1..254")
        self.sysid = int(sysid)
        self._own_dir: str | None = None
        self._params_arg = params
        self.log_dir = os.fspath(log_dir) if log_dir is not None else None
        self.mission = os.fspath(mission) if mission is not None else None
        self.extra_args = tuple(extra_args)
        self.start_timeout_s = float(start_timeout_s)
        self.params: str | None = None
        self._proc = None
        self._observer: _Observer | None = None
        self._lock = threading.Lock()
        if start:
            self.start()

    # --- lifetime ---------------------------------------------------------------------------
    def _args(self) -> list[str]:
        args = ["--link", "tcpin:127.0.0.1:0", "--link", "udpin:127.0.0.1:0",
                "--link", "tcpin:127.0.0.1:0", "--profile", self.profile,
                "--speed", repr(self.speed), "--seed", str(self.seed), "--sysid", str(self.sysid)]
        if self.home is not None:
            args += ["--home", ",".join(repr(v) for v in self.home)]
        if self.params is not None:
            args += ["--params", self.params]
        if self.log_dir is not None:
            args += ["--log", self.log_dir]
        if self.mission is not None:
            args += ["--mission", self.mission]
        if self.sensors is not None:
            args += ["--sensors", self.sensors]
        return args + list(self.extra_args)

    def _prepare_params(self) -> None:
        p = self._params_arg
        if p is None:
            return
        if not isinstance(p, Mapping):
            self.params = os.fspath(p)
            return
        for name, value in p.items():
            if not isinstance(name, str) or not name or any(c.isspace() for c in name):
                raise ValueError(f"params: bad parameter name {name!r}")
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"params: {name} = {value!r} is not a finite number")
        self._own_dir = tempfile.mkdtemp(prefix="mavquad-vehicle-")
        self.params = os.path.join(self._own_dir, "vehicle.parm")
        with open(self.params, "w") as f:
            f.writelines(f"{name} {value!r}\n" for name, value in p.items())

    def start(self) -> "Vehicle":
        """Start the child and wait for its banner (its ports); VehicleError if it fails."""
        from mavquad.host.run_process import RunProcess
        if self._proc is not None:
            raise VehicleError("this Vehicle was started already")
        self._prepare_params()
        self._proc = RunProcess(*self._args(), banner_timeout_s=self.start_timeout_s)
        if not self._proc.alive() or len(self._proc.links) < 3:
            err = self._proc.stderr
            code = self._proc.stop()
            self._cleanup()
            raise VehicleError(f"mavquad run did not start (exit {code}): {_reason(err)}")
        return self

    def stop(self) -> int | None:
        """Stop the child (SIGINT: it saves its parameters and closes the log); returns its
        exit status (0 for an orderly stop), None if it was never started.  Idempotent."""
        with self._lock:
            if self._observer is not None:
                self._observer.close()
                self._observer = None
        if self._proc is None:
            return None
        code = self._proc.stop()
        self._cleanup()
        return code

    def _cleanup(self) -> None:
        if self._own_dir is not None:
            shutil.rmtree(self._own_dir, ignore_errors=True)
            self._own_dir = None

    def __enter__(self) -> "Vehicle":
        if self._proc is None:
            self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    # --- what the child reported ------------------------------------------------------------
    def _running(self):
        if self._proc is None:
            raise VehicleError("the vehicle is not started")
        return self._proc

    @property
    def alive(self) -> bool:
        return self._proc is not None and self._proc.alive()

    @property
    def returncode(self) -> int | None:
        return None if self._proc is None else self._proc.proc.returncode

    @property
    def stderr(self) -> str:
        """What the vehicle printed so far (banner, events, errors)."""
        return "" if self._proc is None else self._proc.stderr

    @property
    def pid(self) -> int:
        return self._running().proc.pid

    def _port_of(self, i: int) -> int:
        return self._running().port(i)


class _Observer:
    """A pymavlink reader thread on the vehicle's truth link: keeps the latest messages."""

    WANT = ("LOCAL_POSITION_NED", "ATTITUDE", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE")

    def __init__(self, port: int) -> None:
        from pymavlink import mavutil
        self._conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=254,
                                                retries=20)
        self._latest: dict[str, object] = {}
        self._cond = threading.Condition()
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="mavquad-truth", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop:
            try:
                m = self._conn.recv_match(type=list(self.WANT), blocking=True, timeout=0.2)
            except (OSError, ValueError):          # the vehicle went away / closed
                return
            if m is None:
                continue
            with self._cond:
                self._latest[m.get_type()] = m
                self._cond.notify_all()

    def truth(self, timeout_s: float, alive: bool, stderr) -> Truth:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not all(k in self._latest for k in self.WANT):
                left = deadline - time.monotonic()
                if left <= 0 or not alive:
                    raise VehicleError("no telemetry from the vehicle for truth: "
                                       f"{_tail(stderr()) or 'no output'}")
                self._cond.wait(min(left, 0.1))
            lp, att, gp, ess = (self._latest[k] for k in self.WANT)
            landed = ess.landed_state         # MAV_LANDED_STATE: 0 undefined, 1 on ground
        return Truth(
            t_s=lp.time_boot_ms * 1e-3, position_ned_m=(lp.x, lp.y, lp.z),
            velocity_ned_m_s=(lp.vx, lp.vy, lp.vz),
            attitude_rad=(att.roll, att.pitch, att.yaw),
            rates_frd_rad_s=(att.rollspeed, att.pitchspeed, att.yawspeed),
            lat_deg=gp.lat * 1e-7, lon_deg=gp.lon * 1e-7, alt_m=gp.alt * 1e-3,
            on_ground=None if landed in (None, 0) else landed == 1, source="telemetry")

    def close(self) -> None:
        self._stop = True
        self._thread.join(1.0)
        try:
            self._conn.close()
        except OSError:
            pass


def _reason(text: str) -> str:
    """The one line that says why (click's "Error: ..."), else the end of stderr."""
    for line in text.splitlines():
        if line.startswith("Error: "):
            return line[len("Error: "):]
    return _tail(text) or "no output"


def _tail(text: str, lines: int = 12) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


class FleetMember(_Served):
    """One vehicle of a `Fleet`: its sysid, ports, connection strings, truth and tlog (the
    same calls as a `Vehicle`'s); it lives and stops with its fleet."""

    def __init__(self, fleet: "Fleet", sysid: int, instance: int) -> None:
        self._fleet = fleet
        self.sysid = sysid
        self.instance = instance
        self._observer = None
        self._lock = threading.Lock()
        self._tlog_prefix = f"mavquad: vehicle {sysid} tlog "

    def _running(self):
        return self._fleet._running()

    def _port_of(self, i: int) -> int:
        return self._running().port(i, sysid=self.sysid)

    @property
    def alive(self) -> bool:
        return self._fleet.alive

    @property
    def stderr(self) -> str:
        return self._fleet.stderr

    def _close(self) -> None:
        with self._lock:
            if self._observer is not None:
                self._observer.close()
                self._observer = None


class Fleet(Sequence):
    """`mavquad run --count n` in one child process on free loopback ports: n vehicles
    (sysids 1..n from instance 0, homes `spacing_m` apart due east of `home`), each with
    its own ports (`fleet[i].connection_string(...)`, as a Vehicle's); a context manager.

    Keywords as `Vehicle`'s (profile, speed, seed, home, sensors: None is run's default,
    realistic, every vehicle its own noise; log_dir: each vehicle's tlog in
    log_dir/vehicleK/), plus spacing_m and layout ("line" or "grid").  The fleet's plants
    step as one numpy batch once there are enough of them
    (mavquad.sim.fleet_physics.BATCH_MIN_VEHICLES)."""

    def __init__(self, count: int, profile: str = "ardupilot", speed: float = 1.0, seed: int = 0,
                 home: Sequence[float] | None = None, *, spacing_m: float = 5.0,
                 layout: str = "line", log_dir: str | os.PathLike | None = None,
                 sensors: str | None = None,
                 extra_args: Sequence[str] = (), start_timeout_s: float = 60.0,
                 start: bool = True) -> None:
        if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 250:
            raise ValueError(f"count {count!r}: a fleet has 1 to 250 vehicles")
        if layout not in ("line", "grid"):
            raise ValueError(f"layout {layout!r}: line or grid")
        if not (isinstance(spacing_m, (int, float)) and math.isfinite(spacing_m) and spacing_m >= 0):
            raise ValueError(f"spacing_m {spacing_m!r}: a distance in metres, 0 or more")
        self.count = count
        self.profile = check_profile(profile)
        self.sensors = check_sensors(sensors)
        self.speed = check_speed(speed)
        self.seed = int(seed)
        self.home = check_home(home)
        self.spacing_m = float(spacing_m)
        self.layout = layout
        self.log_dir = os.fspath(log_dir) if log_dir is not None else None
        self.extra_args = tuple(extra_args)
        self.start_timeout_s = float(start_timeout_s)
        self._proc = None
        self._members = [FleetMember(self, k + 1, k) for k in range(count)]
        if count == 1:                              # one vehicle prints the plain banner
            self._members[0]._tlog_prefix = "mavquad: tlog "
        if start:
            self.start()

    def _args(self) -> list[str]:
        args = ["--count", str(self.count), "--instance", "0",
                "--link", "tcpin:127.0.0.1:0", "--link", "udpin:127.0.0.1:0",
                "--link", "tcpin:127.0.0.1:0", "--profile", self.profile,
                "--speed", repr(self.speed), "--seed", str(self.seed),
                "--spacing", repr(self.spacing_m), "--layout", self.layout]
        if self.home is not None:
            args += ["--home", ",".join(repr(v) for v in self.home)]
        if self.log_dir is not None:
            args += ["--log", self.log_dir]
        if self.sensors is not None:
            args += ["--sensors", self.sensors]
        return args + list(self.extra_args)

    def start(self) -> "Fleet":
        """Start the child and wait for its banner; VehicleError if it fails."""
        from mavquad.host.run_process import RunProcess
        if self._proc is not None:
            raise VehicleError("this Fleet was started already")
        self._proc = RunProcess(*self._args(), banner_timeout_s=self.start_timeout_s)
        reported = self._proc.vehicle_links if self.count > 1 else {1: self._proc.links}
        if not self._proc.alive() or any(len(reported.get(m.sysid, [])) < 3 for m in self._members):
            err = self._proc.stderr
            code = self._proc.stop()
            raise VehicleError(f"mavquad run --count {self.count} did not start (exit {code}): "
                               f"{_reason(err)}")
        if self.count == 1:                         # one vehicle prints the plain banner
            self._proc.vehicle_links[1] = list(self._proc.links)
        return self

    def stop(self) -> int | None:
        """Stop the child (SIGINT: every vehicle saves and closes its files); its exit
        status, None if never started.  Idempotent."""
        for m in self._members:
            m._close()
        if self._proc is None:
            return None
        return self._proc.stop(timeout_s=30.0)

    def _running(self):
        if self._proc is None:
            raise VehicleError("the fleet is not started")
        return self._proc

    def __enter__(self) -> "Fleet":
        if self._proc is None:
            self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def __getitem__(self, i):
        return self._members[i]

    def __len__(self) -> int:
        return len(self._members)

    def by_sysid(self, sysid: int) -> FleetMember:
        for m in self._members:
            if m.sysid == sysid:
                return m
        raise KeyError(f"no vehicle with sysid {sysid} in this fleet")

    @property
    def alive(self) -> bool:
        return self._proc is not None and self._proc.alive()

    @property
    def stderr(self) -> str:
        return "" if self._proc is None else self._proc.stderr

    @property
    def pid(self) -> int:
        return self._running().proc.pid

    @property
    def tlog_paths(self) -> list[str | None]:
        return [m.tlog_path for m in self._members]
