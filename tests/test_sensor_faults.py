"""Sensor faults beyond "off" (issue 11 part 3): each MAV_CMD_INJECT_FAILURE type on each
sensor unit (mavquad/sim/sensors/faults.py), ArduPilot SITL's SIM_* glitch parameters,
what the estimator makes of them (firmware_sim/estimator/estimator.py: gating, the GPS
jump check, resets, the barometer's TIMEOUT / STALE and the px4 profile's GPS height
fallback), the texts each autopilot sends and the failsafes.

The readings are compared with a twin suite of the same seed and no fault: the fault
layer draws from its own generators, so the healthy twin's readings are what the faulty
sensor would have said.  Sources: PX4 src/modules/simulation/failure_injection/
failureInjection.cpp and simulator_mavlink/SimulatorMavlink.cpp (what PX4 SITL models),
src/modules/sensors/vehicle_air_data/VehicleAirData.cpp ("Baro #0 failed"),
ArduCopter/events.cpp gpsglitch_check ("GPS Glitch or Compass error", "Glitch cleared"),
ArduPilot libraries/SITL/SITL.cpp (SIM_GPS_GLITCH_*, SIM_BARO_GLITCH, SIM_GYR1_BIAS_*,
SIM_MAG1_FAIL), AP_NavEKF3_PosVelFusion.cpp selectHeightForFusion (no fallback from the
baro).  Times are vehicle times."""
from __future__ import annotations

import math

import pytest
from pymavlink import mavutil

import mavquad
from firmware_sim import atmosphere, frames
from mavquad.sim.plant import hover_state
from mavquad.sim.sensors import SensorConfig, SensorSuite
from mavquad.sim.sensors import faults as F
from support import lockstep_hover

L = mavutil.mavlink
NAN = math.nan
HOME = (47.397742, 8.545594, 488.0)
TICK_US = 2500


class _Plant:
    def __init__(self, state):
        self.state = state


def _suites(seed=1, **cfg):
    c = SensorConfig(**cfg)
    return SensorSuite(c, seed, HOME), SensorSuite(c, seed, HOME)


def _run(suite, t0_us, t1_us, state=None):
    plant = _Plant(state or hover_state(0.0, 0.0, 10.0))
    return [(t, suite.read(t, plant)) for t in range(t0_us, t1_us, TICK_US)]


def _set(suite, unit, kind):
    model, attr = F.UNIT_FIELDS[unit]
    setattr(suite.units[model], attr, kind)


def _new(readings, key):
    """The readings of one slow sensor that were new (a new seq), with their times."""
    out, seq = [], None
    for t, raw in readings:
        r = getattr(raw, key)
        if r is not None and r.seq != seq:
            seq = r.seq
            out.append((t, r))
    return out


def _ned(fix):
    return frames.ned_from_global(fix.lat_deg, fix.lon_deg, fix.alt_m, *HOME)


# --- the readings ----------------------------------------------------------------------------
def test_no_fault_costs_nothing_and_changes_nothing():
    a, b = _suites()
    assert not a.faults.active
    ra, rb = _run(a, 0, 2_000_000), _run(b, 0, 2_000_000)
    assert [r for _, r in ra] == [r for _, r in rb]
    assert "read" not in a.__dict__                               # the plain read, untouched
    _set(a, "gps", "stuck")
    assert a.faults.active and a.read == a._read_faulty
    _set(a, "gps", "ok")
    assert not a.faults.active and "read" not in a.__dict__


@pytest.mark.parametrize("unit, key", [("gps", "gps"), ("baro", "baro"), ("mag", "mag")])
def test_stuck_repeats_the_reading_with_new_sequence_numbers(unit, key):
    a, b = _suites()
    _run(a, 0, 1_000_000)
    _run(b, 0, 1_000_000)
    _set(a, unit, "stuck")
    fa, fb = _new(_run(a, 1_000_000, 3_000_000), key), _new(_run(b, 1_000_000, 3_000_000), key)
    assert len(fa) == len(fb) > 5                                 # still at the sensor's rate
    first = fa[0][1]
    for (_, r), (_, h) in zip(fa[1:], fb[1:]):
        assert r.seq == h.seq
        assert r._replace(seq=0, **({"t_meas_us": 0} if key == "gps" else {})) == \
            first._replace(seq=0, **({"t_meas_us": 0} if key == "gps" else {}))
        if key == "gps":
            assert r.t_meas_us == h.t_meas_us                     # its time stamp advances


