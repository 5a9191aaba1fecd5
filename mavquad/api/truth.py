"""`Truth`: where the vehicle is, how it moves and how it is oriented, in MAVLink's frames
(NED about home, FRD body, Z-Y-X Euler angles; SI units)."""
from __future__ import annotations

from dataclasses import dataclass

from firmware_sim import frames


@dataclass(frozen=True)
class Truth:
    """One sample of the vehicle's state.

    `source` says where it comes from: "plant" is the simulated physics itself (the
    lockstep connection reads it in process, exact); "telemetry" is the vehicle's own
    LOCAL_POSITION_NED, ATTITUDE and GLOBAL_POSITION_INT as a `mavquad.Vehicle` process
    streams them (float32 on the wire, at the stream rates): what the vehicle believes,
    the estimator's solution on realistic sensors (run's default, within about 0.14 m RMS
    of the plant), the plant's state to that precision with `sensors="ideal"`)."""
    t_s: float                                        # vehicle time since boot [s]
    position_ned_m: tuple[float, float, float]        # north, east, down about home [m]
    velocity_ned_m_s: tuple[float, float, float]      # [m/s]
    attitude_rad: tuple[float, float, float]          # roll, pitch, yaw (yaw 0 north, + east)
    rates_frd_rad_s: tuple[float, float, float]       # body rates p, q, r [rad/s]
    lat_deg: float
    lon_deg: float
    alt_m: float                                      # AMSL [m]
    on_ground: bool | None                            # None: not known (telemetry)
    source: str = "plant"

    @property
    def altitude_m(self) -> float:
        """Height above home [m] (minus down)."""
        return -self.position_ned_m[2]


def truth_from_plant(plant, t_us: int, home: tuple[float, float, float]) -> Truth:
    """The plant's exact state (paper frame inside) as a Truth."""
    s = plant.estimate()
    n, e, d = frames.ned_from_paper(s.x_m, s.y_m, s.z_m)
    lat, lon, alt = frames.global_from_ned(n, e, d, *home)
    return Truth(
        t_s=t_us * 1e-6, position_ned_m=(n, e, d),
        velocity_ned_m_s=frames.ned_from_paper(s.vx_m_s, s.vy_m_s, s.vz_m_s),
        attitude_rad=frames.ned_euler_from_paper(s.phi_rad, s.theta_rad, s.psi_rad),
        rates_frd_rad_s=frames.frd_rates_from_paper(s.wx_rad_s, s.wy_rad_s, s.wz_rad_s),
        lat_deg=lat, lon_deg=lon, alt_m=alt, on_ground=bool(plant.on_ground), source="plant")
