"""firmware_sim.params: one table, validated sets, old value kept on refusal."""
import math

import pytest

from firmware_sim.control.param_table import CASCADE_PARAMS
from firmware_sim.params import ParamDef, ParamError, ParamStore


def store():
    return ParamStore(CASCADE_PARAMS)


def test_names_fit_mavlink_and_indices_are_dense():
    s = store()
    names = [d.name for d in s.definitions()]
    assert len(names) == len(set(names)) == len(s)
    assert all(len(n) <= 16 for n in names)
    assert [s.index_of(n) for n in names] == list(range(len(s)))
    assert s.by_index(3).name == names[3]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -1.0, 2e6, "x", None])
def test_invalid_values_are_refused_and_old_value_kept(bad):
    s = store()
    old = s["PSC_X_P"]
    with pytest.raises(ParamError):
        s.set("PSC_X_P", bad)
    assert s["PSC_X_P"] == old


def test_integer_parameters_refuse_fractions():
    s = store()
    with pytest.raises(ParamError, match="integer"):
        s.set("CTRL_MIX_UNITY", 0.5)
    assert s.set("CTRL_MIX_UNITY", 1.0) == 1.0


def test_unknown_parameter_refused():
    with pytest.raises(ParamError, match="unknown"):
        store().set("NO_SUCH_PARAM", 1.0)


def test_subscribers_see_accepted_changes_only():
    s = store()
    seen = []
    s.subscribe(lambda n, v: seen.append((n, v)))
    s.set("PSC_X_P", 20.0)
    with pytest.raises(ParamError):
        s.set("PSC_X_P", math.nan)
    s.set("PSC_X_P", 20.0)          # unchanged: no notification
    assert seen == [("PSC_X_P", 20.0)]


def test_update_is_all_or_nothing():
    s = store()
    with pytest.raises(ParamError):
        s.update({"PSC_X_P": 3.0, "PSC_Y_P": math.nan})
    assert s["PSC_X_P"] != 3.0


def test_definition_checks_its_own_default():
    with pytest.raises(ValueError):
        ParamDef("BAD", "float", 5.0, "", 0.0, 1.0, "default out of range")
    with pytest.raises(ValueError):
        ParamDef("NAME_LONGER_THAN_16", "float", 0.0, "", 0.0, 1.0, "too long")
