"""Failures and crashes (issue 11 parts 3-5, the plant side): motor faults in the plant
(ArduPilot SITL's SIM_ENGINE_FAIL / SIM_ENGINE_MUL, PX4's MAV_CMD_INJECT_FAILURE behind
SYS_FAILURE_EN), the battery (SIM_BATT_VOLTAGE, PX4's battery "off"), ArduPilot's wind
parameters with the default drag, crashes in the plant (scalar and batched) and what each
autopilot's crash check does about them (ArduCopter crash_check.cpp, PX4 FailureDetector +
Commander lockdown / termination)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink import mavutil

import mavquad
from firmware_sim.airframe import TABLE_3_1
from firmware_sim.commander.crash_check import thrust_vector_error_rad
from firmware_sim.commander.land_detector import LandDetector
from firmware_sim.params import ParamStore
from firmware_sim.types import MotorCommand
from mavquad.sim.battery import BATTERY_PARAMS, Battery, cell_ocv_v, soc_at_cell_v
from mavquad.sim.failures import FAILURE_PARAMS, Failures
from mavquad.sim.fleet_physics import FleetPhysics
from mavquad.sim.plant import Plant, hover_state
from support import lockstep_hover

L = mavutil.mavlink
H = TABLE_3_1.hover_w_sq
NAN = math.nan


# --- the plant ----------------------------------------------------------------------------
def test_a_dead_motor_gives_no_thrust_and_a_weak_one_its_share():
    p = Plant(TABLE_3_1)
    p.reset(hover_state(0, 0, 10))
    p.set_motor_gain((0.0, 1.0, 0.5, 1.0))
    p.step(MotorCommand(H, H, H, H), 1e-3)
    w1, w2, w3, w4 = p.rotor_w
    assert w1 == 0.0 and w2 == pytest.approx(math.sqrt(H)) and w3 == pytest.approx(math.sqrt(0.5 * H))
    with pytest.raises(ValueError):
        p.set_motor_gain((1.0, 1.0, 1.5, 1.0))


def _drop(p, vz, tilt_rad=0.0):
    """From 5 cm up, falling at vz, rotors off, until it touches down."""
    p.reset((0.0, 0.0, 0.05, 0.0, 0.0, vz, tilt_rad, 0.0, 0.3, 0.0, 0.0, 0.0))
    for _ in range(1000):
        p.step(MotorCommand(0.0, 0.0, 0.0, 0.0), 1e-3)
        if p.on_ground:
            return


def test_a_hard_touchdown_is_a_crash_a_soft_one_is_a_landing():
    p = Plant(TABLE_3_1)
    p.crash_limits(4.0, math.radians(60))
    _drop(p, -3.0)
    assert p.on_ground and not p.crashed and p.state[6:8] == (0.0, 0.0)
    _drop(p, -6.0)
    assert p.crashed and "touchdown at" in p.crash_reason
    assert p.state[6] == pytest.approx(math.pi / 2) and p.state[2] == 0.0 and p.state[8] == 0.3
    p.step(MotorCommand(4 * H, 4 * H, 4 * H, 4 * H), 1e-3)     # broken: nothing moves
    assert p.crashed and p.state[2] == 0.0
    p.reset(hover_state(0, 0, 0), on_ground=True)                 # a reboot: a new vehicle
    assert not p.crashed


def test_a_tilted_touchdown_is_a_crash_and_no_limits_means_none():
    p = Plant(TABLE_3_1)
    p.crash_limits(4.0, math.radians(60))
    _drop(p, -1.0, tilt_rad=-math.radians(70))
    assert p.crashed and "tilted 70 deg" in p.crash_reason and p.state[6] == pytest.approx(-math.pi / 2)
    q = Plant(TABLE_3_1)                                           # limits off (the default)
    _drop(q, -20.0)
    assert q.on_ground and not q.crashed


class _V:
    def __init__(self, plant, cmd):
        self.plant, self.motor_command, self.dt_s = plant, cmd, 1e-3


def test_a_crash_inside_a_fleet_batch_is_the_scalar_crash():
    def fleet():
        vs = []
        for k in range(30):
            p = Plant(TABLE_3_1, rng=np.random.default_rng(k))
            p.crash_limits(4.0, math.radians(60))
            p.reset((0.0, 0.0, 2.0, 0.0, 0.0, -5.0 if k == 7 else 0.0, 0, 0, 0, 0, 0, 0))
            vs.append(_V(p, MotorCommand(0.0, 0.0, 0.0, 0.0) if k == 7 else MotorCommand(H, H, H, H)))
        return vs
    batched, alone = fleet(), fleet()
    fb, fs = FleetPhysics(batched, batch_min=1), FleetPhysics(alone, batch_min=10**6)
    for _ in range(800):
        fb.step()
        fs.step()
    for a, b in zip(batched, alone):
        assert a.plant.crashed == b.plant.crashed
        assert np.allclose(a.plant.state, b.plant.state, atol=1e-9)
    assert batched[7].plant.crashed and batched[7] in fb.solo and fb.batched == 29


# --- the failure board -------------------------------------------------------------------
def _board():
    params = ParamStore(FAILURE_PARAMS + BATTERY_PARAMS)
    plant, battery = Plant(TABLE_3_1), Battery(TABLE_3_1.d_nm_s2)
    return Failures(plant, battery, params), plant, battery, params


def test_sim_engine_fail_and_mul_scale_the_masked_motors():
    f, plant, _, params = _board()
    params.set("SIM_ENGINE_FAIL", 0b0101)
    assert plant.motor_gain == (0.0, 1.0, 0.0, 1.0)              # ArduPilot's default MUL 0
    params.set("SIM_ENGINE_MUL", 0.5)
    assert plant.motor_gain == (0.5, 1.0, 0.5, 1.0)
    params.set("SIM_ENGINE_FAIL", 0)
    assert plant.motor_gain == (1.0, 1.0, 1.0, 1.0)


@pytest.mark.parametrize("unit, ftype, instance, result, gains", [
    (L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 2, L.MAV_RESULT_ACCEPTED, (1, 0, 1, 1)),
    (L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 0, L.MAV_RESULT_ACCEPTED, (0, 0, 0, 0)),
    (L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 5, L.MAV_RESULT_UNSUPPORTED, (1, 1, 1, 1)),
    (L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_WRONG, 1, L.MAV_RESULT_UNSUPPORTED, (1, 1, 1, 1)),
])
def test_px4_motor_injections(unit, ftype, instance, result, gains):
    f, plant, _, _ = _board()
    assert f.inject(unit, ftype, instance)[0] == result
    assert plant.motor_gain == gains
    if result == L.MAV_RESULT_ACCEPTED:
        assert f.inject(unit, L.FAILURE_TYPE_OK, 0) == (L.MAV_RESULT_ACCEPTED, None)
        assert plant.motor_gain == (1, 1, 1, 1)


def test_px4_battery_off_forces_the_empty_voltage_and_ok_restores_it():
    f, _, battery, _ = _board()
    assert f.inject(L.FAILURE_UNIT_SYSTEM_BATTERY, L.FAILURE_TYPE_OFF, 0)[0] == L.MAV_RESULT_ACCEPTED
    battery.step((300.0,) * 4, 0.01)
    assert battery.voltage_v == pytest.approx(3.6 * 4)
    f.inject(L.FAILURE_UNIT_SYSTEM_BATTERY, L.FAILURE_TYPE_OK, 0)
    battery.step((300.0,) * 4, 0.01)
    assert battery.voltage_v > 16.0
    assert f.inject(L.FAILURE_UNIT_SYSTEM_BATTERY, L.FAILURE_TYPE_OFF, 1)[0] == L.MAV_RESULT_UNSUPPORTED


def test_units_and_types_that_do_not_exist_are_refused_with_a_reason():
    f, *_ = _board()
    assert f.inject(77, 1, 0) == (L.MAV_RESULT_UNSUPPORTED, "failure injection: unit 77 does not exist")
    assert f.inject(L.FAILURE_UNIT_SYSTEM_MOTOR, 42, 0)[1] == "failure injection: type 42 does not exist"
    result, reason = f.inject(L.FAILURE_UNIT_SYSTEM_RC_SIGNAL, L.FAILURE_TYPE_OFF, 0)
    assert result == L.MAV_RESULT_UNSUPPORTED and "not simulated" in reason


def test_sim_batt_voltage_reinitialises_the_state_of_charge():
    f, _, battery, params = _board()
    params.set("SIM_BATT_VOLTAGE", 14.8)
    assert battery.voltage_v == pytest.approx(14.8, abs=1e-9)
    assert cell_ocv_v(soc_at_cell_v(3.8)) == pytest.approx(3.8)


# --- the flight controller's side ----------------------------------------------------------
def test_thrust_vector_error_is_the_angle_between_the_thrust_axes():
    assert thrust_vector_error_rad(0, 0, 0, 0, 1.0) == pytest.approx(0.0, abs=1e-6)
    assert thrust_vector_error_rad(0, 0, math.pi / 2, 0, 0.3) == pytest.approx(math.pi / 2)
    assert thrust_vector_error_rad(0.2, 0, 0, 0.2, 0) == pytest.approx(
        math.acos(math.cos(0.2) ** 2), abs=1e-9)


def test_on_its_side_with_the_motors_fighting_is_not_landed():
    d = LandDetector()
    assert d.update(0, True, 0.0, 20.0, 14.6, cos_tilt=1.0)                 # level contact
    assert not d.update(1000, True, 0.0, 20.0, 14.6, cos_tilt=0.0)          # on its side
    assert d.update(2000, True, 0.0, 0.0, 14.6, cos_tilt=0.0)               # motors low


# --- whole vehicles, lockstep -----------------------------------------------------------------
def _hover(profile, alt_m=20.0, sensors="ideal", **kwargs):
    # the plant side: ideal sensors, so the crash checks, the lean angle and the hold see the
    # true state (on realistic sensors a dead motor also upsets the estimator: its failsafe)
    return lockstep_hover.hover(profile, sensors=sensors, boot_s=3.0, tolerance_m=0.5, alt_m=alt_m,
                                **kwargs)


def _texts(msgs):
    return [(m.severity, m.text) for m in msgs if m.get_type() == "STATUSTEXT"]


def _inject(c, unit, ftype, instance):
    c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, unit, ftype, instance, 0, 0, 0, 0)
    return c.recv_match(type="COMMAND_ACK", blocking=True, timeout=1,
                        condition=f"COMMAND_ACK.command=={L.MAV_CMD_INJECT_FAILURE}")


def _inject_answer(c, unit, ftype, instance):
    """(ACK result, the texts sent with it)."""
    c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, unit, ftype, instance, 0, 0, 0, 0)
    msgs = c.advance(0.2)
    acks = [m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == L.MAV_CMD_INJECT_FAILURE]
    return acks[0], ["".join(t for _, t in _texts(msgs))]        # chunks of 50 joined


def test_ardupilot_dead_motor_falls_crashes_and_the_crash_check_disarms():
    c = _hover("ardupilot")
    c.param_set_send("SIM_ENGINE_FAIL", 1)                      # motor 1 dead (MUL 0)
    texts = _texts(c.advance(15))
    plant = c._session.plant
    assert plant.crashed and "touchdown at" in plant.crash_reason
    assert (L.MAV_SEVERITY_EMERGENCY, "Crash: Disarming") in texts
    assert not c._session.commander.armed
    hb = c.recv_match(type="HEARTBEAT", blocking=True, timeout=2)
    assert not hb.base_mode & L.MAV_MODE_FLAG_SAFETY_ARMED
    c.close()


def test_ardupilot_too_little_thrust_everywhere_is_a_potential_thrust_loss_once():
    c = _hover("ardupilot")
    c.param_set_send("SIM_ENGINE_MUL", 0.45)                     # T/W 2 x 0.45: cannot hold
    c.param_set_send("SIM_ENGINE_FAIL", 0b1111)
    texts = [t for _, t in _texts(c.advance(10))]
    losses = [t for t in texts if t.startswith("Potential Thrust Loss (")]
    assert len(losses) == 1, texts                               # boost latched: said once
    assert c.truth.altitude_m < 15.0 and not c._session.plant.crashed
    c.close()


def test_ardupilot_a_70_percent_motor_still_hovers():
    c = _hover("ardupilot")
    c.param_set_send("SIM_ENGINE_MUL", 0.7)
    c.param_set_send("SIM_ENGINE_FAIL", 1)
    c.advance(15)
    t = c.truth
    assert not c._session.plant.crashed and t.altitude_m == pytest.approx(20.0, abs=0.5)
    assert math.hypot(*t.position_ned_m[:2]) < 1.0
    c.close()


def test_px4_injection_needs_sys_failure_en_and_ardupilot_has_none():
    c = mavquad.connect(profile="px4")
    c.wait_heartbeat(timeout=2)
    ack = _inject(c, L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 1)
    assert ack.result == L.MAV_RESULT_DENIED
    assert not _texts(c.advance(0.2))                           # PX4 says nothing
    assert c._session.plant.motor_gain == (1.0, 1.0, 1.0, 1.0)
    c.param_set_send("SYS_FAILURE_EN", 1)
    c.advance(0.1)
    assert _inject(c, L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 1).result == L.MAV_RESULT_ACCEPTED
    assert c._session.plant.motor_gain == (0.0, 1.0, 1.0, 1.0)
    c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, math.inf, 1, 1, 0, 0, 0, 0)
    ack = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=1)
    assert ack.result == L.MAV_RESULT_DENIED
    assert (L.MAV_SEVERITY_WARNING, "failure injection: param1 not finite") in _texts(c.advance(0.1))
    c.close()
    a = mavquad.connect(profile="ardupilot")
    a.wait_heartbeat(timeout=2)
    assert _inject(a, L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 1).result == L.MAV_RESULT_UNSUPPORTED
    a.close()


def test_px4_motor_off_long_after_takeoff_crashes_and_stays_armed_by_default():
    # FailureDetector flags the attitude failure; with CBRK_FLIGHTTERM at its default
    # (121212: termination off) and the take-off more than COM_LKDOWN_TKO ago, PX4's
    # Commander does nothing about it
    c = _hover("px4", params={"SYS_FAILURE_EN": 1})
    assert _inject(c, L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 1).result == L.MAV_RESULT_ACCEPTED
    texts = _texts(c.advance(10))
    assert c._session.plant.crashed
    assert not any("Critical failure" in t for _, t in texts)
    assert c._session.commander.armed
    c.close()


def test_px4_attitude_failure_soon_after_takeoff_is_a_lockdown():
    # the plant side, as _hover: ideal sensors, so the failure detector sees the true attitude
    c = mavquad.connect(profile="px4", sensors="ideal", params={"SYS_FAILURE_EN": 1})
    c.wait_heartbeat(timeout=2)
    c.advance(3)
    c.arducopter_arm()
    c.advance(0.5)
    c.mav.command_long_send(1, 1, L.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, NAN, NAN, NAN, 488.0 + 10.0)
    for _ in range(200):                                         # just off the ground
        c.advance(0.05)
        if c.truth.altitude_m > 1.0:
            break
    assert c.time_s < 3.0 + 0.5 + 3.0                             # inside COM_LKDOWN_TKO
    assert _inject(c, L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 1).result == L.MAV_RESULT_ACCEPTED
    texts = _texts(c.advance(1))
    assert (L.MAV_SEVERITY_EMERGENCY, "Critical failure detected: lockdown") in texts, texts
    assert c._session.commander.crash_check.motors_locked and c._session.commander.armed
    # down and still, the land detector's landing disarms it (COM_DISARM_LAND, 2 s)
    texts = _texts(c.advance(6))
    assert not c._session.commander.armed and (L.MAV_SEVERITY_INFO, "Disarmed by landing") in texts, texts
    c.close()


def test_px4_flight_termination_when_the_circuit_breaker_is_closed():
    c = _hover("px4", params={"SYS_FAILURE_EN": 1, "CBRK_FLIGHTTERM": 0})
    _inject(c, L.FAILURE_UNIT_SYSTEM_MOTOR, L.FAILURE_TYPE_OFF, 1)
    texts = _texts(c.advance(5))
    assert (L.MAV_SEVERITY_EMERGENCY, "Critical failure detected: terminate flight") in texts
    assert c._session.commander.crash_check.motors_locked
    c.close()


def test_ardupilot_wind_parameters_push_a_hovering_vehicle_through_the_default_drag():
    c = _hover("ardupilot")
    c.param_set_send("SIM_WIND_SPD", 8.0)
    c.param_set_send("SIM_WIND_DIR", 270.0)                      # from the west: blows east
    c.advance(10)
    t = c.truth
    roll_deg = math.degrees(t.attitude_rad[0])
    # leaning into the wind (left, roll < 0) by about atan(K v / m g) = 15 deg, held in place
    assert roll_deg == pytest.approx(-math.degrees(math.atan(0.5 * 8.0 / (TABLE_3_1.mass_kg * 9.80665))),
                                     abs=1.5)
    assert math.hypot(*t.position_ned_m[:2]) < 1.0
    c.close()


# --- mavquad sim --fault ------------------------------------------------------------------
def test_fault_specs_parse_and_bad_ones_are_one_line():
    from mavquad.sim.fault_plan import FaultEvent, parse_fault
    assert parse_fault("motor2@3s:0.5") == FaultEvent(3_000_000, 2, 0.5)
    assert parse_fault("motor4@0.25s") == FaultEvent(250_000, 4, 0.0)
    for bad in ("motor5@1s", "motor1@-1s", "motor1@1s:1.5", "gps@1s", "motor1@1"):
        with pytest.raises(ValueError) as e:
            parse_fault(bad)
        assert "expected motorN@Ts[:F]" in str(e.value) or "within 0..1" in str(e.value)


def test_the_step_with_a_weak_motor_is_flown_with_it_from_its_time():
    from mavquad.experiments.step import run_step
    from mavquad.sim.fault_plan import parse_fault
    clean = run_step((1.0, 1.0, -11.0), duration_s=4.0)
    weak = run_step((1.0, 1.0, -11.0), duration_s=4.0, faults=[parse_fault("motor2@2s:0.6")])
    t = clean.log.column("t_s")
    before = [i for i, v in enumerate(t) if v < 1.99]
    for col in ("east_m", "yaw_rad"):
        a, b = clean.log.column(col), weak.log.column(col)
        assert all(a[i] == b[i] for i in before)                  # identical until the fault
    assert abs(weak.final_ned[1] - 1.0) > abs(clean.final_ned[1] - 1.0) + 0.05
    assert abs(weak.log.column("yaw_rad")[-1]) > 0.05             # the lost torque turns it


def test_sim_refuses_a_bad_fault_before_flying():
    from click.testing import CliRunner
    from mavquad.cli import main
    r = CliRunner().invoke(main, ["sim", "--to", "1,0,-10", "--duration", "1", "--fault", "rotor1@1s"])
    assert r.exit_code == 2 and "expected motorN@Ts[:F]" in r.output


# --- sensor failures and the estimator failsafe (realistic sensors) ----------------------------
def _hover_realistic(profile, **params):
    return lockstep_hover.hover(profile, sensors="realistic", boot_s=5.0, tolerance_m=1.0,
                                params=params or None)       # 5 s: the estimator converges


def _texts_timed(msgs, t0):
    return [(round(m._timestamp - t0, 2), m.text) for m in msgs if m.get_type() == "STATUSTEXT"]


def test_px4_gps_off_injection_loses_the_position_and_lands():
    c = _hover_realistic("px4", SYS_FAILURE_EN=1)
    t0 = c.time_s
    ack = _inject(c, L.FAILURE_UNIT_SENSOR_GPS, L.FAILURE_TYPE_OFF, 0)
    assert ack.result == L.MAV_RESULT_ACCEPTED
    texts = _texts_timed(c.advance(10), t0)
    lost = [t for t, text in texts if text == "Position estimate lost: LAND"]
    assert lost and 1.0 < lost[0] < 8.0, texts        # the estimator dead-reckons a while first
    assert c._session.commander.mode == "LAND"
    # GPS back (OK): the injection is undone; the failsafe's LAND stays (PX4's fallback does)
    assert _inject(c, L.FAILURE_UNIT_SENSOR_GPS, L.FAILURE_TYPE_OK, 0).result == L.MAV_RESULT_ACCEPTED
    assert c._session.vehicle.sensors.gps.fault == "ok"
    c.close()


@pytest.mark.parametrize("action, mode", [(1, "LAND"), (2, "ALT_HOLD")])
def test_ardupilot_gps_disabled_is_an_ekf_failsafe(action, mode):
    c = _hover_realistic("ardupilot", FS_EKF_ACTION=action)
    t0 = c.time_s
    c.param_set_send("SIM_GPS_DISABLE", 1)
    texts = _texts_timed(c.advance(12), t0)
    words = [text for _, text in texts]
    assert "EKF variance" in words and f"EKF Failsafe: changed to {mode} Mode" in words, texts
    assert c._session.commander.mode == mode
    c.close()


def test_ardupilot_ekf_failsafe_leaves_stabilize_alone():
    c = mavquad.connect(profile="ardupilot", sensors="realistic")
    c.wait_heartbeat(timeout=2)
    c.advance(5)
    c.arducopter_arm()                                # STABILIZE, throttle at zero
    c.advance(0.5)
    for _ in range(40):                               # a little throttle: off the ground
        c.mav.manual_control_send(1, 0, 0, 700, 0, 0)
        c.advance(0.1)
    c.param_set_send("SIM_GPS_DISABLE", 1)
    words = []
    for _ in range(100):
        c.mav.manual_control_send(1, 0, 0, 520, 0, 0)
        words += [m.text for m in c.advance(0.1) if m.get_type() == "STATUSTEXT"]
    assert "EKF variance" in words and not any(w.startswith("EKF Failsafe") for w in words), words
    assert c._session.commander.mode == "STABILIZE"
    c.close()


def test_sensor_injections_need_realistic_sensors_and_an_existing_instance():
    c = mavquad.connect(profile="px4", sensors="ideal", params={"SYS_FAILURE_EN": 1})   # the refusal
    c.wait_heartbeat(timeout=2)
    result, texts = _inject_answer(c, L.FAILURE_UNIT_SENSOR_GPS, L.FAILURE_TYPE_OFF, 0)
    assert result == L.MAV_RESULT_UNSUPPORTED and texts == [
        "failure injection: gps: ideal sensors (--sensors realistic)"], texts
    c.close()
    c = mavquad.connect(profile="px4", sensors="realistic", params={"SYS_FAILURE_EN": 1})
    c.wait_heartbeat(timeout=2)
    result, texts = _inject_answer(c, L.FAILURE_UNIT_SENSOR_GPS, L.FAILURE_TYPE_STUCK, 0)
    assert result == L.MAV_RESULT_ACCEPTED and texts == [""], texts    # modelled (faults.py)
    for unit, model, attr in ((L.FAILURE_UNIT_SENSOR_BARO, "baro", "fault"),
                              (L.FAILURE_UNIT_SENSOR_MAG, "mag", "fault"),
                              (L.FAILURE_UNIT_SENSOR_GYRO, "imu", "gyro_fault"),
                              (L.FAILURE_UNIT_SENSOR_ACCEL, "imu", "accel_fault")):
        assert _inject(c, unit, L.FAILURE_TYPE_OFF, 0).result == L.MAV_RESULT_ACCEPTED
        assert getattr(c._session.vehicle.sensors.units[model], attr) == "off"
    assert _inject(c, L.FAILURE_UNIT_SENSOR_MAG, L.FAILURE_TYPE_OFF, 2).result == L.MAV_RESULT_UNSUPPORTED
    c.close()
