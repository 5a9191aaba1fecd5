"""Failsafes of the Commander (mixin): ground-station link, offboard stream, battery and
manual input.  Every threshold is a parameter, every delay counts in vehicle time (the
samples' t_us), every event is announced by a STATUSTEXT and shows in the heartbeat mode.

- GCS link (ArduPilot's FS_GCS_*): once a ground station's HEARTBEAT has been seen, none
  for FS_GCS_TIMEOUT s while armed -> FS_GCS_ENABLE's action (off by default and then
  silent, as in ArduPilot): 1 RTL, 2 RTL unless flying a mission in AUTO, 3/4 RTL (no SmartRTL here),
  5 LAND; landed, it disarms.  Regaining the link is announced and changes no mode (the
  vehicle stays in RTL/LAND until somebody picks another).
- Offboard stream (px4 profile, where GUIDED is PX4's OFFBOARD; PX4's COM_OF_LOSS_T): a
  streamed GUIDED target older than COM_OF_LOSS_T s while flying -> Hold (BRAKE) for
  COM_FAIL_ACT_T s, then COM_OBL_RC_ACT's mode (LAND by default).  When the stream
  resumes during the Hold, the vehicle goes back to OFFBOARD, the mode the user chose
  (PX4's delayed-action hold ends when its condition clears).  Once the action has
  fired it stays: PX4 makes the fallback mode the user's intended mode, so a stream that
  comes back later does not take a landing vehicle back into OFFBOARD.  The
  ardupilot profile's GUIDED has ArduPilot's rule instead (guided.py: a velocity,
  acceleration or attitude target older than GUID_TIMEOUT stops and holds; a position
  target is held).
- Battery: below BATT_LOW_VOLT / BATT_CRT_VOLT for BATT_LOW_TIMER s in flight ->
  BATT_FS_LOW_ACT / BATT_FS_CRT_ACT (latched until the next arming, as ArduPilot).
- Manual input: STABILIZE in flight with no MANUAL_CONTROL for MAN_TIMEOUT s -> LAND (no
  mode would hold the throttle); the climb-rate and position modes centre the sticks and
  hold, announced once.

Who owns the mode: a failsafe remembers the mode it put the vehicle in.  When the mode is
anything else, somebody chose it (a command, a mission, another failsafe), and the failsafe
lets go: it never switches the vehicle back over a choice made since.
"""
from __future__ import annotations

import math

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

SEV_CRITICAL, SEV_WARNING, SEV_INFO = 2, 4, 6
GCS_ACTION_MODES = {1: "RTL", 2: "RTL", 3: "RTL", 4: "RTL", 5: "LAND"}
# PX4's COM_OBL_RC_ACT: 0 Position, 1 Altitude, 2 Manual, 3 Return, 4 Land, 5 Hold
OFFBOARD_ACTION_MODES = {0: "LOITER", 1: "ALT_HOLD", 2: "STABILIZE", 3: "RTL", 4: "LAND", 5: "BRAKE"}

FAILSAFE_PARAMS: list[ParamDef] = [
    ParamDef("FS_GCS_ENABLE", I, 0, "", 0, 5,
             "ground-station heartbeat loss action: 0 off, 1 RTL, 2 RTL (continue a mission in "
             "AUTO), 3/4 RTL (no SmartRTL), 5 LAND"),
    ParamDef("FS_GCS_TIMEOUT", F, 5.0, "s", 2.0, 120.0,
             "no ground-station HEARTBEAT for this long counts as link loss"),
    ParamDef("COM_OF_LOSS_T", F, 1.0, "s", 0.0, 60.0,
             "(PX4) px4 profile: an OFFBOARD setpoint stream older than this counts as lost"),
    ParamDef("COM_FAIL_ACT_T", F, 5.0, "s", 0.0, 25.0,
             "(PX4) px4 profile: hold this long after an offboard loss before COM_OBL_RC_ACT"),
    ParamDef("COM_OBL_RC_ACT", I, 4, "", 0, 5,
             "(PX4) px4 profile: mode after an offboard loss: 0 Position, 1 Altitude, 2 Manual, "
             "3 Return, 4 Land, 5 Hold (PX4's default is 0, which needs a pilot; ours lands)"),
]


class Failsafe:
    """One active failsafe: why, the mode it set, since when [vehicle us]."""

    def __init__(self, cause: str, mode: str, t_us: int):
        self.cause, self.mode, self.t_us = cause, mode, t_us
        self.acted = False          # offboard: the hold has given way to the action


