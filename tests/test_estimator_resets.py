"""Estimator resets and the setpoints (issue 11): the estimator counts its position resets
and keeps the last jump (estimator/status.py PositionResets, set in navigation.py's reset
functions), the commander hands a new one to the active mode once per position step, and
each profile moves what its autopilot moves (modes/base.py Mode.estimator_reset).

Sources (what moves):
- ArduPilot libraries/AC_AttitudeControl/AC_PosControl.cpp handle_ekf_xy_reset /
  handle_ekf_z_reset (called by update_xy_controller / update_z_controller when
  AP_NavEKF3's getLastPosNorthEastReset / getLastPosDownReset report a new reset time):
  pos_target = the new position + the old position error, whatever the mode; AC_WPNav
  (advance_wp_target_along_track: set_pos_vel_accel on the track every step) and
  ModeGuided's guided_pos_target_cm (input_pos_xyz) keep their points, so AUTO and GUIDED
  position targets are flown to again: the vehicle flies the difference.  ArduCopter/
  mode.cpp land_run_horizontal_control (AC_Loiter) and takeoff.cpp _AutoTakeoff::run
  (input_vel_accel_NE_m(0)) hold x/y in the controller: they move with the estimate.
- PX4 src/modules/flight_mode_manager/tasks/FlightTask/FlightTask.cpp
  _checkEkfResetCounters (xy_reset_counter / delta_xy, z_reset_counter / delta_z of
  vehicle_local_position) -> FlightTaskManualAcceleration::_ekfResetHandlerPositionXY
  (StickAccelerationXY::resetPosition: Position locks again where the vehicle is),
  FlightTaskManualAltitude(SmoothVel)'s z lock, FlightTaskAuto::_ekfResetHandlerPositionXY
  / Z (_position_smoothing.forceSetPosition(the current position)) while the navigator's
  triplets stay (latitude / longitude; navigator/loiter.cpp: Hold's point too), and
  mc_pos_control/MulticopterPositionControl.cpp Run (an Offboard setpoint older than the
  estimate += delta_xy, delta_z).  So Position stays put and Hold flies back to its point.

The closed-loop tests hover at 20 m on the realistic sensors (seed 1) and make a sensor
consistently wrong (SIM_BARO_GLITCH, SIM_GPS_GLITCH_X, MAV_CMD_INJECT_FAILURE 'wrong'),
which the estimator believes after RESET_S (7 s).  Before this, mavquad moved no setpoint:
the estimate jumped and the vehicle flew to keep its old estimated position, as far as the
setpoint leash let it (1.5 m up/down, 3 m across), the bounds below fail there."""
from __future__ import annotations

import math

import pytest
from pymavlink import mavutil

from firmware_sim.estimator import NO_RESETS, PositionResets
from firmware_sim.estimator.navigation import Navigation
from support import lockstep_hover
from support.commander_rig import Rig

L = mavutil.mavlink


# --- the estimator's counts and jumps ---------------------------------------------------------
def test_reset_functions_count_and_keep_the_jump_of_what_the_cascade_reads():
    nav = Navigation((1.0, 2.0, 3.0), (0.0, 0.0, 0.0), 1.0, 1.0, 0.01)
    assert nav.resets is NO_RESETS
    nav.lag = [[0.5, 0.1], [-0.25, 0.0], [0.2, 0.0]]      # corrections not yet in the output
    nav.reset_vertical_position(10.0, 0.04)
    assert nav.resets == PositionResets(0, 0.0, 0.0, 1, 10.0 - (3.0 - 0.2))
    nav.reset_horizontal((4.0, -6.0), (0.0, 0.0), 1.0, 1.0)
    assert nav.resets == PositionResets(1, 4.0 - (1.0 - 0.5), -6.0 - (2.0 + 0.25), 1, 7.2)
    nav.reset_vertical_position(11.0, 0.04)
    assert nav.resets.z_count == 2 and nav.resets.dz_m == pytest.approx(1.0)
    # the estimate the cascade reads after a reset is the old one plus the jump
    assert nav.output(2)[0] == 11.0 and nav.output(0)[0] == 4.0


def test_ideal_sensors_have_no_estimator_and_no_resets():
    r = Rig()
    r.run(0.1)
    assert r.fw.estimator is None and r.fw.estimator_resets() is None


