"""The mode arbiter: which flight mode is active, and who chose it.

Every mode change goes through `switch` -- the pilot's and the ground station's commands
(after the commander's refusal checks), a failsafe's or the geofence's action, a mode's own
hand-over (a PX4 take-off ending in Hold, AUTO stopping short of an unreachable item).  A
switch starts the new mode from where the vehicle is (bumpless).  `owner` is whoever made
the last switch (or claimed the mode): a failsafe that no longer owns the mode lets go,
so it never switches the vehicle back over a choice made since (docs/SAFETY.md).
"""
from __future__ import annotations

from firmware_sim.modes.base import Mode, hold_here
from firmware_sim.modes.context import ModeContext

PILOT = "pilot"          # owner token of commands (MAVLink, sticks, arming)


class ModeArbiter:
    def __init__(self, modes: dict[str, Mode], ctx: ModeContext, initial: str):
        if initial not in modes:
            raise ValueError(f"unknown mode {initial}")
        self.modes = modes
        self.ctx = ctx
        self.mode = ctx.mode = initial
        self.active: Mode = modes[initial]
        self.owner: object = PILOT

    def reset(self, initial: str) -> None:
        """At boot: `initial` active, nothing entered (there is no sample yet)."""
        self.mode = self.ctx.mode = initial
        self.active = self.modes[initial]
        self.owner = PILOT

    def claim(self, by: object) -> None:
        """`by` takes over the current mode without a switch (a failsafe's action that is
        the mode the vehicle is already in)."""
        self.owner = by

    def switch(self, name: str, by: object = PILOT, *, force: bool = False,
               at_arming: bool = False) -> None:
        """Make `name` active, starting it from where the vehicle is.  force: restart the
        current mode too (arming); at_arming: the mode's on_arm instead of enter."""
        if name == self.mode and not force:
            return
        ctx = self.ctx
        if name != self.mode:
            self.active.exit(ctx)
        self.mode = ctx.mode = name
        self.active = self.modes[name]
        self.owner = by
        f, s = ctx.flight, ctx.sample
        f.flying = ctx.armed and s is not None and not ctx.land_detector.landed
        if not self.active.keeps_takeoff:
            f.takeoff_z = None
        f.landed_since_us = None
        f.touchdown_us = f.liftoff_us = ctx.t_us
        f.left_ground = True
        if s is None:
            return
        hold_here(ctx, s.estimate)
        if at_arming:
            self.active.on_arm(ctx)
        else:
            self.active.enter(ctx)