def test_gps_wrong_is_50_m_north_50_m_east_20_m_up_and_velocity_right():
    a, b = _suites()
    _set(a, "gps", "wrong")
    fa, fb = _new(_run(a, 0, 2_000_000), "gps"), _new(_run(b, 0, 2_000_000), "gps")
    for (_, r), (_, h) in zip(fa, fb):
        (n, e, d), (n0, e0, d0) = _ned(r), _ned(h)
        assert (n - n0, e - e0, d - d0) == pytest.approx(F.GPS_WRONG_NED_M, abs=0.01)
        assert (r.vn_m_s, r.ve_m_s, r.vd_m_s) == (h.vn_m_s, h.ve_m_s, h.vd_m_s)


def test_garbage_is_anywhere_in_the_range_and_new_every_reading():
    a, _ = _suites()
    for unit in ("gps", "baro", "mag", "gyro", "accel"):
        _set(a, unit, "garbage")
    rs = _run(a, 0, 2_000_000)
    lats = [r.lat_deg for _, r in _new(rs, "gps")]
    assert max(lats) - min(lats) > 20.0 and all(-90.0 <= v <= 90.0 for v in lats)
    pas = [r.pressure_pa for _, r in _new(rs, "baro")]
    assert min(pas) >= F.BARO_RANGE_PA[0] and max(pas) <= F.BARO_RANGE_PA[1] and max(pas) - min(pas) > 20_000
    mx = [r.x_gauss for _, r in _new(rs, "mag")]
    assert max(abs(v) for v in mx) > 1.0 and all(abs(v) <= F.MAG_RANGE_GAUSS for v in mx)
    g = [raw.imu.gx_rad_s for _, raw in rs]
    limit = SensorConfig().gyro_max_rad_s
    assert max(abs(v) for v in g) > 0.5 * limit and all(abs(v) <= limit for v in g)
    assert len(set(g)) == len(g)


def test_baro_and_mag_wrong_and_the_imu_biased():
    a, b = _suites()
    for unit in ("baro", "mag", "gyro", "accel"):
        _set(a, unit, "wrong")
    ra, rb = _run(a, 0, 1_000_000), _run(b, 0, 1_000_000)
    for (_, x), (_, y) in zip(ra, rb):
        assert x.imu.gx_rad_s - y.imu.gx_rad_s == pytest.approx(math.radians(5.0))
        assert x.imu.az_m_s2 - y.imu.az_m_s2 == pytest.approx(1.0)
        up = atmosphere.altitude_m(x.baro.pressure_pa) - atmosphere.altitude_m(y.baro.pressure_pa)
        assert up == pytest.approx(20.0, abs=1e-6)
        turn = math.atan2(y.mag.y_gauss, y.mag.x_gauss) - math.atan2(x.mag.y_gauss, x.mag.x_gauss)
        assert math.degrees(frames.wrap_pi(turn)) == pytest.approx(30.0)


@pytest.mark.parametrize("unit, key, healthy_hz", [("gps", "gps", 5), ("baro", "baro", 50), ("mag", "mag", 100)])
def test_slow_sends_one_reading_in_ten(unit, key, healthy_hz):
    a, _ = _suites()
    _set(a, unit, "slow")
    new = _new(_run(a, 0, 10_000_000), key)
    assert len(new) == pytest.approx(10 * healthy_hz / 10, abs=1)


def test_slow_imu_holds_each_reading_for_ten_reads():
    a, _ = _suites()
    _set(a, "gyro", "slow")
    g = [raw.imu.gx_rad_s for _, raw in _run(a, 0, 1_000_000)]
    assert len(set(g)) == pytest.approx(len(g) / 10, abs=1)


def test_delayed_gyro_is_what_the_healthy_gyro_said_half_a_second_before():
    a, b = _suites()
    _set(a, "gyro", "delayed")
    ra, rb = _run(a, 0, 3_000_000), _run(b, 0, 3_000_000)
    lag = F.DELAY_US // TICK_US
    assert all(x.imu.gx_rad_s == y.imu.gx_rad_s for (_, x), (_, y) in zip(ra[lag:], rb))
    assert all(x.imu.ax_m_s2 == y.imu.ax_m_s2 for (_, x), (_, y) in zip(ra, rb))   # the accelerometer is its own


