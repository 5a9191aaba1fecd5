"""`mavquad sim --fault UNIT@Ts:TYPE`: sensor faults scheduled in the step experiment
(mavquad/sim/fault_plan.py), set on the realistic suite's fault fields by the function
MAV_CMD_INJECT_FAILURE uses (failures.set_sensor_fault).  T counts vehicle seconds from the
step (the log's t = 0), after the 3 s settling of --sensors realistic, as the motor faults.

A run of the same seed is deterministic, so a shorter run is the start of a longer one: the
state "before T" is the end of a run shorter than T."""
from __future__ import annotations

import math

import pytest
from click.testing import CliRunner

from mavquad.cli import main
from mavquad.experiments.step import run_step
from mavquad.io.flight_log import read_csv
from mavquad.sim.fault_plan import FaultEvent, SensorFaultEvent, parse_fault
from mavquad.sim.sensors.faults import UNITS
from mavquad.sim.sensors.noise import FAULTS_KNOWN

TO = (1.0, 0.0, -10.0)
SEED = 3
T_S = 1.0


def _step(duration_s, *specs, seed=SEED):
    return run_step(TO, duration_s=duration_s, seed=seed, sensors="realistic",
                    faults=[parse_fault(s) for s in specs])


def _status(result):
    v = result.vehicle
    return v.firmware.estimator_status(v.t_us)


# --- the specs -----------------------------------------------------------------------------
def test_sensor_specs_parse_every_unit_and_type_and_the_motor_form_stays():
    assert parse_fault("gps@5s:off") == SensorFaultEvent(5_000_000, "gps", "off")
    assert parse_fault(" baro@0.25s:stuck ") == SensorFaultEvent(250_000, "baro", "stuck")
    assert parse_fault("gps@9s:ok") == SensorFaultEvent(9_000_000, "gps", "ok")
    for unit in ("gps", "baro", "mag", "gyro", "accel"):
        for kind in FAULTS_KNOWN:
            assert parse_fault(f"{unit}@1.5s:{kind}") == SensorFaultEvent(1_500_000, unit, kind)
    assert set(UNITS) == {"gps", "baro", "mag", "gyro", "accel"}
    assert parse_fault("motor2@3s:0.5") == FaultEvent(3_000_000, 2, 0.5)


@pytest.mark.parametrize("bad", ["gps@1s", "gps@1s:broken", "lidar@1s:off", "gps@-1s:off",
                                 "gps@1:off", "GPS@1s:off", "gps@1s:off:2", "imu@1s:off",
                                 "gps1@1s:off", "gps@s:off", ""])
def test_a_bad_sensor_spec_is_one_line_naming_it_and_the_forms(bad):
    with pytest.raises(ValueError) as e:
        parse_fault(bad)
    text = str(e.value)
    assert "\n" not in text and repr(bad) in text
    assert "motorN@Ts[:F]" in text and "UNIT@Ts:TYPE" in text and "intermittent" in text


# --- refused before anything runs -----------------------------------------------------------
@pytest.mark.parametrize("sensors", [[], ["--sensors", "ideal"]])
def test_sim_refuses_a_sensor_fault_on_ideal_sensors_before_flying(tmp_path, sensors):
    log = tmp_path / "x.csv"
    r = CliRunner().invoke(main, ["sim", "--to", "1,0,-10", "--duration", "1", *sensors,
                                  "--fault", "motor1@0.5s:0.9", "--fault", "gps@0.5s:off",
                                  "--log", str(log)])
    assert r.exit_code == 2 and "Traceback" not in r.output
    errors = [line for line in r.output.splitlines() if line.startswith("Error")]
    assert errors == ["Error: Invalid value for '--fault': fault 'gps@0.5s:off': a sensor fault "
                      "needs --sensors realistic (ideal sensors have nothing to fail)"], r.output
    assert not log.exists()                       # not flown


