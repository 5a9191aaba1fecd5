"""The mission protocol in memory (the endpoint on a fake commander): upload, download,
retries and duplicates, clear, set current, the MISSION_ACK codes, bad input."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from support.mavlink_fakes import Rig, of_type
from support.mission_client import LAT, LON, download, requests, send_item, upload, wp

M = mavlink
NAN = math.nan


SQUARE = [wp(0, command=22, lat=0, lon=0)] + [wp(i, LAT + 1000 * i, LON) for i in range(1, 5)] \
    + [wp(5, 0, 0, 0.0, frame=2, command=20)]


def test_upload_then_download_gives_it_back():
    rig = Rig()
    ack, out = upload(rig, SQUARE)
    assert ack.type == M.MAV_MISSION_ACCEPTED and ack.target_system == 255
    assert [m.seq for m in requests(out)] == list(range(6))
    got = download(rig)
    assert [(m.seq, m.command, m.frame, m.x, m.y, m.z) for m in got[1:]] == \
        [(s, c, f, la, lo, pytest.approx(al)) for s, f, c, _, _, _, la, lo, al, _ in SQUARE[1:]]
    # seq 0 reads as home, whatever was uploaded there (AP_Mission::read_cmd_from_storage)
    home = got[0]
    assert (home.command, home.frame) == (M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL)
    assert (home.x, home.y) == (round(rig.commander.status().home_lat_deg * 1e7),
                                round(rig.commander.status().home_lon_deg * 1e7))
    plain = download(rig, request="MISSION_REQUEST")
    assert plain[1].x == pytest.approx((LAT + 1000) * 1e-7) and plain[1].get_type() == "MISSION_ITEM"
    mc = rig.ep.missions.mission_current(None)    # no command loaded yet: 0 (AP_Mission.h)
    assert (mc.seq, mc.total, mc.mission_state) == (0, 6, M.MISSION_STATE_NOT_STARTED)


def test_plain_mission_item_upload():
    rig = Rig()
    ack, _ = upload(rig, SQUARE, plain=True)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert download(rig)[2].x == pytest.approx(LAT + 2000, abs=50)     # float32 on the wire


@pytest.mark.parametrize("mission_type,command", [(1, 5001), (2, 5100)])
def test_fence_and_rally_stored_apart(mission_type, command):
    rig = Rig()
    items = [wp(i, LAT + i * 100, LON, 0.0, frame=0, command=command, p1=4, mission_type=mission_type)
             for i in range(4 if mission_type == 1 else 1)]
    assert upload(rig, items, mission_type)[0].type == M.MAV_MISSION_ACCEPTED
    assert len(download(rig, mission_type)) == len(items)
    assert download(rig, 0) == []
    # a mission command is not a fence item
    bad = [wp(0, mission_type=mission_type)]
    assert upload(rig, bad, mission_type)[0].type == M.MAV_MISSION_UNSUPPORTED


def test_unanswered_request_is_repeated_then_cancelled():
    rig = Rig()
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, 2, 0))
    assert requests(rig.poll())[0].seq == 0
    out = rig.run(0.6)
    assert [m.seq for m in requests(out)] == [0]     # one re-request per 0.5 s
    send_item(rig, SQUARE[0])
    assert requests(rig.poll())[0].seq == 1
    out = rig.run(3.5)
    assert [m.seq for m in requests(out)] == [1] * 5
    ack = of_type(out, "MISSION_ACK")[0]
    assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED and of_type(out, "STATUSTEXT")
    assert download(rig) == []                           # a broken upload changes nothing
    assert len(download(rig, request_first=True)) == 1   # seq 0 (home) is readable all the same


def test_duplicates_and_out_of_order_items():
    rig = Rig()
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, 3, 0))
    rig.poll()
    send_item(rig, SQUARE[0])
    assert requests(rig.poll())[0].seq == 1
    send_item(rig, SQUARE[0])                            # duplicate: ignored
    assert not rig.poll()
    send_item(rig, wp(2))                                # ahead of the request
    out = rig.poll()
    assert of_type(out, "MISSION_ACK")[0].type == M.MAV_MISSION_INVALID_SEQUENCE
    send_item(rig, SQUARE[1])
    assert requests(rig.poll())[0].seq == 2
    send_item(rig, wp(2))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    send_item(rig, wp(2))                                # our ACK was lost: answered again
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    assert len(download(rig)) == 3


@pytest.mark.parametrize("item,code", [
    (wp(0, command=31), M.MAV_MISSION_UNSUPPORTED),                 # LOITER_TO_ALT: not flown
    (wp(0, frame=10), M.MAV_MISSION_UNSUPPORTED_FRAME),             # terrain altitude
    (wp(0, alt=NAN), M.MAV_MISSION_INVALID_PARAM7),
    (wp(0, alt=1e9), M.MAV_MISSION_INVALID_PARAM7),
    (wp(0, lat=95 * 10 ** 7), M.MAV_MISSION_INVALID_PARAM5_X),
    (wp(0, command=177, p1=7, frame=2), M.MAV_MISSION_INVALID_PARAM1),   # DO_JUMP outside
    (wp(0, command=19, p1=-1), M.MAV_MISSION_INVALID_PARAM1),       # LOITER_TIME < 0
])
def test_bad_items_refused_at_upload(item, code):
    rig = Rig()
    assert upload(rig, [wp(0)])[0].type == M.MAV_MISSION_ACCEPTED
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, 1, 0))
    rig.poll()
    send_item(rig, item)
    out = rig.poll()
    assert of_type(out, "MISSION_ACK")[0].type == code
    assert of_type(out, "STATUSTEXT")
    assert len(download(rig)) == 1                       # the old mission stays


def test_no_space_unknown_type_and_another_client():
    rig = Rig()
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, 5000, 0))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_NO_SPACE
    rig.send(rig.gcs.mav.mission_request_list_encode(1, 1, 7))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_UNSUPPORTED
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, 2, 0))
    rig.poll()
    from support.mavlink_fakes import Client
    other = Client(sysid=200, compid=1, peer="other")
    rig.send(other.mav.mission_count_encode(1, 1, 1, 0), client=other)
    assert of_type(rig.poll(other), "MISSION_ACK")[0].type == M.MAV_MISSION_DENIED


def test_denied_while_flying_auto():
    rig = Rig()
    assert upload(rig, SQUARE)[0].type == M.MAV_MISSION_ACCEPTED
    rig.commander.armed, rig.commander.mode = True, "AUTO"
    ack, out = upload(rig, SQUARE)
    assert ack.type == M.MAV_MISSION_DENIED and of_type(out, "STATUSTEXT")
    rig.send(rig.gcs.mav.mission_clear_all_encode(1, 1, 0))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_DENIED
    rig.commander.mode = "LOITER"
    rig.send(rig.gcs.mav.mission_clear_all_encode(1, 1, 0))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    assert download(rig) == []


def test_download_bad_seq_and_clear_all_types():
    rig = Rig()
    upload(rig, SQUARE)
    upload(rig, [wp(0, frame=0, command=5100, mission_type=2)], 2)
    rig.send(rig.gcs.mav.mission_request_int_encode(1, 1, 6, 0))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_INVALID_SEQUENCE
    rig.send(rig.gcs.mav.mission_clear_all_encode(1, 1, M.MAV_MISSION_TYPE_ALL))
    assert of_type(rig.poll(), "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    assert download(rig, 0) == [] and download(rig, 2) == []


def test_set_current_message_and_command():
    rig = Rig()
    upload(rig, SQUARE)
    rig.send(rig.gcs.mav.mission_set_current_encode(1, 1, 3))
    assert of_type(rig.poll(), "MISSION_CURRENT")[0].seq == 3
    rig.send(rig.gcs.mav.mission_set_current_encode(1, 1, 9))
    out = rig.poll()
    assert of_type(out, "MISSION_CURRENT")[0].seq == 3 and of_type(out, "STATUSTEXT")
    out = rig.cmd(M.MAV_CMD_DO_SET_MISSION_CURRENT, 2)
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    assert rig.ep.missions.store.current == 2
    out = rig.cmd(M.MAV_CMD_DO_SET_MISSION_CURRENT, 42)
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_DENIED


def test_seq0_home_rule_per_profile():
    home = [wp(0, frame=0, alt=488.0)] + [wp(i, LAT + 1000 * i, LON, frame=3) for i in (1, 2)]
    ardu, px4 = Rig("ardupilot"), Rig("px4")
    for rig in (ardu, px4):
        assert upload(rig, home)[0].type == M.MAV_MISSION_ACCEPTED
    assert ardu.ep.missions.store.first_seq() == 1       # item 0 is home: not flown
    assert px4.ep.missions.store.first_seq() == 0
    rig = Rig("ardupilot")                               # any item 0 is home's slot in ArduPilot
    upload(rig, [wp(i, LAT + 1000 * i, LON, frame=3) for i in range(3)])
    assert rig.ep.missions.store.first_seq() == 1


def test_garbage_never_raises():
    rig = Rig()
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, 2, 0))
    rig.poll()
    send_item(rig, wp(0, alt=math.inf, command=65535, frame=255))
    rig.send(rig.gcs.mav.mission_item_encode(1, 1, 0, 3, 16, 0, 1, NAN, NAN, NAN, NAN, NAN, NAN, NAN, 0))
    rig.send(rig.gcs.mav.mission_set_current_encode(1, 1, 65535))
    rig.cmd(M.MAV_CMD_DO_SET_MISSION_CURRENT, NAN, NAN)
    rig.cmd(M.MAV_CMD_MISSION_START, NAN, NAN)
    rig.run(4.0)
    assert rig.ep.handler_errors == 0
