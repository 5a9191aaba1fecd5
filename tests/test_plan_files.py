"""QGC .plan files whole (mission, geofence, rally points, planned home) in `run --mission`
and `mission check`; the mission, fence and rally kept beside --params (atomic, a bad
stored file kept as .bad); QGC WPL 110 read with line numbers and bound to mavwp."""
from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner
from pymavlink import mavwp
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.nav.mission import FENCE, MISSION, RALLY, Item
from mavquad.cli import main
from mavquad.host.session import Session
from mavquad.io.mission_file import MissionFileError, read_checked, read_mission_file
from mavquad.io.wpl_file import format_wpl, parse_wpl
from support.mission_client import download, started_without
from support.stack import MissionStack

M = mavlink
HOME = (46.5, 7.5, 600.0)          # the plan's planned home, far from the default home


def at(n, e):
    lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
    return [lat, lon]


def simple(command, frame=3, params=(0, 0, 0, None, 0, 0, 0), jump_id=None):
    it = {"type": "SimpleItem", "command": command, "frame": frame, "autoContinue": True,
          "params": list(params)}
    if jump_id is not None:
        it["doJumpId"] = jump_id
    return it


def plan_doc(items=None, fence=True, rally=True):
    items = items if items is not None else [
        simple(22, params=(0, 0, 0, None, 0, 0, 10), jump_id=1),
        simple(16, params=(0, 0, 0, None, *at(40, 0), 10), jump_id=2),
        {"type": "ComplexItem", "complexItemType": "survey", "TransectStyleComplexItem": {"Items": [
            simple(16, params=(0, 0, 0, None, *at(40, 20), 10), jump_id=3),
            simple(206, frame=2, params=(25, 0, 1, 0, 0, 0, 0), jump_id=4),
            simple(16, params=(0, 0, 0, None, *at(0, 20), 10), jump_id=5),
            simple(206, frame=2, params=(0, 0, 1, 0, 0, 0, 0), jump_id=6)]}},
        simple(177, frame=2, params=(2, 1, 0, 0, 0, 0, 0), jump_id=7),       # DO_JUMP to doJumpId 2
        simple(20, frame=2, params=(0, 0, 0, 0, 0, 0, 0), jump_id=8),
    ]
    doc = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
           "mission": {"version": 2, "items": items, "plannedHomePosition": list(HOME)}}
    if fence:
        doc["geoFence"] = {"version": 2, "breachReturn": [0, 0, 0],
                           "polygons": [{"inclusion": True, "version": 1, "polygon": [
                               at(-50, -50), at(100, -50), at(100, 100), at(-50, 100)]}],
                           "circles": [{"inclusion": False, "version": 1,
                                        "circle": {"center": at(20, 60), "radius": 10.0}}]}
    if rally:
        doc["rallyPoints"] = {"version": 2, "points": [[*at(30, 30), 15.0], [*at(-30, 0), 20.0]]}
    return doc


def write(tmp_path, doc, name="m.plan"):
    path = tmp_path / name
    path.write_text(json.dumps(doc, indent=2))
    return path


def test_plan_read_whole(tmp_path):
    mf = read_checked(write(tmp_path, plan_doc()))
    assert mf.home == HOME and mf.kind == "plan"
    assert [i.command for i in mf.mission] == [22, 16, 16, 16, 177, 20]     # camera items left out
    assert mf.mission[4].p1 == 1.0                  # doJumpId 2 is the item at index 1
    assert any("2 camera items left out" in n for n in mf.notes)
    fence = mf.items[FENCE]
    assert [i.command for i in fence] == [5001] * 4 + [5004]
    assert [i.p1 for i in fence] == [4.0] * 4 + [10.0]
    assert fence[0].x == pytest.approx(at(-50, -50)[0]) and fence[0].y == pytest.approx(at(-50, -50)[1])
    rally = mf.items[RALLY]
    assert [(i.command, i.frame, i.z) for i in rally] == [(5100, 3, 15.0), (5100, 3, 20.0)]


