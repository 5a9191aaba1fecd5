"""The seam between the MAVLink protocol layer (firmware_sim.mavlink) and the flight logic
(firmware_sim.commander): what the protocol layer may ask of the vehicle.

Everything here is in MAVLink's conventions (NED, FRD, yaw 0 = north, positive east, SI
units, radians) because the protocol layer must not flip signs; the commander converts to
the paper frame through firmware_sim.frames.  A method that refuses returns the reason as a
short human sentence (it becomes a STATUSTEXT and the ACK is DENIED or TEMPORARILY_REJECTED);
None means accepted.

CommanderAPI declares every member the protocol layer touches, so it calls them directly
(no `getattr` probe for optional features).  A vehicle that lacks a feature (a test double)
may raise NotImplementedError from the method: a command that needs it is answered
MAV_RESULT_UNSUPPORTED (commands.py).
"""
from __future__ import annotations

from typing import NamedTuple, Protocol

from firmware_sim.nav.mission import MissionStore

# The firmware's own mode names. Profiles (ardupilot / px4) only encode them.
MODES = ("STABILIZE", "ALT_HOLD", "LOITER", "POSHOLD", "GUIDED", "AUTO", "RTL", "LAND", "BRAKE",
         "CIRCLE", "GUIDED_NOGPS", "FOLLOW")


class VehicleStatus(NamedTuple):
    """A snapshot for telemetry [SI; NED / FRD; time in vehicle microseconds]."""
    t_us: int
    armed: bool
    mode: str                     # one of MODES
    landed: bool                  # land detector (EXTENDED_SYS_STATE)
    in_takeoff: bool              # climbing out after NAV_TAKEOFF
    in_landing: bool              # descending in LAND / the end of RTL
    pos_ned_m: tuple[float, float, float]
    vel_ned_m_s: tuple[float, float, float]
    acc_ned_m_s2: tuple[float, float, float]
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    rate_frd_rad_s: tuple[float, float, float]
    motor_w_rad_s: tuple[float, float, float, float]  # rotors 1..4, '+' frame
    motor_max_rad_s: float
    thrust_fraction: float        # U1 / max thrust, 0..1 (VFR_HUD throttle)
    pos_sp_ned_m: tuple[float, float, float]     # what the cascade tracks (NaN if not)
    vel_sp_ned_m_s: tuple[float, float, float]
    yaw_sp_rad: float
    att_sp_rpy_rad: tuple[float, float, float]   # attitude target (ATTITUDE_TARGET)
    thrust_sp_fraction: float
    home_lat_deg: float
    home_lon_deg: float
    home_alt_m: float             # AMSL
    battery_v: float
    battery_a: float
    battery_remaining_pct: int    # -1 when unknown
    battery_consumed_mah: float
    # The local NED frame's origin (the boot position): pos_ned_m is about this point, and
    # global positions are global_from_ned(pos_ned_m, origin). Home (RTL's target, the
    # HOME_POSITION message) starts there but moves at arming and with DO_SET_HOME.
    origin_lat_deg: float = 0.0
    origin_lon_deg: float = 0.0
    origin_alt_m: float = 0.0
    home_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0)   # home in the local frame
    # The geofence (fence_mode.py): SYS_STATUS's GEOFENCE bits and FENCE_STATUS.
    fence_present: bool = False       # a fence type that can breach is selected
    fence_enabled: bool = False       # FENCE_ENABLE
    fence_report_only: bool = False   # FENCE_ACTION 0
    fence_breaches: int = 0           # FENCE_TYPE bits breached now (1 alt, 2 circle, 4 items)
    fence_breach_count: int = 0
    fence_breach_time_us: int = 0     # vehicle time of the last breach from none
    # GUIDED flying to a target a command gave (DO_REPOSITION, a take-off's end), not a
    # setpoint stream: PX4 shows that as Hold, not Offboard (identity.py)
    guided_commanded: bool = False
    # realistic sensors (issue 11): the estimator's status (firmware_sim.estimator
    # EstimatorStatus) and the last sample's raw readings (firmware_sim.types RawSensors);
    # None with ideal sensors (every estimate is the truth: valid, healthy)
    estimator: object | None = None
    sensors: object | None = None


class LeadReport(NamedTuple):
    """One report of a target to follow, decoded by the MAVLink layer [SI; NED about the
    origin; vehicle time of arrival is the commander's]."""
    kind: str                     # the message: "FOLLOW_TARGET" or "GLOBAL_POSITION_INT"
    sysid: int                    # the sender's MAVLink system id
    pos_ned_m: tuple[float, float, float]     # down from the AMSL altitude
    vel_ned_m_s: tuple[float, float, float]   # NaN: unknown
    heading_rad: float | None     # 0 north, positive east; None: unknown
    above_home_m: float | None    # GLOBAL_POSITION_INT's relative_alt [m up]; None for FOLLOW_TARGET


