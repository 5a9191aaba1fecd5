"""Every range of the parameter table agrees with every start-up check (issue 13, part 2):
for each parameter of each profile (build_params: the cascade, commander, modes, MAVLink,
battery, SIM_* and the profile's inert tables) and for its minimum and its maximum,
PARAM_SET is accepted or refused with a reason, and a restart with that value in the
--params file starts: with the value, or with one line naming the file, the parameter and
why, and the default, the file left as it was."""
from __future__ import annotations

import math
import struct

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.mavlink.params_protocol import int_to_bytewise
from firmware_sim.params import PARAM_TYPE_INT
from firmware_sim.rate_group import MAX_LOOP_HZ, validate_rates
from mavquad.host.session import Session, build_params
from mavquad.sim.vehicle import DEFAULT_PHYSICS_HZ
from support.mavlink_fakes import of_type
from support.stack import Stack

REAL32, INT32 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32
PROFILES = ("ardupilot", "px4")


def _param_set(s: Stack, d, value: float):
    """PARAM_SET as the profile's clients encode it: (accepted, the output)."""
    integer = d.type == PARAM_TYPE_INT
    wire = value
    if integer and s.session.profile == "px4":
        wire = int_to_bytewise(int(value))
    s.send(s.gcs.mav.param_set_encode(1, 1, d.name.encode(), wire, INT32 if integer else REAL32))
    out = s.gcs.wire(s.ep.poll(s.t_us))
    f32 = struct.unpack("<f", struct.pack("<f", value))[0] if math.isfinite(value) else value
    accepted = not of_type(out, "PARAM_ERROR") and s.session.params[d.name] in (float(value), f32)
    return accepted, out


def _restart(tmp_path, profile: str, lines: str, ticks: int = 50):
    """A Session started on a .parm holding `lines`, stepped a little: (session, file text
    before, file text after close)."""
    path = tmp_path / "vehicle.parm"
    path.write_text(lines)
    session = Session([], profile=profile, params_path=str(path))
    for _ in range(ticks):
        session.vehicle.step()
        session.endpoint.poll(session.vehicle.t_us)
    session.close()
    return session, lines, path.read_text()


def _extremes(profile):
    for d in build_params(profile).definitions():
        for value in sorted({d.min, d.max}):
            yield d, value


@pytest.mark.parametrize("profile", PROFILES)
def test_every_extreme_is_settable_or_refused_and_restarts(profile, tmp_path):
    s = Stack(profile)
    s.run(0.05)
    problems = []
    for n, (d, value) in enumerate(_extremes(profile)):
        accepted, out = _param_set(s, d, value)
        if not accepted:
            said = [m.text for m in of_type(out, "STATUSTEXT")]
            if not (of_type(out, "PARAM_ERROR") and any(d.name in t for t in said)):
                problems.append(f"{d.name} {value:g}: refused without a reason ({said})")
            s.run(0.2)           # a client's pace: refusal texts are held back past 5/s
        s.session.params.set(d.name, d.default)        # the next one starts from the defaults
        folder = tmp_path / str(n)
        folder.mkdir()
        text = f"{d.name} {value!r}\n"
        try:
            session, before, after = _restart(folder, profile, text)
        except Exception as exc:                        # noqa: BLE001 - the finding itself
            problems.append(f"{d.name} {value:g}: the restart failed: {type(exc).__name__}: {exc}")
            continue
        got = session.params[d.name]
        if accepted and got != float(value):
            problems.append(f"{d.name} {value:g}: accepted by PARAM_SET but not by a restart")
        if got != float(value):
            said = [w for w in session.warnings if f"vehicle.parm:1: {d.name}: " in w]
            if len(said) != 1 or got != d.default:
                problems.append(f"{d.name} {value:g}: not applied at start, reported {said}")
            if after != before:
                problems.append(f"{d.name} {value:g}: the file was rewritten at start")
    assert not problems, "\n".join(problems)


def test_table_agrees_with_the_start_up_rate_check():
    """The loop-rate ranges are the start-up check's: at most the physics tick."""
    store = build_params("ardupilot")
    assert store.definition("ATT_RATE_HZ").max == MAX_LOOP_HZ == DEFAULT_PHYSICS_HZ
    assert store.definition("POS_RATE_HZ").max == MAX_LOOP_HZ
    # every value the store accepts passes validate_rates
    for att in range(10, MAX_LOOP_HZ + 1):
        if store.check("ATT_RATE_HZ", att) is None:
            validate_rates(DEFAULT_PHYSICS_HZ, att, store["POS_RATE_HZ"])
    for pos in range(1, MAX_LOOP_HZ + 1):
        if store.check("POS_RATE_HZ", pos) is None:
            validate_rates(DEFAULT_PHYSICS_HZ, store["ATT_RATE_HZ"], pos)


