"""Which sensors a vehicle flies on at start (issue 11: `mavquad run` defaults to realistic
sensors, as SITL does; `sim`, `paper`, `tune` and a bare Session to ideal).  The rule: an
explicit choice (--sensors, the API's sensors=) wins; else a SIM_SENSORS line in the
--params file (or the lockstep API's params= mapping); else run's default, realistic.
In-process only: the CLI's own start is tests/test_run_sensors.py's banner tests."""
from __future__ import annotations

import mavquad
from mavquad.cli import run as cli_run
from mavquad.host.session import RUN_SENSORS, Session


def _parm(tmp_path, text: str):
    path = tmp_path / "v.parm"
    path.write_text(text)
    return path


def test_run_default_is_realistic_and_the_cli_says_the_same():
    assert RUN_SENSORS == "realistic"
    assert cli_run.RUN_SENSORS == RUN_SENSORS        # the CLI's copy (kept light to import)


def test_a_bare_session_flies_ideal_run_s_default_realistic():
    bare = Session([])
    assert (bare.sensors, bare.sensors_from) == ("ideal", "parameter")
    assert bare.vehicle.sensors is None
    s = Session([], sensors_default=RUN_SENSORS)
    assert (s.sensors, s.sensors_from) == ("realistic", "default")
    assert s.vehicle.sensors is not None              # the sensor suite is built


def test_a_params_file_s_sim_sensors_wins_over_the_default_and_is_named(tmp_path):
    path = _parm(tmp_path, "SIM_SENSORS 0\nPILOT_TKO_ALT_M 3\n")
    s = Session([], params_path=str(path), sensors_default=RUN_SENSORS)
    assert (s.sensors, s.sensors_from) == ("ideal", "file")
    assert any("SIM_SENSORS in" in w and str(path) in w for w in s.warnings), s.warnings
    assert any("sensors ideal" in line for line in s.banner())
    path = _parm(tmp_path, "SIM_SENSORS 1\n")
    assert Session([], params_path=str(path)).sensors == "realistic"     # even without a default


def test_an_explicit_choice_wins_over_the_file_and_does_not_rewrite_it(tmp_path):
    path = _parm(tmp_path, "SIM_SENSORS 0\n")
    s = Session([], params_path=str(path), sensors="realistic", sensors_default=RUN_SENSORS)
    assert (s.sensors, s.sensors_from) == ("realistic", "chosen")
    assert not s.param_file.dirty                      # a start-up choice is no change to save
    assert not any("SIM_SENSORS in" in w for w in s.warnings)
    s = Session([], params_path=str(_parm(tmp_path, "SIM_SENSORS 1\n")), sensors="ideal")
    assert s.sensors == "ideal"


def test_a_file_without_sim_sensors_or_with_a_refused_value_takes_the_default(tmp_path):
    s = Session([], params_path=str(_parm(tmp_path, "PILOT_TKO_ALT_M 3\n")), sensors_default=RUN_SENSORS)
    assert (s.sensors, s.sensors_from) == ("realistic", "default")
    s = Session([], params_path=str(_parm(tmp_path, "SIM_SENSORS 5\n")), sensors_default=RUN_SENSORS)
    assert (s.sensors, s.sensors_from) == ("realistic", "default")
    assert any("SIM_SENSORS" in w for w in s.warnings)          # the bad line is reported
    assert (tmp_path / "v.parm.bad").exists()


def test_a_client_s_sim_sensors_saved_in_the_file_applies_at_the_next_start(tmp_path):
    path = tmp_path / "v.parm"
    s = Session([], params_path=str(path), sensors_default=RUN_SENSORS)   # a new file
    assert s.sensors == "realistic"
    s.params.set("SIM_SENSORS", 0)                   # a client's PARAM_SET
    s.close()
    again = Session([], params_path=str(path), sensors_default=RUN_SENSORS)
    assert (again.sensors, again.sensors_from) == ("ideal", "file")


def test_the_lockstep_api_follows_run():
    c = mavquad.connect()
    try:
        assert c.sensors == "realistic"
        assert c._session.vehicle.sensors is not None
    finally:
        c.close()
    with mavquad.connect_fleet(2) as fleet:
        assert [v.sensors for v in fleet._session.vehicles] == ["realistic"] * 2


def test_the_lockstep_api_params_sim_sensors_as_in_a_file_and_sensors_wins():
    c = mavquad.connect(params={"SIM_SENSORS": 0})
    try:
        assert c.sensors == "ideal" and c._session.vehicle.sensors is None
    finally:
        c.close()
    c = mavquad.connect(sensors="ideal", params={"SIM_SENSORS": 1, "PILOT_TKO_ALT_M": 3})
    try:
        assert c.sensors == "ideal" and c._session.params["SIM_SENSORS"] == 0
        assert c._session.params["PILOT_TKO_ALT_M"] == 3      # the rest of the mapping is set
    finally:
        c.close()
