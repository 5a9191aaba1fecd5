"""Failsafes in process (failsafes.py), closed loop on vehicle time: what each does, what it
says, and that it hands the mode back to nobody -- the vehicle stays in a mode somebody
chose.  The black-box runs at 1x and 10x are tests/test_failsafe_speed.py."""
import math

import pytest

from firmware_sim.commander.commander import Commander
from support.flight import HOME, Flight


def texts(f) -> list[str]:
    return [t for _, t in f.c.pop_messages()]


def said(messages, words) -> bool:
    return any(words in t for t in messages)


def offboard_flight(**params) -> Flight:
    """A Flight whose GUIDED is PX4's OFFBOARD (the px4 profile's Commander)."""
    f = Flight(**params)
    f.c = Commander(f.params, *HOME, firmware=f.vehicle.firmware, guided_is_offboard=True)
    f.run(0.2)
    return f


def hover_at(f, ned, seconds=8.0):
    assert f.c.set_position_target(ned, None, None, None, None) is None
    assert f.run(seconds, until=lambda s: math.dist(s.pos_ned_m, ned) < 0.3)


# --- GCS heartbeat --------------------------------------------------------------------

def test_gcs_loss_needs_a_gcs_seen_first():
    f = Flight(FS_GCS_ENABLE=1, FS_GCS_TIMEOUT=2.0)
    f.takeoff(5.0)
    f.run(5.0)                              # no GCS ever: a script without heartbeats
    assert f.c.status().mode == "GUIDED"
    assert not said(texts(f), "GCS")


@pytest.mark.parametrize("action,mode", [(1, "RTL"), (5, "LAND")])
def test_gcs_loss_acts_after_the_timeout_and_regaining_keeps_the_mode(action, mode):
    f = Flight(FS_GCS_ENABLE=action, FS_GCS_TIMEOUT=2.0)
    f.takeoff(5.0)
    hover_at(f, (6.0, 0.0, -5.0))
    f.c.gcs_heartbeat()
    texts(f)
    f.run(1.9)
    assert f.c.status().mode == "GUIDED"
    f.run(0.2)
    assert f.c.status().mode == mode
    assert said(texts(f), f"GCS link lost: {mode}")
    f.run(1.0)
    f.c.gcs_heartbeat()
    f.run(0.1)
    assert said(texts(f), "GCS link regained")
    assert f.c.status().mode == mode        # not switched back to GUIDED
    assert f.run(40.0, until=lambda s: not s.armed)


def test_gcs_loss_off_by_default_does_nothing():
    f = Flight(FS_GCS_TIMEOUT=2.0)
    assert f.params["FS_GCS_ENABLE"] == 0
    f.takeoff(5.0)
    f.c.gcs_heartbeat()
    f.run(3.0)
    assert f.c.status().mode == "GUIDED"
    assert not said(texts(f), "GCS")
    f.params.set("FS_GCS_ENABLE", 1)        # switched on while the link is down: acts
    f.run(0.1)
    assert f.c.status().mode == "RTL" and said(texts(f), "GCS link lost: RTL")


def test_gcs_loss_on_the_ground_disarms():
    f = Flight(FS_GCS_ENABLE=1, FS_GCS_TIMEOUT=2.0, DISARM_DELAY=0.0)
    assert f.c.set_mode("GUIDED") is None and f.c.arm() is None
    f.c.gcs_heartbeat()
    f.run(2.5)
    assert not f.c.status().armed
    assert said(texts(f), "GCS link lost: disarmed on the ground")


# --- px4 OFFBOARD stream ------------------------------------------------------------------

def test_offboard_needs_a_stream_to_enter():
    f = offboard_flight()
    assert f.c.arm() is None
    assert f.c.set_mode("GUIDED") == "Offboard needs a setpoint stream: send setpoints first"
    f.c.set_position_target((0.0, 0.0, -2.0), None, None, None, None)
    assert f.c.set_mode("GUIDED") is None


def stream_for(f, ned, seconds):
    for _ in range(int(seconds * 10)):
        f.c.set_position_target(ned, None, None, None, None)
        f.run(0.1)


def offboard_hover(f, ned):
    assert f.c.arm() is None
    assert f.c.takeoff(5.0) is None
    assert f.run(15.0, until=lambda s: not s.in_takeoff)
    assert f.c.status().mode == "BRAKE"     # PX4: Takeoff ends in Hold
    f.c.set_position_target(ned, None, None, None, None)
    assert f.c.set_mode("GUIDED") is None
    stream_for(f, ned, 6.0)
    assert math.dist(f.c.status().pos_ned_m, ned) < 0.3
    texts(f)


def test_offboard_stream_loss_holds_then_lands():
    f = offboard_flight(COM_OF_LOSS_T=1.0, COM_FAIL_ACT_T=3.0, COM_OBL_RC_ACT=4)
    offboard_hover(f, (5.0, 0.0, -5.0))
    f.run(0.9)
    assert f.c.status().mode == "GUIDED"
    f.run(0.2)
    assert f.c.status().mode == "BRAKE"
    assert said(texts(f), "Offboard lost: Hold, LAND in 3 s")
    f.run(2.8)
    assert f.c.status().mode == "BRAKE"
    assert math.dist(f.c.status().pos_ned_m, (5.0, 0.0, -5.0)) < 0.5      # held there
    f.run(0.3)
    assert f.c.status().mode == "LAND"
    assert said(texts(f), "Offboard lost: LAND")
    stream_for(f, (5.0, 0.0, -5.0), 1.0)    # too late: the landing goes on
    assert f.c.status().mode == "LAND"
    assert f.run(30.0, until=lambda s: not s.armed)
    assert math.hypot(f.ned()[0] - 5.0, f.ned()[1]) < 0.5


