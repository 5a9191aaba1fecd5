"""The geofence in flight (commander/fence_monitor.py), closed loop on vehicle time: the lead's Vehicle
(plant + firmware in lockstep) with the Commander as its setpoint source, as in
test_commander_flight.py; and through MAVLink on the in-memory Session for
DO_FENCE_ENABLE, FENCE_STATUS and SYS_STATUS's geofence bits.  Each test asserts what the
vehicle did: the mode it flew, the STATUSTEXTs, where the breach was seen and where it ended.
"""
from __future__ import annotations

import math
import re

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.nav.mission import FENCE, Item
from support.flight import PHYSICS_HZ, Flight, HOME
from support.stack import Stack
from support.mavlink_fakes import of_type

M = mavlink
GEOFENCE = M.MAV_SYS_STATUS_GEOFENCE
ALT, CIRCLE, ITEMS = 1, 2, 4


def breach_texts(f) -> list[str]:
    return [t for _, t in f.texts if t.startswith("Fence breach:")]


class FenceFlight(Flight):
    """Flight, stepped one physics tick at a time so that the commander's texts and mode
    changes are seen at the tick they happen (vehicle time), and so is the first tick at
    which the TRUE position (the plant's) is beyond a given fence line."""

    def __init__(self, line=None, **params):
        self.texts: list[tuple[float, str]] = []          # (t_s, STATUSTEXT)
        self.modes: list[tuple[float, bool, str]] = []    # (t_s, armed, mode), changes only
        self.line = line              # f(ned) -> True once the vehicle is beyond the fence
        self.t_cross_s = None         # first vehicle time it was
        self.track: list[tuple[float, tuple]] = []        # (t_s, true NED) at 10 Hz
        super().__init__(**params)

    def run(self, seconds: float, until=None) -> bool:
        v, c = self.vehicle, self.c
        for _ in range(int(round(seconds * PHYSICS_HZ))):
            if self.sticks is not None and v.t_us % 40_000 == 0:
                c.manual_control(*self.sticks)
            v.step()
            self.texts += [(self.t_s, text) for _, text in c.pop_messages()]
            if not self.modes or self.modes[-1][1:] != (c.armed, c.mode):
                self.modes.append((self.t_s, c.armed, c.mode))
            if self.line is not None and self.t_cross_s is None and self.line(self.ned()):
                self.t_cross_s = self.t_s
            if v.t_us % 100_000 == 0:
                s = c.status()
                self.log.append((self.t_s, s))
                self.track.append((self.t_s, self.ned()))
                if until is not None and until(s):
                    return True
        return until is None

    def sequence(self):
        return [(armed, mode) for _, armed, mode in self.modes]

    def text_time(self, words: str) -> float | None:
        return next((t for t, text in self.texts if words in text), None)

    def fly_until_disarmed(self, seconds: float = 90.0) -> None:
        assert self.run(seconds, until=lambda s: not s.armed), (self.sequence(), self.texts)
        assert self.vehicle.plant.on_ground


def up(ned) -> float:
    return -ned[2]


def horizontal(ned) -> float:
    return math.hypot(ned[0], ned[1])


def fence_item(command: int, n: float, e: float, p1: float) -> Item:
    lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
    return Item(command, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, p1, 0.0, 0.0, 0.0, lat, lon, 0.0)


# --- 1. the altitude fence: RTL, LAND, report only ---------------------------------------------

def _altitude_flight(action: int, target_ned=(0.0, 0.0, -15.0), **params) -> FenceFlight:
    f = FenceFlight(line=lambda ned: up(ned) >= 10.0, FENCE_ENABLE=1, FENCE_TYPE=ALT,
                    FENCE_ALT_MAX=10.0, FENCE_ACTION=action, LAND_ALT_LOW_M=2.0, **params)
    f.takeoff(5.0)
    assert f.c.set_position_target(target_ned, None, None, None, None) is None
    return f


