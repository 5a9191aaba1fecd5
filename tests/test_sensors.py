"""The sensor models (mavquad/sim/sensors) against their definitions: noise density and
rate, bias random walk, gravity and range, GPS rate and latency, baro drift, the field,
faults, and determinism for a seed."""
import math
from dataclasses import replace

import numpy as np
import pytest

from firmware_sim import atmosphere, frames
from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.estimator.attitude import heading_from_mag
from mavquad.sim.plant import hover_state
from mavquad.sim.sensors import SensorConfig, SensorSuite
from mavquad.sim.sensors.baro import Baro
from mavquad.sim.sensors.gps import Gps
from mavquad.sim.sensors.imu import Imu
from mavquad.sim.sensors.mag import Mag
from mavquad.sim.sensors.noise import NormalStream

HOME = (47.397742, 8.545594, 488.0)
QUIET = SensorConfig(gyro_rnd_rad_s=0.0, gyro_bias_sd_rad_s=0.0, gyro_bias_rw=0.0, acc_rnd_m_s2=0.0,
                     acc_bias_sd_m_s2=0.0, acc_bias_rw=0.0, gps_noise_m=0.0, gps_vel_noise_m_s=0.0,
                     baro_rnd_m=0.0, mag_rnd_gauss=0.0)


def normal(seed=0):
    return NormalStream(np.random.default_rng(seed))


def gyro_std(period_us, n=4000):
    cfg = replace(QUIET, gyro_rnd_rad_s=math.radians(0.1))
    imu, state = Imu(cfg, normal()), hover_state()
    xs = [imu.read(k * period_us, state).gx_rad_s for k in range(1, n + 1)]
    return float(np.std(xs))


def test_gyro_noise_at_the_physics_rate_is_the_parameter():
    assert gyro_std(1000) == pytest.approx(math.radians(0.1), rel=0.05)


def test_gyro_noise_read_slower_is_the_noise_of_the_mean():
    # density N = RND / sqrt(1000 Hz): at 250 Hz the mean of 4 samples, sigma N sqrt(250)
    assert gyro_std(4000) == pytest.approx(math.radians(0.1) * math.sqrt(250 / 1000), rel=0.05)


def test_bias_random_walk_variance_grows_with_time():
    q = 0.01
    cfg = replace(QUIET, gyro_bias_rw=q)
    finals = []
    for seed in range(300):
        imu = Imu(cfg, normal(seed))
        for k in range(1, 101):              # 1 s at 100 Hz
            imu.read(k * 10_000, hover_state())
        finals.append(imu.gyro_bias[0])
    assert np.var(finals) == pytest.approx(q * q * 1.0, rel=0.25)


def test_accelerometer_reads_gravity_in_the_body_and_saturates():
    imu = Imu(QUIET, normal())
    level = imu.read(1000, hover_state())
    assert (level.ax_m_s2, level.ay_m_s2, level.az_m_s2) == pytest.approx((0.0, 0.0, GRAVITY_M_S2))
    tilted = list(hover_state())
    tilted[7] = 0.2                          # theta: the thrust towards +x
    r = Imu(QUIET, normal()).read(1000, tilted)
    assert r.ax_m_s2 == pytest.approx(-GRAVITY_M_S2 * math.sin(0.2))
    assert r.az_m_s2 == pytest.approx(GRAVITY_M_S2 * math.cos(0.2))
    spin = list(hover_state())
    spin[9] = 100.0                          # rad/s, beyond the 2000 deg/s range
    assert Imu(QUIET, normal()).read(1000, spin).gx_rad_s == pytest.approx(math.radians(2000.0))


def test_accelerometer_bias_parameter_is_frd():
    cfg = replace(QUIET, acc_bias_frd_m_s2=(0.0, 0.0, 0.5))      # +0.5 down
    r = Imu(cfg, normal()).read(1000, hover_state())
    assert r.az_m_s2 == pytest.approx(GRAVITY_M_S2 - 0.5)


