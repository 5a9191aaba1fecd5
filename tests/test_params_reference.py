"""Parameters under the imitated autopilots' names (mavlink/profile_params.py, the aliases
of commander/param_defs.py) and the generated reference docs/PARAMS.md."""
from __future__ import annotations

import pathlib

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.commander.param_defs import PROFILE_ALIASES
from firmware_sim.mavlink.profile_params import PROFILE_PARAMS
from firmware_sim.modes.registry import mode_params
from mavquad.cli.params import markdown, reference
from mavquad.host.session import build_params
from support.mavlink_fakes import of_type
from support.stack import Stack

DOC = pathlib.Path(__file__).resolve().parents[1] / "docs" / "PARAMS.md"


def test_docs_params_is_the_generated_reference():
    assert DOC.read_text(encoding="utf-8") == markdown(), "regenerate: mavquad params --markdown > docs/PARAMS.md"


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_every_alias_and_inert_parameter_is_on_the_wire(profile):
    store = build_params(profile)
    names = [r[0] for r in reference(profile)]
    assert len(names) == len(set(names))                     # no name twice
    for alias, ours, scale in PROFILE_ALIASES[profile]:
        assert ours in store and alias in names and scale > 0, alias
    for d in PROFILE_PARAMS[profile] + mode_params(profile):
        assert d.name in store and d.check(d.default) is None, d.name
    other = "px4" if profile == "ardupilot" else "ardupilot"
    foreign = PROFILE_PARAMS[other] + mode_params(other)              # PX4's FLW_TGT_*, ArduCopter's FOLL_*
    assert not {d.name for d in foreign} & set(names)                # no foreign names


def _set(s, name, value, kind=mavlink.MAV_PARAM_TYPE_REAL32):
    s.send(s.gcs.mav.param_set_encode(1, 1, name.encode(), value, kind))
    return of_type(s.gcs.wire(s.ep.poll(s.t_us)), "PARAM_VALUE")


def test_clients_parameters_answered_and_bound():
    """DroneKit's suite reads and sets MOT_SPIN_MIN (ArduCopter's inert one here); MAVSDK's
    action.set_maximum_speed sets MPC_XY_VEL_MAX, which caps every horizontal speed."""
    ardu = Stack("ardupilot")
    got = _set(ardu, "MOT_SPIN_MIN", 0.2)
    assert got and got[0].param_id == "MOT_SPIN_MIN" and abs(got[0].param_value - 0.2) < 1e-6
    got = _set(ardu, "WPNAV_RADIUS", 250.0)                   # cm
    assert ardu.session.params["WP_RADIUS_M"] == pytest.approx(2.5)
    px4 = Stack("px4")
    got = _set(px4, "MPC_XY_VEL_MAX", 3.0)
    assert got[0].param_id == "MPC_XY_VEL_MAX" and px4.session.params["SPD_MAX_MS"] == 3.0
    ctx = px4.session.commander.ctx
    assert ctx.wp_speeds()[0] == 3.0                          # WP_SPD 5 m/s, capped at 3
    assert "MOT_SPIN_MIN" not in px4.session.params
