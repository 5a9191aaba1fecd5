"""A black-box harness for failsafe scenarios: `mavquad run` in a child process at a given
--speed, one pymavlink client on loopback, and every wait counted in VEHICLE time.

Why vehicle time: a scenario must mean the same thing at 1x and at 10x.  The client reads
the vehicle's clock from the time_boot_ms of its telemetry (ATTITUDE, raised to 20 Hz,
LOCAL_POSITION_NED, raised to 10 Hz), and everything periodic it sends (the GCS heartbeat
at 1 Hz, setpoint or stick streams at 10 Hz) is paced by that clock, from the receiving
thread; nothing sleeps a wall-clock amount that assumes a speed.  Wall-clock bounds exist
only as generous guards against a dead or stuck vehicle, never as figures under test.

What is recorded: the vehicle's (armed, mode) from its HEARTBEATs, consecutive duplicates
merged, with custom_mode decoded through firmware_sim.mavlink.identity's tables (ArduCopter
names for the ardupilot profile, the PX4 names QGC shows for px4: "Offboard", "Hold",
"Land", ...), each with the vehicle time it was first seen; the STATUSTEXTs; and the last
LOCAL_POSITION_NED.

The reading thread is support.observer's; Vehicle is an Observer that paces its periodic
sends from on_message.
"""
from __future__ import annotations

import concurrent.futures
import struct
import time
from typing import Callable, NamedTuple

from pymavlink import mavutil

from firmware_sim.mavlink.identity import (ARDUCOPTER_MODE_BY_NUMBER, ARDUCOPTER_MODE_NUMBERS,
                                           PX4_MODES, PX4_ENCODING, px4_custom_mode, px4_split)
from mavquad.host.run_process import RunProcess
from support.observer import Observer

mavlink = mavutil.mavlink
STREAM_PERIOD_S = 0.1       # setpoint / stick streams: 10 Hz of vehicle time
GCS_HEARTBEAT_PERIOD_S = 1.0
WALL_GUARD_S = 60.0         # the most any single wait may take in wall time (a dead vehicle)

_PX4_NAME = {(m.main, m.sub): m.name for m in PX4_MODES if m.firmware_mode != "STABILIZE"}
_PX4_NAME[PX4_ENCODING["STABILIZE"]] = "Stabilized"


def mode_name(profile: str, custom_mode: int) -> str:
    """The heartbeat's custom_mode as the profile's mode name."""
    if profile == "ardupilot":
        return ARDUCOPTER_MODE_BY_NUMBER.get(custom_mode, f"mode{custom_mode}")
    main, sub = px4_split(custom_mode)
    if main != 4:                   # only AUTO has sub modes
        sub = 0
    return _PX4_NAME.get((main, sub), f"px4:{main}.{sub}")


class ModeEvent(NamedTuple):
    t_s: float          # vehicle time it was first seen [s]
    armed: bool
    mode: str


class ScenarioFailed(AssertionError):
    pass


