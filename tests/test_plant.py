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
