"""The plant's SIM_* parameters (as ArduPilot SITL exposes its simulator through the
autopilot's parameter table): model choice, drag, rotor inertia, motor lag and limit, wind.

`bind_plant(params, plant)` applies them now and on every change, so a ground station can
switch the model or raise the wind in flight; the airframe's rigid-body constants stay
those of Table 3.1 (the firmware's FRAME_* parameters are its belief, not the truth).
"""
from __future__ import annotations

from dataclasses import replace

from firmware_sim import frames
from firmware_sim.airframe import TABLE_3_1
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef, ParamStore

from mavquad.sim.plant import Plant, PlantConfig

MODEL_NAMES = ("full", "simplified")

SIM_PARAMS: list[ParamDef] = [
    ParamDef("SIM_MODEL", I, 0, "", 0, 1, "plant model: 0 = eq. 36 (full), 1 = eq. 39 (simplified)"),
    ParamDef("SIM_DRAG_X", F, 0.0, "N s/m", 0.0, 10.0, "drag K_Dx of eq. 13 (0 = the paper's simplified case)"),
    ParamDef("SIM_DRAG_Y", F, 0.0, "N s/m", 0.0, 10.0, "drag K_Dy of eq. 13"),
    ParamDef("SIM_DRAG_Z", F, 0.0, "N s/m", 0.0, 10.0, "drag K_Dz of eq. 13"),
    ParamDef("SIM_ROTOR_INER", F, 0.0, "kg m^2", 0.0, 1e-2, "rotor inertia I_r of eq. 28"),
    ParamDef("SIM_MOT_TAU", F, 0.0, "s", 0.0, 0.5, "first-order motor lag time constant (0 = ideal)"),
    ParamDef("SIM_TW_RATIO", F, TABLE_3_1.thrust_to_weight, "", 1.05, 10.0,
             "true thrust-to-weight ratio of the rotors (motor speed limit)"),
    ParamDef("SIM_WIND_N", F, 0.0, "m/s", -50.0, 50.0, "constant wind towards north"),
    ParamDef("SIM_WIND_E", F, 0.0, "m/s", -50.0, 50.0, "constant wind towards east"),
    ParamDef("SIM_WIND_D", F, 0.0, "m/s", -20.0, 20.0, "constant wind downwards"),
    ParamDef("SIM_TURB_SIGMA", F, 0.0, "m/s", 0.0, 20.0, "turbulence standard deviation per axis"),
    ParamDef("SIM_TURB_TAU", F, 2.0, "s", 0.05, 60.0, "turbulence correlation time"),
]


def plant_config_from_params(params: ParamStore) -> PlantConfig:
    return PlantConfig(model=MODEL_NAMES[int(params["SIM_MODEL"])],
                       wind_xyz_m_s=frames.paper_from_ned(params["SIM_WIND_N"], params["SIM_WIND_E"],
                                                          params["SIM_WIND_D"]),
                       turbulence_sigma_m_s=params["SIM_TURB_SIGMA"],
                       turbulence_tau_s=params["SIM_TURB_TAU"])


def apply_to_plant(params: ParamStore, plant: Plant) -> None:
    """Set the plant's truth from the SIM_* parameters (the vehicle keeps its state)."""
    af = replace(plant.airframe, kd_x_n_s_m=params["SIM_DRAG_X"], kd_y_n_s_m=params["SIM_DRAG_Y"],
                 kd_z_n_s_m=params["SIM_DRAG_Z"], rotor_inertia_kg_m2=params["SIM_ROTOR_INER"],
                 motor_tau_s=params["SIM_MOT_TAU"], thrust_to_weight=params["SIM_TW_RATIO"])
    plant.set_truth(af, plant_config_from_params(params))


def bind_plant(params: ParamStore, plant: Plant) -> None:
    """Apply now and after every SIM_* change."""
    if "SIM_MODEL" not in params:
        params.add(SIM_PARAMS)
    apply_to_plant(params, plant)
    params.subscribe(lambda name, _v: apply_to_plant(params, plant) if name.startswith("SIM_") else None)