@pytest.mark.parametrize("unit", ["gps", "baro", "mag"])
def test_delayed_slow_sensor_readings_arrive_late_by_the_delay(unit):
    a, b = _suites()
    _set(a, unit, "delayed")
    na, nb = _new(_run(a, 0, 3_000_000), unit), _new(_run(b, 0, 3_000_000), unit)
    by_seq = {r.seq: t for t, r in nb}
    lates = [t - by_seq[r.seq] for t, r in na[1:]]
    assert len(lates) > 5 and all(d == F.DELAY_US for d in lates)


def test_intermittent_drops_out_in_bursts_the_same_for_the_same_seed():
    def gaps(seed):
        a, _ = _suites(seed)
        _set(a, "gps", "intermittent")
        _set(a, "gyro", "intermittent")
        rs = _run(a, 0, 30_000_000)
        return [raw.gps is None for _, raw in rs], [math.isnan(raw.imu.gx_rad_s) for _, raw in rs]
    off, imu_off = gaps(1)
    assert 0.05 < sum(off) / len(off) < 0.6 and 0.05 < sum(imu_off) / len(imu_off) < 0.6
    bursts = sum(1 for i in range(1, len(off)) if off[i] and not off[i - 1])
    assert 4 <= bursts <= 20                                     # bursts of 0.3..2 s in 30 s
    assert gaps(1) == (off, imu_off) and gaps(2)[0] != off


def test_ok_clears_the_fault():
    a, b = _suites()
    _set(a, "gps", "wrong")
    _run(a, 0, 1_000_000)
    _run(b, 0, 1_000_000)
    _set(a, "gps", "ok")
    assert [r for _, r in _run(a, 1_000_000, 2_000_000)] == [r for _, r in _run(b, 1_000_000, 2_000_000)]


# --- ArduPilot SITL's SIM_* glitches ------------------------------------------------------------
def test_sim_glitch_parameters_move_the_readings():
    a, _ = _suites(gps_glitch=(0.0001, 0.0, 5.0), baro_glitch_m=10.0,
                   gyro_bias_frd_rad_s=(0.02, 0.0, 0.0), mag_fail=True)
    h, _ = _suites()
    x, y = _run(a, 0, 1_000_000)[-1][1], _run(h, 0, 1_000_000)[-1][1]
    assert x.gps.lat_deg - y.gps.lat_deg == pytest.approx(0.0001)       # degrees, as SIM_GPS.cpp
    assert x.gps.alt_m - y.gps.alt_m == pytest.approx(5.0)
    assert atmosphere.altitude_m(x.baro.pressure_pa) - atmosphere.altitude_m(y.baro.pressure_pa) == \
        pytest.approx(10.0)
    assert x.imu.gx_rad_s - y.imu.gx_rad_s == pytest.approx(0.02)        # forward is forward in FLU
    assert x.mag is None


def test_sim_parameters_reach_the_suite_and_out_of_range_is_refused():
    c = mavquad.connect(profile="ardupilot", sensors="realistic")
    c.wait_heartbeat(timeout=2)
    c.param_set_send("SIM_BARO_GLITCH", 15.0)
    c.param_set_send("SIM_GPS_GLITCH_X", 2.0)                      # range -1..1 deg
    msgs = c.advance(0.5)
    suite = c._session.vehicle.sensors
    assert suite.faults.baro_glitch_m == 15.0 and suite.faults.active
    assert suite.faults.gps_glitch == (0.0, 0.0, 0.0)
    assert c._session.params["SIM_GPS_GLITCH_X"] == 0.0
    values = [m.param_value for m in msgs if m.get_type() == "PARAM_VALUE" and m.param_id == "SIM_GPS_GLITCH_X"]
    assert values == [0.0] or values == []                         # refused: the old value (if any) answered
    c.close()


# --- MAV_CMD_INJECT_FAILURE: what is accepted ---------------------------------------------------
def _ack(c, unit, ftype, instance=0):
    c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, unit, ftype, instance, 0, 0, 0, 0)
    msgs = c.advance(0.2)
    acks = [m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == L.MAV_CMD_INJECT_FAILURE]
    texts = "".join(m.text for m in msgs if m.get_type() == "STATUSTEXT")   # chunks of 50 joined
    return acks[0], [texts] if texts else []


