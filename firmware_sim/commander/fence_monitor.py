"""The geofence in flight: breaches, the breach action, the pilot's recovery window, the
pre-arm check and what telemetry shows.  A component of the commander that *requests* its
action's mode through the arbiter (arbiter.py); the geometry is nav/geofence.py's.  Paper
frame; vehicle time.

- `update(est)` runs every position-loop update while armed, when FENCE_ENABLE is 1.
  A fence type (FENCE_TYPE: altitude, circle about home, item polygons/circles) is breached
  when the vehicle is on or beyond its line, and cleared once it is FENCE_MARGIN back
  inside (a hover at the line does not chatter breach/clear).
- A new breach says so in a STATUSTEXT ("Fence breach: altitude 103.0 m, max 100 m: RTL") and
  fires FENCE_ACTION once (0 report only, 1 RTL, 2 LAND; a vehicle landing in LAND is
  left landing).  Never while landed: a breach seen on the ground acts once airborne.
- While breached, going FENCE_BACKUP_M farther beyond the altitude or the home circle is
  a new breach (ArduPilot's backup fence; item polygons have none, as in ArduPilot).
- A mode change during a breach (by the pilot, or a failsafe) is honoured: ArduPilot's
  manual recovery.  For FENCE_RECOVER_S no breach action fires; after that only a new
  breach acts (the backup fence, or leaving again after coming back inside), so the
  pilot who flies back in is never taken over.
- Arming is refused while the fence is enabled and the vehicle breaches it, or the
  fence cannot work (none selected, invalid items, margin too large); see geofence.py.
- FENCE_ENABLE 0 (or MAV_CMD_DO_FENCE_ENABLE 0) clears any breach.
- With the altitude fence on, an RTL returns at most FENCE_ALT_MAX - 2 FENCE_MARGIN above
  home (`rtl_z_cap`; ArduPilot's mode_rtl caps RTL_ALT_M below the fence the same way).
"""
from __future__ import annotations

import math

from firmware_sim.commander.arbiter import ModeArbiter
from firmware_sim.modes.context import ModeContext
from firmware_sim.nav.geofence import ACTION_MODES, ACTION_REPORT, ALT_MAX, CIRCLE, Fence, limits_from_params
from firmware_sim.nav.mission import FENCE

SEV_CRITICAL, SEV_NOTICE, SEV_INFO = 2, 5, 6
MAX_BREACH_COUNT = 65535          # FENCE_STATUS.breach_count is uint16
BACKUP_TYPES = (ALT_MAX, CIRCLE)


