"""Failsafes, black-box, at 1x and at a raised --speed (issue 4, item 6 and "Tests and
figures"): each scenario flies `mavquad run` from a pymavlink client, asserts what the
vehicle did (the sequence of armed/mode states its HEARTBEATs showed, the STATUSTEXTs,
where it ended) and that the 1x run and the FAST run agree on the outcome.

The two speeds of a scenario fly concurrently, in two processes.  Every wait and every
stream is paced in vehicle time (support/failsafe_harness.py), so the same scenario means the
same thing at both speeds; the only difference left is when the client's messages land in
vehicle time (a wall-clock delay of a few ms is ten times longer in vehicle time at 10x),
which is what the position tolerances below allow for.
"""
from __future__ import annotations

import math
import re

import pytest

from support.failsafe_harness import ScenarioFailed, Vehicle, format_sequence, mavlink, run_at_speeds

pytestmark = pytest.mark.blackbox

FAST = 10.0
SPEEDS = (1.0, FAST)


def _report(name, runs):
    for speed, (v, res) in sorted(runs.items()):
        print(f"\n[{name} {speed:g}x] {format_sequence(v.sequence())}; end {v.position()}; "
              f"texts {[t for _, t in v.texts]}; {res}")


def _horizontal(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _events(v: Vehicle) -> list[str]:
    """The STATUSTEXTs with their numbers blanked (a voltage may differ in the last digit)."""
    return [re.sub(r"-?\d+(\.\d+)?", "#", t) for _, t in v.texts]


# The vehicles fly on run's default, realistic sensors: the positions read are estimates,
# and where a run lands (RTL lands where it enters WP_RADIUS of home) moves with the noise.
# The tolerances below were set on ideal sensors; the end positions (about home, or where a
# LAND began) and _same_outcome add what a realistic hover strays at worst (0.29 m
# horizontally, README "Sensors and estimator") and 0.1 m of barometer for the height.
# Typical 1x/10x differences are a few cm; one of 32 was 0.41 m (the fence scenario); RTL
# ends read 0.51-0.57 m from home with the merged plant steps (an estimate 0.3 m off).
SENSOR_XY_M = 0.3
SENSOR_Z_M = 0.1
WP_RADIUS_M = 0.5              # where RTL starts its landing, and a LAND holds x/y


def _same_outcome(runs, tol_xy_m: float, tol_z_m: float):
    """The mode sequence and the announced events are identical, and the end positions
    agree within the tolerances (plus the sensors' allowance)."""
    (v1, _), (vf, _) = runs[1.0], runs[FAST]
    assert v1.sequence() == vf.sequence(), (format_sequence(v1.sequence()), format_sequence(vf.sequence()))
    assert _events(v1) == _events(vf)
    p1, pf = v1.position(), vf.position()
    assert _horizontal(p1, pf) < tol_xy_m + SENSOR_XY_M, (p1, pf)
    assert abs(p1[2] - pf[2]) < tol_z_m + SENSOR_Z_M, (p1, pf)


# --- 1. GUIDED: the velocity stream stops (GUID_TIMEOUT) -> stop and hold, still GUIDED -------
GUID_TIMEOUT_S = 1.0
VEL_N_M_S = 2.0


def _guided_stream_stops(v: Vehicle) -> dict:
    v.set_params(GUID_TIMEOUT=GUID_TIMEOUT_S, WP_ACC=2.5)
    v.set_mode("GUIDED")
    v.arm()
    v.takeoff(5.0)
    v.wait_for(lambda v: v.text_seen("Takeoff complete"), 5.0, "take-off complete")
    v.start_stream("vel", lambda: v.velocity_ned(VEL_N_M_S, 0.0, 0.0))
    v.wait_vehicle_s(3.0)
    vx_streaming = v.lpos.vx
    v.stop_stream("vel")
    n_stop = v.lpos.x
    v.wait_vehicle_s(GUID_TIMEOUT_S + 4.0)        # the timeout, the brake, settling
    hold_a = v.position()
    v.wait_vehicle_s(2.0)
    hold_b = v.position()
    return dict(vx_streaming=vx_streaming, n_stop=n_stop, hold_a=hold_a, hold_b=hold_b,
                v_end=math.sqrt(v.lpos.vx ** 2 + v.lpos.vy ** 2 + v.lpos.vz ** 2))


def test_guided_velocity_stream_stops_holds_position():
    runs = run_at_speeds(_guided_stream_stops, SPEEDS)
    _report("guided timeout", runs)
    for speed, (v, r) in runs.items():
        assert v.sequence() == [(False, "STABILIZE"), (False, "GUIDED"), (True, "GUIDED")], speed
        assert v.text_seen("velocity target timed out")
        assert r["vx_streaming"] == pytest.approx(VEL_N_M_S, abs=0.3)
        # After the last target the vehicle flies on for GUID_TIMEOUT (vehicle time) and
        # brakes at WP_ACC: v*T + v^2/(2a) = 2 + 0.8 m.  A timeout counted in wall time
        # would give 0.2 + 0.8 m at 10x.
        coast = r["hold_a"][0] - r["n_stop"]
        assert 1.8 < coast < 4.0, (speed, coast)
        # holding: still, at 5 m, not drifting (on realistic sensors, run's default, the
        # estimate's velocity noise is 0.07 m/s RMS: 0.3 m/s, against the 2 m/s it flew)
        assert r["v_end"] < 0.3 and r["hold_a"][2] == pytest.approx(-5.0, abs=0.3)
        assert _horizontal(r["hold_a"], r["hold_b"]) < 0.3
    # The hold point depends on when the last target landed in vehicle time: at 2 m/s a
    # client-side delay of 50 ms (one telemetry period at 20 Hz, or a few ms of wall time
    # at 10x) moves it 0.1 m; 0.5 m allows 250 ms of vehicle-time jitter.
    _same_outcome(runs, tol_xy_m=0.5, tol_z_m=0.2)


# --- 2. STABILIZE: the stick stream stops (MAN_TIMEOUT) -> LAND -> disarmed --------------------
MAN_TIMEOUT_S = 1.0


def _stabilize_sticks_lost(v: Vehicle) -> dict:
    v.set_params(MAN_TIMEOUT=MAN_TIMEOUT_S, LAND_ALT_LOW_M=1.0, LAND_SPD_MS=1.0,
                 LAND_DISARM_S=1.0)
    throttle = {"z": 0}
    v.start_stream("sticks", lambda: v.sticks(0, 0, throttle["z"], 0))
    v.arm()
    throttle["z"] = 600                      # climb
    v.wait_vehicle_s(1.5)
    throttle["z"] = 450                      # slow the climb
    v.wait_vehicle_s(1.5)
    throttle["z"] = 500
    v.wait_vehicle_s(0.5)
    start = v.position()
    t_stop = v.stop_stream("sticks")
    v.wait_for(lambda v: v.now() == (True, "LAND"), MAN_TIMEOUT_S + 2.0, "LAND")
    t_land = v.modes[-1].t_s
    v.wait_for(lambda v: not v.now()[0], 25.0, "disarm")
    return dict(start=start, lost_after_s=t_land - t_stop)


def test_stabilize_sticks_lost_lands_and_disarms():
    runs = run_at_speeds(_stabilize_sticks_lost, SPEEDS)
    _report("sticks lost", runs)
    for speed, (v, r) in runs.items():
        assert v.sequence() == [(False, "STABILIZE"), (True, "STABILIZE"), (True, "LAND"),
                                (False, "LAND")], speed
        assert v.text_seen("Manual control lost")
        assert r["start"][2] < -1.0, "did not fly"
        # LAND after MAN_TIMEOUT of vehicle time (within a telemetry period or two)
        assert MAN_TIMEOUT_S - 0.2 < r["lost_after_s"] < MAN_TIMEOUT_S + 0.6, (speed, r)
        end = v.position()
        assert abs(end[2]) < 0.15, "not on the ground"
        assert _horizontal(end, r["start"]) < 1.0, "LAND drifted"
    _same_outcome(runs, tol_xy_m=0.5, tol_z_m=0.1)


# --- 3. battery low -> RTL -> landed and disarmed at home ----------------------------------------
RTL_ALT_M = 6.0


def _battery_low(v: Vehicle) -> dict:
    v.set_params(BATT_LOW_TIMER=1.0, BATT_FS_LOW_ACT=2, RTL_ALT_M=RTL_ALT_M, LAND_ALT_LOW_M=2.0,
                 LAND_SPD_MS=1.0, LAND_DISARM_S=1.0, WP_SPD=5.0)
    v.set_mode("GUIDED")
    v.arm()
    v.takeoff(5.0)
    v.position_ned(10.0, 5.0, -5.0)
    v.wait_for(lambda v: _horizontal(v.position(), (10.0, 5.0)) < 0.3, 10.0, "the target")
    away = v.position()
    v.set_param("BATT_LOW_VOLT", 20.0)       # above any 4S voltage: low from now on
    t_low = v.t_s
    v.wait_for(lambda v: v.now()[1] == "RTL", 3.0, "RTL")
    t_rtl = v.modes[-1].t_s
    v.wait_for(lambda v: not v.now()[0], 30.0, "disarm")
    track = [p for p in v.lpos_log if p[0] >= t_rtl]
    return dict(away=away, rtl_after_s=t_rtl - t_low, top_m=max(-p[3] for p in track))


def test_battery_low_returns_home_and_disarms():
    runs = run_at_speeds(_battery_low, SPEEDS)
    _report("battery low", runs)
    for speed, (v, r) in runs.items():
        assert v.sequence() == [(False, "STABILIZE"), (False, "GUIDED"), (True, "GUIDED"),
                                (True, "RTL"), (False, "RTL")], speed
        assert v.text_seen("Battery low")
        assert 0.9 < r["rtl_after_s"] < 2.0, r           # BATT_LOW_TIMER of vehicle time
        assert r["top_m"] == pytest.approx(RTL_ALT_M, abs=0.4)   # climbed to RTL_ALT_M first
        end = v.position()
        assert _horizontal(end, (0.0, 0.0)) < WP_RADIUS_M + SENSOR_XY_M and abs(end[2]) < 0.15, end
    # both end within WP_RADIUS_M (0.5 m) of home, where LAND then holds x/y exactly
    _same_outcome(runs, tol_xy_m=0.3, tol_z_m=0.1)


# --- 4. GCS heartbeat lost (FS_GCS_ENABLE 1 RTL, 5 LAND) -> lands, disarms; regained: no switch back
FS_GCS_TIMEOUT_S = 2.0
AWAY_NED = (8.0, -4.0, -5.0)


def _gcs_lost(action: int):
    def scenario(v: Vehicle) -> dict:
        v.set_params(FS_GCS_ENABLE=action, FS_GCS_TIMEOUT=FS_GCS_TIMEOUT_S, RTL_ALT_M=RTL_ALT_M,
                     LAND_ALT_LOW_M=2.0, LAND_SPD_MS=1.0, LAND_DISARM_S=1.0, WP_SPD=5.0)
        v.set_mode("GUIDED")
        v.arm()
        v.takeoff(5.0)
        v.position_ned(*AWAY_NED)
        v.wait_for(lambda v: _horizontal(v.position(), AWAY_NED) < 0.3, 10.0, "the target")
        v.wait_vehicle_s(1.5)           # longer than the GCS timeout would be at wall-clock 10x
        assert v.now() == (True, "GUIDED"), "a live GCS link triggered the failsafe"
        away = v.position()
        v.gcs_heartbeat = False
        v.wait_for(lambda v: v.now()[1] != "GUIDED", FS_GCS_TIMEOUT_S + 2.0, "the GCS failsafe")
        lost_after_s = v.modes[-1].t_s - v.gcs_heartbeat_t_s
        v.wait_vehicle_s(1.0)
        v.gcs_heartbeat = True          # the link comes back: announced, the mode stays
        v.wait_for(lambda v: v.text_seen("GCS link regained"), 2.5, "the link regained")
        mode_after_regain = v.now()
        v.wait_for(lambda v: not v.now()[0], 30.0, "disarm")
        return dict(away=away, lost_after_s=lost_after_s, mode_after_regain=mode_after_regain)
    return scenario


@pytest.mark.parametrize("action,mode", [(1, "RTL"), (5, "LAND")])
def test_gcs_heartbeat_lost(action, mode):
    runs = run_at_speeds(_gcs_lost(action), SPEEDS)
    _report(f"GCS lost {mode}", runs)
    for speed, (v, r) in runs.items():
        assert v.sequence() == [(False, "STABILIZE"), (False, "GUIDED"), (True, "GUIDED"),
                                (True, mode), (False, mode)], speed
        assert v.text_seen(f"GCS link lost: {mode}")
        # FS_GCS_TIMEOUT of vehicle time after the last heartbeat (+ a telemetry period)
        assert FS_GCS_TIMEOUT_S - 0.1 < r["lost_after_s"] < FS_GCS_TIMEOUT_S + 0.5, (speed, r)
        assert r["mode_after_regain"] == (True, mode), "regaining the link switched the mode"
        end = v.position()
        assert abs(end[2]) < 0.15, end
        where = (0.0, 0.0) if mode == "RTL" else r["away"]      # home, or where it was
        assert _horizontal(end, where) < WP_RADIUS_M + SENSOR_XY_M, (speed, end, where)
    _same_outcome(runs, tol_xy_m=0.3, tol_z_m=0.1)


# --- 5. px4 OFFBOARD: the setpoint stream stops (COM_OF_LOSS_T) -> Hold -> Land; or resumes ---
COM_FAIL_ACT_T_S = 2.0
OFFBOARD_NED = (6.0, 0.0, -5.0)
RESUMED_NED = (6.0, 4.0, -5.0)


def _offboard_loss(resume: bool):
    def scenario(v: Vehicle) -> dict:
        v.set_params(COM_OF_LOSS_T=1.0, COM_FAIL_ACT_T=COM_FAIL_ACT_T_S, COM_OBL_RC_ACT=4,
                     LAND_ALT_LOW_M=2.0, LAND_SPD_MS=1.0, LAND_DISARM_S=1.0, WP_SPD=5.0)
        v.arm()                         # MAVSDK's flow: arm, take off, start offboard
        v.takeoff(5.0)
        v.wait_for(lambda v: v.now() == (True, "Hold"), 3.0, "Hold after the take-off")
        target = {"ned": OFFBOARD_NED}
        v.start_stream("sp", lambda: v.position_ned(*target["ned"]))
        v.wait_vehicle_s(0.3)
        v.set_mode("GUIDED")            # Offboard
        v.wait_for(lambda v: _horizontal(v.position(), OFFBOARD_NED) < 0.3, 10.0, "the target")
        v.stop_stream("sp")
        t_stop = v.t_s
        v.wait_for(lambda v: v.now() == (True, "Hold"), 2.0, "Hold")
        t_hold = v.modes[-1].t_s
        hold_at = v.position()
        out = dict(hold_after_s=t_hold - t_stop, hold_at=hold_at)
        if resume:
            v.wait_vehicle_s(0.5)
            target["ned"] = RESUMED_NED
            v.start_stream("sp", lambda: v.position_ned(*target["ned"]))
            v.wait_for(lambda v: v.now() == (True, "Offboard"), 1.0, "Offboard again")
            v.wait_for(lambda v: _horizontal(v.position(), RESUMED_NED) < 0.3, 10.0, "the new target")
            v.wait_vehicle_s(COM_FAIL_ACT_T_S)      # the failsafe's delay has passed: no Land
            out["mode_later"] = v.now()
            v.stop_stream("sp")
            ack = v.command(mavlink.MAV_CMD_NAV_LAND)
            out["land_ack"] = ack.result
        else:
            v.wait_for(lambda v: v.now() == (True, "Land"), COM_FAIL_ACT_T_S + 1.0, "Land")
            out["land_after_s"] = v.modes[-1].t_s - t_hold
        v.wait_for(lambda v: not v.now()[0], 30.0, "disarm")
        return out
    return scenario


@pytest.mark.parametrize("resume", [False, True], ids=["lost", "resumed"])
def test_px4_offboard_stream_loss(resume):
    runs = run_at_speeds(_offboard_loss(resume), SPEEDS, profile="px4")
    _report(f"offboard {'resumed' if resume else 'lost'}", runs)
    head = [(False, "Hold"), (True, "Hold"), (True, "Takeoff"), (True, "Hold"),    # PX4 boots in Hold
            (True, "Offboard"), (True, "Hold")]
    for speed, (v, r) in runs.items():
        assert r["hold_after_s"] < 1.0 + 0.5, r              # COM_OF_LOSS_T, vehicle time
        assert _horizontal(r["hold_at"], OFFBOARD_NED) < 0.3
        end = v.position()
        assert abs(end[2]) < 0.15, end
        if resume:
            assert v.sequence() == head + [(True, "Offboard"), (True, "Land"), (False, "Land")], speed
            assert v.text_seen("Offboard setpoints resumed")
            assert r["mode_later"] == (True, "Offboard") and r["land_ack"] == mavlink.MAV_RESULT_ACCEPTED
            assert _horizontal(end, RESUMED_NED) < WP_RADIUS_M + SENSOR_XY_M, end
        else:
            assert v.sequence() == head + [(True, "Land"), (False, "Land")], speed
            assert COM_FAIL_ACT_T_S - 0.1 < r["land_after_s"] < COM_FAIL_ACT_T_S + 0.5, r
            assert _horizontal(end, OFFBOARD_NED) < WP_RADIUS_M + SENSOR_XY_M, end
    _same_outcome(runs, tol_xy_m=0.3, tol_z_m=0.1)


# --- 6. geofence: altitude breach in GUIDED (FENCE_ACTION 1) -> RTL -> landed and disarmed at home
FENCE_ALT_MAX_M = 10.0               # FENCE_ALT_MAX's minimum
FENCE_CLIMB_NED = (4.0, 3.0, -15.0)


def _fence_altitude(v: Vehicle) -> dict:
    v.set_params(FENCE_ENABLE=1, FENCE_TYPE=1, FENCE_ALT_MAX=FENCE_ALT_MAX_M, FENCE_ACTION=1,
                 LAND_ALT_LOW_M=2.0, LAND_SPD_MS=1.0, LAND_DISARM_S=1.0, WP_SPD=5.0,
                 # braking the climb within 1.5 m of the ceiling takes 2.5 m/s^2 (ArduCopter's
                 # default WPNAV_ACCEL_Z, 1 m/s^2, brakes 3 m above it)
                 WP_ACC_Z=2.5)
    v.set_mode("GUIDED")
    v.arm()
    v.takeoff(5.0)
    v.position_ned(*FENCE_CLIMB_NED)              # up and away, through the ceiling
    v.wait_for(lambda v: v.now()[1] == "RTL", 15.0, "RTL")
    v.wait_for(lambda v: not v.now()[0], 40.0, "disarm")
    t_cross = next(p[0] for p in v.lpos_log if -p[3] >= FENCE_ALT_MAX_M)
    t_text = next(t for t, text in v.texts if text.startswith("Fence breach:"))
    return dict(breach_after_s=t_text - t_cross, top_m=max(-p[3] for p in v.lpos_log))


def test_fence_altitude_breach_returns_home_and_disarms():
    runs = run_at_speeds(_fence_altitude, SPEEDS)
    _report("fence altitude", runs)
    for speed, (v, r) in runs.items():
        assert v.sequence() == [(False, "STABILIZE"), (False, "GUIDED"), (True, "GUIDED"),
                                (True, "RTL"), (False, "RTL")], speed
        # the altitude is the estimate's at the check: 10.0 m on ideal sensors, up to a
        # tenth or two above it on realistic ones (a fusion step while climbing)
        assert any(re.fullmatch(r"Fence breach: altitude 10\.[0-2] m, max 10 m: RTL", t)
                   for _, t in v.texts), v.texts
        assert v.text_seen("Fence breach cleared")
        # seen as it crossed: within a LOCAL_POSITION_NED period (10 Hz) or two
        assert -0.15 < r["breach_after_s"] < 0.3, (speed, r)
        # braked just above the ceiling; the RTL did not climb to RTL_ALT_M (15 m) through it
        assert FENCE_ALT_MAX_M < r["top_m"] < FENCE_ALT_MAX_M + 1.5, (speed, r)
        end = v.position()
        assert _horizontal(end, (0.0, 0.0)) < WP_RADIUS_M + SENSOR_XY_M and abs(end[2]) < 0.15, end
    _same_outcome(runs, tol_xy_m=0.3, tol_z_m=0.1)
