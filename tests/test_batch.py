"""The batch simulator (mavquad.sim.batch) against the single-vehicle Vehicle: the same
trajectory, vehicle by vehicle, to 1e-9 relative over a 10 s run, with per-vehicle gains
and airframes; the plant's rotors and ground; vectorised metrics; bad input refused."""
import math

import numpy as np
import pytest

from firmware_sim.airframe import TABLE_3_1, Airframe
from firmware_sim.params import ParamError
from firmware_sim.types import MotorCommand
from mavquad.sim import batch
from mavquad.experiments import batch_steps
from mavquad.experiments.batch_metrics import batch_step_metrics
from mavquad.experiments.metrics import step_metrics
from mavquad.sim.plant import Plant, PlantConfig
from mavquad.experiments.step import run_step

COLUMNS = ("north_m", "east_m", "down_m", "vn_m_s", "ve_m_s", "vd_m_s", "roll_rad",
           "pitch_rad", "yaw_rad", "p_rad_s", "q_rad_s", "r_rad_s",
           "w1_rad_s", "w2_rad_s", "w3_rad_s", "w4_rad_s", "roll_sp_rad", "pitch_sp_rad")

# Four different vehicles in one batch: the tuned set (motors saturate), the tuned set on a
# heavier and a lighter airframe with a 10 m step (tilt limit), and the paper's Table 3.3
# in pseudo units (CTRL_MIX_UNITY, huge integrator limits): every branch of the cascade.
CASES = [
    dict(to=(1.0, 1.0, -11.0), yaw=30.0, gains="tuned", airframe=TABLE_3_1),
    dict(to=(10.0, -4.0, -13.0), yaw=-120.0, gains="tuned", airframe=TABLE_3_1.scaled(1.2, 0.8)),
    dict(to=(-3.0, 2.0, -9.0), yaw=170.0, gains="tuned", airframe=TABLE_3_1.scaled(0.8, 1.2)),
    dict(to=(1.0, 1.0, -11.0), yaw=30.0, gains="paper-3.3", airframe=TABLE_3_1),
]


def _batch_of(cases, model, duration_s):
    from firmware_sim.control.gains import PRESETS
    n = len(cases)
    names = set().union(*(PRESETS[c["gains"]] for c in cases))
    params = batch.batch_params(n, "tuned", {
        k: np.array([batch.batch_params(1, c["gains"])[k][0] for c in cases]) for k in names})
    sim = batch.BatchSim([c["airframe"] for c in cases], params, model=model)
    to = np.array([c["to"] for c in cases]).T
    yaw = np.radians([c["yaw"] for c in cases])
    sim.start(batch.hover_state(0.0, 0.0, 10.0), (to[0], -to[1], -to[2], batch.wrap_pi(-yaw)))
    return sim.run(duration_s), sim


@pytest.mark.parametrize("model,duration_s", [("full", 10.0), ("simplified", 4.0)])
def test_batch_follows_each_single_vehicle_to_1e_9(model, duration_s):
    cases = CASES if model == "full" else CASES[:2]
    log, sim = _batch_of(cases, model, duration_s)
    assert not sim.diverged.any()
    assert len(log.t_s) == int(duration_s * 100)
    for i, c in enumerate(cases):
        # the batch steps every tick: so does the reference (its plant merges held-input
        # ticks by default, a difference of ~1e-8 m: tests/test_plant.py)
        ref = run_step(c["to"], math.radians(c["yaw"]), duration_s=duration_s, gains=c["gains"],
                       model=model, airframe=c["airframe"],
                       plant_config=PlantConfig(model=model, merge_held_steps=False))
        assert np.array_equal(log.t_s, ref.log.column("t_s"))
        for col in COLUMNS:
            want = ref.log.column(col)
            got = log.column(col)[:, i]
            scale = max(1.0, float(np.max(np.abs(want))))
            err = float(np.max(np.abs(got - want)))
            assert err <= 1e-9 * scale, (i, col, err)
    # the runs really differed and really flew: the big step saturated and tilted hard
    assert np.max(np.abs(log.column("north_m")[-1] - log.column("north_m")[-1, 0])) > 5.0
    tilt = np.maximum(np.abs(log.column("pitch_rad")), np.abs(log.column("roll_rad"))).max(axis=0)
    assert tilt[1] > math.radians(30)                     # the 10 m step reached the tilt limit
    at_limit = (log.rotor_w.max(axis=1) / sim.plant.w_max >= 0.999).mean(axis=0)
    assert at_limit[0] > 0.0 and at_limit.max() > 0.05   # the motors saturated