# --- what each mode moves (scripted samples, a reset record put in by hand) --------------------
def _flying(profile: str, mode: str) -> tuple[Rig, list]:
    """A rig hovering at 10 m in `mode`, its firmware reporting resets from box[0]."""
    r = Rig(guided_is_offboard=profile == "px4")
    box = [NO_RESETS]
    r.fw.estimator_resets = lambda: box[0]
    r.run(0.1)
    r.fly_at(10.0)
    r.state["vz_m_s"] = -2.0
    r.run(2.0)
    r.state["vz_m_s"] = 0.0
    assert r.c.set_mode("LOITER") is None and r.c.arm(force=True) is None
    if mode == "GUIDED":                     # (PX4's Offboard needs a setpoint first)
        assert r.c.set_position_target((0.0, 0.0, -10.0), None, None, None, None) is None
    assert r.c.set_mode(mode) is None
    r.run(1.0)
    return r, box


def _jump(r: Rig, box: list, dxy=None, dz=None) -> None:
    """The estimate jumps by (dxy, dz) and the estimator says so; one position step."""
    b = box[0]
    if dxy is not None:
        r.state["x_m"] += dxy[0]
        r.state["y_m"] += dxy[1]
        b = b._replace(xy_count=b.xy_count + 1, dx_m=dxy[0], dy_m=dxy[1])
    if dz is not None:
        r.state["z_m"] += dz
        b = b._replace(z_count=b.z_count + 1, dz_m=dz)
    box[0] = b
    r.run()


@pytest.mark.parametrize("mode", ["LOITER", "ALT_HOLD", "BRAKE"])
def test_ardupilot_moves_the_setpoint_by_the_jump_whatever_the_mode(mode):
    r, box = _flying("ardupilot", mode)
    before = list(r.c.traj.pos)
    _jump(r, box, (3.0, -4.0), 5.0)
    after = r.c.traj.pos
    assert after[2] == pytest.approx(before[2] + 5.0, abs=1e-6)   # AC_PosControl: error kept
    if mode != "ALT_HOLD":                                        # (x/y velocity-only there)
        assert after[:2] == pytest.approx([before[0] + 3.0, before[1] - 4.0], abs=1e-6)
    assert r.c.modes["BRAKE"].goal is None
    _jump(r, box)                                                 # same counts: nothing again
    assert r.c.traj.pos[2] == pytest.approx(before[2] + 5.0, abs=1e-3)


@pytest.mark.parametrize("mode", ["LOITER", "ALT_HOLD", "POSHOLD"])
def test_px4_manual_tasks_lock_again_where_the_vehicle_is(mode):
    r, box = _flying("px4", mode)
    r.state["z_m"] = 10.2                    # a small error the lock drops
    r.run()
    _jump(r, box, (3.0, -4.0), 5.0)
    assert r.c.traj.pos[2] == pytest.approx(15.2, abs=1e-6)
    if mode != "ALT_HOLD":
        assert r.c.traj.pos[:2] == pytest.approx([3.0, -4.0], abs=1e-6)