def test_gps_rate_and_latency():
    gps = Gps(replace(QUIET, gps_hz=5.0, gps_lag_s=0.1), normal(), HOME)
    arrivals = {}
    for t in range(0, 2_000_001, 1000):
        fix = gps.read(t, hover_state())
        if fix is not None and fix.seq not in arrivals:
            arrivals[fix.seq] = (t, fix.t_meas_us)
    meas = [m for _, m in arrivals.values()]
    assert np.diff(meas).tolist() == [200_000] * (len(meas) - 1)
    assert all(t - m == 100_000 for t, m in arrivals.values())
    assert len(arrivals) == 10               # epochs 0 .. 1.8 s arrive by 2 s


def test_gps_position_noise_and_reported_accuracy():
    cfg = replace(QUIET, gps_noise_m=0.5, gps_lag_s=0.0, gps_numsats=8)
    gps = Gps(cfg, normal(), HOME)
    norths = []
    for k in range(2000):
        fix = gps.read(k * 200_000, hover_state(0, 0, 10))
        norths.append(frames.ned_from_global(fix.lat_deg, fix.lon_deg, fix.alt_m, *HOME)[0])
    assert np.std(norths) == pytest.approx(0.5, rel=0.1)
    assert (fix.fix_type, fix.satellites, fix.hdop, fix.h_acc_m) == (3, 8, pytest.approx(1.5), 0.5)


def test_gps_lock_time_and_off():
    gps = Gps(replace(QUIET, gps_lock_time_s=1.0, gps_lag_s=0.0), normal(), HOME)
    assert gps.read(0, hover_state()).fix_type == 1
    assert gps.read(1_000_000, hover_state()).fix_type == 3
    gps.fault = "off"
    assert gps.read(1_200_000, hover_state()) is None
    gps.fault = "stuck"                     # modelled since issue 11 part 3 (faults.py)
    assert gps.fault == "stuck"
    with pytest.raises(ValueError, match="unknown"):
        gps.fault = "broken"


def test_baro_altitude_noise_and_drift():
    baro = Baro(replace(QUIET, baro_drift_m_s=0.1), normal(), 488.0)
    r0 = baro.read(0, hover_state(0, 0, 10))
    assert atmosphere.altitude_m(r0.pressure_pa) == pytest.approx(498.0, abs=1e-6)
    r1 = baro.read(10_000_000, hover_state(0, 0, 10))
    assert atmosphere.altitude_m(r1.pressure_pa) == pytest.approx(499.0, abs=1e-6)
    noisy = Baro(replace(QUIET, baro_rnd_m=0.3), normal(), 488.0)
    alts = [atmosphere.altitude_m(noisy.read(k * 20_000, hover_state(0, 0, 0)).pressure_pa) for k in range(3000)]
    assert np.std(alts) == pytest.approx(0.3, rel=0.08)
    assert baro.read(10_010_000, hover_state()) is r1      # 50 Hz: held between readings


@pytest.mark.parametrize("psi", [0.0, 1.0, -2.5])
def test_mag_gives_the_heading_through_the_declination(psi):
    mag = Mag(QUIET, normal())
    r = mag.read(0, hover_state(psi_rad=psi))
    heading = heading_from_mag(0.0, 0.0, r.x_gauss, r.y_gauss, r.z_gauss, QUIET.mag_dec_rad)
    assert frames.wrap_pi(heading - psi) == pytest.approx(0.0, abs=1e-9)
    assert math.sqrt(r.x_gauss ** 2 + r.y_gauss ** 2 + r.z_gauss ** 2) == pytest.approx(QUIET.mag_int_gauss)


class _Plant:
    def __init__(self, state):
        self.state = state


def readings(seed):
    suite = SensorSuite(SensorConfig(), seed, HOME)
    plant = _Plant(hover_state(0, 0, 5))
    return [suite.read(t, plant) for t in range(0, 600_000, 2500)] + [suite.battery(16.0, 10.0)]


def test_a_seed_gives_the_same_readings():
    assert readings(3) == readings(3)
    assert readings(3) != readings(4)
