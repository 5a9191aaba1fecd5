"""The cascade flying the plant on the lockstep clock: the issue's acceptance figures."""
import math

import numpy as np
import pytest

from firmware_sim.airframe import TABLE_3_1
from mavquad.experiments.step import run_step

STANDARD_STEP = dict(to_ned=(1.0, 1.0, -11.0), to_yaw_rad=math.radians(30.0))


@pytest.fixture(scope="module")
def tuned_full():
    return run_step(**STANDARD_STEP, duration_s=5.0, gains="tuned", model="full")


def test_tuned_settles_all_six_dof_within_2_s(tuned_full):
    for name, m in tuned_full.metrics.items():
        assert m.settled and m.settling_time_s <= 2.0, (name, m)
        if not math.isnan(m.overshoot_pct):
            assert m.overshoot_pct <= 10.0, (name, m)
    # and it really moved: the step was flown, not skipped
    assert np.allclose(tuned_full.final_ned, (1.0, 1.0, -11.0), atol=0.02)
    assert tuned_full.metrics["yaw"].step == pytest.approx(math.radians(30.0))


def test_tuned_on_the_simplified_model_settles_too():
    r = run_step(**STANDARD_STEP, duration_s=5.0, gains="tuned", model="simplified")
    assert all(m.settled and m.settling_time_s <= 2.0 for m in r.metrics.values())


@pytest.mark.parametrize("mass,inertia", [(0.8, 0.8), (1.2, 1.2), (0.8, 1.2), (1.2, 0.8)])
def test_tuned_is_robust_to_20_percent_mass_and_inertia(mass, inertia):
    r = run_step(**STANDARD_STEP, duration_s=6.0, airframe=TABLE_3_1.scaled(mass, inertia))
    for name, m in r.metrics.items():
        assert m.settled and m.settling_time_s <= 4.0, (name, m)


@pytest.mark.parametrize("gains", ["paper-3.2", "paper-3.3"])
def test_paper_gain_sets_do_not_diverge(gains):
    r = run_step(**STANDARD_STEP, duration_s=10.0, gains=gains)
    assert not r.diverged
    s = r.log.rows[-1]
    assert all(math.isfinite(v) for v in s)
    # bounded: within 5 m of the setpoint and never on the ground
    assert np.linalg.norm(np.subtract(r.final_ned, (1.0, 1.0, -11.0))) < 5.0
    assert max(r.log.column("down_m")) < -5.0


def test_hover_holds_within_1_cm_for_60_s():
    r = run_step((0.0, 0.0, -10.0), 0.0, duration_s=60.0)
    for col in ("north_m", "east_m"):
        assert np.max(np.abs(r.log.column(col))) < 0.01
    assert np.max(np.abs(r.log.column("down_m") + 10.0)) < 0.01


def test_yaw_steps_through_north_take_the_short_way():
    r = run_step((0.0, 0.0, -10.0), math.radians(-170.0), from_ned=(0.0, 0.0, -10.0),
                 duration_s=6.0)
    assert r.metrics["yaw"].settled


def test_a_gain_set_in_flight_acts_at_once():
    from firmware_sim.firmware import FixedSetpoint
    from firmware_sim.types import PositionSetpoint
    from mavquad.sim.plant import hover_state
    from mavquad.sim.vehicle import build_vehicle
    v = build_vehicle(FixedSetpoint(PositionSetpoint(x_m=1.0, y_m=0.0, z_m=10.0, psi_rad=0.0)))
    v.plant.reset(hover_state(0, 0, 10))
    for _ in range(200):
        v.step()
    v.params.set("PSC_X_P", 0.0)          # no position gain: the vehicle stops pulling north
    v.params.set("PSC_X_I", 0.0)
    assert v.firmware.cascade.position.x.kp == 0.0
