"""mavquad.sim.plant: rotors, ground contact, wind; NaN never reaches the physics."""
import math

import numpy as np
import pytest

from firmware_sim.airframe import TABLE_3_1, Airframe
from firmware_sim.types import MotorCommand
from mavquad.sim.plant import Plant, PlantConfig, hover_state

HOVER_SQ = TABLE_3_1.hover_w_sq
HOVER = MotorCommand(*[HOVER_SQ] * 4)


def test_hover_holds_open_loop():
    p = Plant()
    p.reset(hover_state(0, 0, 10))
    for _ in range(1000):
        p.step(HOVER, 0.001)
    assert np.allclose(p.state, hover_state(0, 0, 10), atol=1e-9)


def test_rotor_speed_is_clipped_to_the_thrust_to_weight_limit():
    p = Plant()
    p.step(MotorCommand(1e9, 1e9, 1e9, 1e9), 0.001)
    assert all(math.isclose(w, math.sqrt(2.0 * HOVER_SQ)) for w in p.rotor_w)
    assert math.isclose(p.w_max, 340.03 * math.sqrt(2.0), rel_tol=1e-4)


@pytest.mark.parametrize("bad", [math.nan, -1.0, -math.inf])
def test_bad_motor_commands_count_as_stopped(bad):
    p = Plant()
    p.step(MotorCommand(bad, HOVER_SQ, HOVER_SQ, HOVER_SQ), 0.001)
    assert p.rotor_w[0] == 0.0
    assert all(math.isfinite(v) for v in p.state)


def test_motor_lag_follows_the_command_exponentially():
    p = Plant(Airframe(motor_tau_s=0.02))
    p.reset(hover_state(), rotor_w=(0.0,) * 4)
    target = 300.0
    for _ in range(20):                   # one time constant
        p.step(MotorCommand(*[target ** 2] * 4), 0.001)
    assert math.isclose(p.rotor_w[0], target * (1 - math.exp(-1)), rel_tol=1e-9)


def test_landed_vehicle_stays_on_the_ground_without_sinking():
    p = Plant()
    p.reset(hover_state(0, 0, 0), on_ground=True)
    for _ in range(500):
        p.step(MotorCommand(0.5 * HOVER_SQ, 0.5 * HOVER_SQ, 0.5 * HOVER_SQ, 0.5 * HOVER_SQ), 0.001)
    assert p.on_ground and p.state[2] == 0.0 and p.state[5] == 0.0


def test_take_off_and_touch_down_without_bounce():
    p = Plant()
    p.reset(hover_state(0, 0, 0), on_ground=True)
    for _ in range(500):
        p.step(MotorCommand(*[1.2 * HOVER_SQ] * 4), 0.001)
    assert not p.on_ground and p.state[2] > 0.1 and p.state[5] > 0.0
    for _ in range(3000):                 # motors off: it falls and stops on the ground
        p.step(MotorCommand(0.0, 0.0, 0.0, 0.0), 0.001)
    assert p.on_ground
    assert p.state[2] == 0.0 and all(v == 0.0 for v in p.state[3:6])
    z_min = p.state[2]
    for _ in range(100):
        p.step(MotorCommand(0.0, 0.0, 0.0, 0.0), 0.001)
        z_min = min(z_min, p.state[2])
    assert z_min == 0.0


def test_wind_acts_through_drag():
    af = Airframe(kd_x_n_s_m=0.3, kd_y_n_s_m=0.3, kd_z_n_s_m=0.3)
    p = Plant(af, PlantConfig(wind_xyz_m_s=(5.0, 0.0, 0.0)))
    p.reset(hover_state())
    for _ in range(1000):
        p.step(HOVER, 0.001)
    assert p.state[3] > 0.5          # pushed downwind (+x)
    still = Plant(af, PlantConfig(model="simplified", wind_xyz_m_s=(5.0, 0.0, 0.0)))
    still.reset(hover_state())
    for _ in range(1000):
        still.step(HOVER, 0.001)
    assert still.state[3] == 0.0     # eq. 39 has no drag, hence no wind


def test_turbulence_is_seeded():
    def run(seed):
        p = Plant(Airframe(kd_x_n_s_m=0.3, kd_y_n_s_m=0.3), PlantConfig(turbulence_sigma_m_s=2.0),
                  np.random.default_rng(seed))
        p.reset(hover_state())
        for _ in range(2000):
            p.step(HOVER, 0.001)
        return p.state
    assert run(1) == run(1)
    assert run(1) != run(2)


