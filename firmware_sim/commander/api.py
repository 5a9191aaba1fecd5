"""The seam between the MAVLink protocol layer (firmware_sim.mavlink) and the flight logic
(firmware_sim.commander): what the protocol layer may ask of the vehicle.

Everything here is in MAVLink's conventions (NED, FRD, yaw 0 = north, positive east, SI
units, radians) because the protocol layer must not flip signs; the commander converts to
the paper frame through firmware_sim.frames.  A method that refuses returns the reason as a
short human sentence (it becomes a STATUSTEXT and the ACK is DENIED or TEMPORARILY_REJECTED);
None means accepted.
"""
from __future__ import annotations

from typing import NamedTuple, Protocol

# The firmware's own mode names. Profiles (ardupilot / px4) only encode them.
MODES = ("STABILIZE", "ALT_HOLD", "LOITER", "POSHOLD", "GUIDED", "AUTO", "RTL", "LAND", "BRAKE")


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


class CommanderAPI(Protocol):
    """What the MAVLink layer calls. All times are vehicle time."""

    def status(self) -> VehicleStatus: ...

    def arm(self, force: bool = False) -> str | None: ...

    def disarm(self, force: bool = False) -> str | None: ...

    def set_mode(self, mode: str) -> str | None:
        """Switch to one of MODES; re-entering the current mode is accepted and changes nothing."""

    def takeoff(self, alt_m: float | None) -> str | None:
        """Climb to alt_m above home (None: the take-off altitude parameter); GUIDED."""

    def land(self) -> str | None: ...

    def return_to_launch(self) -> str | None: ...

    def reposition(self, pos_ned_m: tuple[float, float, float], yaw_rad: float | None) -> str | None:
        """Fly to a NED point about home (GUIDED); a NaN component keeps the current one."""

    def set_speed(self, horizontal_m_s: float | None, vertical_m_s: float | None) -> str | None: ...

    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> str | None: ...

    def set_position_target(self, pos_ned_m: tuple[float, float, float] | None,
                            vel_ned_m_s: tuple[float, float, float] | None,
                            acc_ned_m_s2: tuple[float, float, float] | None,
                            yaw_rad: float | None, yaw_rate_rad_s: float | None) -> str | None:
        """A GUIDED/offboard setpoint, already resolved to LOCAL_NED by the protocol layer.
        None = not commanded. Values are finite (the protocol layer refuses NaN/inf)."""

    def set_attitude_target(self, roll_rad: float, pitch_rad: float, yaw_rad: float | None,
                            yaw_rate_rad_s: float | None, thrust_fraction: float) -> str | None: ...

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        """Sticks normalised: x pitch fwd +, y roll right +, z throttle 0..1, r yaw right +."""

    def gcs_heartbeat(self) -> None:
        """A ground station's HEARTBEAT arrived (the GCS-link failsafe, failsafes.py)."""

    def reboot(self) -> str | None:
        """Reset the vehicle to landed at home, disarmed (refused while armed)."""
