"""`mavquad run`'s vehicle exposes the plant through SIM_* parameters, live."""
from mavquad.host.session import Session


def test_sim_parameters_reach_the_plant_of_a_run_session():
    s = Session([])
    try:
        assert "SIM_MODEL" in s.params and s.plant.config.model == "full"
        s.params.set("SIM_MODEL", 1)
        s.params.set("SIM_WIND_E", 3.0)
        s.params.set("SIM_DRAG_Y", 0.25)
        assert s.plant.config.model == "simplified"
        assert s.plant.config.wind_xyz_m_s[1] == -3.0      # east is -y in the paper frame
        assert s.plant.constants.kd_y == 0.25
    finally:
        s.close()