@pytest.mark.parametrize("name, value, why", [
    ("ATT_RATE_HZ", 3000, "outside [10, 1000]"),
    ("POS_RATE_HZ", 7, "whole microseconds"),
    ("POS_RATE_HZ", 500, "above ATT_RATE_HZ 400"),
    ("ATT_RATE_HZ", 40, "below POS_RATE_HZ 50"),
])
def test_param_set_refuses_a_rate_the_loop_cannot_run(name, value, why):
    """The issue's values: PARAM_SET refuses them with the reason (STATUSTEXT and
    PARAM_ERROR), the old value stays, so nothing unstartable reaches the file."""
    s = Stack("ardupilot")
    s.run(0.05)
    d = s.session.params.definition(name)
    accepted, out = _param_set(s, d, value)
    assert not accepted and s.session.params[name] == d.default
    err = of_type(out, "PARAM_ERROR")
    assert len(err) == 1 and err[0].error == mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert [m.param_value for m in of_type(out, "PARAM_VALUE")] == [d.default]
    said = "".join(m.text for m in of_type(out, "STATUSTEXT"))     # one text, in chunks
    assert said.startswith(name) and why in said, said


def test_both_rates_raised_together_in_one_update():
    """ATT_RATE_HZ and POS_RATE_HZ to 1000 at once (as mavquad paper's 1 kHz reading does):
    the rule judges the values together, not one at a time against the old other."""
    store = build_params()
    assert sorted(store.update({"POS_RATE_HZ": 1000, "ATT_RATE_HZ": 1000})) == ["ATT_RATE_HZ", "POS_RATE_HZ"]
    assert store["POS_RATE_HZ"] == store["ATT_RATE_HZ"] == 1000


def test_file_order_does_not_matter_for_rates(tmp_path):
    """POS_RATE_HZ 500 written before ATT_RATE_HZ 1000 (a hand-edited file): both apply."""
    session, before, after = _restart(tmp_path, "ardupilot", "POS_RATE_HZ 500\nATT_RATE_HZ 1000\n")
    assert session.params["POS_RATE_HZ"] == 500 and session.params["ATT_RATE_HZ"] == 1000
    assert not [w for w in session.warnings if "RATE_HZ" in w]
    assert session.vehicle.t_us > 0


@pytest.mark.parametrize("lines, bad", [
    ("ATT_RATE_HZ 3000\n", "ATT_RATE_HZ"),
    ("POS_RATE_HZ 7\n", "POS_RATE_HZ"),
    ("POS_RATE_HZ 500\n", "POS_RATE_HZ"),
    ("ATT_RATE_HZ 4000\nPOS_RATE_HZ 1000\n", "ATT_RATE_HZ"),
])
def test_a_rate_that_cannot_apply_is_reported_and_the_default_used(tmp_path, lines, bad):
    """The values the issue found saved by an earlier vehicle: the restart starts, one line
    names the file, the parameter and why, the default flies, the file stays as it was
    (and a copy is kept as FILE.bad before any later save writes over it)."""
    session, before, after = _restart(tmp_path, "ardupilot", lines)
    said = [w for w in session.warnings if f": {bad}: " in w]
    assert len(said) == 1 and said[0].startswith(str(tmp_path / "vehicle.parm") + ":")
    assert session.params[bad] == session.params.definition(bad).default
    assert after == before
    assert (tmp_path / "vehicle.parm.bad").read_text() == before
    validate_rates(DEFAULT_PHYSICS_HZ, session.params["ATT_RATE_HZ"], session.params["POS_RATE_HZ"])
    assert math.isfinite(session.vehicle.t_us) and session.vehicle.t_us > 0


@pytest.mark.blackbox
def test_mavquad_run_starts_on_a_file_with_rates_it_cannot_fly(tmp_path):
    """The issue's finding end to end: `mavquad run --params FILE` with ATT_RATE_HZ 3000,
    POS_RATE_HZ 500 saved in it serves a heartbeat (it died with a ValueError traceback),
    says one line per value, flies the defaults, and leaves the file as it was."""
    from mavquad.host.run_process import RunProcess
    from support.pymavlink_client import connect_udp, wait_vehicle_heartbeat
    path = tmp_path / "vehicle.parm"
    text = "ATT_RATE_HZ 3000\nPOS_RATE_HZ 500\nPSC_X_P 7.5\n"
    path.write_text(text)
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--params", str(path))
    try:
        assert rp.links, rp.stderr
        c = connect_udp(rp.port(0))
        assert wait_vehicle_heartbeat(c) is not None, rp.stderr
        c.close()
    finally:
        code = rp.stop()
    assert code == 0, rp.stderr
    assert "Traceback" not in rp.stderr
    said = [line for line in rp.stderr_lines if "RATE_HZ" in line]
    assert len(said) == 2, said
    assert said[0] == f"mavquad: {path}:1: ATT_RATE_HZ: 3000 outside [10, 1000]; default kept"
    assert said[1].startswith(f"mavquad: {path}:2: POS_RATE_HZ: 500 Hz above ATT_RATE_HZ 400")
    assert path.read_text() == text                  # nothing changed: nothing saved