def test_px4_hold_flies_back_to_its_point_and_ardupilot_brake_stays():
    r, box = _flying("px4", "BRAKE")
    held = tuple(r.c.traj.pos)
    _jump(r, box, (30.0, 0.0), None)
    brake = r.c.modes["BRAKE"]
    assert brake.goal == pytest.approx(held, abs=1e-6)           # the loiter point stays
    assert r.c.traj.pos[0] == pytest.approx(30.0, abs=0.1)       # restarted at the vehicle
    r.run(0.5)
    assert r.c.traj.vel[0] < -0.5                                # on its way back
    _jump(r, box, (5.0, 0.0), None)
    assert brake.goal == pytest.approx(held, abs=1e-6)           # a second reset keeps it
    assert r.c.set_mode("LOITER") is None and r.c.set_mode("BRAKE") is None
    assert brake.goal is None                                    # a new Hold holds here


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_land_holds_its_point_in_the_controller_on_ardupilot_and_flies_back_on_px4(profile):
    r, box = _flying(profile, "LAND")
    xy = r.c.modes["LAND"].descent.xy
    _jump(r, box, (2.0, 1.0), None)
    moved = r.c.modes["LAND"].descent.xy
    if profile == "ardupilot":      # land_run_horizontal_control: AC_Loiter, relative
        assert moved == pytest.approx((xy[0] + 2.0, xy[1] + 1.0))
    else:                           # FlightTaskAuto's _land_position from the triplet
        assert moved == xy and r.c.traj.pos[:2] == pytest.approx([2.0, 1.0], abs=0.01)


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_a_guided_position_target_stays_and_is_flown_to_again(profile):
    r, box = _flying(profile, "GUIDED")
    assert r.c.set_position_target((0.0, 0.0, -10.0), None, None, None, None) is None
    r.run(0.5)
    before = list(r.c.traj.pos)
    assert r.c.set_position_target((0.0, 0.0, -10.0), None, None, None, None) is None   # streamed
    _jump(r, box, None, 4.0)                 # the estimate 4 m higher
    assert r.c.guided.pos == (0.0, 0.0, 10.0) and r.c.mode == "GUIDED"
    assert r.c.traj.pos[2] == pytest.approx(before[2] + 4.0, abs=0.05)   # shifted, then shaped
    r.run(0.5)
    assert r.c.traj.vel[2] < -0.5            # descending to the target again


def test_ardupilot_guided_take_off_holds_x_y_in_the_controller_and_px4_flies_to_its_point():
    for profile in ("ardupilot", "px4"):
        r = Rig(guided_is_offboard=profile == "px4")
        box = [NO_RESETS]
        r.fw.estimator_resets = lambda: box[0]
        r.run(0.1)
        assert r.c.arm() is None and r.c.takeoff(10.0) is None
        r.run(0.5)
        guided = r.c.modes["GUIDED"]
        xy = guided.takeoff_xy
        _jump(r, box, (2.0, 0.0), None)
        if profile == "ardupilot":
            assert guided.takeoff_xy == pytest.approx((xy[0] + 2.0, xy[1]))
        else:
            assert guided.takeoff_xy == xy


def test_resets_while_disarmed_are_taken_not_applied_later():
    r = Rig()
    box = [NO_RESETS]
    r.fw.estimator_resets = lambda: box[0]
    r.run(0.1)
    box[0] = PositionResets(1, 40.0, 0.0, 1, 8.0)     # the first fix's reset, on the ground
    r.run()
    r.fly_at(10.0)
    r.state["vz_m_s"] = -2.0
    r.run(2.0)
    assert r.c.set_mode("LOITER") is None and r.c.arm(force=True) is None
    r.run(0.2)
    assert r.c.traj.pos[0] == pytest.approx(0.0, abs=0.05) and r.c.traj.pos[2] == pytest.approx(10.0, abs=0.5)


# --- closed loop: a consistently wrong sensor believed at 20 m --------------------------------
def _hover(profile: str, mode: str | None):
    params = {"SYS_FAILURE_EN": 1} if profile == "px4" else None
    c = lockstep_hover.hover(profile, sensors="realistic", boot_s=5.0, tolerance_m=1.0,
                             params=params, seed=1)
    if mode is not None:
        assert c.set_mode(mode) is None         # pymavlink's names (px4: POSCTL = Position)
        c.advance(3.0)
    return c


def _after_fault(c, seconds: float):
    """(the truth's displacement from where it was when the fault came [m; paper frame]
    every 0.1 s, the estimator's status at the end)."""
    s = c._session
    p0 = tuple(s.plant.state[:3])
    out = []
    t0 = c.time_s
    while c.time_s - t0 < seconds:
        c.advance(0.1)
        out.append((round(c.time_s - t0, 1), tuple(s.plant.state[i] - p0[i] for i in range(3))))
    est = s.autopilot.firmware.estimator
    return out, est.status(s.vehicle.t_us), est.position_resets, s.autopilot.commander.mode


def _inject(c, unit, kind_code):
    c.mav.command_long_send(1, 1, L.MAV_CMD_INJECT_FAILURE, 0, unit, kind_code, 0, 0, 0, 0, 0)


WRONG = 4                                   # FAILURE_TYPE_WRONG


