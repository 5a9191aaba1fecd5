"""`mavquad.connect()`: a vehicle in this process behind pymavlink's own `mavfile`, on
vehicle time only.

`LockstepConnection` subclasses `pymavlink.mavutil.mavfile`, so what a pymavlink script
calls -- `mav.*_send`, `recv_msg`, `recv_match`, `wait_heartbeat`, `messages`,
`flightmode`, `mode_mapping()`, `set_mode()`, `arducopter_arm()`, `motors_armed_wait()`,
`param_set_send()`, `setup_signing()` ... -- is pymavlink's code.  Only the transport and
the waiting are mavquad's:

- `write(buf)` (what `mav.*_send` ends in) hands the packed bytes to the vehicle's link,
  where its own parser decodes them (CRC, signing, sequence as on a wire); the vehicle
  handles them at the current vehicle time and its answer is packed at once.
- `recv(n)` returns bytes the vehicle has packed; it never advances time, so
  `recv_msg()` and a non-blocking `recv_match()` return None once the queue is empty.
- `recv_match(..., blocking=True, timeout=T)` steps the vehicle until a matching message
  has arrived or T seconds of *vehicle* time have passed (None then), and returns as soon
  as it arrives: no wall clock anywhere.  Without a timeout it waits up to
  `blocking_limit_s` of vehicle time and raises `LockstepTimeout` (a real link would wait
  forever; a test should not).
- `advance(seconds)` lets time pass while reading everything (so `messages`,
  `flightmode` and the parameters stay current) and returns what arrived.

The vehicle is `mavquad run`'s session (host/session.py) with a `LockstepLoop`
(host/lockstep.py) instead of the paced loop, on an in-memory link (transports/memory.py):
the same firmware, plant, endpoint and tick.  Runs with the same arguments and the same
client calls produce the same bytes; the one exception is MAVLink 2 signing, whose
timestamps are wall-clock time by the standard (pymavlink's and the vehicle's).
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from pymavlink import mavutil

from mavquad.api.options import check_home, check_profile, check_sensors
from mavquad.api.truth import Truth, truth_from_plant

DEFAULT_BLOCKING_LIMIT_S = 3600.0


class LockstepTimeout(TimeoutError):
    """A blocking wait without a timeout saw nothing matching in `blocking_limit_s`."""


class LockstepConnection(mavutil.mavfile):
    """A pymavlink connection to an in-process vehicle on vehicle time (see the module)."""

    def __init__(self, *, profile: str = "ardupilot", seed: int = 0,
                 home: tuple[float, float, float] | None = None,
                 params: str | os.PathLike | Mapping[str, float] | None = None,
                 sysid: int = 1, log_dir: str | os.PathLike | None = None,
                 sensors: str | None = None,
                 source_system: int = 255, source_component: int = 0,
                 dialect: str | None = None,
                 blocking_limit_s: float = DEFAULT_BLOCKING_LIMIT_S) -> None:
        from mavquad.host.lockstep import LockstepLoop
        from mavquad.host.session import RUN_SENSORS, Session, SessionError
        from mavquad.transports.memory import MemoryLink

        check_profile(profile)
        home = check_home(home)
        check_sensors(sensors)
        chosen = sensors is not None
        if not chosen and isinstance(params, Mapping) and params.get("SIM_SENSORS") in (0, 1):
            sensors = ("ideal", "realistic")[int(params["SIM_SENSORS"])]   # as in a --params file
        if dialect is not None:
            mavutil.set_dialect(dialect)          # as mavutil.mavlink_connection(dialect=)
        self._link = MemoryLink(sysid)
        params_path = None if params is None or isinstance(params, Mapping) else os.fspath(params)
        try:
            self._session = Session([self._link], profile=profile, home=home,
                                    params_path=params_path, seed=seed, sysid=sysid,
                                    log_dir=os.fspath(log_dir) if log_dir else None,
                                    log=lambda text: None, loop_cls=LockstepLoop, sensors=sensors,
                                    sensors_default=RUN_SENSORS)
        except SessionError as e:
            raise ValueError(str(e)) from None
        if isinstance(params, Mapping):
            from firmware_sim.params import ParamError
            try:
                for name, value in params.items():
                    if not (chosen and name == "SIM_SENSORS"):     # sensors= wins, as --sensors
                        self._session.params.set(name, value)
            except ParamError as e:
                self._session.close()
                raise ValueError(f"params: {e}") from None
        self._setup(self._session.loop, self._link, profile=profile,
                    source_system=source_system, source_component=source_component,
                    blocking_limit_s=blocking_limit_s, owner=True)

    @classmethod
    def _member(cls, assembly, loop, link, *, profile: str, source_system: int = 255,
                source_component: int = 0,
                blocking_limit_s: float = DEFAULT_BLOCKING_LIMIT_S) -> "LockstepConnection":
        """A connection to one vehicle of a lockstep fleet (LockstepFleet): its own link,
        the fleet's loop; closing it leaves the fleet running (close the fleet)."""
        self = cls.__new__(cls)
        self._session = assembly
        self._link = link
        self._setup(loop, link, profile=profile, source_system=source_system,
                    source_component=source_component, blocking_limit_s=blocking_limit_s,
                    owner=False)
        return self

    def _setup(self, loop, link, *, profile: str, source_system: int, source_component: int,
               blocking_limit_s: float, owner: bool) -> None:
        self._loop = loop
        self._link = link
        self._owner = owner
        self._rx = bytearray()
        self._closed = False
        self.blocking_limit_s = float(blocking_limit_s)
        self.profile = profile
        super().__init__(None, "lockstep:", source_system=source_system,
                         source_component=source_component, input=False)
        self._timestamp = 0.0                     # messages stamped with vehicle time
        self._loop.start()                        # the first heartbeat, at t = 0
        self._take()

    # --- vehicle time -------------------------------------------------------------------
    @property
    def time_us(self) -> int:
        """Vehicle time since boot [us]."""
        return self._session.vehicle.t_us

    @property
    def time_s(self) -> float:
        """Vehicle time since boot [s]."""
        return self._session.vehicle.t_us * 1e-6

    @property
    def sensors(self) -> str:
        """What the cascade flies on: "realistic" or "ideal" (SIM_SENSORS at start or at
        the last reboot)."""
        return self._session.sensors

    @property
    def truth(self) -> Truth:
        """The plant's exact state now (NED about home, SI)."""
        return truth_from_plant(self._session.plant, self.time_us, self._session.home)

    @property
    def tlog_path(self) -> str | None:
        """The .tlog being written (log_dir given), else None."""
        tlog = self._session.tlog
        return str(tlog.path) if tlog is not None else None

    def _take(self) -> bool:
        out = self._link.outbox
        if out:
            self._rx += out
            out.clear()
            return True
        return False

    def _step(self, end_us: int) -> bool:
        """Step towards `end_us` until bytes arrive; True if some did."""
        self._check_open()
        link = self._link
        self._loop.run_until(end_us, until=lambda: bool(link.outbox))
        return self._take()

    def advance(self, seconds: float) -> list:
        """Let `seconds` of vehicle time pass, reading every message the vehicle sends
        (each posted as recv_msg() posts it: `messages`, `flightmode`, parameters
        updated); returns them in order.  Messages already queued are read first."""
        if not seconds >= 0:
            raise ValueError(f"advance: seconds must be >= 0, got {seconds!r}")
        end_us = self.time_us + round(seconds * 1e6)
        got = self._drain()
        while self.time_us < end_us:
            self._step(end_us)
            got += self._drain()
        return got

    def _drain(self) -> list:
        out = []
        while True:
            m = self.recv_msg()
            if m is None:
                return out
            out.append(m)

    # --- mavfile's transport hooks ------------------------------------------------------
    def write(self, buf) -> None:
        """Bytes from pymavlink's packer: handled by the vehicle now (vehicle time)."""
        self._check_open()
        self._link.feed(bytes(buf))
        self._loop.receive()
        self._take()

    def recv(self, n: int | None = None) -> bytes:
        rx = self._rx
        if n is None or n >= len(rx):
            data = bytes(rx)
            rx.clear()
        else:
            data = bytes(rx[:n])
            del rx[:n]
        return data

    def pre_message(self) -> None:
        self._timestamp = self.time_s             # msg._timestamp: vehicle seconds

    def select(self, timeout: float) -> bool:
        """Wait up to `timeout` s of vehicle time for data (pymavlink's helpers call it)."""
        if self._rx:
            return True
        return self._step(self.time_us + round(max(timeout, 0.0) * 1e6))

    def time_since(self, mtype: str) -> float:
        """Vehicle seconds since the last `mtype` arrived (pymavlink's uses wall time)."""
        msg = self.messages.get(mtype)
        if msg is None:
            return float("inf")
        return self.time_s - msg._timestamp

    # --- waiting on vehicle time ----------------------------------------------------------
    def recv_match(self, condition: str | None = None, type: Any = None,
                   blocking: bool = False, timeout: float | None = None):
        """pymavlink's recv_match with `timeout` in vehicle seconds: the next message of
        `type` (a name or a list/set of names) for which `condition` holds, stepping the
        vehicle while waiting (blocking); None when nothing matched within `timeout`, or
        at once when not blocking and nothing is queued."""
        if type is not None and not isinstance(type, (list, set, tuple)):
            type = [type]
        if timeout is not None:
            deadline = self.time_us + round(timeout * 1e6)
        else:
            deadline = self.time_us + round(self.blocking_limit_s * 1e6)
        while True:
            m = self.recv_msg()
            if m is None:
                if not blocking or self.time_us >= deadline:
                    if blocking and timeout is None:
                        raise LockstepTimeout(
                            f"no {'/'.join(type) if type else 'message'} matching "
                            f"{condition!r} in {self.blocking_limit_s:g} s of vehicle time "
                            "(recv_match without a timeout)")
                    return None
                for hook in self.idle_hooks:
                    hook(self)
                self._step(deadline)
                continue
            if type is not None and m.get_type() not in type:
                continue
            state = self.sysid_state.get(m.get_srcSystem())
            if state is None or not mavutil.evaluate_condition(condition, state.messages):
                continue
            return m

    # --- lifetime -------------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise ValueError("the lockstep connection is closed")

    def close(self) -> None:
        """Save parameters and the mission (when a file was given), close the tlog."""
        if not self._closed:
            self._closed = True
            if self._owner:
                self._session.close()

    def stats(self) -> dict:
        """The loop's counters (ticks, vehicle seconds, messages in and out)."""
        return self._loop.summary()


def connect(*, profile: str = "ardupilot", seed: int = 0,
            home: tuple[float, float, float] | None = None,
            params: str | os.PathLike | Mapping[str, float] | None = None,
            **kwargs: Any) -> LockstepConnection:
    """A lockstep connection to a new in-process vehicle, landed and disarmed at `home`
    (default PX4 SITL's Zurich home), vehicle time 0, the first HEARTBEAT queued.

    profile: "ardupilot" or "px4".  seed: the plant's noise (wind turbulence).
    params: a parameter file (.parm or QGC .params, loaded, and saved on change as
    `mavquad run --params` does) or a {name: value} mapping set before the first tick.
    sensors: "realistic" (sensor noise and the estimator, as `mavquad run` and SITL; the
    default, over a SIM_SENSORS in `params`) or "ideal" (the cascade flies on the true
    state: positions to the centimetre; docs/TESTING.md, "Sensors").
    Other keywords: sysid, log_dir (a .tlog there), source_system, source_component,
    dialect, blocking_limit_s (see LockstepConnection)."""
    return LockstepConnection(profile=profile, seed=seed, home=home, params=params, **kwargs)
