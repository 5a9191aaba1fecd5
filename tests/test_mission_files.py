"""Mission files: --params FILE keeps the mission in FILE.mission (QGC WPL 110) across
restarts and reboots; --mission loads WPL 110 and .plan; a WPL file with home at item 0
flown in AUTO on the lockstep vehicle, every waypoint reached within its radius."""
from __future__ import annotations

import json
import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from mavquad.host.session import Session
from support.mission_client import home_first_rows, started_without, upload, wpl_text
from support.stack import MissionStack as Stack, fly, item, ll

M = mavlink


def test_params_file_keeps_the_mission(tmp_path):
    parm = str(tmp_path / "v.parm")
    s = Stack()
    s.session = Session([], params_path=parm)
    s.ep, s.vehicle = s.session.endpoint, s.session.vehicle
    items = [item(0, 10.0, 0.0), item(1, 10.0, 10.0, frame=3)]
    assert upload(s, items)[0].type == M.MAV_MISSION_ACCEPTED
    s.session._housekeeping()
    text = open(parm + ".mission").read()
    assert text.startswith("QGC WPL 110") and len(text.strip().splitlines()) == 3
    assert s.cmd(246, 1)[0].result == M.MAV_RESULT_ACCEPTED                 # reboot: kept
    assert len(s.session.commander.mission.mission) == 2
    s.session.close()
    again = Session([], params_path=parm)
    got = again.commander.mission.mission
    assert [(i.command, i.frame) for i in got] == [(16, 6), (16, 3)]
    assert got[0].x == pytest.approx(ll(10.0, 0.0)[0] * 1e-7, abs=1e-7)
    again.close()
    # a cleared mission is stored empty
    again = Session([], params_path=parm)
    again.commander.mission.clear(0)
    again._housekeeping()
    again.close()
    assert Session([], params_path=parm).commander.mission.mission == []


def test_mission_option_wpl_plan_and_bad_files(tmp_path):
    rows, _ = home_first_rows()
    wpl = tmp_path / "m.waypoints"
    wpl.write_text(wpl_text(rows))
    s = Session([], mission_path=str(wpl))
    assert len(s.commander.mission.mission) == 6 and s.commander.mission.current == 1
    assert any("6 mission items" in w for w in s.warnings)
    plan = tmp_path / "m.plan"
    plan.write_text(json.dumps({"fileType": "Plan", "version": 1, "mission": {"items": [
        {"type": "SimpleItem", "command": 22, "frame": 3, "params": [0, 0, 0, None, 0, 0, 5],
         "autoContinue": True},
        {"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, None, 47.3979, 8.5456, 5],
         "autoContinue": True}]}}))
    s = Session([], mission_path=str(plan))
    m = s.commander.mission.mission
    # seq 0 is home's slot in the ardupilot profile: the planned home goes there (QGC does so)
    assert [i.command for i in m] == [16, 22, 16] and math.isnan(m[1].p4)
    bad = tmp_path / "bad.waypoints"
    bad.write_text(wpl_text([(0, 1, 3, 31, 0, 0, 0, 0, 47.39, 8.54, 10, 1)]))   # LOITER_TO_ALT
    # a --mission file the vehicle cannot take: reported (FILE:LINE), kept as FILE.bad, the
    # vehicle starts without it (issue 13 part 3; it stopped the start before)
    started_without(bad, "bad.waypoints:2: mission item 0: command 31 not supported")
    junk = tmp_path / "junk.txt"
    junk.write_text("hello\n")
    started_without(junk, "junk.txt:1: neither QGC WPL 110 nor a .plan")
    survey = tmp_path / "s.plan"
    survey.write_text(json.dumps({"fileType": "Plan", "mission": {"items": [
        {"type": "ComplexItem", "complexItemType": "survey"}]}}))
    started_without(survey, "survey")



def test_wpl_home_at_item_0_flown_in_auto(tmp_path):
    rows, pts = home_first_rows()
    wpl = tmp_path / "m.waypoints"
    wpl.write_text(wpl_text(rows))
    s = Stack()
    s.session = Session([], mission_path=str(wpl))
    s.ep, s.vehicle = s.session.endpoint, s.session.vehicle
    s.run(1.0)
    c = s.session.commander
    # ArduCopter users take off first, then AUTO
    assert s.cmd(176, 1, 4)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(22, 0, 0, 0, 0, 0, 0, 4.0)[0].result == M.MAV_RESULT_ACCEPTED
    s.run(6.0)
    assert s.cmd(176, 1, 3)[0].result == M.MAV_RESULT_ACCEPTED
    reached, _ = fly(s, 150.0, until=lambda: not c.armed)
    assert [seq for seq, _ in reached] == [1, 2, 3, 4, 5]
    for (seq, pos), (la, lo) in zip(reached[1:4], pts):
        n, e = [(a, b) for a, b in [(15.0, 0.0), (15.0, 15.0), (0.0, 15.0)]][seq - 2]
        assert math.dist(pos, (n, e, -8.0)) < 1.5, seq
    assert not c.armed
    e = c.sample.estimate
    assert math.hypot(e.x_m, e.y_m) < 1.0
