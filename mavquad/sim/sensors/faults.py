"""Sensor faults beyond "off" (issue 11 part 3): what each failure type of MAVLink's
FAILURE_TYPE does to a sensor's readings, implemented once for every unit, and ArduPilot
SITL's SIM_* glitch parameters.

The sensor models compute their readings as if healthy ("off" excepted: the model itself
sends nothing, as before); `SensorFaults.apply(t_us, raw)` turns the suite's RawSensors
into the faulty ones.  The suite calls it only while a fault or a glitch is set (its `read`
is swapped for one that does), so a healthy vehicle pays nothing.

Readings of the slow sensors (GPS, barometer, magnetometer) carry a `seq` that counts new
readings; a faulty sensor keeps that rhythm (its readings stay "new" at the sensor's own
rate) unless the fault is about the rate.  Per type, from MAVLink's FAILURE_TYPE
descriptions and what PX4 SITL does where it models the type:

- stuck ("keeps reporting the same value"): the reading at the moment of the fault is
  repeated, its seq and time stamp advancing as new readings would (PX4's
  SimulatorMavlink.cpp update_sensors: gyro, accel, mag, baro re-publish `_last_*` with
  the new time; src/modules/simulation/failure_injection/failureInjection.cpp
  handle_gps_failure: `gps = _gps_prev`).
- garbage ("reporting complete garbage"): each new reading uniformly random across the
  sensor's range (gyro +-SIM_GYR_MAX, accel +-SIM_ACC_MAX, mag +-4 gauss, pressure
  1..120 kPa (an MS5611's 10..1200 mbar), GPS anywhere on Earth, -500..9000 m, +-50 m/s,
  still claiming its 3D fix and accuracies).  PX4 SITL does not model it.
- wrong ("consistently wrong"): plausible, but off by a fixed amount: GPS position 50 m
  north and 50 m east and 20 m up, velocity right (a spoofer's jump; PX4's
  failureInjection.cpp moves the fix by 1 deg in latitude and longitude, 100 m up, and
  its velocity by (+5, -8, +2) m/s NED: 111 km away, which no estimator would mistake for
  a glitch); barometer 20 m high; magnetometer rotated 30 deg about the body's down axis
  (a heading 30 deg off); gyro biased 5 deg/s and accelerometer 1 m/s^2 on every axis.
  PX4 SITL models it for the GPS only.
- slow ("reporting at slower than expected rate"): one reading in SLOW_FACTOR (10) passes,
  the others are not sent (GPS 0.5 Hz, baro 5 Hz, mag 10 Hz); the IMU's reading is held
  for 10 of the host's 400 Hz reads (a 40 Hz sample-and-hold, each read keeping its dt).
- delayed ("data of unit is delayed in time"): every reading arrives DELAY_US (0.5 s)
  late; what was sent before the fault is what is seen until the first late one arrives.
- intermittent ("sometimes working, sometimes not"): the sensor works for 1..4 s, then
  sends nothing for 0.3..2 s (the IMU: NaN, as "off"), drawn from a generator seeded with
  the run's seed and the unit's name, so the same seed drops out at the same times.

ArduPilot SITL's parameters for the same faults (libraries/SITL/SITL.cpp, ArduPilot 4.5 /
4.6 naming, which mavquad's SIM_GPS_* follow; 4.7 moved the GPS ones to SIM_GPS1_* in
SIM_GPS.cpp, SIM_GPS1_GLTCH_X/Y/Z):
- SIM_GPS_GLITCH_X/Y/Z: added to the fix, degrees of latitude, degrees of longitude and
  metres of altitude (SIM_GPS.cpp: `d.latitude += glitch_offsets.x` ...);
- SIM_BARO_GLITCH: metres added to the barometer's altitude (SIM_Baro.cpp);
- SIM_GYR1_BIAS_X/Y/Z: a fixed gyro bias [rad/s; body FRD] (SITL.cpp GYR1_BIAS);
- SIM_MAG1_FAIL: 1, the compass sends nothing (SITL.cpp MAG1_FAIL; the unit's "off").
The glitch is applied first (the sensor's output), an injected fault after it.
"""
from __future__ import annotations

import math
import random
from collections import deque

from firmware_sim import atmosphere, frames
from firmware_sim.types import RawSensors

NAN = math.nan
SLOW_FACTOR = 10
DELAY_US = 500_000
INTERMITTENT_ON_S = (1.0, 4.0)
INTERMITTENT_OFF_S = (0.3, 2.0)
GPS_WRONG_NED_M = (50.0, 50.0, -20.0)
BARO_WRONG_M = 20.0
MAG_WRONG_RAD = math.radians(30.0)
GYRO_WRONG_RAD_S = math.radians(5.0)
ACCEL_WRONG_M_S2 = 1.0
MAG_RANGE_GAUSS = 4.0
BARO_RANGE_PA = (1_000.0, 120_000.0)
GPS_GARBAGE_ALT_M = (-500.0, 9000.0)
GPS_GARBAGE_VEL_M_S = 50.0

