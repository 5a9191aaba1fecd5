"""Refusal STATUSTEXTs under a flood (issue 13: one socket sending DO_SET_HOME with NaN gave
a bystander 141,612 texts in 8 s): every refused command is still ACKed to its sender, the
text goes to every peer (as ArduPilot's GCS_SEND_TEXT and PX4's mavlink_log do) but held
back per (peer, text) and overall (firmware_sim/mavlink/outbox.py: refusal).  And SYS_STATUS
errors_comm counts modulo 2**16 as ArduPilot's does, never stuck at 65535."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.mavlink.outbox import (REFUSAL_BURST, REFUSAL_QUIET_US, REFUSAL_TEXTS_PER_S,
                                         Outbox)
from support.mavlink_fakes import Client, Rig, acks, of_type

NAN = math.nan


def _set_home_nan(rig, client, n, step_us=50):
    out = []
    for _ in range(n):
        rig.t_us += step_us
        rig.send(client.mav.command_long_encode(1, 1, mavlink.MAV_CMD_DO_SET_HOME, 0,
                                                0, 0, 0, 0, NAN, NAN, NAN), client=client)
        out.extend(rig.ep.poll(rig.t_us))
    return out


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_a_flood_of_refused_commands_is_acked_each_and_texted_rarely(profile):
    rig = Rig(profile)
    flooder = Client(sysid=66, compid=1, peer="flooder")
    out = _set_home_nan(rig, flooder, 20_000)             # 20,000 in 1 s of vehicle time
    answered = [m for m, p in out if m.get_type() == "COMMAND_ACK" and p == "flooder"]
    assert len(answered) == 20_000
    assert all(a.result != mavlink.MAV_RESULT_ACCEPTED for a in answered)
    texts = [m for m, p in out if m.get_type() == "STATUSTEXT"]
    assert 1 <= len(texts) <= REFUSAL_BURST + REFUSAL_TEXTS_PER_S * 1.0
    assert all(p is None for m, p in out if m.get_type() == "STATUSTEXT")   # to every peer


def test_the_same_refusal_again_after_the_quiet_time():
    rig = Rig()
    gcs = Client(peer="gcs")
    first = _set_home_nan(rig, gcs, 1)
    again = _set_home_nan(rig, gcs, 1)
    rig.t_us += REFUSAL_QUIET_US
    later = _set_home_nan(rig, gcs, 1)
    assert [len(of_type(x, "STATUSTEXT")) for x in (first, again, later)] == [1, 0, 1]
    assert [len(acks(x)) for x in (first, again, later)] == [1, 1, 1]


def test_another_peer_gets_its_own_refusal_text():
    rig = Rig()
    a, b = Client(peer="a"), Client(sysid=254, peer="b")
    assert len(of_type(_set_home_nan(rig, a, 1), "STATUSTEXT")) == 1
    assert len(of_type(_set_home_nan(rig, b, 1), "STATUSTEXT")) == 1
    assert len(of_type(_set_home_nan(rig, a, 1), "STATUSTEXT")) == 0


def test_varied_texts_are_capped_overall():
    """Texts that differ every time (an unknown parameter's name) still come at most
    REFUSAL_TEXTS_PER_S on average."""
    box = Outbox()
    sent = sum(box.refusal(f"unknown parameter X{i}", peer="p", now_us=i * 1000)
               for i in range(10_000))                          # 10 s of vehicle time
    assert sent <= REFUSAL_BURST + REFUSAL_TEXTS_PER_S * 10
    assert box.held_back == 10_000 - sent


def test_errors_comm_wraps_like_ardupilot():
    rig = Rig()
    rig.ep.count_comm_error(70_000)
    out = rig.run(1.0)
    st = of_type(out, "SYS_STATUS")[-1]
    assert st.errors_comm == 70_000 - 65_536
