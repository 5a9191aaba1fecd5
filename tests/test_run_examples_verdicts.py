"""tools/run_examples.py's verdicts, on made-up vehicle records (no program, no vehicle): a
program's own expectation (orbit radius and height, a target reached, a mode flown), the
programs that run until Ctrl-C, and the ones that leave the vehicle hovering."""
from __future__ import annotations

import importlib.util
import math
import pathlib
import sys

spec = importlib.util.spec_from_file_location(
    "run_examples", pathlib.Path(__file__).parent.parent / "tools" / "run_examples.py")
rx = importlib.util.module_from_spec(spec)
sys.modules.setdefault("run_examples", rx)          # dataclasses look their module up
spec.loader.exec_module(rx)

LAT, LON = 47.398, 8.545
R_EARTH = 6_378_137.0


def _at(n, e):
    return (LAT + math.degrees(n / R_EARTH),
            LON + math.degrees(e / (R_EARTH * math.cos(math.radians(LAT)))))


def _record(track, armed_end=False, landed_end=True):
    return {"armed": True, "max_alt_m": max(p[4] for p in track), "end_armed": armed_end,
            "end_landed": landed_end, "modes": [], "track": track}


def _circle(radius, height, mode="ORBIT", n=60):
    out = []
    for i in range(n):
        a = 2 * math.pi * i / n
        out.append((float(i), mode, *_at(radius * math.cos(a), radius * math.sin(a)), height))
    return out


def test_orbit_check_passes_the_circle_flown_and_fails_the_wrong_height():
    approach = [(0.0, "TAKEOFF", *_at(-30.0, 0.0), 2.5)]
    ok = _record(approach + _circle(10.0, 10.0))
    assert rx.orbit_check(LAT, LON, 10.0, 10.0)(ok) is None
    high = _record(approach + _circle(10.0, 150.0))
    assert "height" in rx.orbit_check(LAT, LON, 10.0, 10.0)(high)
    wide = _record(approach + _circle(14.0, 10.0))
    assert rx.orbit_check(LAT, LON, 10.0, 10.0)(wide) == "never on the circle"
    assert rx.orbit_check(LAT, LON, 10.0, 10.0)(_record(approach)) == "never in Orbit"


def test_reach_check():
    lat, lon = _at(40.0, -20.0)
    there = _record([(0.0, "LOITER", *_at(0.0, 0.0), 5.0), (9.0, "LOITER", lat, lon, 20.2)])
    assert rx.reach_check(lat, lon, 20.0)(there) is None
    short = _record([(0.0, "LOITER", *_at(0.0, 0.0), 5.0), (9.0, "LOITER", *_at(30.0, -15.0), 20.0)])
    assert rx.reach_check(lat, lon, 20.0)(short).startswith("target not reached")


def test_endless_program_stopped_by_us_is_judged_by_the_vehicle():
    ex = rx.Example(flies=True, lands=False, endless_s=60.0, check=rx.mode_check("POSCTL", 40.0))
    flying = _record([(float(t), "POSCTL", *_at(0.0, 0.0), 3.0) for t in range(61)],
                     armed_end=True, landed_end=False)
    assert rx.verdict(ex, "stopped", flying) == "OK"
    brief = _record([(float(t), "POSCTL", *_at(0.0, 0.0), 3.0) for t in range(10)],
                    armed_end=True, landed_end=False)
    assert rx.verdict(ex, "stopped", brief).startswith("FAIL (only 9 s")
    # a program that is not endless and was stopped by its timeout fails
    assert rx.verdict(rx.FLY, "timeout", flying) == "FAIL (exit timeout)"


def test_hovering_programs_must_leave_the_vehicle_armed():
    rec = _record([(0.0, "LOITER", *_at(0.0, 0.0), 4.0)], armed_end=False, landed_end=True)
    assert rx.verdict(rx.HOVERS, 0, rec).startswith("FAIL (the vehicle should still be flying")
    rec["end_armed"], rec["end_landed"] = True, False
    assert rx.verdict(rx.HOVERS, 0, rec) == "OK"


def test_every_program_in_the_tables_is_run_or_skipped_once():
    assert not set(rx.MAVSDK_GRPC) & set(rx.MAVSDK_GRPC_SKIPPED)
    assert "offboard_from_csv/offboard_from_csv.py" in rx.MAVSDK_GRPC