def test_altitude_breach_rtl_names_the_altitude_and_lands_at_home():
    # WP_ACC_Z 2.5 m/s^2: braking the climb within 1.5 m of the line (ArduCopter's default
    # WPNAV_ACCEL_Z, 1 m/s^2, brakes 3 m above it)
    f = _altitude_flight(1, WP_ACC_Z=2.5)
    f.fly_until_disarmed()
    assert f.sequence() == [(False, "STABILIZE"), (True, "GUIDED"), (True, "RTL"), (False, "RTL")]
    t_breach = f.text_time("Fence breach:")
    assert [t for _, t in f.texts if t.startswith("Fence breach:")] == \
        ["Fence breach: altitude 10.0 m, max 10 m: RTL"]
    assert f.modes[2][0] == t_breach                        # RTL at the tick of the text
    # seen within one position-loop period of the true crossing
    delay = t_breach - f.t_cross_s
    assert 0.0 <= delay < 0.05, delay
    # braked just above the line; RTL stayed below the fence (RTL_ALT_M 15 m is capped at
    # FENCE_ALT_MAX - 2 FENCE_MARGIN = 6 m) and the breach cleared on the way down, at
    # FENCE_MARGIN inside, before the return
    assert max(up(p) for _, p in f.track) < 11.5
    t_clear = f.text_time("Fence breach cleared")
    assert t_breach < t_clear < f.text_time("RTL: home reached")
    at_clear = next(p for t, p in f.track if t >= t_clear)
    assert 7.7 < up(at_clear) < 8.0, at_clear
    assert max(up(p) for t, p in f.track if t >= t_clear) < 8.0
    assert min(up(p) for t, p in f.track if t_clear < t < f.text_time("RTL: home reached")) > 5.7
    assert horizontal(f.ned()) < 1.0
    s = f.c.status()
    assert s.fence_breaches == 0 and s.fence_breach_count == 1
    # (the texts are stamped after the physics tick; the commander's sample was before it)
    assert s.fence_breach_time_us == pytest.approx(t_breach * 1e6, abs=1e6 / PHYSICS_HZ)


def test_altitude_breach_land_lands_where_it_is():
    f = _altitude_flight(2, target_ned=(12.0, 6.0, -15.0), WP_SPD_UP=2.0)
    f.fly_until_disarmed()
    assert f.sequence() == [(False, "STABILIZE"), (True, "GUIDED"), (True, "LAND"), (False, "LAND")]
    t_breach = f.text_time("Fence breach: altitude")
    assert f.text_time("Fence breach: altitude 10.0 m, max 10 m: LAND") == t_breach
    at_breach = next(p for t, p in f.track if t >= t_breach)
    assert horizontal(at_breach) > 3.0                      # it was on its way out
    assert math.dist(f.ned()[:2], at_breach[:2]) < 1.5      # and landed there, not at home
    assert 0.0 <= t_breach - f.t_cross_s < 0.05


def test_altitude_breach_report_only_keeps_the_mode_and_the_sys_status_enabled_bit_clear():
    f = _altitude_flight(0)
    assert f.run(20.0, until=lambda s: up(s.pos_ned_m) > 14.8)
    f.run(2.0)
    assert f.sequence() == [(False, "STABILIZE"), (True, "GUIDED")]
    assert [t for _, t in f.texts if "Fence" in t] == ["Fence breach: altitude 10.0 m, max 10 m (report only)"]
    s = f.c.status()
    assert s.mode == "GUIDED" and s.fence_breaches == ALT and s.fence_breach_count == 1
    assert s.fence_report_only and s.fence_enabled
    from firmware_sim.mavlink.telemetry import sys_status
    st = sys_status(s, True, 0, 0)
    assert st.onboard_control_sensors_present & GEOFENCE
    assert not st.onboard_control_sensors_enabled & GEOFENCE        # report only: not enabled
    assert not st.onboard_control_sensors_health & GEOFENCE         # but breached
    # back down: cleared FENCE_MARGIN inside, still GUIDED
    f.c.set_position_target((0.0, 0.0, -5.0), None, None, None, None)
    assert f.run(20.0, until=lambda s: s.fence_breaches == 0)
    assert up(f.ned()) < 8.05
    assert f.texts[-1][1] == "Fence breach cleared" and f.c.mode == "GUIDED"


