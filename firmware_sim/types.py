"""Typed values that cross module boundaries (named tuples: the hot loop reads them).

Every vector here is in the paper frame (firmware_sim.frames): ground x north, y west,
z up; body forward-left-up; angles phi (roll), theta, psi as the paper defines them.
A NaN in a setpoint field means "not commanded" (see PositionSetpoint).
"""
from __future__ import annotations

import math
from typing import NamedTuple

NAN = math.nan


class Estimate(NamedTuple):
    """What the firmware believes about the vehicle [SI; paper frame]."""
    x_m: float
    y_m: float
    z_m: float
    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    wx_rad_s: float   # body rates, paper body frame (forward-left-up)
    wy_rad_s: float
    wz_rad_s: float


class ImuReading(NamedTuple):
    """One IMU sample: the mean over `dt_s` up to the sample time [SI; paper body frame FLU]."""
    gx_rad_s: float
    gy_rad_s: float
    gz_rad_s: float
    ax_m_s2: float              # specific force (at rest, level: +g on z)
    ay_m_s2: float
    az_m_s2: float
    dt_s: float                 # since the previous sample
    temperature_c: float


class GpsFix(NamedTuple):
    """One GNSS solution as a receiver reports it (WGS-84; velocity NED, as receivers do)."""
    seq: int                    # counts fixes: a new one has a new seq
    t_meas_us: int              # vehicle time the solution is valid at (arrives later)
    fix_type: int               # GPS_FIX_TYPE: 0 no GPS, 1 no fix, 2 2D, 3 3D
    satellites: int
    hdop: float
    vdop: float
    lat_deg: float
    lon_deg: float
    alt_m: float                # AMSL
    vn_m_s: float
    ve_m_s: float
    vd_m_s: float
    h_acc_m: float              # 1-sigma accuracies the receiver claims
    v_acc_m: float
    s_acc_m_s: float


class BaroReading(NamedTuple):
    seq: int
    pressure_pa: float
    temperature_c: float


class MagReading(NamedTuple):
    """Magnetic field [gauss; paper body frame FLU]."""
    seq: int
    x_gauss: float
    y_gauss: float
    z_gauss: float


class RawSensors(NamedTuple):
    """The sensor readings of one sample: the IMU is new each sample; the slower sensors
    repeat their latest reading (a new one has a new seq); None: no data (absent or off)."""
    imu: ImuReading | None
    gps: GpsFix | None
    baro: BaroReading | None
    mag: MagReading | None


class SensorSample(NamedTuple):
    """What the hardware layer hands the firmware each physics tick.

    Two kinds (`--sensors`): ideal, where `estimate` is the true state and `raw` is None
    (the paper's experiment: the cascade flies on the truth), and realistic, where `raw`
    holds the sensor readings, `estimate` is None, and the firmware's estimator
    (firmware_sim/estimator) fills it in before anything else reads the sample."""
    t_us: int
    estimate: Estimate | None   # navigation solution (None: the firmware estimates it from raw)
    on_ground: bool             # contact switch: the plant's ground-contact flag
    battery_v: float            # NaN when no battery is modelled
    battery_a: float            # current drawn [A]; NaN when no battery is modelled
    raw: RawSensors | None = None


class PositionSetpoint(NamedTuple):
    """Input of the position loop (eq. 45) [SI; paper frame].

    Per axis: a finite position holds that position with the velocity as feed-forward;
    a NaN position makes the axis a velocity loop on the given velocity. Accelerations are
    feed-forward (NOTES erratum 8). psi NaN means yaw-rate control with psi_rate.
    """
    x_m: float = NAN
    y_m: float = NAN
    z_m: float = NAN
    vx_m_s: float = 0.0
    vy_m_s: float = 0.0
    vz_m_s: float = 0.0
    ax_m_s2: float = 0.0
    ay_m_s2: float = 0.0
    az_m_s2: float = 0.0
    psi_rad: float = NAN
    psi_rate_rad_s: float = 0.0


class AttitudeSetpoint(NamedTuple):
    """Output of the position loop / input of the attitude loop (eq. 44 -> eq. 46).

    psi NaN means yaw-rate control with psi_rate. thrust_n is U1 [N].
    """
    phi_rad: float
    theta_rad: float
    psi_rad: float
    psi_rate_rad_s: float
    thrust_n: float


class VirtualInputs(NamedTuple):
    """U1..U4 of eq. 38: collective thrust [N] and body torques [N m] (paper body frame)."""
    u1_n: float
    u2_nm: float
    u3_nm: float
    u4_nm: float


class MotorCommand(NamedTuple):
    """Commanded rotor speeds squared [(rad/s)^2], rotors 1..4 of the '+' frame (eq. 41)."""
    w1_sq: float
    w2_sq: float
    w3_sq: float
    w4_sq: float


class Saturation(NamedTuple):
    """Which virtual input the mixer had to limit: +1 at its upper limit, -1 lower, 0 free.

    Fed back to the PID integrators (anti-windup)."""
    u1: int
    u2: int
    u3: int
    u4: int


NO_SATURATION = Saturation(0, 0, 0, 0)


class Reason(str):
    """A refusal sentence with the key of the check that made it (None: no key)."""
    key: str | None
    mode: str | None          # the mode, for "mode not armable"
    climb_rate: bool          # the throttle check of a climb-rate mode

    def __new__(cls, text: str, key: str | None = None, mode: str | None = None,
                climb_rate: bool = False):
        obj = super().__new__(cls, text)
        obj.key, obj.mode, obj.climb_rate = key, mode, climb_rate
        return obj