def test_sim_refuses_a_malformed_sensor_spec_with_the_forms():
    r = CliRunner().invoke(main, ["sim", "--to", "1,0,-10", "--duration", "1", "--sensors", "realistic",
                                  "--fault", "baro@1s:frozen"])
    assert r.exit_code == 2 and "'baro@1s:frozen'" in r.output and "UNIT@Ts:TYPE" in r.output


def test_run_step_refuses_sensor_faults_on_ideal_sensors():
    with pytest.raises(ValueError, match="realistic"):
        run_step(TO, duration_s=0.1, faults=[parse_fault("gps@0s:off")])


# --- what the fault does, from its time -----------------------------------------------------------
def test_gps_off_from_t_is_no_longer_fused_and_the_run_is_the_clean_one_until_t():
    before = _step(T_S - 0.05, f"gps@{T_S}s:off")
    s = _status(before)
    assert s.gps_ok and s.pos_horiz_ok                        # fused until T
    assert before.vehicle.sensors.gps.fault == "ok"
    after = _step(T_S + 1.5, f"gps@{T_S}s:off")
    s = _status(after)
    assert after.vehicle.sensors.gps.fault == "off"
    assert not s.gps_ok                                       # no fix for 1.5 s: not fused
    assert after.vehicle.firmware.last_sample.raw.gps is None
    clean = _step(T_S + 1.5)
    assert _status(clean).gps_ok                              # the fault did it, not the time
    t = clean.log.column("t_s")
    assert t[0] == 0.0 and len(t) == len(after.log.column("t_s"))
    first_diff = next(i for i, (a, b) in enumerate(zip(clean.log.rows, after.log.rows)) if a != b)
    # identical before T; the first fix lost is the one in flight at T (SIM_GPS_LAG_MS 100)
    assert T_S <= t[first_diff] <= T_S + 0.1 + 0.005
    assert clean.log.rows[-1] != after.log.rows[-1]


def test_gps_ok_later_replaces_the_off_from_its_time():
    specs = (f"gps@{T_S}s:off", f"gps@{T_S + 0.5}s:ok")
    assert _step(T_S + 0.3, *specs).vehicle.sensors.gps.fault == "off"
    healed = _step(T_S + 1.0, *specs)
    assert healed.vehicle.sensors.gps.fault == "ok"
    assert healed.vehicle.firmware.last_sample.raw.gps is not None     # fixes again


def test_baro_stuck_from_t_repeats_the_reading_of_the_moment():
    ends = [_step(d, f"baro@{T_S}s:stuck") for d in (T_S + 0.1, T_S + 0.6, T_S + 1.2)]
    readings = [r.vehicle.firmware.last_sample.raw.baro for r in ends]
    assert len({b.pressure_pa for b in readings}) == 1                 # constant after T
    assert readings[0].seq < readings[1].seq < readings[2].seq         # still reporting
    clean = [_step(d).vehicle.firmware.last_sample.raw.baro for d in (T_S + 0.1, T_S + 1.2)]
    assert clean[0].pressure_pa != clean[1].pressure_pa                # noise moves a healthy one
    before = _step(T_S - 0.1, f"baro@{T_S}s:stuck").vehicle.firmware.last_sample.raw.baro
    assert before.pressure_pa != readings[0].pressure_pa               # not stuck before T


def test_a_faulted_realistic_run_logs_truth_and_estimate_and_plots(tmp_path):
    log, png = tmp_path / "gps.csv", tmp_path / "gps.png"
    r = CliRunner().invoke(main, ["sim", "--to", "1,0,-10", "--duration", "2.5", "--sensors", "realistic",
                                  "--seed", str(SEED), "--fault", "gps@0.5s:off", "--fault",
                                  "motor2@2s:0.9", "--log", str(log)])
    assert r.exit_code == 0, r.output
    cols = read_csv(str(log))
    assert len(cols["t_s"]) == 250 and all(math.isfinite(v) for v in cols["est_north_m"])
    assert any(abs(a - b) > 1e-3 for a, b in zip(cols["north_m"], cols["est_north_m"]))
    r = CliRunner().invoke(main, ["plot", str(log), "-o", str(png)])
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
