"""A profile's personality: the words, result codes and flags by which a client tells
ArduCopter from PX4, for the behaviours where the two differ on the wire.

The flight logic answers in plain reasons (commander/arming.py `Reason`, with a key that
says which check refused); this module says how the imitated autopilot would put it.
docs/BEHAVIOUR.md has the table (behaviour -> ardupilot -> px4 -> the source file read),
and tests/test_personality.py a test per row.  The sources read:

- ArduCopter 4.x: libraries/AP_Arming/AP_Arming.cpp (check_failed: "PreArm: " outside an
  arming attempt, "Arm: " during one, severity CRITICAL; the pre-arm report every 30 s),
  ArduCopter/AP_Arming_Copter.cpp (arm_checks texts "%s mode not armable", "Leaning",
  "Throttle too high"; disarm refused while flying; "Arming motors" / "Disarming motors" in
  SITL), libraries/GCS_MAVLink/GCS_Common.cpp (COMPONENT_ARM_DISARM -> MAV_RESULT_FAILED
  when arm()/disarm() fail), ArduCopter/GCS_MAVLink_Copter.cpp (base_mode),
  ArduCopter/mode.h (mode numbers and names), libraries/GCS_MAVLink/MissionItemProtocol.cpp
  (uploads request items with MISSION_REQUEST; "Flight plan received").
- PX4 1.15: src/modules/commander/Commander.cpp (arm(): "Arming denied: ..." texts,
  TEMPORARILY_REJECTED for a denied transition, "Armed by external command",
  "Disarming denied: not landed"), src/modules/mavlink/mavlink_messages.cpp and
  src/modules/commander/px4_custom_mode.h (base_mode flags per navigation state),
  src/modules/mavlink/mavlink_mission.cpp (MISSION_REQUEST_INT).
"""
from __future__ import annotations

from typing import NamedTuple

from pymavlink.dialects.v20 import all as mavlink

M = mavlink
SEVERITY_CRITICAL = M.MAV_SEVERITY_CRITICAL

# ArduCopter's modes (ArduCopter/mode.h: Mode::Number and each mode's name()).  The ones the
# firmware flies are in identity.ARDUCOPTER_MODE_NUMBERS; asking for another is answered as
# ArduCopter answers a mode it was built without.
ARDUCOPTER_MODE_NAMES = {
    0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL",
    7: "CIRCLE", 9: "LAND", 11: "DRIFT", 13: "SPORT", 14: "FLIP", 15: "AUTOTUNE",
    16: "POSHOLD", 17: "BRAKE", 18: "THROW", 19: "AVOID_ADSB", 20: "GUIDED_NOGPS",
    21: "SMART_RTL", 22: "FLOWHOLD", 23: "FOLLOW", 24: "ZIGZAG", 25: "SYSTEMID",
    26: "AUTOROTATE", 27: "AUTO_RTL", 28: "TURTLE",
}

# ArduCopter sets GUIDED_ENABLED while the horizontal position controller runs
# (GCS_MAVLink_Copter.cpp: pos_control->NE_is_active()); earlier releases listed the modes.
# mavquad reads it as: armed in one of the modes that fly the position controller.
_ARDU_POSITION_MODES = frozenset({"LOITER", "POSHOLD", "GUIDED", "AUTO", "RTL", "BRAKE", "LAND",
                                  "FOLLOW"})   # FOLLOW flies GUIDED's velocity controller
# PX4 (mavlink_messages.cpp, HEARTBEAT): per navigation state
_PX4_FLAGS = {
    "STABILIZE": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "ALT_HOLD": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "LOITER": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
              | M.MAV_MODE_FLAG_GUIDED_ENABLED,
    "POSHOLD": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
               | M.MAV_MODE_FLAG_GUIDED_ENABLED,
}
_PX4_AUTO = M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED

# ArduCopter's words for the firmware's refusal keys (commander/arming.py); a key not here
# keeps the firmware's own sentence.
_ARDU_WORDS = {
    "no_data": "AHRS not healthy",
    "no_position": "Need Position Estimate",
    "leaning": "Leaning",
    "throttle": "Throttle too high",
    "battery": "Battery 1 below minimum arming voltage",
    # the estimator (commander/arming.py estimator_reason): AP_Arming_Copter
    # mandatory_gps_checks "AHRS: %s" with EKF3's prearm_fail_string at start
    # (AP_NavEKF3_core.cpp InitialiseVariables), and "Need Position Estimate"
    "ekf_init": "AHRS: EKF3 still initialising",
    "ekf_no_gps": "Need Position Estimate",
}
# PX4's words for the estimator's refusals: the health check's own text
# (HealthAndArmingChecks/checks/estimatorCheck.cpp mavlink_log_critical), sent as it is
_PX4_TEXTS = {
    "ekf_init": "Preflight Fail: ekf2 missing data",
    "ekf_no_gps": "Preflight Fail: Estimator not using GPS",
}


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


class Refusal(NamedTuple):
    result: int           # MAV_RESULT of the COMMAND_ACK
    text: str | None      # the STATUSTEXT, or None (ArduCopter says nothing, e.g. disarm in flight)
    severity: int


