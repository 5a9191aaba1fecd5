"""The plants of a fleet stepped together: the vehicles that share a model and a constant
wind fly one mavquad.sim.batch.BatchPlant (the plant's own rotor, ground and RK4 functions
on numpy arrays, bit for bit the scalar plant: tests/test_batch.py), the others (turbulence
on, or too few to pay for numpy's per-call cost) step their own scalar Plant.

Why batch: the scalar plant costs about 6 us a step in CPython, a batch of N about
150-200 us whatever N up to a few hundred (tools/bench_fleet.py prints both), so at N = 100
the physics of a fleet costs about 2 us per vehicle instead of 6.

Each vehicle keeps its own Plant object, which stays the one everybody reads (the sensors,
truth, the console): after each batch step its state, ground flag and rotor speeds are
written back (`Plant.assign`).  A plant changed from outside -- a reset (reboot, a test
placing it) or new truth (SIM_* parameters: drag, model, wind, motor lag) -- bumps its
`revision`; the fleet then regroups from the plants' own states before the next step.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from mavquad.sim.batch import BatchPlant
from mavquad.sim.model import rotor_inputs
from mavquad.sim.plant import HEALTHY

# a group smaller than this steps vehicle by vehicle (the batch's fixed cost is about 25
# scalar steps: tools/bench_fleet.py --physics prints the crossover on the machine at hand)
BATCH_MIN_VEHICLES = 24


class _Group:
    """Vehicles flying one BatchPlant."""

    def __init__(self, vehicles: Sequence, model: str, wind, dt_s: float):
        self.vehicles = list(vehicles)
        plants = [v.plant for v in self.vehicles]
        self.batch = BatchPlant([p.airframe for p in plants], model=model, wind_xyz_m_s=wind,
                                dt_s=dt_s)
        self.batch.reset(np.array([p.state for p in plants]).T,
                         on_ground=[p.on_ground for p in plants])
        # the rotors as they spin now (reset put them at hover or stopped)
        self.batch.rotor_w = tuple(np.array([p.rotor_w for p in plants]).T.copy())
        self.batch.inputs = rotor_inputs(*self.batch.rotor_w, self.batch.c)
        self.batch.crash_speed_m_s = np.array([p.crash_speed_m_s for p in plants])
        self.batch.cos_crash_tilt = np.array([p.cos_crash_tilt for p in plants])
        self._commands: list = [None] * len(self.vehicles)

    def step(self) -> None:
        vehicles = self.vehicles
        commands = [v.motor_command for v in vehicles]
        last = self._commands
        for c, p in zip(commands, last):
            if c is not p:                       # a new command somewhere: hand all over
                self.batch.set_command(tuple(np.array(commands, dtype=float).T))
                self._commands = commands
                break
        self.batch.step()
        b = self.batch
        states = b.state.T.tolist()
        grounded = b.on_ground.tolist()
        rotors = np.array(b.rotor_w).T.tolist()
        for v, s, g, w in zip(vehicles, states, grounded, rotors):
            v.plant.assign(tuple(s), g, tuple(w))
        if b.crashed_now is not None:        # on their sides now; they leave the batch
            mask, contact = b.crashed_now
            for j, i in enumerate(np.flatnonzero(mask)):
                p = vehicles[i].plant
                s = tuple(contact[:, j].tolist())
                p.crash(s, p.crash_reason_at(s) or "touchdown")


class FleetPhysics:
    """Steps every vehicle's plant for one physics tick (the vehicles' `control()` ran
    before, their `after_physics()` runs after: mavquad.host.fleet.FleetStepper)."""

    def __init__(self, vehicles: Sequence, batch_min: int = BATCH_MIN_VEHICLES):
        if not vehicles:
            raise ValueError("a fleet has at least one vehicle")
        dts = {v.dt_s for v in vehicles}
        if len(dts) != 1:
            raise ValueError("a fleet's vehicles share one physics rate")
        self.vehicles = list(vehicles)
        self.dt_s = dts.pop()
        self.batch_min = int(batch_min)
        self.groups: list[_Group] = []
        self.solo: list = []
        self._revisions: list[int] = []
        self.regroup()

    def regroup(self) -> None:
        """Group the vehicles by (model, wind) from their plants as they are now."""
        by_key: dict[tuple, list] = {}
        solo = []
        for v in self.vehicles:
            p = v.plant
            cfg = p.config
            # the batch has no turbulence, no motor faults; a crashed plant rests alone
            if cfg.turbulence_sigma_m_s > 0.0 or p.motor_gain is not HEALTHY or p.crashed:
                solo.append(v)
            else:
                by_key.setdefault((cfg.model, tuple(cfg.wind_xyz_m_s)), []).append(v)
        groups = []
        for (model, wind), members in by_key.items():
            if len(members) < self.batch_min:
                solo += members
            else:
                groups.append(_Group(members, model, wind, self.dt_s))
        self.groups = groups
        self.solo = solo
        self._revisions = [v.plant.revision for v in self.vehicles]

    @property
    def batched(self) -> int:
        """How many vehicles fly a batch."""
        return sum(len(g.vehicles) for g in self.groups)

    def step(self) -> None:
        if self.groups:
            for v, r in zip(self.vehicles, self._revisions):
                if v.plant.revision != r:            # reset or new truth from outside
                    self.regroup()
                    break
            for g in self.groups:
                g.step()
        dt = self.dt_s
        for v in self.solo:
            v.plant.step(v.motor_command, dt)