class CommanderAPI(Protocol):
    """What the MAVLink layer calls. All times are vehicle time."""

    # --- state read between commands (cheaper than a whole status snapshot) -----------
    @property
    def armed(self) -> bool:
        """Motors armed (the same as status().armed)."""

    @property
    def mode(self) -> str:
        """The current mode, one of MODES (the same as status().mode)."""

    @property
    def mission(self) -> MissionStore:
        """The mission, fence and rally store (firmware_sim/nav/mission.py) that AUTO flies
        and the mission protocol reads and replaces; kept across reboots."""

    def status(self) -> VehicleStatus: ...

    def pop_messages(self) -> list[tuple[int, str]]:
        """The texts queued since the last call, as (MAV_SEVERITY, text): arming, failsafes,
        take-off... (they become STATUSTEXTs)."""

    def prearm_reason(self) -> str | None:
        """Why arming would be refused now, or None (SYS_STATUS's PREARM_CHECK health bit)."""

    # --- arming, modes, flight ----------------------------------------------------------
    def arm(self, force: bool = False) -> str | None: ...

    def disarm(self, force: bool = False) -> str | None: ...

    def set_mode(self, mode: str) -> str | None:
        """Switch to one of MODES; re-entering the current mode is accepted and changes nothing."""

    def takeoff(self, alt_m: float | None) -> str | None:
        """Climb to alt_m above home [m] (None: the take-off altitude parameter); GUIDED."""

    def land(self) -> str | None: ...

    def return_to_launch(self) -> str | None: ...

    def reposition(self, pos_ned_m: tuple[float, float, float], yaw_rad: float | None) -> str | None:
        """Fly to a NED point about the origin [m; NED] (GUIDED), yaw [rad; 0 north, positive
        east] or None to keep it; a NaN component keeps the current one."""

    def set_speed(self, horizontal_m_s: float | None, vertical_m_s: float | None) -> str | None:
        """DO_CHANGE_SPEED [m/s]; None leaves that component as it is."""

    def follow_target(self, report: "LeadReport") -> None:
        """Where a vehicle or person to follow is: a FOLLOW_TARGET, or another system's
        GLOBAL_POSITION_INT (ArduCopter's FOLLOW, modes/follow_lead.py; PX4's Follow Me,
        modes/follow.py, reads FOLLOW_TARGET only)."""

    def orbit(self, centre_ned_m: tuple[float, float] | None, radius_m: float, speed_m_s: float | None,
              yaw_behaviour: int | None, down_m: float | None) -> str | None:
        """MAV_CMD_DO_ORBIT: CIRCLE round a centre [m; NED about the origin; None: here] at a
        radius [m; positive clockwise], tangential speed [m/s; None: the default] and
        altitude [m down; None: the current one]; yaw_behaviour ORBIT_YAW_BEHAVIOUR 0..4,
        None for 5, UNCHANGED (the orbit being flown's, else the vehicle default)."""

    # --- home, fence ---------------------------------------------------------------------
    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> str | None:
        """Home at a point [deg, deg, m AMSL] (WGS-84)."""

    def set_home_current(self) -> str | None:
        """Home where the vehicle is now (DO_SET_HOME with param1 = 1)."""

    def fence_enable(self, enable: bool) -> str | None:
        """DO_FENCE_ENABLE: switch the geofence on or off (sets FENCE_ENABLE)."""

    # --- setpoints, sticks, links --------------------------------------------------------
    def set_position_target(self, pos_ned_m: tuple[float, float, float] | None,
                            vel_ned_m_s: tuple[float, float, float] | None,
                            acc_ned_m_s2: tuple[float, float, float] | None,
                            yaw_rad: float | None, yaw_rate_rad_s: float | None) -> str | None:
        """A GUIDED/offboard setpoint, already resolved to LOCAL_NED by the protocol layer
        [m, m/s, m/s^2; NED; rad, rad/s]. None = not commanded. Values are finite (the
        protocol layer refuses NaN/inf)."""

    def set_attitude_target(self, roll_rad: float, pitch_rad: float, yaw_rad: float | None,
                            yaw_rate_rad_s: float | None, thrust_fraction: float,
                            climb_rate_m_s: float | None = None) -> str | None:
        """Attitude [rad; FRD about NED] and collective thrust (0..1 of the maximum), or,
        with climb_rate_m_s [m/s; NED: positive down] given, the attitude with the altitude
        following that rate (ArduCopter's reading of the thrust field)."""

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        """Sticks normalised: x pitch fwd +, y roll right +, z throttle 0..1, r yaw right +."""

    def gcs_heartbeat(self) -> None:
        """A ground station's HEARTBEAT arrived (the GCS-link failsafe, failsafes.py)."""

    # --- missions (the mission protocol's commands and MISSION_SET_CURRENT) -------------
    def mission_start(self, first: int | None = None) -> str | None:
        """MAV_CMD_MISSION_START: start or resume AUTO (from item `first` if given)."""

    def mission_set_current(self, seq: int) -> str | None:
        """Make item `seq` the current one (AUTO re-plans from it)."""

    def mission_reset_jumps(self) -> None:
        """Forget the DO_JUMP repeat counts (DO_SET_MISSION_CURRENT with param2 = 1)."""

    # --- the vehicle --------------------------------------------------------------------
    def reboot(self) -> str | None:
        """Reset the vehicle to landed at home, disarmed (refused while armed)."""