SENSOR_UNITS = {"gyro": L.FAILURE_UNIT_SENSOR_GYRO, "accel": L.FAILURE_UNIT_SENSOR_ACCEL,
                "mag": L.FAILURE_UNIT_SENSOR_MAG, "baro": L.FAILURE_UNIT_SENSOR_BARO,
                "gps": L.FAILURE_UNIT_SENSOR_GPS}
TYPES = {"ok": 0, "off": 1, "stuck": 2, "garbage": 3, "wrong": 4, "slow": 5, "delayed": 6, "intermittent": 7}


def test_every_type_on_every_sensor_unit_is_accepted_disarmed_as_px4_does():      # BEHAVIOUR row 33
    c = mavquad.connect(profile="px4", sensors="realistic", params={"SYS_FAILURE_EN": 1})
    c.wait_heartbeat(timeout=2)
    suite = c._session.vehicle.sensors
    for unit, code in SENSOR_UNITS.items():
        model, attr = F.UNIT_FIELDS[unit]
        for kind, t in TYPES.items():
            result, texts = _ack(c, code, t, 0 if kind != "wrong" else 1)
            assert (result, texts) == (L.MAV_RESULT_ACCEPTED, []), (unit, kind, texts)
            assert getattr(suite.units[model], attr) == kind
        _ack(c, code, TYPES["ok"])
    assert not c._session.autopilot.commander.armed and not suite.faults.active
    c.close()


def test_bad_injections_are_refused_with_a_reason_and_change_nothing():
    c = mavquad.connect(profile="px4", sensors="realistic", params={"SYS_FAILURE_EN": 1})
    c.wait_heartbeat(timeout=2)
    suite = c._session.vehicle.sensors
    cases = [((L.FAILURE_UNIT_SENSOR_GPS, 2, 2), "failure injection: gps 2 does not exist (1..1, 0 all)"),
             ((L.FAILURE_UNIT_SENSOR_GPS, 9, 0), "failure injection: type 9 does not exist"),
             ((77, 1, 0), "failure injection: unit 77 does not exist"),
             ((L.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, 1, 0),
              "failure injection: mavlink_signal: not handled (PX4 has no handler either)")]
    for (unit, ftype, inst), reason in cases:
        result, texts = _ack(c, unit, ftype, inst)
        assert result == L.MAV_RESULT_UNSUPPORTED and texts == [reason], texts
    assert not suite.faults.active and suite.gps.fault == "ok"
    c.close()


# --- in flight: the estimator, the failsafes and the texts (hover at 20 m, seed 1) -------------
def _hover(profile, **params):
    if profile == "px4":
        params.setdefault("SYS_FAILURE_EN", 1)
    return lockstep_hover.hover(profile, sensors="realistic", boot_s=5.0, tolerance_m=1.0,
                                params=params or None, seed=1)


class _Watch:
    """What happens over `seconds` after a fault: texts with their times, the estimator's
    status and the truth every 0.1 s, the messages."""

    def __init__(self, c, seconds):
        s = c._session
        self.t0, self.texts, self.samples, self.msgs = c.time_s, [], [], []
        est = s.autopilot.firmware.estimator
        while c.time_s - self.t0 < seconds:
            msgs = c.advance(0.1)
            self.msgs += msgs
            t = round(c.time_s - self.t0, 1)
            self.texts += [(t, m.text) for m in msgs if m.get_type() == "STATUSTEXT" and m.text]
            e = s.autopilot.firmware.last_sample.estimate
            self.samples.append((t, est.status(s.vehicle.t_us), tuple(s.plant.state[:3]),
                                 (e.x_m, e.y_m, e.z_m), s.autopilot.commander.mode, s.plant.crashed))

    def first(self, text):
        return next((t for t, x in self.texts if x == text), None)

    def words(self):
        return [x for _, x in self.texts]


def _inject(c, unit, kind):
    c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, SENSOR_UNITS[unit], TYPES[kind], 0, 0, 0, 0, 0)


