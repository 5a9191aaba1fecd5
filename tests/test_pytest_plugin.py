"""The pytest plugin from a test project of its own: a user's tests written to a temporary
directory and run by `python -m pytest` in a child process, with the plugin found through
its `pytest11` entry point only (nothing here loads it), serially and under xdist -n 2."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.blackbox

USER_TESTS = textwrap.dedent('''
    import os
    import pytest
    from pymavlink import mavutil

    AUTOPILOT = {"ardupilot": mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                 "px4": mavutil.mavlink.MAV_AUTOPILOT_PX4}[os.environ["EXPECT_PROFILE"]]


    def test_lockstep_takeoff(mavquad_lockstep):
        c = mavquad_lockstep
        hb = c.wait_heartbeat(timeout=5)
        assert hb.autopilot == AUTOPILOT                  # --mavquad-profile reached it
        c.advance(2.0)
        if hb.autopilot == mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
            c.set_mode("GUIDED")                          # PX4 arms in Hold, as it boots
        c.arducopter_arm()
        assert c.recv_match(type="HEARTBEAT", condition="HEARTBEAT.base_mode & 128",
                            blocking=True, timeout=5)


    def test_vehicle_heartbeat(mavquad_vehicle):
        assert mavquad_vehicle.speed == float(os.environ["EXPECT_SPEED"])
        c = mavutil.mavlink_connection(mavquad_vehicle.connection_string("pymavlink"),
                                       source_system=255)
        try:
            hb = c.wait_heartbeat(timeout=20)
            assert hb is not None and hb.autopilot == AUTOPILOT
        finally:
            c.close()


    @pytest.mark.mavquad(count=2)
    def test_fleet_each_vehicle_on_its_ports(mavquad_fleet):
        assert len(mavquad_fleet) == 2
        for k, v in enumerate(mavquad_fleet):
            c = mavutil.mavlink_connection(v.connection_string("pymavlink"), source_system=255)
            try:
                hb = c.wait_heartbeat(timeout=20)
                assert hb.get_srcSystem() == k + 1 and hb.autopilot == AUTOPILOT
            finally:
                c.close()


    @pytest.mark.mavquad(profile="px4")
    def test_marker_profile(mavquad_lockstep):
        assert mavquad_lockstep.wait_heartbeat(timeout=1).autopilot == mavutil.mavlink.MAV_AUTOPILOT_PX4


    def test_fails_and_keeps_its_tlog(mavquad_lockstep):
        mavquad_lockstep.advance(3.0)
        assert mavquad_lockstep.truth.altitude_m > 1.0, "USER FAILURE: still on the ground"


    @pytest.mark.mavquad(profile="bogus")
    def test_unknown_profile(mavquad_vehicle):
        pass
''')


def run_user_project(tmp_path, *args, profile="ardupilot", speed="1.0", name="user_project"):
    proj = tmp_path / name
    proj.mkdir()
    (proj / "test_user.py").write_text(USER_TESTS)
    env = {**os.environ, "EXPECT_PROFILE": profile, "EXPECT_SPEED": speed,
           "PYTEST_ADDOPTS": ""}
    env.pop("PYTEST_XDIST_WORKER", None)
    out = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q",
                          "--basetemp", str(tmp_path / f"{name}-tmp"), *args, str(proj)],
                         cwd=proj, env=env, capture_output=True, text=True, timeout=600)
    return out.returncode, out.stdout + out.stderr


def check_outcome(code, text):
    assert code == 1, text                                           # the two failures
    assert re.search(r"1 failed, 4 passed, 1 error", text), text
    # the failing test's tlog: named in its report, kept, not empty
    kept = re.findall(r"mavquad tlog kept: (\S+\.tlog)", text)
    assert len(kept) == 1 and os.path.getsize(kept[0]) > 1000, text
    assert "USER FAILURE" in text
    # the unknown profile: one clear line, no traceback into mavquad
    assert "mavquad: unknown profile 'bogus' (choose from ardupilot, px4)" in text, text
    assert "mavquad/api" not in text.split("test_unknown_profile")[1].split("====")[0], text
    # the passing tests' tlogs are gone: only the failing test's directory holds one
    base = os.path.dirname(os.path.dirname(kept[0]))
    tlogs = [os.path.join(d, f) for d, _, fs in os.walk(base) for f in fs if f.endswith(".tlog")]
    assert tlogs == [kept[0]], tlogs


def test_plugin_fixtures_options_marker_and_failure_report(tmp_path):
    code, text = run_user_project(tmp_path, "--mavquad-profile", "px4", "--mavquad-speed", "3",
                                  profile="px4", speed="3.0")
    check_outcome(code, text)


def test_plugin_under_xdist_two_workers(tmp_path):
    code, text = run_user_project(tmp_path, "-n", "2", "-v")
    assert "created: 2/2 workers" in text, text
    check_outcome(code, text)


def test_bad_option_is_one_clear_error(tmp_path):
    code, text = run_user_project(tmp_path, "--mavquad-profile", "inav")
    assert code == 4 and "invalid choice: 'inav' (choose from 'ardupilot', 'px4')" in text, text
    code, text = run_user_project(tmp_path, "--mavquad-speed", "0", name="second")
    assert code == 4 and "--mavquad-speed 0: out of range 0.01 .. 1000" in text, text
