"""A fleet in one process (`mavquad run --count N`): N vehicles, each with its own links,
parameters, mission, console and .tlog, served by one run loop on one clock.

The loop (runtime.RunLoop, or lockstep.LockstepLoop) sees the fleet through the same two
seams as one vehicle:

- `FleetStepper` is its Stepper: one physics tick is every vehicle's controller (each at its
  own rate groups' times), then all the plants together (mavquad.sim.fleet_physics: one
  numpy batch for those that share a model and wind), then each vehicle's battery and
  clock.  All vehicles share the vehicle time.
- `FleetEndpoint` is its Endpoint: a link belongs to one vehicle (`link_of`), so a message
  from a peer goes to that vehicle's Autopilot only, and what a vehicle sends "to every
  peer" goes to every peer of its own links (`(link_id, None)`), never another's.

Each vehicle's .tlog is written here (the loop's own tlog is off): what it received as it
is handed over, what it sent from the packing the links made (the loop's `watch` sees every
batch after sending).  The console lines carry the vehicle's sysid.
"""
from __future__ import annotations

from typing import Sequence

from mavquad.host.console import Console
from mavquad.host.instances import Member
from mavquad.host.runtime import RunLoop, RunStats
from mavquad.host.session import VehicleAssembly
from mavquad.sim.fleet_physics import BATCH_MIN_VEHICLES, FleetPhysics

STREAM_PHASE_SPREAD_US = 1_000_000


class FleetStepper:
    """The fleet as the loop's Stepper: `step()` advances every vehicle one physics tick."""

    def __init__(self, vehicles: Sequence, batch_min: int = BATCH_MIN_VEHICLES):
        periods = {v.period_us for v in vehicles}
        if len(periods) != 1:
            raise ValueError("a fleet's vehicles share one physics tick")
        self.vehicles = list(vehicles)
        self.period_us = periods.pop()
        self.physics = FleetPhysics(self.vehicles, batch_min=batch_min)
        self.t_us = self.vehicles[0].t_us

    def step(self) -> None:
        vehicles = self.vehicles
        for v in vehicles:
            v.control()
        self.physics.step()
        for v in vehicles:
            v.after_physics()
        self.t_us = vehicles[0].t_us


class FleetEndpoint:
    """Routes the loop's calls to the vehicle that owns the link (module docstring)."""

    def __init__(self, autopilots: Sequence, links_of: Sequence[Sequence[int]], tlogs: Sequence):
        self.autopilots = list(autopilots)
        self.links_of = [tuple(ids) for ids in links_of]
        self.tlogs = list(tlogs)
        self.link_of: dict[int, int] = {}
        for i, ids in enumerate(self.links_of):
            for link_id in ids:
                if link_id in self.link_of:
                    raise ValueError(f"link {link_id} given to two vehicles")
                self.link_of[link_id] = i

    def handle(self, msg, peer, now_us: int) -> None:
        i = self.link_of[peer[0]]
        tlog = self.tlogs[i]
        if tlog is not None:
            tlog.write(now_us, msg.get_msgbuf())
        self.autopilots[i].handle(msg, peer, now_us)

    def poll(self, now_us: int) -> list:
        out = []
        for ap, links in zip(self.autopilots, self.links_of):
            got = ap.poll(now_us)
            if not got:
                continue
            for msg, peer in got:
                if peer is None:                     # every peer of this vehicle's links
                    out.extend([(msg, (link_id, None)) for link_id in links])
                else:
                    out.append((msg, peer))
        return out

    def count_comm_error(self, n: int = 1, peer=None) -> None:
        if peer is not None and peer[0] in self.link_of:
            self.autopilots[self.link_of[peer[0]]].count_comm_error(n, peer)

    def peer_gone(self, peer) -> None:
        i = self.link_of.get(peer[0])
        if i is not None:
            self.autopilots[i].peer_gone(peer)

    def vehicle_of(self, out) -> dict[int, list]:
        """A sent batch split by vehicle index (each message once)."""
        by: dict[int, list] = {}
        seen: set[int] = set()
        for item in out:
            msg, peer = item
            if id(msg) in seen:
                continue
            seen.add(id(msg))
            by.setdefault(self.link_of[peer[0]], []).append(item)
        return by