class Vehicle(Observer):
    """One `mavquad run --speed SPEED` and its client; use as a context manager."""

    def __init__(self, speed: float, profile: str = "ardupilot", seed: int = 0):
        self.speed = float(speed)
        self.profile = profile
        self.rp = RunProcess("--link", "udpin:127.0.0.1:0", "--speed", f"{speed:g}",
                             "--profile", profile, "--seed", str(seed))
        if not self.rp.alive() or not self.rp.links:
            raise ScenarioFailed(f"mavquad run did not start:\n{self.rp.stderr}")
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{self.rp.port(0)}",
                                          source_system=255, source_component=190,
                                          dialect="all")
        conn.target_system, conn.target_component = 1, 1
        # the GCS heartbeat is paced in vehicle time by on_message, not by the Observer
        super().__init__(conn=conn, heartbeat_period_s=None, recv_timeout_s=0.05,
                         vehicle_component=1, start=False)
        self.t_s = 0.0                                   # latest vehicle time seen [s]
        self.modes: list[ModeEvent] = []
        self.texts: list[tuple[float, str]] = []
        self._chunks: dict[int, tuple[float, list[str]]] = {}
        self.lpos = None                                 # last LOCAL_POSITION_NED
        self.home_amsl_m: float | None = None          # from GLOBAL_POSITION_INT
        self.lpos_log: list[tuple[float, float, float, float]] = []   # (t_s, n, e, d)
        self.acks: list = []
        self.armable = False                             # SYS_STATUS's PREARM_CHECK health bit
        self.sys_status_n = 0                            # SYS_STATUS messages seen
        self.param_values: dict[str, float] = {}
        self.gcs_heartbeat = True                        # send the 1 Hz GCS heartbeat
        self.gcs_heartbeat_t_s = 0.0                     # when the last one was sent
        self._streams: dict[str, tuple[float, Callable[[], None], float]] = {}
        self._next_hb_t_s = 0.0
        self._hello()
        self.start()
        self.wait_for(lambda v: v.modes, 10.0, "a vehicle HEARTBEAT")
        for msg_id, hz in ((mavlink.MAVLINK_MSG_ID_ATTITUDE, 20.0),
                           (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 10.0)):
            self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)

    # --- plumbing (send() and heartbeat() are the Observer's) ----------------------------------
    def _hello(self) -> None:
        """The vehicle listens (udpin): speak until it answers."""
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline:
            self.heartbeat()
            m = self.c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if m is not None and self.from_vehicle(m):
                self._record(m)
                return
        raise ScenarioFailed(f"no vehicle heartbeat:\n{self.rp.stderr}")

    def on_message(self, m) -> None:
        """The reading thread, with self.cond held: record, then the periodic sends, paced by
        the vehicle's clock (an error here ends the thread; wait_for raises it)."""
        self._record(m)
        t = self.t_s
        if self.gcs_heartbeat and t >= self._next_hb_t_s:
            self.heartbeat()
            self.gcs_heartbeat_t_s = t
            self._next_hb_t_s = t + GCS_HEARTBEAT_PERIOD_S
        for name, (period, fn, due) in list(self._streams.items()):
            if t >= due:
                fn()
                self._streams[name] = (period, fn, t + period)

    def _record(self, m) -> None:
        kind = m.get_type()
        boot_ms = getattr(m, "time_boot_ms", None)
        if boot_ms is not None and kind in ("ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT",
                                            "SYSTEM_TIME"):
            self.t_s = max(self.t_s, boot_ms / 1000.0)
        if kind == "HEARTBEAT":
            ev = (bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
                  mode_name(self.profile, m.custom_mode))
            if not self.modes or (self.modes[-1].armed, self.modes[-1].mode) != ev:
                self.modes.append(ModeEvent(self.t_s, *ev))
        elif kind == "STATUSTEXT":
            self._on_statustext(m)
        elif kind == "LOCAL_POSITION_NED":
            self.lpos = m
            self.lpos_log.append((m.time_boot_ms / 1000.0, m.x, m.y, m.z))
        elif kind == "GLOBAL_POSITION_INT":
            self.home_amsl_m = (m.alt - m.relative_alt) / 1000.0
        elif kind == "COMMAND_ACK":
            self.acks.append(m)
        elif kind == "SYS_STATUS":
            self.armable = bool(m.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK)
            self.sys_status_n += 1
        elif kind == "PARAM_VALUE":
            value = m.param_value
            if self.profile == "px4" and m.param_type == mavlink.MAV_PARAM_TYPE_INT32:
                value = struct.unpack("<i", struct.pack("<f", value))[0]
            self.param_values[m.param_id] = value

    def _on_statustext(self, m) -> None:
        """Texts longer than 50 characters come in chunks sharing a non-zero id."""
        if not getattr(m, "id", 0):
            self.texts.append((self.t_s, m.text))
            return
        t, parts = self._chunks.get(m.id, (self.t_s, []))
        parts.append(m.text)
        if len(m.text) < 50:                     # the last chunk is the short one
            self._chunks.pop(m.id, None)
            self.texts.append((t, "".join(parts)))
        else:
            self._chunks[m.id] = (t, parts)

    def close(self) -> None:
        self.stop()
        self.rp.stop()
        self.c.close()

    def __enter__(self) -> "Vehicle":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- waiting, in vehicle time ---------------------------------------------------------
    def wait_for(self, pred: Callable[["Vehicle"], object], vehicle_s: float, what: str):
        """Wait until pred(self) is true; fail after `vehicle_s` seconds of vehicle time
        (or the wall guard, if the vehicle stops answering)."""
        t_end = self.t_s + vehicle_s
        wall_end = time.monotonic() + min(WALL_GUARD_S, 10.0 + 3.0 * vehicle_s / self.speed)
        with self.cond:
            while True:
                if self.reader_error is not None:
                    raise self.reader_error
                v = pred(self)
                if v:
                    return v
                if self.t_s > t_end:
                    raise ScenarioFailed(f"{self.speed:g}x: no {what} within {vehicle_s:g} s of "
                                         f"vehicle time; {self.summary()}")
                if time.monotonic() > wall_end:
                    raise ScenarioFailed(f"{self.speed:g}x: vehicle stopped answering waiting for "
                                         f"{what}; {self.summary()}\n{self.rp.stderr[-2000:]}")
                self.cond.wait(0.1)

    def wait_vehicle_s(self, dt_s: float) -> None:
        t_end = self.t_s + dt_s
        self.wait_for(lambda v: v.t_s >= t_end, dt_s + 1.0, f"{dt_s:g} s of vehicle time")

    def mode_seen(self, mode: str, armed: bool | None = None):
        return any(e.mode == mode and (armed is None or e.armed == armed) for e in self.modes)

    def now(self) -> tuple[bool, str]:
        e = self.modes[-1]
        return e.armed, e.mode

    def text_seen(self, words: str) -> bool:
        return any(words in t for _, t in self.texts)

    def summary(self) -> str:
        return (f"modes={self.sequence()} texts={[t for _, t in self.texts]} "
                f"pos={self.position()}")

    # --- what the vehicle did -----------------------------------------------------------------
    def sequence(self) -> list[tuple[bool, str]]:
        return [(e.armed, e.mode) for e in self.modes]

    def position(self) -> tuple[float, float, float] | None:
        m = self.lpos
        return None if m is None else (m.x, m.y, m.z)

    # --- commands -----------------------------------------------------------------------------
    def command(self, cmd: int, *params: float, vehicle_s: float = 3.0):
        """COMMAND_LONG, resent each vehicle second until its ACK; returns the ACK."""
        p = list(params) + [0.0] * (7 - len(params))
        n0 = len(self.acks)
        for attempt in range(3):
            self.send("command_long_send", 1, 1, cmd, attempt, *p)
            try:
                return self.wait_for(lambda v: next((a for a in v.acks[n0:] if a.command == cmd), None),
                                     vehicle_s / 3, f"ACK of command {cmd}")
            except ScenarioFailed:
                continue
        raise ScenarioFailed(f"{self.speed:g}x: no ACK of command {cmd}; {self.summary()}")

    def set_param(self, name: str, value: float) -> None:
        kind = mavlink.MAV_PARAM_TYPE_REAL32 if isinstance(value, float) else mavlink.MAV_PARAM_TYPE_INT32
        wire = float(value)
        if kind == mavlink.MAV_PARAM_TYPE_INT32 and self.profile == "px4":    # PX4 is bytewise
            wire = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        for _ in range(3):
            self.param_values.pop(name, None)
            self.send("param_set_send", 1, 1, name.encode(), wire, kind)
            try:
                got = self.wait_for(lambda v: name in v.param_values, 1.0, f"PARAM_VALUE {name}")
            except ScenarioFailed:
                continue
            if abs(self.param_values[name] - value) > 1e-4 * max(1.0, abs(value)):
                raise ScenarioFailed(f"{name} = {value} refused (now {self.param_values[name]})")
            return
        raise ScenarioFailed(f"{self.speed:g}x: no PARAM_VALUE for {name}")

    def set_params(self, **values: float) -> None:
        for name, value in values.items():
            self.set_param(name, value)

    def custom_mode_of(self, mode: str) -> int:
        """Firmware mode name (commander/api.py MODES) -> the profile's custom_mode word."""
        if self.profile == "ardupilot":
            return ARDUCOPTER_MODE_NUMBERS[mode]
        return px4_custom_mode(*PX4_ENCODING[mode])

    def shown_name(self, mode: str) -> str:
        """Firmware mode name -> the name its heartbeat decodes to in this profile."""
        return mode_name(self.profile, self.custom_mode_of(mode))

    def set_mode(self, mode: str, shown: str | None = None) -> None:
        """SET_MODE to a firmware mode; waits until the heartbeat shows it (`shown`: the
        profile's name, default the firmware name)."""
        shown = shown or self.shown_name(mode)
        custom = self.custom_mode_of(mode)
        for _ in range(3):
            self.send("set_mode_send", 1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom)
            try:
                self.wait_for(lambda v: v.now()[1] == shown, 1.0, f"mode {shown}")
                return
            except ScenarioFailed:
                continue
        raise ScenarioFailed(f"{self.speed:g}x: mode {mode} not entered; {self.summary()}")

    def arm(self, vehicle_s: float = 8.0) -> None:
        """Arm once SYS_STATUS reports the pre-arm checks passed (as a ground station's
        "Ready to fly": on realistic sensors the estimator settles about 1.2 s after boot,
        and an ARM sent before is refused with a text that would differ between speeds),
        retried while they settle (vehicle time)."""
        t_end = self.t_s + vehicle_s
        n0 = self.sys_status_n                           # a SYS_STATUS sent in the mode now
        self.wait_for(lambda v: v.sys_status_n > n0 and v.armable, vehicle_s,
                      "SYS_STATUS pre-arm checks passed")
        ack = None
        while self.t_s < t_end:
            ack = self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            if ack.result == mavlink.MAV_RESULT_ACCEPTED:
                self.wait_for(lambda v: v.now()[0], 1.0, "armed heartbeat")
                return
            self.wait_vehicle_s(0.5)
        raise ScenarioFailed(f"{self.speed:g}x: arming refused ({ack and ack.result}); {self.summary()}")

    def takeoff(self, alt_m: float) -> None:
        """alt_m above home; the px4 profile reads param7 as AMSL (as PX4 and MAVSDK do)."""
        param7 = alt_m
        if self.profile == "px4":
            self.wait_for(lambda v: v.home_amsl_m is not None, 3.0, "GLOBAL_POSITION_INT")
            param7 += self.home_amsl_m
        ack = self.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, param7)
        if ack.result != mavlink.MAV_RESULT_ACCEPTED:
            raise ScenarioFailed(f"take-off refused: {ack.result}; {self.summary()}")
        self.wait_for(lambda v: v.lpos is not None and -v.lpos.z > alt_m - 0.3, 20.0,
                      f"take-off to {alt_m} m")

    # --- streams, paced in vehicle time -----------------------------------------------------------
    def start_stream(self, name: str, fn: Callable[[], None], period_s: float = STREAM_PERIOD_S) -> None:
        fn()
        with self.cond:
            self._streams[name] = (period_s, fn, self.t_s + period_s)

    def stop_stream(self, name: str) -> float:
        """Stop a stream; returns the vehicle time it stopped at."""
        with self.cond:
            self._streams.pop(name, None)
            return self.t_s

    def velocity_ned(self, vn: float, ve: float, vd: float) -> None:
        mask = 0b0000_1111_1100_0111       # velocities only (positions, accels, yaw ignored)
        self.send("set_position_target_local_ned_send", 0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED,
                  mask, 0, 0, 0, vn, ve, vd, 0, 0, 0, 0, 0)

    def position_ned(self, n: float, e: float, d: float) -> None:
        mask = 0b0000_1111_1111_1000       # positions only
        self.send("set_position_target_local_ned_send", 0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED,
                  mask, n, e, d, 0, 0, 0, 0, 0, 0, 0, 0)

    def sticks(self, x: int, y: int, z: int, r: int) -> None:
        self.send("manual_control_send", 1, x, y, z, r, 0)


