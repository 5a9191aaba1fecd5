"""The console (mavquad/host/console.py): the vehicle's events, one line each with vehicle
time, through logging (caplog here), and on `mavquad run`'s stderr unless --quiet."""
from __future__ import annotations

import logging
import math
import socket
import time

import pytest

from firmware_sim.commander.arbiter import PILOT
from firmware_sim.commander.failsafes import Failsafe
from mavquad.host.console import Console, describe_owner
from mavquad.host.run_process import RunProcess
from support.stack import Stack

NAN = math.nan


class FakeLink:
    link_id = 0

    def __init__(self):
        self.keys = []

    def peers(self):
        return list(self.keys)

    def describe(self):
        return "tcpin:127.0.0.1:5760"


def test_events_with_vehicle_time(caplog):
    s = Stack("ardupilot")
    link = FakeLink()
    console = Console([link], s.session.commander)
    caplog.set_level(logging.INFO, logger="mavquad.vehicle")
    s.run(0.5)
    console.tick(s.t_us)
    link.keys.append(("127.0.0.1", 40000))
    console.tick(s.t_us)
    _, out = s.cmd(176, 1, 4)                         # GUIDED
    console.tick(s.t_us)
    _, more = s.cmd(400, 1)
    console.sent(out + more + s.run(0.2), s.t_us)
    console.tick(s.t_us)
    link.keys.clear()
    console.tick(s.t_us)
    lines = [r.getMessage() for r in caplog.records]
    assert any(line.endswith("peer 127.0.0.1:40000 on tcpin:127.0.0.1:5760") for line in lines), lines
    assert any("mode STABILIZE -> GUIDED (a command)" in line for line in lines), lines
    assert any("armed in GUIDED" in line for line in lines), lines
    assert any(line.endswith("says: Arming motors") for line in lines), lines
    assert any(line.endswith("gone") for line in lines), lines
    assert all(line.startswith("[") and " s] " in line for line in lines)


def test_long_texts_joined_and_owners_named(caplog):
    s = Stack("ardupilot")
    console = Console([], s.session.commander)
    caplog.set_level(logging.INFO, logger="mavquad.vehicle")
    long = "x" * 60 + " the end"
    s.ep.outbox.statustext(long, 4, now_us=s.t_us)
    console.sent(s.gcs.wire(s.ep.poll(s.t_us)), s.t_us)
    assert [r.getMessage().split("says: ")[1] for r in caplog.records if "says:" in r.getMessage()] == [long]
    assert caplog.records[-1].levelno == logging.WARNING
    assert describe_owner(PILOT) == "a command"
    assert describe_owner(Failsafe("battery low", "RTL", 0)) == "failsafe: battery low"


@pytest.mark.blackbox
@pytest.mark.parametrize("quiet", [False, True])
def test_run_prints_events_unless_quiet(quiet):
    args = ["--link", "tcpin:127.0.0.1:0", "--speed", "5"] + (["--quiet"] if quiet else [])
    with RunProcess(*args) as rp:
        c = socket.create_connection(("127.0.0.1", rp.port(0)))
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and "peer 127.0.0.1:" not in rp.stderr:
            time.sleep(0.1)
        c.close()
        time.sleep(0.5)
        text = rp.stderr
    assert "serving" in text                                   # the banner either way
    assert ("peer 127.0.0.1:" in text) is (not quiet), text


@pytest.mark.blackbox
def test_run_prints_texts_sent_between_commands(tmp_path):
    """A STATUSTEXT the vehicle sends on its own tick (here ArduCopter's pre-arm report at
    boot, no command asked for it) reaches the console as one that answers a command does."""
    parm = tmp_path / "vehicle.parm"
    parm.write_text("BATT_ARM_VOLT 30\n")
    with RunProcess("--link", "tcpin:127.0.0.1:0", "--speed", "5", "--params", str(parm)) as rp:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and "says: PreArm" not in rp.stderr:
            time.sleep(0.1)
        text = rp.stderr
    assert "says: PreArm: Battery 1 below minimum arming voltage" in text, text