def test_px4_gps_wrong_is_rejected_then_believed_after_7_s_and_flagged_a_glitch():      # BEHAVIOUR row 37
    c = _hover("px4")
    _inject(c, "gps", "wrong")
    w = _Watch(c, 12)
    early = [st for t, st, *_ in w.samples if 1.5 <= t <= 6.0]      # the jump fails the checks for 1 s
    assert all(st.pos_ratio > 1.0 and st.gps_glitching and st.pos_horiz_ok for st in early), \
        [(t, st.pos_ratio, st.gps_glitching, st.pos_horiz_ok) for t, st, *_ in w.samples[:70:5]]
    flags = [m.flags for m in w.msgs if m.get_type() == "ESTIMATOR_STATUS"]
    assert any(f & L.ESTIMATOR_GPS_GLITCH for f in flags)
    jump = [t for t, st, *_ in w.samples if st.resets]
    assert jump and 7.0 <= jump[0] <= 9.5, jump[:3]                # RESET_S after the first rejection
    t, st, true, est, mode, crashed = w.samples[-1]
    assert math.hypot(est[0] - true[0], est[1] - true[1]) == pytest.approx(math.hypot(50, 50), abs=5)
    assert not st.gps_glitching and mode == "BRAKE" and not crashed       # no failsafe: it is "good"
    c.close()


def test_px4_gps_garbage_never_passes_the_checks_and_the_position_is_lost():
    c = _hover("px4")
    _inject(c, "gps", "garbage")
    w = _Watch(c, 8)
    lost = w.first("Position estimate lost: LAND")
    assert lost is not None and 4.0 <= lost <= 6.5, w.texts
    assert all(st.resets == 0 for _, st, *_ in w.samples)         # never reset to garbage
    assert c._session.autopilot.commander.mode == "LAND"
    c.close()


@pytest.mark.parametrize("kind", ["slow", "delayed", "intermittent"])
def test_px4_gps_slow_delayed_intermittent_are_flown_through(kind):
    c = _hover("px4")
    _inject(c, "gps", kind)
    w = _Watch(c, 15)
    assert "Position estimate lost: LAND" not in w.words()
    assert all(mode == "BRAKE" for *_, mode, _ in w.samples)
    assert max(math.hypot(true[0], true[1]) for _, _, true, *_ in w.samples) < 8.0
    c.close()


def test_px4_gps_stuck_is_not_detected_and_the_vehicle_drifts_off():
    """The receiver repeats its last fix, velocity included: the estimator cannot tell it from
    hovering, and the position it holds drifts from the truth (PX4 SITL's stuck GPS)."""
    c = _hover("px4")
    _inject(c, "gps", "stuck")
    w = _Watch(c, 30)
    errs = [math.hypot(est[0] - true[0], est[1] - true[1]) for _, _, true, est, *_ in w.samples]
    assert errs[-1] > 20.0, errs[::50]
    assert all(st.pos_horiz_ok and not st.gps_glitching for t, st, *_ in w.samples if t < 10.0)   # not detected
    c.close()


def test_px4_baro_off_falls_back_to_the_gps_height_and_says_so():      # BEHAVIOUR row 38
    c = _hover("px4")
    _inject(c, "baro", "off")
    w = _Watch(c, 20)
    t = w.first("Baro #0 failed:  TIMEOUT!")
    assert t is not None and 0.4 <= t <= 1.0, w.texts
    after = [(st, true) for tt, st, true, *_ in w.samples if tt > 1.5]
    assert all(st.hgt_source == "gps" and not st.baro_ok and st.pos_vert_ok for st, _ in after)
    assert max(abs(true[2] - 20.0) for _, true in after) < 1.5      # EKF2 flies on, the mission would too
    health = [m for m in w.msgs if m.get_type() == "SYS_STATUS"][-1]
    assert not health.onboard_control_sensors_health & L.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    assert all(mode == "BRAKE" for *_, mode, _ in w.samples)
    c.close()


def test_px4_baro_stuck_is_stale_after_100_samples():
    c = _hover("px4")
    _inject(c, "baro", "stuck")
    w = _Watch(c, 6)
    t = w.first("Baro #0 failed:  STALE!")
    assert t is not None and 1.8 <= t <= 2.6, w.texts                # 100 samples at 50 Hz
    assert w.samples[-1][1].hgt_source == "gps"
    c.close()


