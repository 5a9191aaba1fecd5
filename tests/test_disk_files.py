"""Files that survive kill -9 (issue 13 part 3): a MISSION_ACK means the items are on disk,
an acknowledged PARAM_SET is on disk within param_file.DURABLE_WITHIN_S, every kind of file
is whole after a kill -9 during its writes (tools/kill9.py, a short run here), and a
malformed file of any kind is reported FILE:LINE, kept as FILE.bad, and the vehicle starts
with what is valid."""
from __future__ import annotations

import importlib.util
import os
import pathlib
import sys
import random
import signal

import pytest
from pymavlink.dialects.v20 import all as mavlink

from mavquad.host.run_process import RunProcess
from support.mavlink_fakes import Rig, of_type
from support.mission_client import upload, wp

M = mavlink
ROOT = pathlib.Path(__file__).resolve().parent.parent


def _kill9():
    spec = importlib.util.spec_from_file_location("kill9", ROOT / "tools" / "kill9.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod            # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


# --- in process ---------------------------------------------------------------------------
def test_the_mission_ack_follows_the_save():
    rig = Rig()
    order = []
    store = rig.ep.missions.store

    def saver(mission_type):
        order.append(("saved", mission_type, len(store.items.get(mission_type, ()))))
        return None

    store.saver = saver
    ack, _ = upload(rig, [wp(0), wp(1, alt=20.0)])
    assert ack.type == M.MAV_MISSION_ACCEPTED and order == [("saved", 0, 2)]
    rig.send(rig.gcs.mav.mission_clear_all_encode(1, 1, M.MAV_MISSION_TYPE_ALL))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    assert order[-1] == ("saved", M.MAV_MISSION_TYPE_ALL, 0)


def test_a_mission_that_cannot_be_stored_is_not_acknowledged_accepted():
    rig = Rig()
    rig.ep.missions.store.saver = lambda mission_type: "disk full"
    ack, out = upload(rig, [wp(0), wp(1)])
    assert ack.type == M.MAV_MISSION_ERROR
    texts = [m.text for m in of_type(out + rig.poll(), "STATUSTEXT")]
    assert "mission not stored: disk full" in texts


def test_the_session_saves_before_the_ack(tmp_path):
    """Session wires MissionStore.saver to the plan store: the file is written during the
    handling of the last item, before any housekeeping."""
    from mavquad.host.session import Session
    from mavquad.io.mission_file import read_checked
    s = Session([], params_path=str(tmp_path / "v.parm"))
    try:
        t_us = 0
        gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
        items = [wp(0), wp(1, alt=25.0)]

        def send(msg):
            s.autopilot.handle(msg, (0, "gcs"), t_us)

        send(gcs.mission_count_encode(1, 1, len(items), 0))
        for it in items:
            seq, frame, command, p1, p2, p4, lat, lon, alt, mt = it
            send(gcs.mission_item_int_encode(1, 1, seq, frame, command, 0, 1, p1, p2, 0, p4, lat, lon, alt, mt))
        out = [m for m, _peer in s.autopilot.poll(t_us)]
        assert any(m.get_type() == "MISSION_ACK" and m.type == 0 for m in out)
        assert read_checked(tmp_path / "v.parm.mission").mission[1].z == 25.0
    finally:
        s.close()


# --- a `mavquad run` child ------------------------------------------------------------------
@pytest.mark.blackbox
@pytest.mark.parametrize("kind", ["params", "mission", "fence", "rally", "signing"])
def test_kill_9_during_writes_leaves_whole_files_and_loses_nothing_acknowledged(kind, tmp_path):
    k9 = _kill9()
    # params: whole files only here (the 1 s bound is wall time; the next test checks it on
    # vehicle time); the other kinds acknowledge after the write: nothing acknowledged lost
    tally = k9.run_kind(kind, 3, tmp_path, random.Random(7), bound_s=None)
    assert tally.starts_failed == 0, tally.notes
    assert tally.acked > 0
    assert (tally.torn, tally.lost, tally.temps) == (0, 0, 0), tally.notes


@pytest.mark.blackbox
def test_an_acknowledged_param_set_is_on_disk_within_the_bound(tmp_path):
    """PARAM_VALUE, then DURABLE_WITHIN_S of *vehicle* time (at 1x no more than wall time),
    then kill -9: the value is in the file (before: up to the once-a-second save lost it,
    and nothing bounded it)."""
    from mavquad.io.param_file import DURABLE_WITHIN_S, read_param_file
    k9 = _kill9()
    path = tmp_path / "v.parm"
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--params", str(path), "--quiet")
    try:
        c = k9._connect(rp.port(0))
        for value in (101.0, 102.0, 103.0):
            c.mav.param_set_send(1, 1, b"PSC_XY_IMAX", value, M.MAV_PARAM_TYPE_REAL32)
            assert k9._recv(c, "PARAM_VALUE", lambda m: m.param_id == "PSC_XY_IMAX" and m.param_value == value)
        t0 = k9._recv(c, "ATTITUDE", timeout=5).time_boot_ms
        assert k9._recv(c, "ATTITUDE", lambda m: m.time_boot_ms >= t0 + DURABLE_WITHIN_S * 1000 + 100,
                        timeout=10)
        os.kill(rp.proc.pid, signal.SIGKILL)
    finally:
        rp.stop(signal.SIGKILL)
    assert read_param_file(path)["PSC_XY_IMAX"] == 103.0


@pytest.mark.blackbox
def test_malformed_files_of_every_kind_are_reported_kept_and_the_vehicle_starts(tmp_path):
    params = tmp_path / "v.parm"
    params.write_text("PSC_XY_IMAX 7\nPSC_Z_IMAX lots\n")
    (tmp_path / "v.parm.mission").write_text("QGC WPL 110\n0\t1\t0\t16\n")
    (tmp_path / "v.parm.fence").write_text("QGC WPL 110\n0 0 0 5001 4 0 0 0 x 8.5 0 1\n")
    (tmp_path / "v.parm.rally").write_text("not a mission\n")
    given = tmp_path / "given.waypoints"
    given.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3\t8.5\t488\t1\n1\t0\t3\t16\n")
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--params", str(params), "--mission", str(given),
                    "--quiet")
    try:
        assert rp.alive() and rp.links, rp.stderr
    finally:
        code = rp.stop(signal.SIGTERM)
    err = rp.stderr
    assert code == 0 and "Traceback" not in err, err
    for where in (f"{params}:2", f"{params}.mission:2", f"{params}.fence:2", f"{params}.rally:1",
                  f"{given}:3"):
        assert where in err, (where, err)
    for name in ("v.parm.bad", "v.parm.mission.bad", "v.parm.fence.bad", "v.parm.rally.bad",
                 "given.waypoints.bad"):
        assert (tmp_path / name).exists(), name
    assert "v.parm:1" not in err                                   # the good line was used