def _braking_m(f) -> float:
    """The stopping distance from WP_SPD at WP_ACC (the RTL's hold brakes at that)."""
    return f.params["WP_SPD"] ** 2 / (2.0 * f.params["WP_ACC"])


# --- 2. the circle about home --------------------------------------------------------------------

def test_circle_breach_at_the_radius_then_rtl_home():
    f = FenceFlight(line=lambda ned: horizontal(ned) >= 30.0, FENCE_ENABLE=1, FENCE_TYPE=CIRCLE,
                    FENCE_RADIUS=30.0, RTL_ALT_M=8.0, LAND_ALT_LOW_M=2.0)
    f.takeoff(5.0)
    f.c.set_position_target((40.0, 0.0, -5.0), None, None, None, None)
    f.fly_until_disarmed(120.0)
    assert f.sequence() == [(False, "STABILIZE"), (True, "GUIDED"), (True, "RTL"), (False, "RTL")]
    t_breach = f.text_time("Fence breach:")
    assert f.text_time("Fence breach: 30.") == t_breach
    assert re.fullmatch(r"Fence breach: 30\.\d m from home, max 30 m: RTL", breach_texts(f)[-1])
    assert 0.0 <= t_breach - f.t_cross_s < 0.05
    out = max(horizontal(p) for _, p in f.track)
    assert 30.0 < out < 30.0 + _braking_m(f) + 0.5, out      # braked, never near 40 m
    assert f.text_time("Fence breach cleared") > t_breach
    assert horizontal(f.ned()) < 1.0


# --- 3. fence items: an inclusion polygon, an exclusion circle ----------------------------------

SQUARE = [(20.0, -20.0), (20.0, 20.0), (-20.0, 20.0), (-20.0, -20.0)]      # NED n, e


def _items_flight(items, target_ned, line):
    f = FenceFlight(line=line, FENCE_ENABLE=1, FENCE_TYPE=ITEMS, RTL_ALT_M=8.0, LAND_ALT_LOW_M=2.0)
    f.c.mission.replace(FENCE, items)
    assert f.c.fence().zones and f.c.fence().invalid is None
    f.takeoff(5.0)
    f.c.set_position_target(target_ned, None, None, None, None)
    f.fly_until_disarmed(120.0)
    return f


def test_inclusion_polygon_crossed_rtl():
    vertex = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    items = [fence_item(vertex, n, e, 4) for n, e in SQUARE]
    f = _items_flight(items, (30.0, 5.0, -5.0), line=lambda ned: ned[0] >= 20.0)
    assert f.sequence() == [(False, "STABILIZE"), (True, "GUIDED"), (True, "RTL"), (False, "RTL")]
    t_breach = f.text_time("Fence breach:")
    assert f.text_time("Fence breach: outside inclusion polygon (item 0): RTL") == t_breach
    assert 0.0 <= t_breach - f.t_cross_s < 0.05
    assert max(p[0] for _, p in f.track) < 20.0 + _braking_m(f) + 0.5
    assert horizontal(f.ned()) < 1.0


def test_exclusion_circle_entered_rtl():
    # the polygon around home and, inside it, a no-fly circle of 4 m at 12 m east
    vertex = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    items = [fence_item(vertex, n, e, 4) for n, e in SQUARE]
    items.append(fence_item(M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 0.0, 12.0, 4.0))
    f = _items_flight(items, (0.0, 18.0, -5.0), line=lambda ned: math.dist(ned[:2], (0.0, 12.0)) <= 4.0)
    assert f.sequence() == [(False, "STABILIZE"), (True, "GUIDED"), (True, "RTL"), (False, "RTL")]
    t_breach = f.text_time("Fence breach:")
    assert f.text_time("Fence breach: inside exclusion circle (item 4): RTL") == t_breach
    assert 0.0 <= t_breach - f.t_cross_s < 0.05
    at = next(p for t, p in f.track if t >= t_breach)
    assert 7.5 < at[1] < 9.0, at                              # at the circle's edge, 8 m east
    assert f.text_time("Fence breach cleared") > t_breach   # left it on the way home
    assert horizontal(f.ned()) < 1.0


