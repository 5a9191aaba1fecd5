"""The plant-side battery: voltage from state of charge, drained by motor power."""
import math

import pytest

from firmware_sim.airframe import TABLE_3_1
from firmware_sim.params import ParamStore
from mavquad.sim.battery import BATTERY_PARAMS, Battery, BatteryConfig, cell_ocv_v, config_from_params

HOVER_W = math.sqrt(TABLE_3_1.hover_w_sq)   # 340 rad/s


def test_cell_curve_is_monotonic_and_clamped():
    socs = [i / 100 for i in range(101)]
    volts = [cell_ocv_v(s) for s in socs]
    assert all(b >= a for a, b in zip(volts, volts[1:]))
    assert cell_ocv_v(1.0) == pytest.approx(4.2) and cell_ocv_v(2.0) == pytest.approx(4.2)
    assert cell_ocv_v(-1.0) == pytest.approx(3.27) and cell_ocv_v(float("nan")) == pytest.approx(3.27)


def test_idle_draws_avionics_only_and_full_pack_reads_16_8_v():
    b = Battery(TABLE_3_1.d_nm_s2)
    v, a = b.step((0.0, 0.0, 0.0, 0.0), 0.01)
    assert a == pytest.approx(5.0 / 16.8, rel=0.01)
    assert v == pytest.approx(16.8, abs=0.01)


def test_hover_current_matches_shaft_power():
    b = Battery(TABLE_3_1.d_nm_s2)
    v, a = b.step((HOVER_W,) * 4, 0.01)
    shaft = 4 * TABLE_3_1.d_nm_s2 * HOVER_W ** 3
    assert shaft == pytest.approx(122.7, rel=0.01)
    assert v * a == pytest.approx(shaft / 0.75 + 5.0, rel=1e-6)
    assert 10.0 < a < 12.0
    assert v < 16.8                                  # sag under load


def test_drain_integrates_charge_and_lowers_voltage():
    b = Battery(TABLE_3_1.d_nm_s2, BatteryConfig(capacity_mah=1000.0))
    v0 = b.step((HOVER_W,) * 4, 0.01)[0]
    first = b.consumed_mah
    total = 0.0
    for _ in range(600):                             # one minute at 10 Hz
        total += b.step((HOVER_W,) * 4, 0.1)[1] * 0.1 / 3.6
    assert b.consumed_mah - first == pytest.approx(total)
    assert 150.0 < b.consumed_mah < 250.0            # ~11 A for 60 s = 183 mAh
    assert b.remaining_pct == pytest.approx(100.0 * (1.0 - b.consumed_mah / 1000.0), abs=1e-6)
    assert b.voltage_v < v0 and b.current_a > 0.0


def test_empty_pack_stops_at_zero_and_nan_speeds_are_ignored():
    b = Battery(TABLE_3_1.d_nm_s2, BatteryConfig(capacity_mah=10.0, initial_soc=0.01))
    for _ in range(100):
        v, a = b.step((HOVER_W, math.nan, HOVER_W, HOVER_W), 1.0)
        assert math.isfinite(v) and math.isfinite(a)
    assert b.remaining_pct == 0.0


def test_parameters_build_the_config():
    p = ParamStore(BATTERY_PARAMS)
    p.set("SIM_BATT_CAP_AH", 2.2)
    p.set("SIM_BATT_CELLS", 3)
    c = config_from_params(p)
    assert c.capacity_mah == pytest.approx(2200.0) and c.cells == 3
    assert Battery(TABLE_3_1.d_nm_s2, c).voltage_v == pytest.approx(12.6)
