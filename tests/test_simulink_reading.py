"""The Simulink reading of the paper's gains (mavquad.experiments.simulink_reading): the
cascade's options it needs (eq. 42's derivative on the error with the filter N, eq. 49
without limits, the z integrator preloaded), the unlimited batch plant, and what it flies
(Table 3.3 settles on eq. 39 near 4 s with rotor commands no motor gives, and not without
its idealisations)."""
import math

import numpy as np
import pytest

from firmware_sim.airframe import TABLE_3_1
from mavquad.experiments import simulink_reading as sr
from mavquad.experiments.batch_steps import run_steps
from mavquad.experiments.paper import FROM_NED, STEP_TO_NED, STEP_YAW_RAD, _overrides
from mavquad.experiments.step import run_step
from mavquad.sim import batch
from mavquad.sim.plant import PlantConfig

OPTIONS = {"PSC_D_ON_ERR": 1, "ATC_D_ON_ERR": 1, "PSC_D_FLT_N": 100.0, "ATC_D_FLT_N": 60.0}


def test_the_batch_follows_the_single_vehicle_with_the_derivative_on_the_error():
    # per vehicle: on in both loops, off, and in the attitude loop only (a mixed batch)
    cases = [OPTIONS, {}, {"ATC_D_ON_ERR": 1, "ATC_D_FLT_N": 0.0}]
    r = run_steps(STEP_TO_NED, STEP_YAW_RAD, from_ned=FROM_NED, duration_s=3.0, n=3,
                  params_override=_overrides([("tuned", c) for c in cases]))
    for i, c in enumerate(cases):
        ref = run_step(STEP_TO_NED, STEP_YAW_RAD, duration_s=3.0, params_override=c,
                       plant_config=PlantConfig(merge_held_steps=False))   # a step per tick, as the batch
        for col in ("north_m", "down_m", "roll_rad", "yaw_rad", "w1_rad_s"):
            want, got = ref.log.column(col), r.column(col)[:, i]
            assert np.max(np.abs(got - want)) <= 1e-9 * max(1.0, np.max(np.abs(want))), (i, col)
    # the option changes the flight (the kick), so the binding is not vacuous
    assert not np.allclose(r.column("yaw_rad")[:20, 0], r.column("yaw_rad")[:20, 1])


def test_preload_holds_hover_at_t0_in_pseudo_units():
    specs = [("paper-3.3", {"PSC_Z_I_HOVER": 0}), ("paper-3.3", {"PSC_Z_I_HOVER": 1})]
    r = run_steps((0.0, 0.0, -10.0), 0.0, from_ned=FROM_NED, duration_s=2.0, n=2,
                  params_override=_overrides(specs))
    sink = r.column("down_m").max(axis=0) - (-10.0)
    assert sink[0] > 1.0            # the empty integrator: the presets sink more than a metre
    assert abs(sink[1]) < 1e-6      # preloaded: t = 0 is hover


def test_unlimited_mixer_and_plant_pass_negative_and_huge_w_squared():
    params = batch.batch_params(1, "paper-3.3", {**sr.DEGREES, **sr.SIMULINK})
    sim = batch.BatchSim(TABLE_3_1, params, n=1, model="simplified", rotor_limits=False)
    sim.start(batch.hover_state(0.0, 0.0, 10.0), (1.0, -1.0, 11.0, -STEP_YAW_RAD))
    sim.run(0.05)
    w = np.array(sim.plant.rotor_w)[:, 0]
    assert sim.plant.peak_w[0] > 5 * TABLE_3_1.max_w_sq ** 0.5     # beyond any motor
    # the same command through the project's plant is clipped to [0, w_max]
    clipped = batch.BatchSim(TABLE_3_1, params, n=1, model="simplified")
    clipped.start(batch.hover_state(0.0, 0.0, 10.0), (1.0, -1.0, 11.0, -STEP_YAW_RAD))
    clipped.run(0.05)
    assert np.max(np.array(clipped.plant.rotor_w)) <= TABLE_3_1.max_w_sq ** 0.5 + 1e-9
    assert np.isfinite(w).all()


def test_table_3_3_settles_on_eq_39_only_idealised():
    rows = sr.fly_variants([sr.Variant("reading", {}, "simplified", "paper-3.3"),
                            sr.Variant("radians", {k: 1.0 for k in ("FRAME_IXX", "FRAME_IYY",
                                                                      "FRAME_IZZ")}),
                            sr.Variant("eq. 36", {}, "full")], {}, duration_s=6.0)
    ok, radians, eq36 = rows
    assert 3.5 < ok["worst_s"] < 5.0 and ok["worst_dof"] is not None       # about 4.2 s
    assert ok["peak_w_rad_s"] > 10 * TABLE_3_1.max_w_sq ** 0.5            # not flyable
    assert ok["peak_tilt_deg"] > 45.0
    assert math.isnan(radians["worst_s"]) and math.isnan(eq36["worst_s"])
    assert "**" in sr.markdown(rows)


def test_the_single_vehicle_cascade_mixes_unlimited_and_preloads_too():
    from firmware_sim.control.cascade import Cascade
    from firmware_sim.control.gains import PRESETS
    from firmware_sim.control.param_table import CASCADE_PARAMS
    from firmware_sim.params import ParamStore
    from firmware_sim.types import AttitudeSetpoint, Estimate
    level = Estimate(*([0.0] * 12))
    demand = AttitudeSetpoint(3.0, 0.0, 0.0, 0.0, TABLE_3_1.mass_kg * 9.81)   # a hard roll
    out = {}
    for unlim in (0, 1):
        p = ParamStore(CASCADE_PARAMS)
        p.update(PRESETS["tuned"])
        p.update({"CTRL_MIX_UNLIM": unlim, "PSC_Z_I_HOVER": 1})
        c = Cascade(p)
        c.reset()
        out[unlim] = c.attitude_step(level, demand, 0.0025)
        assert c.position.z.integral == 0.0           # SI: hover needs no integrator
    assert min(out[0]) >= 0.0 and max(out[0]) <= TABLE_3_1.max_w_sq + 1e-6
    assert min(out[1]) < 0.0 or max(out[1]) > TABLE_3_1.max_w_sq      # eq. 41 unclipped
    # pseudo units: the preload is g (1 / b - 1), about 3.1e5
    p = ParamStore(CASCADE_PARAMS)
    p.update(PRESETS["paper-3.3"])
    p.update({"PSC_Z_I_HOVER": 1})
    c = Cascade(p)
    c.reset()
    assert c.position.z.integral == pytest.approx(9.81 * (1.0 / TABLE_3_1.b_n_s2 - 1.0))