UNITS = ("gyro", "accel", "mag", "baro", "gps")
# where each unit's fault lives on the suite's models (failures.py sets them)
UNIT_FIELDS = {"gyro": ("imu", "gyro_fault"), "accel": ("imu", "accel_fault"),
               "mag": ("mag", "fault"), "baro": ("baro", "fault"), "gps": ("gps", "fault")}


class _Unit:
    """One sensor's fault state: the kind, what it repeats or holds, its queue."""

    def __init__(self, name: str, kind: str, seed: int):
        self.name, self.kind = name, kind
        self.rng = random.Random(f"{int(seed)}:{name}:{kind}")
        self.last_in = None          # the reading last seen (the models repeat one object)
        self.out = None              # what was last handed on
        self.held = None             # stuck: the values repeated
        self.started = False
        self.count = 0               # slow: readings seen
        self.queue: deque = deque()  # delayed: (due_us, reading)
        self.switch_us: int | None = None     # intermittent: the next change
        self.working = True


class SensorFaults:
    """The injected faults and SIM_* glitches of one sensor suite."""

    def __init__(self, seed: int):
        self.seed = int(seed)
        self.units: dict[str, _Unit] = {}
        self.config = None
        self.gps_glitch = (0.0, 0.0, 0.0)
        self.baro_glitch_m = 0.0
        self.gyro_bias_flu = (0.0, 0.0, 0.0)
        self.mag_fail = False
        self._glitch_cache: dict[str, tuple] = {}
        self.active = False

    # --- what is set ------------------------------------------------------------------
    def set_fault(self, unit: str, kind: str) -> None:
        """A unit's fault changed ("ok" and "off" clear the state: the model handles off)."""
        if kind in ("ok", "off"):
            self.units.pop(unit, None)
        else:
            self.units[unit] = _Unit(unit, kind, self.seed)
        self._update_active()

    def configure(self, config) -> None:
        self.config = config
        self.gps_glitch = tuple(config.gps_glitch)
        self.baro_glitch_m = config.baro_glitch_m
        self.gyro_bias_flu = frames.paper_rates_from_frd(*config.gyro_bias_frd_rad_s)
        self.mag_fail = config.mag_fail
        self._glitch_cache.clear()
        self._update_active()

    def _update_active(self) -> None:
        self.active = bool(self.units) or any(self.gps_glitch) or self.baro_glitch_m != 0.0 \
            or any(self.gyro_bias_flu) or self.mag_fail

    # --- the readings -------------------------------------------------------------------
    def apply(self, t_us: int, raw: RawSensors) -> RawSensors:
        imu, gps, baro, mag = raw
        if any(self.gyro_bias_flu) and imu is not None:
            bx, by, bz = self.gyro_bias_flu
            imu = imu._replace(gx_rad_s=imu.gx_rad_s + bx, gy_rad_s=imu.gy_rad_s + by,
                               gz_rad_s=imu.gz_rad_s + bz)
        if gps is not None and any(self.gps_glitch):
            gps = self._cached("gps", gps, self._gps_glitched)
        if baro is not None and self.baro_glitch_m != 0.0:
            baro = self._cached("baro", baro, self._baro_glitched)
        if self.mag_fail:
            mag = None
        u = self.units
        if u:
            if imu is not None and ("gyro" in u or "accel" in u):
                imu = self._imu(t_us, imu)
            if "gps" in u:
                gps = self._slow(u["gps"], t_us, gps)
            if "baro" in u:
                baro = self._slow(u["baro"], t_us, baro)
            if "mag" in u:
                mag = self._slow(u["mag"], t_us, mag)
        return RawSensors(imu, gps, baro, mag)

    def _cached(self, key: str, reading, fn):
        c = self._glitch_cache.get(key)
        if c is not None and c[0] is reading:
            return c[1]
        out = fn(reading)
        self._glitch_cache[key] = (reading, out)
        return out

    def _gps_glitched(self, fix):
        if not math.isfinite(fix.lat_deg):
            return fix
        dlat, dlon, dalt = self.gps_glitch
        return fix._replace(lat_deg=fix.lat_deg + dlat, lon_deg=fix.lon_deg + dlon, alt_m=fix.alt_m + dalt)

    def _baro_glitched(self, b):
        alt = atmosphere.altitude_m(b.pressure_pa) + self.baro_glitch_m
        return b._replace(pressure_pa=atmosphere.pressure_pa(alt))

    # --- the slow sensors (a reading with a seq, repeated between new ones) --------------
    def _slow(self, u: _Unit, t_us: int, reading):
        kind = u.kind
        if kind == "intermittent":
            return reading if self._working(u, t_us) else None
        if kind == "delayed":
            if reading is not None and reading is not u.last_in:
                if not u.started:
                    u.started, u.out = True, reading     # sent before the fault: seen until the late ones
                else:
                    u.queue.append((t_us + DELAY_US, reading))
            u.last_in = reading
            q = u.queue
            while q and q[0][0] <= t_us:
                u.out = q.popleft()[1]
            return u.out
        if reading is None:
            u.last_in = None
            return None if kind != "stuck" or u.held is None else u.out
        if reading is u.last_in:
            return u.out
        u.last_in = reading
        if kind == "slow":
            if u.count % SLOW_FACTOR == 0:
                u.out = reading
            u.count += 1
            return u.out
        if kind == "stuck":
            if u.held is None:
                u.held = reading
                u.out = reading
            else:
                u.out = _restamp(u.held, reading)
            return u.out
        u.out = (self._garbage if kind == "garbage" else self._wrong)(u, reading)
        return u.out

    def _working(self, u: _Unit, t_us: int) -> bool:
        if u.switch_us is None or t_us >= u.switch_us:
            if u.switch_us is not None:
                u.working = not u.working
            lo, hi = INTERMITTENT_ON_S if u.working else INTERMITTENT_OFF_S
            u.switch_us = t_us + int(u.rng.uniform(lo, hi) * 1e6)
        return u.working

    def _garbage(self, u: _Unit, r):
        g = u.rng.uniform
        if u.name == "gps":
            if not math.isfinite(r.lat_deg):
                return r
            v = GPS_GARBAGE_VEL_M_S
            return r._replace(lat_deg=g(-90.0, 90.0), lon_deg=g(-180.0, 180.0), alt_m=g(*GPS_GARBAGE_ALT_M),
                              vn_m_s=g(-v, v), ve_m_s=g(-v, v), vd_m_s=g(-v, v))
        if u.name == "baro":
            return r._replace(pressure_pa=g(*BARO_RANGE_PA))
        m = MAG_RANGE_GAUSS
        return r._replace(x_gauss=g(-m, m), y_gauss=g(-m, m), z_gauss=g(-m, m))

    def _wrong(self, u: _Unit, r):
        if u.name == "gps":
            if not math.isfinite(r.lat_deg):
                return r
            lat, lon, alt = frames.global_from_ned(*GPS_WRONG_NED_M, r.lat_deg, r.lon_deg, r.alt_m)
            return r._replace(lat_deg=lat, lon_deg=lon, alt_m=alt)
        if u.name == "baro":
            alt = atmosphere.altitude_m(r.pressure_pa) + BARO_WRONG_M
            return r._replace(pressure_pa=atmosphere.pressure_pa(alt))
        # the field turned about the body's down axis: FLU z is up, so the heading it
        # gives is MAG_WRONG_RAD clockwise (east) of the truth
        c, s = math.cos(MAG_WRONG_RAD), math.sin(MAG_WRONG_RAD)
        x, y = r.x_gauss, r.y_gauss
        return r._replace(x_gauss=c * x + s * y, y_gauss=-s * x + c * y)

    # --- the IMU (a new reading every read; gyro and accel fail apart) --------------------
    def _imu(self, t_us: int, imu):
        g = (imu.gx_rad_s, imu.gy_rad_s, imu.gz_rad_s)
        a = (imu.ax_m_s2, imu.ay_m_s2, imu.az_m_s2)
        u = self.units
        if "gyro" in u:
            g = self._triple(u["gyro"], t_us, g, self.config.gyro_max_rad_s, GYRO_WRONG_RAD_S)
        if "accel" in u:
            a = self._triple(u["accel"], t_us, a, self.config.acc_max_m_s2, ACCEL_WRONG_M_S2)
        return imu._replace(gx_rad_s=g[0], gy_rad_s=g[1], gz_rad_s=g[2],
                            ax_m_s2=a[0], ay_m_s2=a[1], az_m_s2=a[2])

    def _triple(self, u: _Unit, t_us: int, v, limit: float, offset: float):
        kind = u.kind
        if kind == "stuck":
            if u.held is None:
                u.held = v
            return u.held
        if kind == "garbage":
            g = u.rng.uniform
            return (g(-limit, limit), g(-limit, limit), g(-limit, limit))
        if kind == "wrong":
            return (v[0] + offset, v[1] + offset, v[2] + offset)
        if kind == "slow":
            if u.count % SLOW_FACTOR == 0:
                u.out = v
            u.count += 1
            return u.out
        if kind == "delayed":
            u.queue.append((t_us + DELAY_US, v))
            if u.out is None:
                u.out = v
            q = u.queue
            while q and q[0][0] <= t_us:
                u.out = q.popleft()[1]
            return u.out
        # intermittent
        return v if self._working(u, t_us) else (NAN, NAN, NAN)


def _restamp(held, new):
    """The held reading with the new one's sequence number (and, for a GPS fix, its
    measurement time): the sensor still reports, always the same values."""
    if hasattr(held, "t_meas_us"):
        return held._replace(seq=new.seq, t_meas_us=new.t_meas_us)
    return held._replace(seq=new.seq)