def test_bad_configuration_refused():
    with pytest.raises(ValueError):
        PlantConfig(model="quantum")
    with pytest.raises(ValueError):
        PlantConfig(wind_xyz_m_s=(math.nan, 0.0, 0.0))
    with pytest.raises(ValueError):
        Plant().reset((0.0,) * 11)


def test_sim_parameters_drive_the_plant():
    from firmware_sim.params import ParamError, ParamStore
    from mavquad.sim.sim_params import SIM_PARAMS, bind_plant
    params = ParamStore(SIM_PARAMS)
    p = Plant()
    bind_plant(params, p)
    params.update({"SIM_DRAG_X": 0.3, "SIM_DRAG_Y": 0.3, "SIM_WIND_E": 5.0})
    p.reset(hover_state())
    for _ in range(1000):
        p.step(HOVER, 0.001)
    assert p.state[4] < -0.5            # pushed east: -y in the paper frame
    with pytest.raises(ParamError):
        params.set("SIM_WIND_N", math.nan)
    params.set("SIM_MODEL", 1)
    assert p.config.model == "simplified"


# --- one RK4 step over a held input (plant.py, merge_held_steps) --------------------------
def _counting(p: Plant) -> list:
    calls = [0]
    deriv = p._deriv

    def counted(*a):
        calls[0] += 1
        return deriv(*a)
    p._deriv = counted
    return calls


def _reference_step(s, cmd, dt):
    """What one RK4 step of dt on `cmd` gives (a per-tick plant stepped once)."""
    q = Plant(config=PlantConfig(merge_held_steps=False))
    q.reset(s)
    q.step(cmd, dt)
    return q.state


def test_ticks_with_a_held_command_are_one_rk4_step_taken_when_the_state_is_read():
    cmd = MotorCommand(HOVER_SQ * 1.05, HOVER_SQ, HOVER_SQ * 0.97, HOVER_SQ)
    p = Plant()
    p.reset(hover_state(0, 0, 10))
    calls = _counting(p)
    for _ in range(3):
        p.step(cmd, 0.001)
    assert calls[0] == 4                         # the third tick reached 3 ms: one RK4 step
    assert p.state == _reference_step(hover_state(0, 0, 10), cmd, 0.003)
    p.step(cmd, 0.001)
    assert calls[0] == 4                         # pending, until read
    s1 = p.state
    assert calls[0] == 8
    # a new command ends the held interval: the old one flies its 1 ms first
    p.step(cmd, 0.001)
    other = MotorCommand(*[HOVER_SQ] * 4)
    p.step(other, 0.001)
    s2 = _reference_step(s1, cmd, 0.001)
    assert p.state == _reference_step(s2, other, 0.001)


def test_turbulence_or_motor_lag_step_every_tick():
    for p in (Plant(config=PlantConfig(turbulence_sigma_m_s=0.5)), Plant(Airframe(motor_tau_s=0.02))):
        p.reset(hover_state(0, 0, 10))
        calls = _counting(p)
        for _ in range(3):
            p.step(HOVER, 0.001)
        assert calls[0] == 12


@pytest.mark.parametrize("to,yaw", [((5.0, -5.0, -15.0), 0.5), ((50.0, 0.0, -10.0), 0.0)])
def test_merged_steps_fly_the_per_tick_trajectory(to, yaw):
    """The closed loop (the cascade commands at 400 Hz, 2-3 ms apart) on merged steps
    against one RK4 step per 1 ms tick: measured 4.5e-8 m, 5e-8 rad at most (the big step
    saturates the tilt)."""
    from mavquad.experiments.step import run_step
    merged = run_step(to, yaw, duration_s=6.0)
    per_tick = run_step(to, yaw, duration_s=6.0, plant_config=PlantConfig(merge_held_steps=False))
    for col, tol in (("north_m", 1e-6), ("east_m", 1e-6), ("down_m", 1e-6), ("roll_rad", 1e-6),
                     ("pitch_rad", 1e-6), ("yaw_rad", 1e-6)):
        a, b = np.array(merged.log.column(col)), np.array(per_tick.log.column(col))
        assert np.max(np.abs(a - b)) <= tol, col
    assert np.ptp(np.array(merged.log.column("north_m"))) > 4.0       # it flew the step
