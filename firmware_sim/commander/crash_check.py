"""The crash check, per profile: what the autopilot does when the vehicle is upside down,
on its side or otherwise far from the attitude it asked for.

- ardupilot (ArduCopter/crash_check.cpp, crash_check()): armed, not landed, FS_CRASH_CHECK
  on, not in ACRO or FLIP, the earth-frame acceleration (gravity removed, low-passed) under
  CRASH_CHECK_ACCEL_MAX 3 m/s^2, and the thrust-vector angle error (AC_AttitudeControl's
  get_att_error_angle_deg: between the attitude asked for and the one flown) over
  CRASH_CHECK_ANGLE_DEVIATION_DEG 30 deg, continuously for CRASH_CHECK_TRIGGER_SEC 2 s:
  "Crash: Disarming" (EMERGENCY) and the motors are disarmed.
  And thrust_loss_check(): armed, not landed, the attitude asked for within 15 deg of level,
  the collective at 90 % or more (and at least 25 %), descending, attitude error under
  30 deg, for THRUST_LOSS_CHECK_TRIGGER_SEC 1 s: "Potential Thrust Loss (N)" (EMERGENCY),
  N the motor with the highest output (AP_MotorsMatrix get_lost_motor).  ArduCopter then
  boosts the other motors; mavquad's mixer already gives what it has, so only the text.
- px4 (FailureDetector.cpp updateAttitudeStatus, Commander.cpp): roll beyond FD_FAIL_R or
  pitch beyond FD_FAIL_P (60 deg) for FD_FAIL_R_TTRI / FD_FAIL_P_TTRI (0.3 s) while armed
  is an attitude failure.  Within COM_LKDOWN_TKO (3 s) of the take-off: "Critical failure
  detected: lockdown" (EMERGENCY), the motors are stopped (armed, outputs off; the land
  detector then disarms as after any landing).  Later, only if the flight-termination
  circuit breaker is closed (CBRK_FLIGHTTERM != 121212; PX4's default 121212 leaves it
  open): "Critical failure detected: terminate flight", motors stopped.  With the
  default, PX4 does nothing more: its vehicle keeps trying, as a real one does.

The angles come from the estimate the controller flies on (the sensors' view, not the
plant's truth).  Vehicle time throughout.
"""
from __future__ import annotations

import math

from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef

SEV_EMERGENCY = 0
ARDUPILOT_ANGLE_DEG = 30.0          # CRASH_CHECK_ANGLE_DEVIATION_DEG
ARDUPILOT_TRIGGER_S = 2.0           # CRASH_CHECK_TRIGGER_SEC
ARDUPILOT_ACCEL_MAX = 3.0           # CRASH_CHECK_ACCEL_MAX [m/s^2]
FLIGHT_TERMINATION_OPEN = 121212    # CBRK_FLIGHTTERM's "disabled" key
NO_CRASH_CHECK_MODES = ("ACRO", "FLIP")
THRUST_LOSS_TILT_DEG = 15.0         # THRUST_LOSS_CHECK_ANGLE_DEVIATION_CD / 100
THRUST_LOSS_THROTTLE = 0.9          # THRUST_LOSS_CHECK_MINIMUM_THROTTLE
THRUST_LOSS_TRIGGER_S = 1.0         # THRUST_LOSS_CHECK_TRIGGER_SEC

CRASH_PARAMS: dict[str, list[ParamDef]] = {
    "ardupilot": [
        ParamDef("FS_CRASH_CHECK", I, 1, "", 0, 1,
                 "crash check: 1 disarms the motors after 2 s more than 30 deg from the attitude "
                 "asked for while not accelerating (ArduCopter crash_check.cpp); 0 off"),
    ],
    "px4": [
        ParamDef("FD_FAIL_R", I, 60, "deg", 60, 180,
                 "(PX4) failure detector: roll beyond this is an attitude failure"),
        ParamDef("FD_FAIL_P", I, 60, "deg", 60, 180,
                 "(PX4) failure detector: pitch beyond this is an attitude failure"),
        ParamDef("FD_FAIL_R_TTRI", F, 0.3, "s", 0.02, 5.0,
                 "(PX4) failure detector: roll failure after this long"),
        ParamDef("FD_FAIL_P_TTRI", F, 0.3, "s", 0.02, 5.0,
                 "(PX4) failure detector: pitch failure after this long"),
        ParamDef("COM_LKDOWN_TKO", F, 3.0, "s", -1.0, 5.0,
                 "(PX4) an attitude failure this soon after take-off stops the motors (lockdown)"),
        ParamDef("CBRK_FLIGHTTERM", I, FLIGHT_TERMINATION_OPEN, "", 0, FLIGHT_TERMINATION_OPEN,
                 "(PX4) flight termination circuit breaker: 121212 (default) off; other values "
                 "let an attitude failure after the lockdown window terminate the flight"),
    ],
}


def thrust_vector_error_rad(roll_sp: float, pitch_sp: float, roll: float, pitch: float,
                            yaw: float) -> float:
    """The angle between the thrust axis asked for and the one flown [rad] (both with the
    flown heading: the yaw error does not tilt the thrust), Z-Y-X Euler angles."""
    def axis(r: float, p: float) -> tuple[float, float, float]:
        cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
        cy, sy = math.cos(yaw), math.sin(yaw)
        return (cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr)
    a, b = axis(roll_sp, pitch_sp), axis(roll, pitch)
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return math.acos(max(-1.0, min(1.0, dot)))