# --- 4. the pilot's recovery -----------------------------------------------------------------

def _circle_breached(**params) -> FenceFlight:
    f = FenceFlight(FENCE_ENABLE=1, FENCE_TYPE=CIRCLE, FENCE_RADIUS=30.0, RTL_ALT_M=8.0,
                    LAND_ALT_LOW_M=2.0, **params)
    f.takeoff(5.0)
    f.c.set_position_target((40.0, 0.0, -5.0), None, None, None, None)
    assert f.run(20.0, until=lambda s: s.mode == "RTL")
    return f


def test_recovery_guided_back_inside_no_action_then_cleared_at_the_margin():
    f = _circle_breached()
    assert f.c.set_mode("GUIDED") is None                   # the pilot takes over, outside
    f.run(0.1)
    t_pilot = f.modes[-1][0]
    assert f.text_time("Fence: GUIDED during the breach, no fence action for 10 s") == t_pilot
    assert f.c.status().fence_breaches == CIRCLE
    f.c.set_position_target((15.0, 0.0, -5.0), None, None, None, None)
    assert f.run(20.0, until=lambda s: s.fence_breaches == 0)
    t_clear = f.text_time("Fence breach cleared")
    assert t_clear - t_pilot < f.params["FENCE_RECOVER_S"]
    # cleared FENCE_MARGIN (2 m) inside the 30 m circle, within a 10 Hz sample at 5 m/s
    assert 27.3 < horizontal(f.ned()) < 28.0
    f.run(5.0)
    assert [m for _, _, m in f.modes][-2:] == ["RTL", "GUIDED"]          # never taken over
    # leaving again later is a new breach and acts again
    f.c.set_position_target((40.0, 0.0, -5.0), None, None, None, None)
    assert f.run(20.0, until=lambda s: s.mode == "RTL")
    assert f.c.status().fence_breach_count == 2
    assert re.fullmatch(r"Fence breach: 30\.\d m from home, max 30 m: RTL", breach_texts(f)[-1])


def test_recovery_pilot_staying_outside_is_not_taken_over_until_the_backup_fence():
    f = _circle_breached(FENCE_BACKUP_M=10.0)
    assert f.c.set_mode("GUIDED") is None
    f.c.set_position_target((34.0, 0.0, -5.0), None, None, None, None)
    f.run(f.params["FENCE_RECOVER_S"] + 5.0)                # past the recovery time
    assert f.c.mode == "GUIDED" and f.c.status().fence_breaches == CIRCLE
    assert 33.5 < horizontal(f.ned()) < 34.5
    # ten metres (FENCE_BACKUP_M) beyond where it breached: a new breach, RTL
    f.line = lambda ned: horizontal(ned) >= 40.0
    f.c.set_position_target((50.0, 0.0, -5.0), None, None, None, None)
    assert f.run(20.0, until=lambda s: s.mode == "RTL")
    t_backup = f.modes[-1][0]
    assert f.t_cross_s is not None and 0.0 <= t_backup - f.t_cross_s < 0.15
    assert re.fullmatch(r"Fence breach: 40\.\d m from home, max 30 m: RTL", breach_texts(f)[-1])
    assert f.c.status().fence_breach_count == 2
    f.fly_until_disarmed(120.0)
    assert horizontal(f.ned()) < 1.0


def test_recovery_new_breach_inside_the_window_acts_after_it():
    f = _circle_breached(FENCE_BACKUP_M=5.0, FENCE_RECOVER_S=6.0)
    assert f.c.set_mode("GUIDED") is None
    f.run(0.05)
    t_pilot = f.modes[-1][0]
    f.c.set_position_target((45.0, 0.0, -5.0), None, None, None, None)     # beyond the backup
    assert f.run(10.0, until=lambda s: s.mode == "RTL")
    t_rtl = f.modes[-1][0]
    assert any(t.endswith(": RTL after the recovery time") for _, t in f.texts)
    assert t_rtl - t_pilot == pytest.approx(6.0, abs=0.05)                # FENCE_RECOVER_S


# --- 5. disabling; DO_FENCE_ENABLE, FENCE_STATUS and SYS_STATUS through MAVLink ------------------

