"""The geofence in flight: breaches, the breach action, the pilot's recovery window, the
pre-arm check and what telemetry shows.  A mixin of the Commander (commander.py), in the
style of auto_mode.py; the geometry is geofence.py's.  Paper frame; vehicle time.

- `_fence_update(est)` runs every position-loop update while armed, when FENCE_ENABLE is 1.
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
  home (ArduPilot's mode_rtl caps RTL_ALT_M below the fence the same way).
"""
from __future__ import annotations

import math

from firmware_sim.nav.geofence import ACTION_MODES, ACTION_REPORT, ALT_MAX, CIRCLE, Fence, limits_from_params
from firmware_sim.nav.mission import FENCE

SEV_CRITICAL, SEV_NOTICE, SEV_INFO = 2, 5, 6
MAX_BREACH_COUNT = 65535          # FENCE_STATUS.breach_count is uint16
BACKUP_TYPES = (ALT_MAX, CIRCLE)


class FenceMonitor:
    """The breach state of one vehicle (kept by the Commander, reset with nothing: a
    breach count outlives a flight as ArduPilot's does until reboot)."""

    def __init__(self) -> None:
        self.fence: Fence | None = None
        self.key = None
        self.breaches = 0                 # FENCE_TYPE bits breached now
        self.backup: dict[int, float] = {}   # type -> distance outside that is a new breach
        self.count = 0
        self.time_us = 0                  # vehicle time of the last breach from none
        self.pending = False              # an action not yet fired (landed, recovering)
        self.text = ""                    # what the last breach was
        self.recover_until_us: int | None = None
        self.seen_mode: str | None = None


