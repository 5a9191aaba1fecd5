"""`mavquad mission check FILE`: WPL 110 and .plan files, refused items, malformed files,
the seq-0 rule per profile, and the path length and time estimate."""
from __future__ import annotations

import json
import re

import pytest
from click.testing import CliRunner
from pymavlink import mavwp
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from mavquad.cli import main

M = mavlink
HOME = (47.397742, 8.545594, 488.0)
SIDE_M = 50.0
SQUARE_NE = [(SIDE_M, 0.0), (SIDE_M, SIDE_M), (0.0, SIDE_M), (0.0, 0.0)]


def ll(n, e):
    lat, lon, _ = frames.global_from_ned(n, e, 0.0, *HOME)
    return lat, lon


def run(*args):
    return CliRunner().invoke(main, ["mission", "check", *map(str, args)])


def figure(text, pattern):
    m = re.search(pattern, text)
    assert m, text
    return float(m.group(1))


def write_wpl(path, rows):
    """rows: (frame, command, p1, p2, p4, lat, lon, alt); home item first as MAVProxy writes it."""
    lines = ["QGC WPL 110"]
    for seq, (frame, command, p1, p2, p4, lat, lon, alt) in enumerate(rows):
        lines.append(f"{seq}\t{int(seq == 0)}\t{frame}\t{command}\t{p1}\t{p2}\t0\t{p4}\t"
                     f"{lat:.8f}\t{lon:.8f}\t{alt}\t1")
    path.write_text("\n".join(lines) + "\n")
    return path


def square_rows(home_ne=(0.0, 0.0)):
    rows = [(0, 16, 0, 0, 0, *ll(*home_ne), HOME[2]), (3, 22, 0, 0, 0, 0.0, 0.0, 10.0)]
    rows += [(3, 16, 0, 0, 0, *ll(n, e), 10.0) for n, e in SQUARE_NE]
    rows.append((3, 21, 0, 0, 0, 0.0, 0.0, 0.0))
    return rows


def test_valid_wpl_written_by_mavwp(tmp_path):
    wp = mavwp.MAVWPLoader()
    mav = M.MAVLink(None)
    msgs = [(0, 16, *HOME), (3, 22, 0.0, 0.0, 10.0)] + [(3, 16, *ll(n, e), 10.0) for n, e in SQUARE_NE]
    for seq, (frame, cmd, lat, lon, alt) in enumerate(msgs):
        wp.add(mav.mission_item_encode(1, 1, seq, frame, cmd, 0, 1, 0, 0, 0, 0, lat, lon, alt))
    path = tmp_path / "square.waypoints"
    wp.save(str(path))
    r = run(path)
    assert r.exit_code == 0, r.output
    assert "NAV_TAKEOFF" in r.output and "GLOBAL_RELATIVE_ALT" in r.output
    assert "home (not flown)" in r.output and "item 0 is home" in r.output
    assert figure(r.output, r"estimated flight time ([\d.]+) s") > 0.0


def test_square_distance_and_time(tmp_path):
    r = run(write_wpl(tmp_path / "sq.waypoints", square_rows()))
    assert r.exit_code == 0, r.output
    horizontal = figure(r.output, r"horizontal ([\d.]+) m")
    total = figure(r.output, r"total ([\d.]+) m")
    assert abs(horizontal - 4 * SIDE_M) < 0.01 * 4 * SIDE_M
    assert abs(total - (4 * SIDE_M + 2 * 10.0)) < 0.01 * (4 * SIDE_M + 20.0)     # climb and land
    t = figure(r.output, r"estimated flight time ([\d.]+) s")
    assert 4 * SIDE_M / 5.0 < t < 4 * SIDE_M / 5.0 + 60.0                # WP_SPD 5 m/s + climb/land
    assert "lands" in r.output
    slow = run("--speed", "2.5", tmp_path / "sq.waypoints")
    assert figure(slow.output, r"estimated flight time ([\d.]+) s") > t + 35.0


def test_change_speed_and_hold_change_the_time(tmp_path):
    base = square_rows()
    # both at --speed 5 (WP_SPD), so that the DO_CHANGE_SPEED to 10 m/s speeds the legs up
    # (the ardupilot profile's default is ArduCopter's WPNAV_SPEED, 10 m/s, itself)
    fast = run("--speed", 5, write_wpl(tmp_path / "a.waypoints", base)).output
    rows = base[:2] + [(2, 178, 1, 10.0, 0, 0.0, 0.0, 0.0)] + base[2:]
    rows[4] = rows[4][:2] + (7.0,) + rows[4][3:]                              # hold 7 s
    r = run("--speed", 5, write_wpl(tmp_path / "b.waypoints", rows))
    assert r.exit_code == 0, r.output
    t0 = figure(fast, r"estimated flight time ([\d.]+) s")
    t1 = figure(r.output, r"estimated flight time ([\d.]+) s")
    assert figure(r.output, r"holds and delays ([\d.]+) s") == 7.0
    assert t1 - 7.0 < t0 - 8.0                  # 50 m legs at 10 m/s: 3 s less each


