"""`mavquad.connect_fleet(n)`: a fleet of n vehicles in this process on one vehicle clock,
one lockstep pymavlink connection per vehicle (`fleet[i]`, a LockstepConnection).

The fleet is `mavquad run --count n`'s (host/fleet.py: one stepper, one endpoint routing by
link, the plants batched) with the LockstepLoop, each vehicle on an in-memory link of its
own.  Time is shared: a blocking `recv_match` on any connection steps the whole fleet until
its message arrives, so a script that waits on vehicle 2 sees vehicles 1 and 3 fly on too;
what the others sent meanwhile stays queued on their connections (read them, or
`fleet.advance(s)` reads all).  Deterministic for a seed, as one lockstep vehicle is.
"""
from __future__ import annotations

import os
from collections.abc import Iterator, Sequence

from mavquad.api.lockstep import DEFAULT_BLOCKING_LIMIT_S, LockstepConnection
from mavquad.api.options import check_home, check_profile, check_sensors


class LockstepFleet(Sequence):
    """n lockstep connections sharing one in-process fleet (a sequence of them, by index;
    `by_sysid(s)` by system id).  A context manager; `close()` saves and closes all."""

    def __init__(self, count: int, *, profile: str = "ardupilot", seed: int = 0,
                 home: tuple[float, float, float] | None = None, instance: int = 0,
                 spacing_m: float = 5.0, layout: str = "line",
                 log_dir: str | os.PathLike | None = None, sensors: str | None = None,
                 source_system: int = 255,
                 blocking_limit_s: float = DEFAULT_BLOCKING_LIMIT_S) -> None:
        from mavquad.host.fleet import FleetSession
        from mavquad.host.instances import FleetError, layout_fleet
        from mavquad.host.lockstep import LockstepLoop
        from mavquad.host.session import DEFAULT_HOME, RUN_SENSORS, SessionError
        from mavquad.transports.memory import MemoryLink

        check_profile(profile)
        home = check_home(home)
        check_sensors(sensors)
        if isinstance(count, bool) or not isinstance(count, int):
            raise ValueError(f"count must be an integer, got {count!r}")
        try:
            members = layout_fleet(count=count, profile=profile, home=home or DEFAULT_HOME,
                                   instance=instance, spacing_m=spacing_m, layout=layout,
                                   log_dir=os.fspath(log_dir) if log_dir else None)
        except FleetError as e:
            raise ValueError(str(e)) from None
        if log_dir and count > 1:
            from mavquad.io.tlog import log_directory
            log_directory(log_dir)
        links = [[MemoryLink(m.sysid, link_id=k)] for k, m in enumerate(members)]
        try:
            self._session = FleetSession(members, links, profile=profile, seed=seed,
                                         log=lambda text: None, loop_cls=LockstepLoop,
                                         sensors=sensors, sensors_default=RUN_SENSORS)
        except SessionError as e:
            raise ValueError(str(e)) from None
        loop = self._session.loop
        self.profile = profile
        self._connections = [
            LockstepConnection._member(v, loop, mine[0], profile=profile,
                                       source_system=source_system,
                                       blocking_limit_s=blocking_limit_s)
            for v, mine in zip(self._session.vehicles, links)]
        self._closed = False

    # --- the sequence of connections ----------------------------------------------------
    def __getitem__(self, i):
        return self._connections[i]

    def __len__(self) -> int:
        return len(self._connections)

    def __iter__(self) -> Iterator[LockstepConnection]:
        return iter(self._connections)

    def by_sysid(self, sysid: int) -> LockstepConnection:
        for c, v in zip(self._connections, self._session.vehicles):
            if v.sysid == sysid:
                return c
        raise KeyError(f"no vehicle with sysid {sysid} in this fleet")

    # --- time ---------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Vehicle time since boot [s], the same for every vehicle."""
        return self._session.stepper.t_us * 1e-6

    def advance(self, seconds: float) -> list[list]:
        """Let `seconds` of vehicle time pass for the whole fleet, reading every
        connection's messages as they come (so each one's `messages` stays current);
        returns what each received, in the fleet's order."""
        if not seconds >= 0:
            raise ValueError(f"advance: seconds must be >= 0, got {seconds!r}")
        end_us = self._session.stepper.t_us + round(seconds * 1e6)
        got: list[list] = [c._drain() for c in self._connections]
        loop = self._session.loop
        step_us = 20_000                       # read every 20 ms of vehicle time
        while self._session.stepper.t_us < end_us:
            loop.run_until(min(end_us, self._session.stepper.t_us + step_us))
            for i, c in enumerate(self._connections):
                c._take()
                got[i] += c._drain()
        return got

    @property
    def physics_batched(self) -> int:
        """How many of the fleet's plants step in the numpy batch."""
        return self._session.stepper.physics.batched

    # --- lifetime -----------------------------------------------------------------------
    def close(self) -> None:
        if not self._closed:
            self._closed = True
            for c in self._connections:
                c.close()
            self._session.close()

    def __enter__(self) -> "LockstepFleet":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def connect_fleet(count: int, **kwargs) -> LockstepFleet:
    """A lockstep fleet of `count` vehicles (sysids 1..count from instance 0), landed and
    disarmed at homes `spacing_m` apart due east of `home`; keywords as LockstepFleet."""
    return LockstepFleet(count, **kwargs)
