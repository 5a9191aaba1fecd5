"""--params FILE: the .parm format pymavlink's mavparm reads, atomic saves."""
from __future__ import annotations

import os

import pytest
from pymavlink import mavparm

from firmware_sim.params import PARAM_TYPE_FLOAT, PARAM_TYPE_INT, ParamDef, ParamStore
from mavquad.io.param_file import ParamFile, ParamFileError, load_params, save_params


def _store():
    return ParamStore([
        ParamDef("GAIN_TINY", PARAM_TYPE_FLOAT, 1.2345678e-07, "", 0.0, 1.0, "tiny gain"),
        ParamDef("GAIN", PARAM_TYPE_FLOAT, 4.5, "", 0.0, 10.0, "a gain"),
        ParamDef("RATE_HZ", PARAM_TYPE_INT, 400, "Hz", 10, 4000, "a rate"),
    ])


def test_save_is_read_back_exactly_by_mavparm(tmp_path):
    store = _store()
    store.set("GAIN", 3.3)
    path = tmp_path / "vehicle.parm"
    save_params(store, path)
    d = mavparm.MAVParmDict()
    d.load(str(path))
    assert d["GAIN_TINY"] == 1.2345678e-07 and d["GAIN"] == 3.3 and d["RATE_HZ"] == 400
    other = _store()
    other.set("GAIN", 1.0)
    assert load_params(other, path) == []
    assert other.as_dict() == store.as_dict()
    # no temporary file is left behind
    assert [p.name for p in tmp_path.iterdir()] == ["vehicle.parm"]


def test_load_reads_mavparm_files_and_reports_bad_lines(tmp_path):
    path = tmp_path / "in.parm"
    path.write_text("# saved by MAVProxy\nGAIN 7.25\nRATE_HZ,800\nUNKNOWN_P 1\nGAIN_TINY 5\n")
    store = _store()
    warnings = load_params(store, path)
    assert store["GAIN"] == 7.25 and store["RATE_HZ"] == 800
    assert store["GAIN_TINY"] == pytest.approx(1.2345678e-07)       # out of range: refused
    assert any("UNKNOWN_P" in w for w in warnings) and any("GAIN_TINY" in w for w in warnings)


def test_garbage_file_is_a_clear_error(tmp_path):
    path = tmp_path / "bad.parm"
    path.write_text("GAIN notanumber\n")
    with pytest.raises(ParamFileError, match="bad.parm"):
        load_params(_store(), path)


def test_missing_file_is_created_with_defaults(tmp_path):
    store = _store()
    path = tmp_path / "sub" / "new.parm"
    assert load_params(store, path) == []
    pf = ParamFile(store, path)
    assert pf.maybe_save(0.0) and path.exists()


def test_param_file_debounces_and_saves_at_close(tmp_path):
    store = _store()
    path = tmp_path / "p.parm"
    save_params(store, path)
    pf = ParamFile(store, path, min_interval_s=1.0)
    assert not pf.maybe_save(0.0)                  # nothing changed
    store.set("GAIN", 1.0)
    assert pf.maybe_save(10.0)
    store.set("GAIN", 2.0)
    store.set("GAIN", 3.0)
    assert not pf.maybe_save(10.5)                 # within the interval
    pf.close()
    assert "3.0" in path.read_text() and pf.saves == 2


def test_atomic_save_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    store = _store()
    path = tmp_path / "p.parm"
    save_params(store, path)
    before = path.read_text()
    store.set("GAIN", 9.0)

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        save_params(store, path)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["p.parm"]


def test_a_saved_file_restores_every_parameter_of_the_vehicle(tmp_path):
    """Every table the Commander adds (failsafes, fence, rally) is in the store before the
    file is read, so a restart keeps their values instead of calling them unknown."""
    from mavquad.host.session import Session
    path = tmp_path / "vehicle.parm"
    s = Session([], params_path=str(path))
    try:
        names = {d.name for d in s.params.definitions()}
    finally:
        s.close()
    values = {"FS_GCS_ENABLE": 5, "COM_OF_LOSS_T": 2.5, "FENCE_ENABLE": 1, "RALLY_LIMIT_KM": 1.5}
    assert set(values) <= names
    path.write_text("".join(f"{k} {v}\n" for k, v in values.items()))
    s = Session([], params_path=str(path))
    try:
        assert not s.warnings, s.warnings
        assert {k: s.params[k] for k in values} == values
    finally:
        s.close()
