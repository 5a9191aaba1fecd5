"""Preflight calibration, answered as each autopilot answers it (the simulated sensors need
none, so every calibration that runs succeeds; what a client sees is the autopilot's
protocol: the ACK, the progress and the result).

ardupilot (libraries/GCS_MAVLink/GCS_Common.cpp _handle_command_preflight_calibration,
libraries/AP_Compass/AP_Compass_Calibration.cpp):
- MAV_CMD_PREFLIGHT_CALIBRATION while armed: FAILED ("*preflight*, remember?").
- gyro (param1 1), baro (param3 1), board level (param5 2), simple accel (param5 4):
  ACCEPTED, done at once.
- the 6-position accelerometer calibration (param5 1) needs the vehicle turned by hand
  (AP_AccelCal's MAV_CMD_ACCELCAL_VEHICLE_POS dialogue): refused with TEMPORARILY_REJECTED
  and a text saying so -- mavquad cannot be turned over.
- MAV_CMD_DO_START_MAG_CAL: ACCEPTED; MAG_CAL_PROGRESS at 1 Hz for MAG_CAL_S of vehicle
  time, then MAG_CAL_REPORT (MAG_CAL_SUCCESS); with autosave (param3 1) it is saved, else it
  waits for MAV_CMD_DO_ACCEPT_MAG_CAL; MAV_CMD_DO_CANCEL_MAG_CAL stops it.
px4 (src/modules/commander/calibration_messages.h, gyro_calibration.cpp,
level_calibration.cpp, baro_calibration.cpp; MAVSDK's calibration plugin parses these texts):
- armed: TEMPORARILY_REJECTED (Commander.cpp: no calibration while armed).
- gyro, level (param5 2), baro: ACCEPTED, then "[cal] calibration started: 2 <sensor>",
  "[cal] progress <N>" and "[cal] calibration done: <sensor>" over CAL_S of vehicle time.
- accelerometer and magnetometer need the vehicle turned by hand: TEMPORARILY_REJECTED.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

M = mavlink
MAG_CAL_S = 5.0           # a compass calibration's length [s of vehicle time]
CAL_S = 2.0               # a PX4 gyro/level/baro calibration's length
INFO, WARNING, CRITICAL = M.MAV_SEVERITY_INFO, M.MAV_SEVERITY_WARNING, M.MAV_SEVERITY_CRITICAL


def _set(v: float) -> bool:
    return math.isfinite(v) and round(v) != 0


class Calibration:
    def __init__(self, outbox, commander, profile: str, params=None):
        self._outbox = outbox
        self._params = params                     # the store (COMPASS_OFS_* in the report)
        self._commander = commander
        self.ardupilot = profile == "ardupilot"
        self._mag_start_us: int | None = None     # a compass calibration running since
        self._mag_autosave = False
        self._mag_next_us = 0
        self._mag_done = False                    # reported, waiting for DO_ACCEPT_MAG_CAL
        self._px4: tuple[str, int] | None = None  # (sensor, start) of a PX4 calibration
        self._px4_next_us = 0
        self._now_us = 0

    # --- commands (commands.py answers with the Outcome fields returned here) ---------------
    def preflight(self, c, now_us: int) -> tuple[int, str | None, int]:
        """MAV_CMD_PREFLIGHT_CALIBRATION: (MAV_RESULT, text or None, severity)."""
        self._now_us = now_us
        if self._commander.armed:
            if self.ardupilot:
                return M.MAV_RESULT_FAILED, None, WARNING
            return M.MAV_RESULT_TEMPORARILY_REJECTED, None, CRITICAL      # no text in PX4
        p5 = round(c.p5) if math.isfinite(c.p5) else 0
        if self.ardupilot:
            if p5 == 1:
                return (M.MAV_RESULT_TEMPORARILY_REJECTED,
                        "Accel calibration needs the vehicle turned: not in mavquad", WARNING)
            if _set(c.p1) or _set(c.p3) or p5 in (2, 4):
                return M.MAV_RESULT_ACCEPTED, None, INFO
            if _set(c.p2) or _set(c.p4) or _set(c.p6) or _set(c.p7):
                return M.MAV_RESULT_UNSUPPORTED, None, WARNING
            return M.MAV_RESULT_ACCEPTED, None, INFO       # all zero: nothing asked
        sensor = "gyro" if _set(c.p1) else "level" if p5 == 2 else "baro" if _set(c.p3) else None
        if sensor is None:
            if _set(c.p2) or p5 in (1, 4):
                return (M.MAV_RESULT_TEMPORARILY_REJECTED,
                        "[cal] calibration failed: needs the vehicle turned", CRITICAL)
            return M.MAV_RESULT_ACCEPTED, None, INFO
        if self._px4 is not None:
            return M.MAV_RESULT_TEMPORARILY_REJECTED, None, WARNING
        self._px4 = (sensor, now_us)
        self._px4_next_us = now_us
        self._outbox.statustext(f"[cal] calibration started: 2 {sensor}", INFO, now_us=now_us)
        return M.MAV_RESULT_ACCEPTED, None, INFO

    def start_mag(self, c, now_us: int) -> tuple[int, str | None, int]:
        """MAV_CMD_DO_START_MAG_CAL (ArduPilot's onboard compass calibration)."""
        if not self.ardupilot:
            return M.MAV_RESULT_UNSUPPORTED, None, WARNING
        if self._commander.armed:
            return M.MAV_RESULT_FAILED, None, WARNING
        self._mag_start_us = now_us
        self._mag_next_us = now_us
        self._mag_done = False
        self._mag_autosave = _set(c.p3)
        return M.MAV_RESULT_ACCEPTED, None, INFO

    def accept_mag(self, c, now_us: int) -> tuple[int, str | None, int]:
        if not self.ardupilot:
            return M.MAV_RESULT_UNSUPPORTED, None, WARNING
        if not self._mag_done:
            return M.MAV_RESULT_FAILED, None, WARNING
        self._mag_start_us, self._mag_done = None, False
        return M.MAV_RESULT_ACCEPTED, None, INFO

    def cancel_mag(self, c, now_us: int) -> tuple[int, str | None, int]:
        if not self.ardupilot:
            return M.MAV_RESULT_UNSUPPORTED, None, WARNING
        self._mag_start_us, self._mag_done = None, False
        return M.MAV_RESULT_ACCEPTED, None, INFO

    def _compass_offsets(self) -> tuple[float, float, float]:
        names = ("COMPASS_OFS_X", "COMPASS_OFS_Y", "COMPASS_OFS_Z")
        if self._params is None or any(n not in self._params for n in names):
            return 0.0, 0.0, 0.0
        return tuple(float(self._params[n]) for n in names)

    # --- progress ---------------------------------------------------------------------------
    @property
    def next_wake_us(self) -> int:
        if self._px4 is None and self._mag_start_us is None:
            return 2 ** 62                        # none running (the endpoint asks every poll)
        wakes = [w for w, on in ((self._mag_next_us, self._mag_start_us is not None and not self._mag_done),
                                 (self._px4_next_us, self._px4 is not None)) if on]
        return min(wakes) if wakes else 2 ** 62

    def poll(self, now_us: int) -> list:
        out = []
        if self._mag_start_us is not None and not self._mag_done and now_us >= self._mag_next_us:
            self._mag_next_us = now_us + 1_000_000
            frac = min(1.0, (now_us - self._mag_start_us) / (MAG_CAL_S * 1e6))
            if frac < 1.0:
                out.append((M.MAVLink_mag_cal_progress_message(
                    0, 1, M.MAG_CAL_RUNNING_STEP_ONE if frac < 0.5 else M.MAG_CAL_RUNNING_STEP_TWO, 1,
                    int(frac * 100), [0xFF] * 10, 0.0, 0.0, 1.0), None))
            else:
                # the simulator's field is exact with the offsets in use: the calibration
                # finds them again (and saving them changes nothing)
                ofs = self._compass_offsets()
                out.append((M.MAVLink_mag_cal_report_message(
                    0, 1, M.MAG_CAL_SUCCESS, 1 if self._mag_autosave else 0, 0.1, *ofs,
                    1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0, 0, 1.0), None))
                if self._mag_autosave:
                    self._mag_start_us = None
                else:
                    self._mag_done = True
        if self._px4 is not None and now_us >= self._px4_next_us:
            sensor, start = self._px4
            frac = min(1.0, (now_us - start) / (CAL_S * 1e6))
            self._px4_next_us = now_us + 200_000
            if frac < 1.0:
                self._outbox.statustext(f"[cal] progress <{int(frac * 100)}>", INFO, now_us=now_us)
            else:
                self._outbox.statustext("[cal] progress <100>", INFO, now_us=now_us)
                self._outbox.statustext(f"[cal] calibration done: {sensor}", INFO, now_us=now_us)
                self._px4 = None
        return out