SETTLE_S = 0.5               # vehicle time after a scenario before its texts are compared


def run_at_speeds(scenario: Callable[[Vehicle], dict], speeds=(1.0, 10.0), profile="ardupilot"):
    """Fly `scenario(vehicle)` at each speed concurrently (one process each); returns
    {speed: (vehicle, scenario's result)} with the vehicles closed."""
    return run_many({None: scenario}, speeds, profile)[None]


def run_many(scenarios: dict, speeds=(1.0, 10.0), profile="ardupilot") -> dict:
    """Every scenario at every speed, all concurrently: {key: {speed: (vehicle, result)}}.
    A failure in any run is raised (the first one, after all have ended)."""

    def one(scenario, speed):
        with Vehicle(speed, profile) as v:
            result = scenario(v)
            # the STATUSTEXT of the last event may trail the HEARTBEAT that showed it
            v.wait_vehicle_s(SETTLE_S)
            return v, result

    with concurrent.futures.ThreadPoolExecutor(len(scenarios) * len(speeds)) as pool:
        futures = {(k, s): pool.submit(one, fn, s) for k, fn in scenarios.items() for s in speeds}
        concurrent.futures.wait(futures.values())
        out: dict = {}
        for (k, s), f in futures.items():
            out.setdefault(k, {})[s] = f.result()
        return out


def format_sequence(seq) -> str:
    return " -> ".join(f"{'armed' if a else 'disarmed'} {m}" for a, m in seq)