def test_batch_plant_matches_plant_through_ground_contact_and_motor_lag():
    rng = np.random.default_rng(7)
    afs = [Airframe(motor_tau_s=0.02, kd_x_n_s_m=0.2, kd_y_n_s_m=0.2, kd_z_n_s_m=0.3,
                    rotor_inertia_kg_m2=3e-5), TABLE_3_1, TABLE_3_1.scaled(1.1, 0.9)]
    bp = batch.BatchPlant(afs, "full", wind_xyz_m_s=(1.0, -0.5, 0.0))
    start = [(0.0, 0.0, 0.3, 0, 0, -0.5, 0.02, -0.01, 0.3, 0, 0, 0),
             (1.0, 2.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
             (0.0, 0.0, 5.0, 0.2, 0, 0, 0, 0, 1.0, 0.1, 0, 0)]
    on_ground = [False, True, False]
    plants = [Plant(a, PlantConfig(model="full", wind_xyz_m_s=(1.0, -0.5, 0.0), merge_held_steps=False))
              for a in afs]
    for p, s, g in zip(plants, start, on_ground):
        p.reset(s, on_ground=g)
    bp.reset(np.array(start).T, on_ground=on_ground)
    touched = lifted = False
    for k in range(1500):
        if k % 3 == 0:
            base = 0.6 if k < 500 else 1.3       # sink, then climb
            cmd = [rng.uniform(0.9, 1.1, 4) * base * a.hover_w_sq for a in afs]
            cmd[2][1] = math.nan                  # NaN never reaches the physics
            bp.set_command(tuple(np.array([c[j] for c in cmd]) for j in range(4)))
            for p, c in zip(plants, cmd):
                p._pending = MotorCommand(*c)
        for p in plants:
            p.step(p._pending, 1e-3)
        bp.step()
        touched |= bool(bp.on_ground[0])
        lifted |= not bp.on_ground[1]
        for i, p in enumerate(plants):
            assert np.allclose(bp.state[:, i], p.state, rtol=1e-9, atol=1e-12), (k, i)
            assert bool(bp.on_ground[i]) == p.on_ground, (k, i)
    assert touched and lifted     # guard: the ground really was hit and left


def test_batch_metrics_match_step_metrics():
    rng = np.random.default_rng(1)
    t = np.arange(500) / 100.0
    values = []
    for i in range(40):
        wn, zeta = rng.uniform(1, 8), rng.uniform(0.2, 1.2)
        y = 1.0 - np.exp(-zeta * wn * t) * np.cos(wn * math.sqrt(abs(1 - zeta ** 2)) * t)
        values.append(y + rng.normal(0, 0.003) + (0.5 if i == 3 else 0.0))
    values.append(np.zeros_like(t))                   # no step at all
    values.append(np.linspace(3.0, 3.14, len(t)))     # angle near the wrap
    v = np.array(values).T
    setpoints = np.r_[np.ones(40), 0.0, -3.1]
    for angle in (False, True):
        got = batch_step_metrics(t, v, setpoints, angle=angle)
        for i in range(v.shape[1]):
            want = step_metrics(t, v[:, i], setpoints[i], angle=angle)
            for field, g in zip(want._fields, got):
                assert np.allclose(g[i], getattr(want, field), equal_nan=True, atol=1e-12), (i, field)


def test_run_steps_gives_per_vehicle_figures_and_flags_divergence():
    # vehicle 1 is sent 20 km away: the batch flags it (as mavquad.sim stops such a run)
    to = np.array([[1.0, 2e4, 1.0], [1.0, 1.0, 1.0], [-11.0, -11.0, -11.0]])
    r = batch_steps.run_steps(to, math.radians(30.0), duration_s=1.0)
    assert r.diverged.tolist() == [False, True, False]
    m = r.metrics()
    assert m["north"].step.shape == (3,)
    assert r.peak_motor_fraction.shape == (3,) and r.max_tilt_rad.shape == (3,)
    assert np.allclose(r.column("north_m")[:, 0], r.column("north_m")[:, 2])


def test_bad_batch_input_is_refused():
    with pytest.raises(ParamError):
        batch.batch_params(2, overrides={"PSC_X_P": [1.0, -5.0]})
    with pytest.raises(ParamError):
        batch.batch_params(2, overrides={"NOT_A_PARAM": 1.0})
    with pytest.raises(ValueError):
        batch.batch_params(2, preset="nope")
    with pytest.raises(ValueError):
        batch.BatchSim(TABLE_3_1, batch.batch_params(2, overrides={"POS_RATE_HZ": [50, 25]}), n=2)
    sim = batch.BatchSim(TABLE_3_1, batch.batch_params(2), n=2)
    with pytest.raises(ValueError):
        sim.start(batch.hover_state(), (1.0, math.nan, 10.0, 0.0))


def test_benchmark_reports_a_rate():
    assert batch.benchmark(20, 0.05) > 0.0