class Failsafes:
    """The failsafe checks of the Commander (mixin: uses its attributes)."""

    def _failsafes_reset(self) -> None:
        self.failsafe: Failsafe | None = None
        self._gcs_seen_us: int | None = None
        self._gcs_lost = False
        self._offboard_t_us = -(1 << 62)
        self._sticks_lost_told = False
        self._batt_low_since = self._batt_crt_since = None
        self._batt_fs_level = 0                  # 0 none, 1 low, 2 critical (latched)

    # --- inputs from the MAVLink layer ------------------------------------------------
    def gcs_heartbeat(self) -> None:
        """A ground station's HEARTBEAT arrived (counted at the last update's vehicle time)."""
        self._gcs_seen_us = self._t_us
        if self._gcs_lost:
            self._gcs_lost = False
            self.message(SEV_INFO, "GCS link regained")

    def _offboard_setpoint(self) -> None:
        """A streamed GUIDED/OFFBOARD target arrived (guided.py calls this)."""
        self._offboard_t_us = self._t_us

    # --- the checks, each position-loop update while armed -----------------------------
    def _failsafes(self) -> None:
        fs = self.failsafe
        if fs is not None and self.mode != fs.mode:
            self.failsafe = None                 # somebody chose another mode: let go
        self._check_gcs()
        self._check_offboard()
        self._check_manual()
        self._check_battery()

    def _take_over(self, cause: str, mode: str, text: str) -> None:
        self.message(SEV_CRITICAL, text)
        if mode != self.mode:
            self._enter_mode(mode)
        self.failsafe = Failsafe(cause, mode, self._t_us)

    def _check_gcs(self) -> None:
        p, t = self.params, self._t_us
        action = int(p["FS_GCS_ENABLE"])
        if action == 0:
            # off: not even a message, as ArduPilot.  (At a raised --speed a client's 1 Hz
            # wall-clock heartbeat is many vehicle seconds apart: a message would be noise.)
            self._gcs_lost = False
            return
        seen = self._gcs_seen_us
        if seen is None or self._gcs_lost or t - seen <= p["FS_GCS_TIMEOUT"] * 1e6:
            return
        self._gcs_lost = True
        if self.land_detector.landed and not self.flying:
            self.message(SEV_CRITICAL, "GCS link lost: disarmed on the ground")
            self._disarm("Disarmed: GCS failsafe")
            return
        mode = GCS_ACTION_MODES[action]
        if action == 2 and self.mode == "AUTO":
            self.message(SEV_CRITICAL, "GCS link lost: continuing the mission")
            return
        if self.mode in ("RTL", "LAND") or (mode == "RTL" and self._auto_in_landing()):
            self.message(SEV_CRITICAL, f"GCS link lost: already {self.mode}")
            return
        self._take_over("gcs", mode, f"GCS link lost: {mode}")

    def _check_offboard(self) -> None:
        if not self.guided_is_offboard:
            return
        p, t = self.params, self._t_us
        fresh = t - self._offboard_t_us <= p["COM_OF_LOSS_T"] * 1e6
        fs = self.failsafe
        if fs is not None and fs.cause == "offboard":
            if fresh and self.flying and not fs.acted:
                self.failsafe = None
                self.message(SEV_INFO, "Offboard setpoints resumed: Offboard")
                self._enter_mode("GUIDED")      # applies the pending target (guided.py)
                return
            if not fs.acted and t - fs.t_us >= p["COM_FAIL_ACT_T"] * 1e6:
                mode = OFFBOARD_ACTION_MODES[int(p["COM_OBL_RC_ACT"])]
                self.message(SEV_CRITICAL, f"Offboard lost: {mode}")
                if mode != self.mode:
                    self._enter_mode(mode)
                fs.mode, fs.acted = mode, True
            return
        if (self.mode == "GUIDED" and self.flying and self.takeoff_z is None and self.guided.streamed
                and not fresh):
            delay = p["COM_FAIL_ACT_T"]
            mode = OFFBOARD_ACTION_MODES[int(p["COM_OBL_RC_ACT"])]
            self._take_over("offboard", "BRAKE", f"Offboard lost: Hold, {mode} in {delay:g} s")

    def _check_manual(self) -> None:
        if self._sticks_fresh():
            if self._sticks_lost_told:
                self._sticks_lost_told = False
                self.message(SEV_INFO, "Manual control regained")
            return
        if self.mode == "STABILIZE" and not self.land_detector.landed:
            # nothing would hold the throttle: land
            self._take_over("manual", "LAND", "Manual control lost: LAND")
            self._sticks_lost_told = True
        elif (self.mode in ("ALT_HOLD", "LOITER", "POSHOLD") and self._sticks is not None
              and self.flying and not self._sticks_lost_told):
            self._sticks_lost_told = True
            self.message(SEV_WARNING, "Manual control lost: sticks centred, holding")

    def _check_battery(self) -> None:
        p, t = self.params, self._t_us
        v = self._sample.battery_v
        if not (math.isfinite(v) and self.flying):
            return
        for level, name, since_attr, act in ((2, "BATT_CRT_VOLT", "_batt_crt_since", "BATT_FS_CRT_ACT"),
                                             (1, "BATT_LOW_VOLT", "_batt_low_since", "BATT_FS_LOW_ACT")):
            limit = p[name]
            if not (limit > 0.0 and v < limit):
                setattr(self, since_attr, None)
                continue
            since = getattr(self, since_attr)
            if since is None:
                setattr(self, since_attr, t)
            elif t - since >= p["BATT_LOW_TIMER"] * 1e6 and self._batt_fs_level < level:
                self._batt_fs_level = level
                word = "critical" if level == 2 else "low"
                target = {1: "LAND", 2: "RTL"}.get(int(p[act]))
                text = f"Battery {word} ({v:.1f} V)"
                if target is None:
                    self.message(SEV_CRITICAL, text)
                elif self.mode == "LAND" or (target == "RTL" and self.mode == "RTL"):
                    self.message(SEV_CRITICAL, f"{text}: already {self.mode}")
                else:
                    self._take_over("battery", target, f"{text}: {target}")
                return