def test_run_mission_plan_loads_fence_rally_and_home_as_if_uploaded(tmp_path):
    path = write(tmp_path, plan_doc())
    s = MissionStack()
    s.session = Session([], mission_path=str(path))
    s.ep, s.vehicle = s.session.endpoint, s.session.vehicle
    try:
        assert s.session.home == HOME
        assert any("6 mission items, 5 fence items, 2 rally points" in w for w in s.session.warnings)
        fence = s.session.commander.fence()
        assert [z.name for z in fence.zones] == ["inclusion polygon (item 0)", "exclusion circle (item 4)"]
        # what a client downloads is what QGC would have uploaded
        got = download(s, M.MAV_MISSION_TYPE_FENCE)
        assert [(m.command, m.param1) for m in got] == [(5001, 4.0)] * 4 + [(5004, 10.0)]
        assert got[4].x == round(at(20, 60)[0] * 1e7) and got[4].y == round(at(20, 60)[1] * 1e7)
        rally = download(s, M.MAV_MISSION_TYPE_RALLY)
        assert [(m.command, m.frame, m.z) for m in rally] == [(5100, 3, 15.0), (5100, 3, 20.0)]
        # ardupilot: the planned home in seq 0's home slot (QGC's upload), DO_JUMP moved up one
        mission = download(s, M.MAV_MISSION_TYPE_MISSION)
        assert [m.command for m in mission] == [16, 22, 16, 16, 16, 177, 20]
        assert (mission[0].frame, mission[0].x, mission[0].y) == (0, round(HOME[0] * 1e7), round(HOME[1] * 1e7))
        assert mission[5].param1 == 2.0                     # doJumpId 2: the first waypoint, seq 2
    finally:
        s.session.close()
    px4 = Session([], mission_path=str(path), profile="px4")      # PX4 has no home item
    assert [i.command for i in px4.commander.mission.mission] == [22, 16, 16, 16, 177, 20]
    assert px4.commander.mission.mission[4].p1 == 1.0
    px4.close()
    explicit = Session([], mission_path=str(path), home=(47.0, 8.0, 400.0))   # --home wins
    assert explicit.home == (47.0, 8.0, 400.0)
    explicit.close()


@pytest.mark.parametrize("item, words", [
    ({"type": "ComplexItem", "complexItemType": "StructureScan"}, "StructureScan items are not supported"),
    ({"type": "ComplexItem", "complexItemType": "survey", "TransectStyleComplexItem": {}}, "survey"),
    ({"type": "Mystery"}, "'Mystery' items are not supported"),
    (simple(16, params=(0, 0, 0, "x", 1, 2, 3)), "is not a number"),
])
def test_plan_items_the_vehicle_cannot_take_are_reported_and_left_out(tmp_path, item, words):
    path = write(tmp_path, plan_doc(items=[simple(22, params=(0, 0, 0, None, 0, 0, 10)), item]))
    started_without(path, words)


def test_bad_fence_polygon_is_refused_with_the_file(tmp_path):
    doc = plan_doc()
    doc["geoFence"]["polygons"][0]["polygon"] = [at(0, 0), at(10, 0)]      # two vertices
    started_without(write(tmp_path, doc), "polygon at item 0: 2 vertices")


def test_mission_check_plan_reads_home_fence_and_rally(tmp_path):
    doc = plan_doc()
    doc["geoFence"]["circles"][0]["circle"]["center"] = at(40, 20)          # on a waypoint
    r = CliRunner().invoke(main, ["mission", "check", str(write(tmp_path, doc))])
    assert r.exit_code == 0, r.output
    assert f"from {HOME[0]:.7f} {HOME[1]:.7f}" in r.output
    assert "note: " in r.output and "camera items left out" in r.output
    assert "fence: inclusion polygon (item 0), exclusion circle (item 4)" in r.output
    assert "fence: item 3 is inside exclusion circle (item 4)" in r.output      # seq 0: home
    px4 = CliRunner().invoke(main, ["mission", "check", "--profile", "px4", str(write(tmp_path, doc))])
    assert "fence: item 2 is inside exclusion circle (item 4)" in px4.output
    assert "rally point 0:" in r.output and "42.4 m from home" in r.output
    doc["geoFence"]["polygons"][0]["polygon"] = [at(0, 0), at(10, 0)]
    bad = CliRunner().invoke(main, ["mission", "check", str(write(tmp_path, doc, "bad.plan"))])
    assert bad.exit_code == 1 and "refused:" in bad.output and "2 vertices" in bad.output


def test_mission_check_plan_with_planned_home_flies_from_it(tmp_path):
    """The review's case: a .plan whose planned home is 50 m south of its only waypoint."""
    doc = plan_doc(items=[simple(22, params=(0, 0, 0, None, 0, 0, 10)),
                          simple(16, params=(0, 0, 0, None, *at(50, 0), 10)),
                          simple(20, frame=2)], fence=False, rally=False)
    r = CliRunner().invoke(main, ["mission", "check", str(write(tmp_path, doc))])
    assert r.exit_code == 0, r.output
    h = float(r.output.split("path: horizontal ")[1].split(" m")[0])
    assert abs(h - 100.0) < 1.0                    # there and back, not 0 m


def test_wpl_bad_lines_are_reported_by_number(tmp_path):
    path = tmp_path / "m.waypoints"
    path.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.0\t8.0\t400\t1\n"
                    "1\t0\t3\t16\t0\t0\n"
                    "# a comment\n"
                    "2\t0\t3\tsixteen\t0\t0\t0\t0\t47.0\t8.0\t10\t1\n")
    with pytest.raises(MissionFileError) as e:
        read_mission_file(path)
    assert [line.split(": ")[0] for line in e.value.errors] == [f"{path}:3", f"{path}:5"]
    assert "expected 12 fields" in e.value.errors[0]


