"""The failsafes: ground-station link, offboard stream, battery and manual input, watched by
one component that *requests* a mode through the arbiter (arbiter.py).  Every threshold is a
parameter, every delay counts in vehicle time (the samples' t_us), every event is announced
by a STATUSTEXT and shows in the heartbeat mode.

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
- Position estimate (realistic sensors: the estimator's status; nothing to lose with ideal
  ones), in a mode that needs a position:
  ardupilot (ArduCopter/ekf_check.cpp): two of the velocity, position and compass test
  ratios at FS_EKF_THRESH or more, or no absolute position, for 1 s (EKF_CHECK_ITERATIONS_MAX
  at 10 Hz) -> "EKF variance", then FS_EKF_ACTION: 1 LAND (default), 2 ALT_HOLD, 3 LAND even
  in STABILIZE, announced "EKF Failsafe: changed to LAND Mode"; cleared when the estimate
  is good again for as long (the mode stays).
  px4 (Commander failsafe framework, modeCanRun): a mode needing a local position cannot
  run without one -> the fallback of COM_POSCTL_NAVL: 0 Altitude with fresh stick input,
  else Land (mavquad has no RC: MANUAL_CONTROL counts as the sticks), 1 Land.  The text is
  mavquad's ("Position estimate lost: LAND"): PX4 reports it through its events interface.
- Sensor texts (realistic sensors), what each autopilot says when the estimator sees a sensor
  fail: ardupilot "GPS Glitch or Compass error" while the GPS is used and its fixes are
  rejected, "Glitch cleared" after (ArduCopter/events.cpp gpsglitch_check, on EKF3's
  gps_glitching); px4 "Baro #0 failed:  TIMEOUT!" / "STALE!" (emergency) when the
  barometer stops or repeats itself, "Mag #0 failed: ..." for the compass
  (src/modules/sensors/vehicle_air_data/VehicleAirData.cpp and
  vehicle_magnetometer/VehicleMagnetometer.cpp CheckFailover, the DataValidator's flags;
  PX4 reports the IMU the same way, mavquad does not).  No failsafe follows from a barometer alone: EKF2 flies on
  the GNSS height (EKF2_HGT_REF 1), ArduCopter's ekf_check looks at no height variance.
- Manual input: STABILIZE in flight with no MANUAL_CONTROL for MAN_TIMEOUT s -> LAND (no
  mode would hold the throttle); the climb-rate and position modes centre the sticks and
  hold, announced once.

Who owns the mode: a failsafe that switches (or claims) a mode owns it in the arbiter.  Once
somebody else has switched (a command, a mission, the fence, another failsafe), the
failsafe lets go: it never switches the vehicle back over a choice made since.
"""
from __future__ import annotations

import math
from typing import Callable

from firmware_sim.commander.arbiter import PILOT, ModeArbiter
from firmware_sim.modes.context import ModeContext
from firmware_sim.modes.guided import Guided
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

