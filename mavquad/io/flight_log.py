"""The flight log of `mavquad sim`: samples at a fixed rate, in MAVLink conventions (NED,
FRD, yaw 0 = north positive east), written as CSV with the columns below.  The true state
comes first; the est_* columns are what the cascade flew on (the estimator's solution with
--sensors realistic, the truth itself with ideal sensors)."""
from __future__ import annotations

import csv
import math
from typing import TextIO

import numpy as np

from firmware_sim import frames

COLUMNS = ("t_s", "north_m", "east_m", "down_m", "vn_m_s", "ve_m_s", "vd_m_s",
           "roll_rad", "pitch_rad", "yaw_rad", "p_rad_s", "q_rad_s", "r_rad_s",
           "w1_rad_s", "w2_rad_s", "w3_rad_s", "w4_rad_s",
           "sp_north_m", "sp_east_m", "sp_down_m", "sp_yaw_rad",
           "roll_sp_rad", "pitch_sp_rad", "thrust_sp_n", "on_ground",
           "est_north_m", "est_east_m", "est_down_m", "est_vn_m_s", "est_ve_m_s", "est_vd_m_s",
           "est_roll_rad", "est_pitch_rad", "est_yaw_rad")


class FlightLog:
    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def record(self, t_us: int, vehicle) -> None:
        """One row from a mavquad.vehicle.Vehicle (paper frame inside, NED here)."""
        s = vehicle.plant.state
        n, e, d = frames.ned_from_paper(s[0], s[1], s[2])
        vn, ve, vd = frames.ned_from_paper(s[3], s[4], s[5])
        roll, pitch, yaw = frames.ned_euler_from_paper(s[6], s[7], s[8])
        p, q, r = frames.frd_rates_from_paper(s[9], s[10], s[11])
        fw = vehicle.firmware
        psp = fw.position_setpoint
        if psp is not None:
            spn, spe, spd = frames.ned_from_paper(psp.x_m, psp.y_m, psp.z_m)
            spyaw = frames.ned_yaw_from_paper(psp.psi_rad) if math.isfinite(psp.psi_rad) else math.nan
        else:
            spn = spe = spd = spyaw = math.nan
        asp = fw.attitude_setpoint
        if asp is not None:
            rsp, psp_, _ = frames.ned_euler_from_paper(asp.phi_rad, asp.theta_rad, 0.0)
            thrust = asp.thrust_n
        else:
            rsp = psp_ = thrust = math.nan
        w1, w2, w3, w4 = vehicle.plant.rotor_w
        sample = fw.last_sample
        est = sample.estimate if sample is not None else None
        if est is not None and est is not s:
            en, ee, ed = frames.ned_from_paper(est.x_m, est.y_m, est.z_m)
            evn, eve, evd = frames.ned_from_paper(est.vx_m_s, est.vy_m_s, est.vz_m_s)
            er, ep, ey = frames.ned_euler_from_paper(est.phi_rad, est.theta_rad, est.psi_rad)
        else:
            en, ee, ed, evn, eve, evd, er, ep, ey = n, e, d, vn, ve, vd, roll, pitch, yaw
        self.rows.append((t_us / 1e6, n, e, d, vn, ve, vd, roll, pitch, yaw, p, q, r,
                          w1, w2, w3, w4, spn, spe, spd, spyaw, rsp, psp_, thrust,
                          int(vehicle.plant.on_ground), en, ee, ed, evn, eve, evd, er, ep, ey))

    def column(self, name: str) -> np.ndarray:
        i = COLUMNS.index(name)
        return np.array([row[i] for row in self.rows], dtype=float)

    def write_csv(self, out: TextIO) -> None:
        w = csv.writer(out, lineterminator="\n")
        w.writerow(COLUMNS)
        for row in self.rows:
            w.writerow([repr(v) if isinstance(v, float) else v for v in row])


def read_csv(path: str) -> dict[str, np.ndarray]:
    """A sim CSV as columns (for plotting and tests)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}