def test_offboard_stream_resumed_during_the_hold_goes_back_to_offboard():
    f = offboard_flight(COM_OF_LOSS_T=1.0, COM_FAIL_ACT_T=3.0)
    offboard_hover(f, (5.0, 0.0, -5.0))
    f.run(1.5)
    assert f.c.status().mode == "BRAKE"
    stream_for(f, (5.0, 4.0, -5.0), 6.0)
    assert f.c.status().mode == "GUIDED"
    assert said(texts(f), "Offboard setpoints resumed")
    assert math.dist(f.c.status().pos_ned_m, (5.0, 4.0, -5.0)) < 0.3


def test_a_mode_chosen_during_the_hold_ends_the_failsafe():
    f = offboard_flight(COM_OF_LOSS_T=1.0, COM_FAIL_ACT_T=2.0)
    offboard_hover(f, (5.0, 0.0, -5.0))
    f.run(1.5)
    assert f.c.status().mode == "BRAKE"
    assert f.c.set_mode("LOITER") is None   # the user takes over
    f.run(4.0)
    assert f.c.status().mode == "LOITER"    # no LAND over the user's choice
    assert f.c.failsafe is None


# --- ArduPilot GUIDED setpoint timeout -------------------------------------------------------

def test_guided_velocity_timeout_is_announced_and_holds():
    f = Flight(GUID_TIMEOUT=1.0)
    f.takeoff(5.0)
    f.c.set_position_target(None, (2.0, 0.0, 0.0), None, None, None)
    f.run(3.0)
    assert said(texts(f), "Guided: velocity target timed out, holding position")
    here = f.c.status().pos_ned_m
    f.run(3.0)
    s = f.c.status()
    assert s.mode == "GUIDED" and math.dist(s.pos_ned_m, here) < 1.5
    assert math.hypot(*s.vel_ned_m_s) < 0.1


def test_guided_position_target_is_simply_held():
    f = Flight(GUID_TIMEOUT=1.0)
    f.takeoff(5.0)
    hover_at(f, (4.0, 0.0, -5.0))
    f.run(3.0)
    assert math.dist(f.c.status().pos_ned_m, (4.0, 0.0, -5.0)) < 0.1
    assert not said(texts(f), "timed out")


# --- manual input -------------------------------------------------------------------------

def test_alt_hold_sticks_lost_centres_and_holds_then_regained():
    f = Flight(MAN_TIMEOUT=0.5)
    f.takeoff(5.0)
    f.sticks = (0.0, 0.0, 0.5, 0.0)
    assert f.c.set_mode("ALT_HOLD") is None
    f.run(1.0)
    f.sticks = None
    f.run(1.0)
    assert said(texts(f), "Manual control lost: sticks centred, holding")
    assert f.c.status().mode == "ALT_HOLD"
    f.run(2.0)
    assert abs(f.c.status().pos_ned_m[2] + 5.0) < 0.3
    f.sticks = (0.0, 0.0, 0.5, 0.0)
    f.run(0.2)
    assert said(texts(f), "Manual control regained")


# --- battery ------------------------------------------------------------------------------

def test_battery_critical_lands_and_stays_latched():
    f = Flight(soc=0.3, BATT_LOW_VOLT=0.0, BATT_FS_CRT_ACT=1, BATT_LOW_TIMER=1.0)
    f.takeoff(5.0)
    f.params.set("BATT_CRT_VOLT", 15.0)     # the pack sags to 14.8 V in the hover
    f.run(0.9)
    assert f.c.status().mode == "GUIDED"    # BATT_LOW_TIMER not yet
    assert f.run(0.3, until=lambda s: s.mode == "LAND")
    assert said(texts(f), "Battery critical")
    assert f.c.set_mode("GUIDED") is None   # the user overrides: honoured, not retaken
    f.run(3.0)
    assert f.c.status().mode == "GUIDED"


# --- the MAVLink side: which heartbeats count ---------------------------------------------

def test_only_ground_station_heartbeats_feed_the_link_check():
    from pymavlink.dialects.v20 import all as mavlink

    from support.mavlink_fakes import Client, Rig

    rig = Rig()
    seen = []
    rig.commander.gcs_heartbeat = lambda: seen.append(rig.t_us)
    hb = lambda c, kind: rig.send(c.mav.heartbeat_encode(kind, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0), client=c)
    hb(rig.gcs, mavlink.MAV_TYPE_GCS)                                    # QGC / MAVProxy, 255
    hb(Client(sysid=245, compid=190, peer="sdk"), mavlink.MAV_TYPE_GCS)  # MAVSDK
    hb(Client(sysid=1, compid=191, peer="cc"), mavlink.MAV_TYPE_ONBOARD_CONTROLLER)
    hb(Client(sysid=2, compid=1, peer="uav"), mavlink.MAV_TYPE_QUADROTOR)
    assert len(seen) == 2