def test_px4_baro_garbage_is_rejected_and_the_height_holds():
    c = _hover("px4")
    _inject(c, "baro", "garbage")
    w = _Watch(c, 15)
    assert all(st.resets == 0 for _, st, *_ in w.samples)
    assert max(st.hgt_ratio for _, st, *_ in w.samples) > 1.0
    assert max(abs(true[2] - 20.0) for _, _, true, *_ in w.samples) < 2.0
    c.close()


def test_px4_mag_wrong_turns_the_heading_30_deg():
    c = _hover("px4")
    psi0 = c._session.plant.state[8]
    _inject(c, "mag", "wrong")
    c.advance(40)
    turn = math.degrees(frames.wrap_pi(c._session.plant.state[8] - psi0))
    assert 20.0 < abs(turn) < 45.0, turn                # the heading follows the compass (no gate in
    # attitude_estimator_q either), overshooting while the position loop turns with it
    c.close()


def test_px4_gyro_stuck_is_a_crash_and_a_lockdown():
    c = _hover("px4")
    _inject(c, "gyro", "stuck")
    w = _Watch(c, 10)
    assert any(crashed for *_, crashed in w.samples)
    assert "Critical failure detected: lockdown" in w.words(), w.texts
    c.close()


def test_ardupilot_sim_gps_glitch_is_a_glitch_then_a_reset_to_it():      # BEHAVIOUR row 37
    c = _hover("ardupilot")
    c.param_set_send("SIM_GPS_GLITCH_X", 0.0003)                   # 33 m north
    w = _Watch(c, 12)
    on, off = w.first("GPS Glitch or Compass error"), w.first("Glitch cleared")
    assert on is not None and on < 0.5 and off is not None and 7.0 <= off <= 9.5, w.texts
    flags = [m.flags for m in w.msgs if m.get_type() == "EKF_STATUS_REPORT"]
    assert any(f & L.EKF_GPS_GLITCHING for f in flags) and not flags[-1] & L.EKF_GPS_GLITCHING
    assert "EKF variance" not in w.words()                          # the velocity stayed good
    c.close()


def test_ardupilot_baro_disabled_dead_reckons_the_height_without_a_failsafe():      # BEHAVIOUR row 38
    """EKF3 with EK3_SRC1_POSZ = 1 has no fallback from the baro (selectHeightForFusion): the
    height rides on the accelerometer and the GPS vertical velocity, and drifts."""
    c = _hover("ardupilot")
    c.param_set_send("SIM_BARO_DISABLE", 1)
    w = _Watch(c, 30)
    assert w.texts == [] or all("EKF" not in x and "Baro" not in x for x in w.words()), w.texts
    after = [(st, true) for t, st, true, *_ in w.samples if t > 1.0]
    assert all(st.hgt_source == "" and not st.baro_ok for st, _ in after)
    assert max(abs(true[2] - 20.0) for _, true in after) < 5.0
    assert c._session.autopilot.commander.mode == "GUIDED"
    c.close()


def test_ardupilot_sim_mag1_fail_and_gyro_bias_are_flown_through():
    c = _hover("ardupilot")
    c.param_set_send("SIM_MAG1_FAIL", 1)
    c.param_set_send("SIM_GYR1_BIAS_Z", 0.02)                       # within what the filter learns
    w = _Watch(c, 20)
    st = w.samples[-1][1]
    assert not st.mag_ok and st.pos_horiz_ok
    assert max(math.hypot(true[0], true[1]) for _, _, true, *_ in w.samples) < 2.0
    assert c._session.autopilot.commander.mode == "GUIDED"
    c.close()


def test_px4_mag_stuck_or_off_is_failed_and_said():
    """PX4's sensors module fails a compass that repeats itself (DataValidator STALE) or
    stops (TIMEOUT): "Mag #0 failed" (VehicleMagnetometer.cpp CheckFailover)."""
    c = _hover("px4")
    _inject(c, "mag", "stuck")
    w = _Watch(c, 3)
    t = w.first("Mag #0 failed:  STALE!")
    assert t is not None and 0.9 <= t <= 1.5, w.texts                # 100 samples at 100 Hz
    assert w.samples[-1][1].mag_fault == "STALE" and not w.samples[-1][1].mag_ok
    _inject(c, "mag", "off")
    w = _Watch(c, 2)
    assert w.first("Mag #0 failed:  TIMEOUT!") is not None, w.texts
    assert all(mode == "BRAKE" for *_, mode, _ in w.samples)
    c.close()