def test_ardupilot_loiter_stays_put_when_a_wrong_baro_is_believed():
    c = _hover("ardupilot", "LOITER")
    c.param_set_send("SIM_BARO_GLITCH", 10.0)
    track, st, resets, mode = _after_fault(c, 16.0)
    assert st.resets == 1 and resets.z_count == 1 and resets.dz_m == pytest.approx(10.0, abs=1.0)
    assert mode == "LOITER"
    # the jump came within RESET_S + 2 s; from 1 s after it the truth stays within 0.75 m of
    # where it hovered (mavquad before: 1.0 m down, the leash's 1.5 m less the step it took)
    worst = max(abs(d[2]) for t, d in track if t >= 10.0)
    assert worst < 0.75, [(t, round(d[2], 2)) for t, d in track[::10]]
    c.close()


def test_ardupilot_loiter_stays_put_when_a_gps_offset_is_believed():
    c = _hover("ardupilot", "LOITER")
    c.param_set_send("SIM_GPS_GLITCH_X", 0.0001)           # 11 m north
    track, st, resets, mode = _after_fault(c, 16.0)
    assert st.resets == 1 and resets.dx_m == pytest.approx(11.1, abs=1.5)
    worst = max(math.hypot(d[0], d[1]) for t, d in track if t >= 10.0)
    assert worst < 1.2, [(t, round(d[0], 2)) for t, d in track[::10]]   # before: 2.5 m south
    c.close()


def test_ardupilot_guided_flies_the_difference_to_its_target():
    """After the take-off the vehicle holds a GUIDED position target, which ArduCopter
    keeps where it was (guided_pos_target_cm): believing a GPS 11 m north, it flies 11 m
    south to it."""
    c = _hover("ardupilot", None)
    assert c._session.autopilot.commander.guided.kind == "pos"
    c.param_set_send("SIM_GPS_GLITCH_X", 0.0001)
    track, st, resets, mode = _after_fault(c, 16.0)
    assert st.resets == 1 and mode == "GUIDED"
    assert track[-1][1][0] == pytest.approx(-11.1, abs=1.0) and abs(track[-1][1][1]) < 1.0
    c.close()


def test_px4_position_stays_put_when_a_wrong_gps_or_baro_is_believed():
    c = _hover("px4", "POSCTL")
    assert c._session.autopilot.commander.mode == "LOITER"            # PX4's Position
    _inject(c, L.FAILURE_UNIT_SENSOR_GPS, WRONG)                      # 50 m N, 50 m E
    _inject(c, L.FAILURE_UNIT_SENSOR_BARO, WRONG)                     # 20 m high
    track, st, resets, mode = _after_fault(c, 18.0)
    assert resets.xy_count >= 2 and resets.z_count == 1 and st.resets == 2, (resets, st.resets)
    assert (resets.dx_m, resets.dy_m, resets.dz_m) == pytest.approx((50.0, -50.0, 20.0), abs=2.0)
    late = [d for t, d in track if t >= 11.0]
    assert max(math.hypot(d[0], d[1]) for d in late) < 1.2             # before: 2.6 m
    assert max(abs(d[2]) for d in late) < 0.75                         # before: 1.5 m down
    assert mode == "LOITER" and not c._session.plant.crashed
    c.close()


def test_px4_hold_flies_back_to_its_point_when_a_wrong_gps_is_believed():
    """PX4's Hold loiters at a latitude and longitude (navigator/loiter.cpp) that the reset
    does not move: believing a GPS 50 m north and 50 m east, the vehicle flies 50 m south
    and 50 m west to where it now thinks its point is (mavquad before: 3 m, the leash)."""
    c = _hover("px4", None)
    assert c._session.autopilot.commander.mode == "BRAKE"             # Takeoff ends in Hold
    _inject(c, L.FAILURE_UNIT_SENSOR_GPS, WRONG)
    track, st, resets, mode = _after_fault(c, 30.0)
    assert st.resets == 1 and mode == "BRAKE"
    dx, dy, dz = track[-1][1]
    assert (dx, dy) == pytest.approx((-50.0, 50.0), abs=2.0) and abs(dz) < 1.0
    speeds = [math.dist(a[1][:2], b[1][:2]) / 0.1 for a, b in zip(track, track[1:])]
    assert max(speeds) < 1.5 * c._session.params["WP_SPD"]             # flown, not a jump
    c.close()