SEV_EMERGENCY, SEV_CRITICAL, SEV_WARNING, SEV_INFO = 0, 2, 4, 6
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
    ParamDef("FS_EKF_ACTION", I, 1, "", 1, 3,
             "estimator failsafe action (realistic sensors): 1 LAND, 2 ALT_HOLD, 3 LAND even in "
             "STABILIZE (ArduCopter ekf_check.cpp)"),
    ParamDef("FS_EKF_THRESH", F, 0.8, "", 0.0, 1.0,
             "estimator failsafe: test ratio limit (two of velocity, position, compass at or "
             "above it; 0 disables the check)"),
    ParamDef("COM_POSCTL_NAVL", I, 0, "", 0, 1,
             "(PX4) px4 profile: a position mode without a position estimate falls back to "
             "0 Altitude with stick input, else Land; 1 Land"),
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
    """The failsafe checks, run each position-loop update while armed."""

    def __init__(self, ctx: ModeContext, arbiter: ModeArbiter, guided: Guided,
                 disarm: Callable[[str], None], estimator_status: Callable[[int], object] | None = None,
                 profile: str = "ardupilot"):
        """estimator_status(t_us): the estimator's EstimatorStatus (None: ideal sensors)."""
        self.ctx, self.arbiter, self.guided, self._disarm = ctx, arbiter, guided, disarm
        self._estimator_status = estimator_status
        self.profile = profile
        self.reset()

    def reset(self) -> None:
        """At boot."""
        self.active: Failsafe | None = None
        self._gcs_seen_us: int | None = None
        self._gcs_lost = False
        self._sticks_lost_told = False
        self._batt_since: dict[int, int | None] = {1: None, 2: None}   # level -> below since
        self.battery_level = 0                   # 0 none, 1 low, 2 critical (latched)
        self._ekf_bad_since: int | None = None
        self._ekf_good_since: int | None = None
        self.ekf_failsafe = False
        self._glitch_told = False
        self._told: dict[str, str] = {}       # px4: the sensor fault last announced

    def armed(self) -> None:
        """At arming: no failsafe, the battery latch and the estimator failsafe released."""
        self.battery_level = 0
        self.active = None
        self._ekf_bad_since = self._ekf_good_since = None
        self.ekf_failsafe = False

    # --- inputs from the MAVLink layer ------------------------------------------------
    def gcs_heartbeat(self) -> None:
        """A ground station's HEARTBEAT arrived (counted at the last update's vehicle time)."""
        self._gcs_seen_us = self.ctx.t_us
        if self._gcs_lost:
            self._gcs_lost = False
            self.ctx.message(SEV_INFO, "GCS link regained")

    # --- the checks ---------------------------------------------------------------------
    def check(self) -> None:
        fs = self.active
        if fs is not None and self.arbiter.owner is not fs:
            self.active = None                   # somebody chose another mode: let go
        self._check_gcs()
        self._check_offboard()
        self._check_manual()
        self._check_battery()
        self._check_estimator()

    def _take_over(self, cause: str, mode: str, text: str) -> None:
        self.ctx.message(SEV_CRITICAL, text)
        fs = Failsafe(cause, mode, self.ctx.t_us)
        self._request(mode, fs)
        self.active = fs

    def _request(self, mode: str, fs: Failsafe) -> None:
        if mode != self.arbiter.mode:
            self.arbiter.switch(mode, by=fs)
        else:
            self.arbiter.claim(fs)

    def _check_gcs(self) -> None:
        ctx = self.ctx
        p, t, mode_now = ctx.params, ctx.t_us, self.arbiter.mode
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
        if ctx.land_detector.landed and not ctx.flight.flying:
            ctx.message(SEV_CRITICAL, "GCS link lost: disarmed on the ground")
            self._disarm("Disarmed: GCS failsafe")
            return
        mode = GCS_ACTION_MODES[action]
        if action == 2 and mode_now == "AUTO":
            ctx.message(SEV_CRITICAL, "GCS link lost: continuing the mission")
            return
        auto_landing = mode_now == "AUTO" and self.arbiter.active.in_landing(ctx)
        if mode_now in ("RTL", "LAND") or (mode == "RTL" and auto_landing):
            ctx.message(SEV_CRITICAL, f"GCS link lost: already {mode_now}")
            return
        self._take_over("gcs", mode, f"GCS link lost: {mode}")

    def _check_offboard(self) -> None:
        g = self.guided
        if not g.offboard:
            return
        ctx = self.ctx
        p, t = ctx.params, ctx.t_us
        fresh = t - g.stream_t_us <= p["COM_OF_LOSS_T"] * 1e6
        fs = self.active
        if fs is not None and fs.cause == "offboard":
            if fresh and ctx.flight.flying and not fs.acted:
                self.active = None
                ctx.message(SEV_INFO, "Offboard setpoints resumed: Offboard")
                self.arbiter.switch("GUIDED", by=PILOT)   # the user's mode; applies the pending target
                return
            if not fs.acted and t - fs.t_us >= p["COM_FAIL_ACT_T"] * 1e6:
                mode = OFFBOARD_ACTION_MODES[int(p["COM_OBL_RC_ACT"])]
                ctx.message(SEV_CRITICAL, f"Offboard lost: {mode}")
                self._request(mode, fs)
                fs.mode, fs.acted = mode, True
            return
        if (self.arbiter.mode == "GUIDED" and ctx.flight.flying and ctx.flight.takeoff_z is None
                and g.target.streamed and not fresh):
            delay = p["COM_FAIL_ACT_T"]
            mode = OFFBOARD_ACTION_MODES[int(p["COM_OBL_RC_ACT"])]
            self._take_over("offboard", "BRAKE", f"Offboard lost: Hold, {mode} in {delay:g} s")

    def _check_manual(self) -> None:
        ctx = self.ctx
        if ctx.sticks_fresh():
            if self._sticks_lost_told:
                self._sticks_lost_told = False
                ctx.message(SEV_INFO, "Manual control regained")
            return
        active = self.arbiter.active
        if active.manual_throttle and not ctx.land_detector.landed:
            # nothing would hold the throttle: land
            self._take_over("manual", "LAND", "Manual control lost: LAND")
            self._sticks_lost_told = True
        elif (active.pilot_climb and ctx.sticks.last is not None
              and ctx.flight.flying and not self._sticks_lost_told):
            self._sticks_lost_told = True
            ctx.message(SEV_WARNING, "Manual control lost: sticks centred, holding")

    def _check_estimator(self) -> None:
        est = self._estimator_status(self.ctx.t_us) if self._estimator_status else None
        if est is None:
            return
        self._sensor_texts(est)
        if self.profile == "px4":
            self._px4_position(est)
            return
        ctx = self.ctx
        p, t = ctx.params, ctx.t_us
        limit = p["FS_EKF_THRESH"]
        if limit <= 0.0:
            self._ekf_bad_since = self._ekf_good_since = None
            return
        over = sum(r >= limit for r in (est.vel_ratio, est.pos_ratio, est.mag_ratio))
        bad = over >= 2 or not est.pos_horiz_ok
        if not bad:
            self._ekf_bad_since = None
            if self.ekf_failsafe:
                if self._ekf_good_since is None:
                    self._ekf_good_since = t
                elif t - self._ekf_good_since >= 1e6:
                    self.ekf_failsafe = False       # cleared: the mode stays (ArduCopter)
            return
        self._ekf_good_since = None
        if self.ekf_failsafe:
            return
        if self._ekf_bad_since is None:
            self._ekf_bad_since = t
            return
        if t - self._ekf_bad_since < 1e6:
            return
        self.ekf_failsafe = True
        ctx.message(SEV_CRITICAL, "EKF variance")
        action = int(p["FS_EKF_ACTION"])
        active = self.arbiter.active
        if not active.requires_position and action != 3:
            return                                   # STABILIZE, ALT_HOLD fly on
        if self.arbiter.mode == "LAND":
            return                                   # lands already (without GPS now)
        mode = "ALT_HOLD" if action == 2 else "LAND"
        self._take_over("ekf", mode, f"EKF Failsafe: changed to {mode} Mode")

    def _sensor_texts(self, est) -> None:
        ctx = self.ctx
        if self.profile == "px4":
            for sensor, fault in (("Baro", est.baro_fault), ("Mag", est.mag_fault)):
                if fault != self._told.get(sensor, ""):
                    self._told[sensor] = fault
                    if fault:
                        ctx.message(SEV_EMERGENCY, f"{sensor} #0 failed:  {fault}!")
            return
        glitching = est.gps_glitching
        if glitching != self._glitch_told:
            self._glitch_told = glitching
            ctx.message(SEV_CRITICAL, "GPS Glitch or Compass error" if glitching else "Glitch cleared")

    def _px4_position(self, est) -> None:
        ctx = self.ctx
        if est.pos_horiz_ok:
            return
        active = self.arbiter.active
        if not active.requires_position or self.arbiter.mode == "LAND":
            return
        fs = self.active
        if fs is not None and fs.cause == "position":
            return
        sticks = ctx.sticks_fresh() and est.pos_vert_ok
        mode = "ALT_HOLD" if (int(ctx.params["COM_POSCTL_NAVL"]) == 0 and sticks) else "LAND"
        self._take_over("position", mode, f"Position estimate lost: {mode}")

    def _check_battery(self) -> None:
        ctx = self.ctx
        p, t = ctx.params, ctx.t_us
        v = ctx.sample.battery_v
        if not (math.isfinite(v) and ctx.flight.flying):
            return
        for level, name, act in ((2, "BATT_CRT_VOLT", "BATT_FS_CRT_ACT"),
                                 (1, "BATT_LOW_VOLT", "BATT_FS_LOW_ACT")):
            limit = p[name]
            if not (limit > 0.0 and v < limit):
                self._batt_since[level] = None
                continue
            since = self._batt_since[level]
            if since is None:
                self._batt_since[level] = t
            elif t - since >= p["BATT_LOW_TIMER"] * 1e6 and self.battery_level < level:
                self.battery_level = level
                word = "critical" if level == 2 else "low"
                target = {1: "LAND", 2: "RTL"}.get(int(p[act]))
                text = f"Battery {word} ({v:.1f} V)"
                mode_now = self.arbiter.mode
                if target is None:
                    ctx.message(SEV_CRITICAL, text)
                elif mode_now == "LAND" or (target == "RTL" and mode_now == "RTL"):
                    ctx.message(SEV_CRITICAL, f"{text}: already {mode_now}")
                else:
                    self._take_over("battery", target, f"{text}: {target}")
                return