def test_disabling_the_fence_clears_the_breach():
    f = _altitude_flight(0)
    assert f.run(20.0, until=lambda s: s.fence_breaches)
    assert f.c.fence_enable(False) is None
    f.run(0.1)
    s = f.c.status()
    assert f.params["FENCE_ENABLE"] == 0 and not s.fence_enabled and s.fence_breaches == 0
    f.run(5.0)                                              # at 15 m now: no new breach
    assert up(f.ned()) > 14.0 and f.c.status().fence_breach_count == 1
    assert f.c.mode == "GUIDED"
    # enabled again up there: a new breach at once (armed, in the air)
    assert f.c.fence_enable(True) is None
    f.run(0.1)
    assert f.c.status().fence_breaches == ALT and f.c.status().fence_breach_count == 2


def _set(s, **params):
    for k, v in params.items():
        s.session.params.set(k, v)


def test_do_fence_enable_and_fence_status_through_mavlink():
    s = Stack()
    _set(s, FENCE_TYPE=ALT, FENCE_ALT_MAX=10.0, FENCE_ACTION=1)
    out = s.run(2.0)
    assert not of_type(out, "FENCE_STATUS")                 # disabled: not sent
    st = s.last["SYS_STATUS"]
    assert st.onboard_control_sensors_present & GEOFENCE
    assert not st.onboard_control_sensors_enabled & GEOFENCE
    ack, out = s.cmd(M.MAV_CMD_DO_FENCE_ENABLE, 2)
    assert ack.result == M.MAV_RESULT_DENIED
    assert "fence enable: param1 must be 0 or 1" in [m.text for m in of_type(out, "STATUSTEXT")]
    assert s.session.params["FENCE_ENABLE"] == 0
    ack, out = s.cmd(M.MAV_CMD_DO_FENCE_ENABLE, 1)
    assert ack.result == M.MAV_RESULT_ACCEPTED and s.session.params["FENCE_ENABLE"] == 1
    out = s.run(2.0)
    fs = of_type(out, "FENCE_STATUS")
    assert fs and fs[-1].breach_status == 0 and fs[-1].breach_count == 0
    assert fs[-1].breach_type == M.FENCE_BREACH_NONE
    assert s.last["SYS_STATUS"].onboard_control_sensors_enabled & GEOFENCE
    assert s.last["SYS_STATUS"].onboard_control_sensors_health & GEOFENCE
    # fly through the ceiling: RTL, and FENCE_STATUS shows the breach
    c = s.session.commander
    assert c.set_mode("GUIDED") is None and c.arm() is None and c.takeoff(5.0) is None
    s.run(6.0)
    c.set_position_target((0.0, 0.0, -15.0), None, None, None, None)
    out = s.run(6.0)
    texts = [m.text for m in of_type(out, "STATUSTEXT")]
    assert "Fence breach: altitude 10.0 m, max 10 m: RTL" in texts
    assert s.last["HEARTBEAT"].custom_mode == 6                        # ArduCopter RTL
    fs = of_type(out, "FENCE_STATUS")[-1]
    assert fs.breach_status == 1 and fs.breach_count == 1
    assert fs.breach_type == M.FENCE_BREACH_MAXALT
    assert fs.breach_time == c.status().fence_breach_time_us // 1000
    assert not s.last["SYS_STATUS"].onboard_control_sensors_health & GEOFENCE
    # DO_FENCE_ENABLE 0 in the breach: cleared, FENCE_STATUS stops
    ack, _ = s.cmd(M.MAV_CMD_DO_FENCE_ENABLE, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED and s.session.params["FENCE_ENABLE"] == 0
    out = s.run(2.0)
    assert not of_type(out, "FENCE_STATUS")
    assert s.last["SYS_STATUS"].onboard_control_sensors_health & GEOFENCE
    assert not s.last["SYS_STATUS"].onboard_control_sensors_enabled & GEOFENCE
    assert c.status().fence_breaches == 0 and c.mode == "RTL"          # the RTL goes on
    assert s.ep.handler_errors == 0 and s.ep.build_errors == 0