class FenceMonitor:
    """The breach state of one vehicle and what it does about it (a breach count outlives a
    flight, as ArduPilot's does, until reboot)."""

    def __init__(self, ctx: ModeContext, arbiter: ModeArbiter) -> None:
        self.ctx, self.arbiter = ctx, arbiter
        self._fence: Fence | None = None
        self._key = None
        self.breaches = 0                 # FENCE_TYPE bits breached now
        self.backup: dict[int, float] = {}   # type -> distance outside that is a new breach
        self.count = 0
        self.time_us = 0                  # vehicle time of the last breach from none
        self.pending = False              # an action not yet fired (landed, recovering)
        self.text = ""                    # what the last breach was
        self.recover_until_us: int | None = None
        self.seen_mode: str | None = None

    def enabled(self) -> bool:
        return self.ctx.params["FENCE_ENABLE"] >= 1

    def fence(self) -> Fence:
        """The fence as it stands (rebuilt when the items, home or a parameter change)."""
        ctx = self.ctx
        items = ctx.mission.items[FENCE]
        limits = limits_from_params(ctx.params)
        key = (items, len(items), ctx.origin, ctx.home_pos, limits)
        if self._fence is None or self._key is None or self._key[0] is not items or self._key[1:] != key[1:]:
            self._fence = Fence(items, ctx.origin, ctx.home_pos, limits)
            self._key = key
        return self._fence

    def enabled_fence(self) -> Fence | None:
        """The fence when enabled, else None (AUTO's feasibility check, rally points)."""
        return self.fence() if self.enabled() else None

    # --- the API ------------------------------------------------------------------------
    def enable(self, enable: bool) -> str | None:
        """MAV_CMD_DO_FENCE_ENABLE: sets FENCE_ENABLE (as ArduPilot does)."""
        self.ctx.params.set("FENCE_ENABLE", 1 if enable else 0)
        if not enable:
            self.clear()
        return None

    # --- every update while armed ------------------------------------------------------------
    def update(self, est) -> None:
        ctx, mode = self.ctx, self.arbiter.mode
        t = ctx.t_us
        if not self.enabled():
            self.clear()
            self.seen_mode = mode
            return
        pos = (est.x_m, est.y_m, est.z_m)
        if not all(math.isfinite(v) for v in pos):
            return
        fence = self.fence()
        p = ctx.params
        margin, backup_m = fence.limits.margin_m, p["FENCE_BACKUP_M"]
        outside = fence.outside(pos)
        was = self.breaches
        self.breaches &= sum(outside)              # types no longer selected are not breached
        new_bits, texts = 0, []
        for bit, (d, text) in outside.items():
            if self.breaches & bit:
                if d < -margin:
                    self.breaches &= ~bit
                    self.backup.pop(bit, None)
                elif bit in self.backup and d >= self.backup[bit]:
                    new_bits |= bit
                    texts.append(text)
            elif d >= 0.0:
                new_bits |= bit
                texts.append(text)
            if new_bits & bit and bit in BACKUP_TYPES:
                self.backup[bit] = d + backup_m
        if was and not self.breaches:
            self.pending = False
            self.recover_until_us = None
            ctx.message(SEV_NOTICE, "Fence breach cleared")
        action = int(p["FENCE_ACTION"])
        if (self.breaches and self.seen_mode is not None and mode != self.seen_mode
                and action != ACTION_REPORT):
            # ArduPilot's manual recovery: a mode chosen during a breach is honoured
            self.recover_until_us = t + int(p["FENCE_RECOVER_S"] * 1e6)
            self.pending = False
            ctx.message(SEV_NOTICE, f"Fence: {mode} during the breach, no fence action "
                                    f"for {p['FENCE_RECOVER_S']:g} s")
        self.seen_mode = mode
        if new_bits:
            self._new_breach(new_bits, ", ".join(texts), action)
        if self.pending and self._may_act():
            self._act(action, with_text=True)

    def rtl_z_cap(self) -> float:
        """ArduPilot's RTL under an altitude fence (mode_rtl.cpp, get_safe_alt_max): the
        highest return altitude [m, up; paper frame], so an RTL (the breach action's or
        anyone's) never climbs to RTL_ALT_M through the fence.  The cap is FENCE_MARGIN
        below the line where a breach clears (FENCE_ALT_MAX - 2 FENCE_MARGIN), so an RTL
        from a breach clears it on the way rather than hovering at the clear line; not below
        half of FENCE_ALT_MAX (a large margin would return at ground level).  inf: no cap."""
        if not self.enabled():
            return math.inf
        fence = self.fence()
        if not fence.types & ALT_MAX:
            return math.inf
        lim = fence.limits
        return self.ctx.home_pos[2] + max(lim.alt_max_m - 2.0 * lim.margin_m, 0.5 * lim.alt_max_m)

    def _may_act(self) -> bool:
        recovering = self.recover_until_us is not None and self.ctx.t_us < self.recover_until_us
        return not recovering and not self.ctx.land_detector.landed

    def _new_breach(self, bits: int, text: str, action: int) -> None:
        ctx = self.ctx
        if not self.breaches:
            self.time_us = ctx.t_us
        self.breaches |= bits
        self.count = min(MAX_BREACH_COUNT, self.count + bin(bits).count("1"))
        self.text = text
        target = ACTION_MODES.get(action)
        if target is None:
            ctx.message(SEV_CRITICAL, f"Fence breach: {text} (report only)")
            self.pending = False
        elif self._may_act():
            ctx.message(SEV_CRITICAL, f"Fence breach: {text}: {target}")
            self._act(action, with_text=False)
        else:
            when = "when airborne" if ctx.land_detector.landed else "after the recovery time"
            ctx.message(SEV_CRITICAL, f"Fence breach: {text}: {target} {when}")
            self.pending = True

    def _act(self, action: int, with_text: bool) -> None:
        self.pending = False
        target = ACTION_MODES.get(action)
        if target is None:
            return
        if with_text:
            self.ctx.message(SEV_CRITICAL, f"Fence breach: {self.text}: {target}")
        # a vehicle already landing stays landing (the safer of the two actions)
        mode = self.arbiter.mode
        if mode != target and not (target == "RTL" and mode == "LAND"):
            self.arbiter.switch(target, by=self)
        self.seen_mode = self.arbiter.mode

    def clear(self) -> None:
        self.breaches = 0
        self.backup.clear()
        self.pending = False
        self.recover_until_us = None

    # --- arming -------------------------------------------------------------------------
    def arming_reason(self) -> str | None:
        """The fence's arming refusal, or None (disabled, or inside a valid fence)."""
        if not self.enabled() or self.ctx.sample is None:
            return None
        e = self.ctx.est
        return self.fence().arming_reason((e.x_m, e.y_m, e.z_m))

    # --- telemetry ------------------------------------------------------------------------
    def telemetry(self) -> dict:
        """VehicleStatus's fence fields. Disarmed, the breach bits are measured afresh
        (nothing updates them then; the pre-arm check needs the same answer)."""
        ctx = self.ctx
        enabled = self.enabled()
        fence = self.fence()
        breaches = self.breaches if enabled else 0
        if enabled and not ctx.armed and ctx.sample is not None:
            e = ctx.est
            pos = (e.x_m, e.y_m, e.z_m)
            breaches = fence.breach(pos)[0] if all(math.isfinite(v) for v in pos) else 0
        return dict(fence_present=fence.present, fence_enabled=enabled,
                    fence_report_only=int(ctx.params["FENCE_ACTION"]) == ACTION_REPORT,
                    fence_breaches=breaches, fence_breach_count=self.count,
                    fence_breach_time_us=self.time_us)