class FleetSession:
    """N vehicles (mavquad.host.instances.Member each) on their opened links, one loop.

    `links_per_member[k]` are vehicle k's opened links, whose link_id is their index in the
    concatenation of all (the loop's list).  Each vehicle's plant and sensor noise is
    seeded with `seed + k`, so vehicles differ and the fleet is deterministic for a seed.
    sensors: "ideal" or "realistic" for every vehicle (each reads its own plant, which the
    batch physics keeps current); None: each vehicle's --params SIM_SENSORS, else
    `sensors_default` (as VehicleAssembly)."""

    def __init__(self, members: Sequence[Member], links_per_member: Sequence[Sequence], *,
                 profile: str = "ardupilot", speed: float = 1.0, seed: int = 0,
                 mission_path=None, log=None, loop_cls: type[RunLoop] = RunLoop,
                 batch_min: int = BATCH_MIN_VEHICLES, sensors: str | None = None,
                 sensors_default: str | None = None):
        self.members = list(members)
        self.links = [link for links in links_per_member for link in links]
        self.profile = profile
        self.speed = speed
        self.vehicles: list[VehicleAssembly] = []
        for k, m in enumerate(self.members):
            self.vehicles.append(VehicleAssembly(
                sysid=m.sysid, profile=profile, home=m.home, params_path=m.params_path,
                seed=seed + k, log_dir=m.log_dir, mission_path=mission_path, sensors=sensors,
                sensors_default=sensors_default))
        ids = [[link.link_id for link in links] for links in links_per_member]
        self.consoles = [Console(list(links), v.commander, who=f"sysid {v.sysid}: ")
                         for v, links in zip(self.vehicles, links_per_member)]
        self.stepper = FleetStepper([v.vehicle for v in self.vehicles], batch_min=batch_min)
        self.endpoint = FleetEndpoint([v.autopilot for v in self.vehicles], ids,
                                      [v.tlog for v in self.vehicles])
        self.loop = loop_cls(self.stepper, self.endpoint, self.links, tick_us=self.stepper.period_us,
                             speed=speed, tlog=None, housekeeping=self._housekeeping, log=log,
                             watch=self._sent)
        for k, (v, links) in enumerate(zip(self.vehicles, links_per_member)):
            v.use_links(links)                       # its own key and replay table
            v.report_error = lambda what, e: self.loop._report(what, e, None)
            v.log_line = self.loop._log
            # spread the vehicles' stream phases over a second (in whole ms): in phase, a
            # fleet of 100 built all its 2 Hz messages in one 37 ms burst every 0.5 s
            v.endpoint.streams.phase_us = (k * STREAM_PHASE_SPREAD_US // len(self.vehicles)) // 1000 * 1000

    def _sent(self, out, t_us: int) -> None:
        """What the loop sent: each vehicle's console and .tlog (one packing per message)."""
        for i, items in self.endpoint.vehicle_of(out).items():
            self.consoles[i].sent(items, t_us)
            tlog = self.vehicles[i].tlog
            if tlog is not None:
                for msg, _peer in items:
                    buf = msg.get_msgbuf()
                    if buf:                          # packed: some peer got it
                        tlog.write(t_us, bytes(buf))

    def _housekeeping(self) -> None:
        t_us = self.stepper.t_us
        for console, v in zip(self.consoles, self.vehicles):
            console.tick(t_us)
            v.save_files()

    def banner(self) -> list[str]:
        lines = [f"fleet of {len(self.vehicles)}, profile {self.profile}, speed {self.speed:g}x, "
                 f"physics batched for {self.stepper.physics.batched} of {len(self.vehicles)}"]
        for m, v, links in zip(self.members, self.vehicles, self._links_by_member()):
            lines.append(f"vehicle sysid {v.sysid} (instance {m.instance}), sensors {v.sensors}, home "
                         f"{v.home[0]:.7f},{v.home[1]:.7f},{v.home[2]:g} m")
            lines += [f"vehicle {v.sysid} link {link.describe()}" for link in links]
            lines += [f"vehicle {v.sysid}: {w}" for w in v.warnings]
            if v.tlog is not None:
                lines.append(f"vehicle {v.sysid} tlog {v.tlog.path}")
            if v.param_file is not None:
                lines.append(f"vehicle {v.sysid} params {v.param_file.path}")
        lines.append("serving (Ctrl-C to stop)")
        return lines

    def _links_by_member(self) -> list[list]:
        by = [[] for _ in self.vehicles]
        for link in self.links:
            by[self.endpoint.link_of[link.link_id]].append(link)
        return by

    def run(self, should_stop) -> RunStats:
        return self.loop.run(should_stop)

    def close(self) -> None:
        """Every vehicle's files saved and closed, then the sockets (each even if one fails)."""
        try:
            for v in self.vehicles:
                try:
                    v.close_files()
                except OSError as e:
                    self.loop._report("close", e, None)
        finally:
            self.loop.close()