def test_wpl_written_is_read_back_by_mavwp_and_mavwp_files_by_us(tmp_path):
    items = [Item(16, 0, 0, 0, 0, 0, 47.39774212, 8.54559412, 488.0),
             Item(22, 3, 0, 0, 0, math.nan, 0, 0, 10.0),
             Item(178, 2, 1, 7.5, -1, 0, 0, 0, 0),
             Item(16, 3, 2.0, 1.0, 0, math.nan, 47.398, 8.546, 10.0, 0)]
    path = tmp_path / "m.waypoints"
    path.write_text(format_wpl(items))
    wp = mavwp.MAVWPLoader()
    assert wp.load(str(path)) == 4
    for i, it in enumerate(items):
        w = wp.wp(i)
        got = (w.command, w.frame, w.param1, w.param2, w.param3, w.param4, w.x, w.y, w.z, w.autocontinue)
        assert all((a == b) or (isinstance(a, float) and math.isnan(a) and math.isnan(b))
                   for a, b in zip(got, it)), (got, it)
    saved = tmp_path / "mavwp.waypoints"
    wp.save(str(saved))
    back, lines = parse_wpl(saved.read_text(), str(saved))
    assert [(b.command, b.frame, b.autocontinue) for b in back] == [(i.command, i.frame, i.autocontinue)
                                                                 for i in items]
    assert lines == [2, 3, 4, 5]


def test_mission_fence_and_rally_kept_beside_params_and_a_bad_one_kept_aside(tmp_path):
    parm = tmp_path / "v.parm"
    s = Session([], params_path=str(parm), mission_path=str(write(tmp_path, plan_doc())))
    s._housekeeping()
    s.close()
    for suffix in (".mission", ".fence", ".rally"):
        assert (tmp_path / f"v.parm{suffix}").read_text().startswith("QGC WPL 110\n")
    loader = mavwp.MAVWPLoader()        # the reader under MAVProxy's `fence load` (its QGC format)
    assert loader.load(str(tmp_path / "v.parm.fence")) == 5
    assert [loader.wp(i).command for i in range(5)] == [5001] * 4 + [5004]
    again = Session([], params_path=str(parm))
    store = again.commander.mission
    assert [len(store.items[t]) for t in (MISSION, FENCE, RALLY)] == [7, 5, 2]     # home at seq 0
    again.close()
    # a torn or edited stored file: reported by line, kept aside, the rest still loaded
    mission_file = tmp_path / "v.parm.mission"
    broken = mission_file.read_text().replace("\t22\t", "\tbad\t", 1)
    mission_file.write_text(broken)
    (tmp_path / ".v.parm.fence.5eadbeef.tmp").write_text("QGC WPL 110\n0\t1")
    third = Session([], params_path=str(parm))
    store = third.commander.mission
    assert [len(store.items[t]) for t in (MISSION, FENCE, RALLY)] == [0, 5, 2]
    assert any(w.startswith(f"stored mission not loaded: {mission_file}:3: ") for w in third.warnings), \
        third.warnings
    assert (tmp_path / "v.parm.mission.bad").read_text() == broken
    assert not (tmp_path / ".v.parm.fence.5eadbeef.tmp").exists()
    third._housekeeping()
    third.close()
    assert mission_file.read_text() == broken       # nothing changed: not written over


def test_mission_check_rtl_goes_to_the_plan_s_rally_point(tmp_path):
    """RTL 200 m north of home with a rally point 10 m from it: the estimate returns to
    the rally point (about 200 m there and 10 m back), not home (400 m)."""
    items = [simple(22, params=(0, 0, 0, None, 0, 0, 10)),
             simple(16, params=(0, 0, 0, None, *at(200, 0), 10)),
             simple(20, frame=2)]
    doc = plan_doc(items=items, fence=False, rally=False)
    home_r = CliRunner().invoke(main, ["mission", "check", str(write(tmp_path, doc))])
    doc["rallyPoints"] = {"version": 2, "points": [[*at(190, 0), 15.0]]}
    rally_r = CliRunner().invoke(main, ["mission", "check", str(write(tmp_path, doc, "r.plan"))])
    assert home_r.exit_code == 0 and rally_r.exit_code == 0, (home_r.output, rally_r.output)
    horizontal = lambda out: float(out.split("path: horizontal ")[1].split(" m")[0])   # noqa: E731
    assert abs(horizontal(home_r.output) - 400.0) < 2.0
    assert abs(horizontal(rally_r.output) - 210.0) < 2.0