def test_seq0_rule_per_profile(tmp_path):
    path = write_wpl(tmp_path / "h.waypoints", square_rows(home_ne=(-30.0, 0.0)))
    at = "--home", ",".join(map(str, HOME))                  # the vehicle boots at HOME
    ardu = run(*at, path)
    px4 = run(*at, "--profile", "px4", path)
    assert ardu.exit_code == 0 and px4.exit_code == 0, (ardu.output, px4.output)
    assert "item 0 is flown" in px4.output and "home (not flown)" not in px4.output
    # ardupilot: home is item 0, 30 m south of the boot origin; px4 flies item 0 as a waypoint
    h_ardu = figure(ardu.output, r"horizontal ([\d.]+) m")
    h_px4 = figure(px4.output, r"horizontal ([\d.]+) m")
    assert abs(h_ardu - 4 * SIDE_M) < 2.0
    assert abs(h_px4 - (4 * SIDE_M + 60.0)) < 2.0             # 30 m south to item 0 and back
    bad = run("--home", "1,2", path)
    assert bad.exit_code == 2 and "--home" in bad.output


def write_plan(path, planned_home):
    items = [{"type": "SimpleItem", "command": 22, "frame": 3, "autoContinue": True,
              "params": [0, 0, 0, None, 0, 0, 10]}]
    items += [{"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": True,
               "params": [0, 0, 0, None, *ll(n, e), 10]} for n, e in SQUARE_NE]
    items.append({"type": "SimpleItem", "command": 20, "frame": 2, "autoContinue": True,
                  "params": [0, 0, 0, 0, 0, 0, 0]})
    doc = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
           "mission": {"version": 2, "items": items, "plannedHomePosition": list(planned_home)}}
    path.write_text(json.dumps(doc))
    return path


def test_plan_file(tmp_path):
    path = write_plan(tmp_path / "m.plan", HOME)
    r = run(path)
    assert r.exit_code == 0, r.output
    # ardupilot: the plan's planned home becomes seq 0 (QGC uploads it there), its items follow
    assert "item 0 is home" in r.output and "NAV_RETURN_TO_LAUNCH" in r.output
    assert abs(figure(r.output, r"horizontal ([\d.]+) m") - 4 * SIDE_M) < 0.01 * 4 * SIDE_M


def test_refused_items_exit_1_one_line_each(tmp_path):
    rows = square_rows()
    rows[3] = (3, 999) + rows[3][2:]                        # unsupported command
    rows[4] = (3, 16, 0, 0, 0, 95.0, 8.5, 10.0)             # latitude out of range
    r = run(write_wpl(tmp_path / "bad.waypoints", rows))
    assert r.exit_code == 1, r.output
    refused = [line for line in r.output.splitlines() if line.startswith("refused:")]
    assert refused == ["refused: mission item 3: command 999 not supported",
                       "refused: mission item 4: latitude/longitude out of range"]
    assert "Traceback" not in r.output


@pytest.mark.parametrize("text, name", [
    ("garbage\n", "x.waypoints"),
    ("QGC WPL 110\n0\t1\t0\t16\tzero\n", "short.waypoints"),
    ("{not json", "broken.plan"),
    (json.dumps({"fileType": "Plan", "mission": {"items": [{"type": "ComplexItem",
                                                             "complexItemType": "survey"}]}}), "survey.plan"),
    ("QGC WPL 110\n", "empty.waypoints"),
])
def test_malformed_file_is_a_clean_usage_error(tmp_path, text, name):
    path = tmp_path / name
    path.write_text(text)
    r = run(path)
    assert r.exit_code == 2, r.output
    assert "Error:" in r.output and "Traceback" not in r.output
    assert not isinstance(r.exception, Exception) or isinstance(r.exception, SystemExit)


def test_missing_file(tmp_path):
    r = run(tmp_path / "nope.waypoints")
    assert r.exit_code == 2 and "does not exist" in r.output


def test_plan_file_planned_home_is_where_the_vehicle_starts(tmp_path):
    """QGC's plannedHomePosition is the take-off point: 30 m south of the first waypoint
    adds the leg there and back to the path (not 0 m from a guessed home)."""
    south = (*ll(-30.0, 0.0), HOME[2])
    r = run(write_plan(tmp_path / "m.plan", south))
    assert r.exit_code == 0, r.output
    assert f"from {south[0]:.7f} {south[1]:.7f}" in r.output
    assert abs(figure(r.output, r"horizontal ([\d.]+) m") - (4 * SIDE_M + 60.0)) < 2.0