class FenceMode:
    """The geofence of the Commander (mixin: uses its params, mission, mode, home, time)."""

    def _fence_monitor(self) -> FenceMonitor:
        """The breach state, made on first use (the Commander adds FENCE_PARAMS)."""
        mon = getattr(self, "_fence_mon", None)
        if mon is None:
            mon = self._fence_mon = FenceMonitor()
        return mon

    def _fence_enabled(self) -> bool:
        self._fence_monitor()
        return self.params["FENCE_ENABLE"] >= 1

    def fence(self) -> Fence:
        """The fence as it stands (rebuilt when the items, home or a parameter change)."""
        mon = self._fence_monitor()
        items = self.mission.items[FENCE]
        limits = limits_from_params(self.params)
        key = (items, len(items), self.origin, self.home_pos, limits)
        if mon.fence is None or mon.key is None or mon.key[0] is not items or mon.key[1:] != key[1:]:
            mon.fence = Fence(items, self.origin, self.home_pos, limits)
            mon.key = key
        return mon.fence

    # --- the API ------------------------------------------------------------------------
    def fence_enable(self, enable: bool) -> str | None:
        """MAV_CMD_DO_FENCE_ENABLE: sets FENCE_ENABLE (as ArduPilot does)."""
        self._fence_monitor()
        self.params.set("FENCE_ENABLE", 1 if enable else 0)
        if not enable:
            self._fence_clear()
        return None

    # --- every update while armed ------------------------------------------------------------
    def _fence_update(self, est) -> None:
        mon = self._fence_monitor()
        t = self._t_us
        if not self._fence_enabled():
            self._fence_clear()
            mon.seen_mode = self.mode
            return
        pos = (est.x_m, est.y_m, est.z_m)
        if not all(math.isfinite(v) for v in pos):
            return
        fence = self.fence()
        p = self.params
        margin, backup_m = fence.limits.margin_m, p["FENCE_BACKUP_M"]
        outside = fence.outside(pos)
        was = mon.breaches
        mon.breaches &= sum(outside)              # types no longer selected are not breached
        new_bits, texts = 0, []
        for bit, (d, text) in outside.items():
            if mon.breaches & bit:
                if d < -margin:
                    mon.breaches &= ~bit
                    mon.backup.pop(bit, None)
                elif bit in mon.backup and d >= mon.backup[bit]:
                    new_bits |= bit
                    texts.append(text)
            elif d >= 0.0:
                new_bits |= bit
                texts.append(text)
            if new_bits & bit and bit in BACKUP_TYPES:
                mon.backup[bit] = d + backup_m
        if was and not mon.breaches:
            mon.pending = False
            mon.recover_until_us = None
            self.message(SEV_NOTICE, "Fence breach cleared")
        action = int(p["FENCE_ACTION"])
        if (mon.breaches and mon.seen_mode is not None and self.mode != mon.seen_mode
                and action != ACTION_REPORT):
            # ArduPilot's manual recovery: a mode chosen during a breach is honoured
            mon.recover_until_us = t + int(p["FENCE_RECOVER_S"] * 1e6)
            mon.pending = False
            self.message(SEV_NOTICE, f"Fence: {self.mode} during the breach, no fence action "
                                     f"for {p['FENCE_RECOVER_S']:g} s")
        mon.seen_mode = self.mode
        if new_bits:
            self._fence_new_breach(new_bits, ", ".join(texts), action)
        if mon.pending and self._fence_may_act():
            self._fence_act(action, with_text=True)
        self._fence_cap_rtl(fence)

    def _fence_cap_rtl(self, fence: Fence) -> None:
        """ArduPilot's RTL under an altitude fence (mode_rtl.cpp, get_safe_alt_max): the
        return altitude is capped below FENCE_ALT_MAX, so an RTL (the breach action's or
        anyone's) never climbs to RTL_ALT_M through the fence.  The cap is FENCE_MARGIN
        below the line where a breach clears (FENCE_ALT_MAX - 2 FENCE_MARGIN), so an RTL
        from a breach clears it on the way rather than hovering at the clear line; not below
        half of FENCE_ALT_MAX (a large margin would return at ground level)."""
        if not fence.types & ALT_MAX:
            return
        lim = fence.limits
        safe_z = self.home_pos[2] + max(lim.alt_max_m - 2.0 * lim.margin_m, 0.5 * lim.alt_max_m)
        if self.rtl_z > safe_z:
            self.rtl_z = safe_z

    def _fence_may_act(self) -> bool:
        mon = self._fence_mon
        recovering = mon.recover_until_us is not None and self._t_us < mon.recover_until_us
        return not recovering and not self.land_detector.landed

    def _fence_new_breach(self, bits: int, text: str, action: int) -> None:
        mon = self._fence_mon
        if not mon.breaches:
            mon.time_us = self._t_us
        mon.breaches |= bits
        mon.count = min(MAX_BREACH_COUNT, mon.count + bin(bits).count("1"))
        mon.text = text
        target = ACTION_MODES.get(action)
        if target is None:
            self.message(SEV_CRITICAL, f"Fence breach: {text} (report only)")
            mon.pending = False
        elif self._fence_may_act():
            self.message(SEV_CRITICAL, f"Fence breach: {text}: {target}")
            self._fence_act(action, with_text=False)
        else:
            when = "when airborne" if self.land_detector.landed else "after the recovery time"
            self.message(SEV_CRITICAL, f"Fence breach: {text}: {target} {when}")
            mon.pending = True

    def _fence_act(self, action: int, with_text: bool) -> None:
        mon = self._fence_mon
        mon.pending = False
        target = ACTION_MODES.get(action)
        if target is None:
            return
        if with_text:
            self.message(SEV_CRITICAL, f"Fence breach: {mon.text}: {target}")
        # a vehicle already landing stays landing (the safer of the two actions)
        if self.mode != target and not (target == "RTL" and self.mode == "LAND"):
            self._enter_mode(target)
        mon.seen_mode = self.mode

    def _fence_clear(self) -> None:
        mon = self._fence_monitor()
        mon.breaches = 0
        mon.backup.clear()
        mon.pending = False
        mon.recover_until_us = None

    # --- arming -------------------------------------------------------------------------
    def _fence_prearm(self) -> str | None:
        """The fence's arming refusal, or None (disabled, or inside a valid fence)."""
        if not self._fence_enabled() or self._sample is None:
            return None
        e = self._sample.estimate
        return self.fence().arming_reason((e.x_m, e.y_m, e.z_m))

    # --- telemetry ------------------------------------------------------------------------
    def _fence_telemetry(self) -> dict:
        """VehicleStatus's fence fields. Disarmed, the breach bits are measured afresh
        (nothing updates them then; the pre-arm check needs the same answer)."""
        mon = self._fence_monitor()
        enabled = self._fence_enabled()
        fence = self.fence()
        breaches = mon.breaches if enabled else 0
        if enabled and not self.armed and self._sample is not None:
            e = self._sample.estimate
            pos = (e.x_m, e.y_m, e.z_m)
            breaches = fence.breach(pos)[0] if all(math.isfinite(v) for v in pos) else 0
        return dict(fence_present=fence.present, fence_enabled=enabled,
                    fence_report_only=int(self.params["FENCE_ACTION"]) == ACTION_REPORT,
                    fence_breaches=breaches, fence_breach_count=mon.count,
                    fence_breach_time_us=mon.time_us)