class Personality:
    """How one profile words and codes what a client sees."""

    def __init__(self, profile: str):
        self.profile = profile
        self.ardupilot = profile == "ardupilot"

    # --- arming ------------------------------------------------------------------------
    def _words(self, reason: str) -> str:
        key = getattr(reason, "key", None)
        mode = getattr(reason, "mode", None)
        if self.ardupilot:
            if key == "mode_not_armable" and mode:
                return f"{mode} mode not armable"
            return _ARDU_WORDS.get(key, _capital(str(reason)))
        if key == "throttle":
            # PX4 Commander::arm(): climb-rate modes want the stick at most centred
            return "throttle above center" if getattr(reason, "climb_rate", False) else "high throttle"
        return str(reason)          # PX4's health checks have their own words; ours stand

    def arm_refused(self, reason: str) -> Refusal:
        """A refused MAV_CMD_COMPONENT_ARM_DISARM arm."""
        words = self._words(reason)
        if self.ardupilot:
            return Refusal(M.MAV_RESULT_FAILED, f"Arm: {words}", SEVERITY_CRITICAL)
        text = _PX4_TEXTS.get(getattr(reason, "key", None))
        if text:
            return Refusal(M.MAV_RESULT_TEMPORARILY_REJECTED, text, SEVERITY_CRITICAL)
        return Refusal(M.MAV_RESULT_TEMPORARILY_REJECTED, f"Arming denied: {words}", SEVERITY_CRITICAL)

    def prearm_report(self, reason: str) -> str:
        """ArduCopter's periodic pre-arm report (AP_Arming::update, every 30 s)."""
        return f"PreArm: {self._words(reason)}"

    PREARM_REPORT_PERIOD_US = 30_000_000

    def disarm_refused(self, reason: str) -> Refusal:
        """A refused disarm (flying, not forced)."""
        if self.ardupilot:
            return Refusal(M.MAV_RESULT_FAILED, None, SEVERITY_CRITICAL)
        return Refusal(M.MAV_RESULT_TEMPORARILY_REJECTED, "Disarming denied: not landed", SEVERITY_CRITICAL)

    def takeoff_refused(self, reason: str) -> Refusal:
        """NAV_TAKEOFF refused by the flight logic.  ArduCopter: FAILED without a text
        (GCS_MAVLink_Copter.cpp handle_MAV_CMD_NAV_TAKEOFF returns FAILED when
        Mode::do_user_takeoff is false, e.g. not landed: "can't takeoff again!" is a code
        comment, never sent); PX4: TEMPORARILY_REJECTED with the reason (Commander.cpp,
        the mode change to Takeoff denied).  (PX4 never refuses one for flying: it takes
        off from where it is, modes/guided.py.)"""
        if self.ardupilot and getattr(reason, "key", None) == "flying":
            return Refusal(M.MAV_RESULT_FAILED, None, M.MAV_SEVERITY_WARNING)
        return Refusal(M.MAV_RESULT_TEMPORARILY_REJECTED, str(reason), M.MAV_SEVERITY_WARNING)

    # --- modes -------------------------------------------------------------------------
    def mode_refused(self, mode: str, reason: str) -> Refusal:
        """A mode switch the firmware refused (Copter::mode_change_failed)."""
        if self.ardupilot:
            return Refusal(M.MAV_RESULT_FAILED, f"Mode change to {mode} failed: {reason}", M.MAV_SEVERITY_WARNING)
        return Refusal(M.MAV_RESULT_TEMPORARILY_REJECTED, str(reason), M.MAV_SEVERITY_WARNING)

    def unknown_mode(self, number: int) -> Refusal:
        """A custom mode the firmware does not fly."""
        if self.ardupilot:
            name = ARDUCOPTER_MODE_NAMES.get(number)
            if name is None:
                return Refusal(M.MAV_RESULT_FAILED, f"No such mode {number}", M.MAV_SEVERITY_WARNING)
            # as ArduCopter built without the mode: it exists in the protocol, not here
            return Refusal(M.MAV_RESULT_FAILED, f"Mode change to {name} failed: not in mavquad",
                           M.MAV_SEVERITY_WARNING)
        return Refusal(M.MAV_RESULT_DENIED, None, M.MAV_SEVERITY_WARNING)

    # --- HEARTBEAT -------------------------------------------------------------------------
    def base_mode(self, mode: str, armed: bool) -> int:
        flags = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if armed:
            flags |= M.MAV_MODE_FLAG_SAFETY_ARMED
        if self.ardupilot:
            # GCS_MAVLINK_Copter::base_mode(): stabilize and manual input always
            flags |= M.MAV_MODE_FLAG_STABILIZE_ENABLED | M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
            if armed and mode in _ARDU_POSITION_MODES:
                flags |= M.MAV_MODE_FLAG_GUIDED_ENABLED
            return flags
        return flags | _PX4_FLAGS.get(mode, _PX4_AUTO)

    # --- missions -------------------------------------------------------------------------
    @property
    def mission_request(self) -> str:
        """The message an upload asks for items with."""
        return "MISSION_REQUEST" if self.ardupilot else "MISSION_REQUEST_INT"

    def mission_received(self, what: str, count: int) -> str | None:
        """The text at the end of an upload (MissionItemProtocol_*::complete)."""
        if self.ardupilot and what == "mission":
            return "Flight plan received"
        return None                 # mavquad's own text (neither autopilot's is checked)