class CrashCheck:
    """One per commander; update() each position-loop step while armed."""

    def __init__(self, profile: str, params, message, disarm):
        self.profile = profile
        self.params = params
        self._message = message          # (severity, text)
        self._disarm = disarm            # () -> None: disarm with the profile's words
        self.reset()

    def reset(self) -> None:
        """At boot and at every arming."""
        self.motors_locked = False       # px4 lockdown / termination: outputs off, armed
        self.reason: str | None = None
        self._bad_since_us: int | None = None
        self._roll_since_us: int | None = None
        self._pitch_since_us: int | None = None
        self._takeoff_us: int | None = None
        self._was_landed = True
        self._loss_since_us: int | None = None
        self.thrust_loss_reported = False
        self._boost = False

    def update(self, t_us: int, est, landed: bool, mode: str, attitude_sp, accel,
               throttle: float = 0.0, motors=()) -> None:
        """est: the Estimate (paper frame); attitude_sp: the attitude asked for (or None);
        accel: the earth-frame acceleration estimate [m/s^2; paper frame]; throttle: the
        collective asked for as a fraction of the maximum; motors: the motor outputs."""
        if self._was_landed and not landed:
            self._takeoff_us = t_us
        self._was_landed = landed
        if self.profile == "ardupilot":
            self._ardupilot(t_us, est, landed, mode, attitude_sp, accel)
            self._thrust_loss(t_us, est, landed, attitude_sp, throttle, motors)
        else:
            self._px4(t_us, est)

    def _thrust_loss(self, t_us, est, landed, attitude_sp, throttle, motors) -> None:
        if self._boost:      # "exit immediately if thrust boost is already engaged"; the
            # motors library drops the boost once the output no longer needs it
            if not throttle >= THRUST_LOSS_THROTTLE or landed:
                self._boost = False
            return
        if landed or attitude_sp is None or not motors:
            self._loss_since_us = None
            return
        tilt_sp = math.degrees(math.hypot(attitude_sp.phi_rad, attitude_sp.theta_rad))
        err = math.degrees(thrust_vector_error_rad(attitude_sp.phi_rad, attitude_sp.theta_rad,
                                                   est.phi_rad, est.theta_rad, est.psi_rad))
        if (tilt_sp > THRUST_LOSS_TILT_DEG or not throttle >= THRUST_LOSS_THROTTLE
                or not est.vz_m_s < 0.0 or err >= ARDUPILOT_ANGLE_DEG):
            self._loss_since_us = None
            return
        if self._loss_since_us is None:
            self._loss_since_us = t_us
        if t_us - self._loss_since_us >= THRUST_LOSS_TRIGGER_S * 1e6:
            self._loss_since_us = None          # ArduCopter resets its counter and boosts
            lost = max(range(len(motors)), key=lambda i: motors[i]) + 1
            self.thrust_loss_reported = True
            self._boost = True
            self._message(SEV_EMERGENCY, f"Potential Thrust Loss ({lost})")

    def _ardupilot(self, t_us, est, landed, mode, attitude_sp, accel) -> None:
        if not self.params["FS_CRASH_CHECK"] or landed or mode in NO_CRASH_CHECK_MODES \
                or attitude_sp is None:
            self._bad_since_us = None
            return
        # accel: dv/dt of the estimate, so at rest it is 0 (gravity already not in it)
        if math.sqrt(accel[0] ** 2 + accel[1] ** 2 + accel[2] ** 2) >= ARDUPILOT_ACCEL_MAX:
            self._bad_since_us = None
            return
        err = thrust_vector_error_rad(attitude_sp.phi_rad, attitude_sp.theta_rad,
                                      est.phi_rad, est.theta_rad, est.psi_rad)
        if not math.degrees(err) > ARDUPILOT_ANGLE_DEG:
            self._bad_since_us = None
            return
        if self._bad_since_us is None:
            self._bad_since_us = t_us
        if t_us - self._bad_since_us >= ARDUPILOT_TRIGGER_S * 1e6:
            self._bad_since_us = None
            self.reason = "crash"
            self._message(SEV_EMERGENCY, "Crash: Disarming")
            self._disarm()

    def _px4(self, t_us, est) -> None:
        if self.motors_locked:
            return
        p = self.params
        roll_bad = abs(math.degrees(est.phi_rad)) > p["FD_FAIL_R"]
        pitch_bad = abs(math.degrees(est.theta_rad)) > p["FD_FAIL_P"]
        self._roll_since_us = (self._roll_since_us if self._roll_since_us is not None else t_us) \
            if roll_bad else None
        self._pitch_since_us = (self._pitch_since_us if self._pitch_since_us is not None else t_us) \
            if pitch_bad else None
        failed = ((self._roll_since_us is not None
                   and t_us - self._roll_since_us >= p["FD_FAIL_R_TTRI"] * 1e6)
                  or (self._pitch_since_us is not None
                      and t_us - self._pitch_since_us >= p["FD_FAIL_P_TTRI"] * 1e6))
        if not failed:
            return
        since_takeoff_s = math.inf if self._takeoff_us is None else (t_us - self._takeoff_us) / 1e6
        if since_takeoff_s < p["COM_LKDOWN_TKO"]:
            self.motors_locked = True
            self.reason = "lockdown"
            self._message(SEV_EMERGENCY, "Critical failure detected: lockdown")
        elif int(p["CBRK_FLIGHTTERM"]) != FLIGHT_TERMINATION_OPEN:
            self.motors_locked = True
            self.reason = "terminate"
            self._message(SEV_EMERGENCY, "Critical failure detected: terminate flight")
