"""The plant's SIM_* parameters (as ArduPilot SITL exposes its simulator through the
autopilot's parameter table): model choice, drag, rotor inertia, motor lag and limit, wind
(mavquad's N/E/D components, and ArduPilot SITL's SIM_WIND_SPD / SIM_WIND_DIR / SIM_WIND_TURB,
SITL.cpp: the two add up), crash limits (mavquad's own: SITL has none).

`bind_plant(params, plant)` applies them now and on every change, so a ground station can
switch the model or raise the wind in flight; the airframe's rigid-body constants stay
those of Table 3.1 (the firmware's FRAME_* parameters are its belief, not the truth).
"""
from __future__ import annotations

import math
from dataclasses import replace

from firmware_sim import frames
from firmware_sim.airframe import TABLE_3_1
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef, ParamStore

from mavquad.sim.plant import Plant, PlantConfig

MODEL_NAMES = ("full", "simplified")
DEFAULT_DRAG_N_S_M = 0.5

SIM_PARAMS: list[ParamDef] = [
    ParamDef("SIM_MODEL", I, 0, "", 0, 1, "plant model: 0 = eq. 36 (full), 1 = eq. 39 (simplified)"),
    # the drag of eq. 13 on the air-relative velocity; `mavquad run` flies a real vehicle in
    # real air, where wind pushes (the paper's Table 3.1 has no K_D: `sim`, `paper` and
    # `tune` keep 0, the paper's simplified case).  0.5 N s/m makes the 1.485 kg airframe's
    # top speed at a 35 deg tilt about 20 m/s and a 10 m/s wind tilt it about 19 deg.
    ParamDef("SIM_DRAG_X", F, DEFAULT_DRAG_N_S_M, "N s/m", 0.0, 10.0,
             "drag K_Dx of eq. 13 (0 = the paper's simplified case: no wind effect)"),
    ParamDef("SIM_DRAG_Y", F, DEFAULT_DRAG_N_S_M, "N s/m", 0.0, 10.0, "drag K_Dy of eq. 13"),
    ParamDef("SIM_DRAG_Z", F, DEFAULT_DRAG_N_S_M, "N s/m", 0.0, 10.0, "drag K_Dz of eq. 13"),
    ParamDef("SIM_ROTOR_INER", F, 0.0, "kg m^2", 0.0, 1e-2, "rotor inertia I_r of eq. 28"),
    ParamDef("SIM_MOT_TAU", F, 0.0, "s", 0.0, 0.5, "first-order motor lag time constant (0 = ideal)"),
    ParamDef("SIM_TW_RATIO", F, TABLE_3_1.thrust_to_weight, "", 1.05, 10.0,
             "true thrust-to-weight ratio of the rotors (motor speed limit)"),
    ParamDef("SIM_WIND_N", F, 0.0, "m/s", -50.0, 50.0, "constant wind towards north"),
    ParamDef("SIM_WIND_E", F, 0.0, "m/s", -50.0, 50.0, "constant wind towards east"),
    ParamDef("SIM_WIND_D", F, 0.0, "m/s", -20.0, 20.0, "constant wind downwards"),
    ParamDef("SIM_TURB_SIGMA", F, 0.0, "m/s", 0.0, 20.0, "turbulence standard deviation per axis"),
    ParamDef("SIM_TURB_TAU", F, 2.0, "s", 0.05, 60.0, "turbulence correlation time"),
    # ArduPilot SITL's wind (libraries/SITL/SITL.cpp WIND_SPD, WIND_DIR: the direction the
    # wind comes from, true degrees; WIND_TURB), added to SIM_WIND_N/E/D and SIM_TURB_SIGMA
    ParamDef("SIM_WIND_SPD", F, 0.0, "m/s", 0.0, 50.0, "horizontal wind speed (ArduPilot SITL's)"),
    ParamDef("SIM_WIND_DIR", F, 180.0, "deg", 0.0, 360.0,
             "direction the SIM_WIND_SPD wind comes from, true (ArduPilot SITL's; 180: from the south)"),
    ParamDef("SIM_WIND_TURB", F, 0.0, "m/s", 0.0, 20.0,
             "wind variation, added to SIM_TURB_SIGMA (ArduPilot SITL's)"),
    # crashes (plant.py): mavquad's own; the simulators the autopilots fly have none
    ParamDef("SIM_CRASH_SPD", F, 4.0, "m/s", 0.0, 100.0,
             "a touchdown faster than this is a crash: the vehicle ends on its side, propellers "
             "broken until a reboot (0: never)"),
    ParamDef("SIM_CRASH_TILT", F, 60.0, "deg", 0.0, 180.0,
             "a touchdown tilted more than this is a crash (0 or 180: never)"),
]


def wind_ned_m_s(params: ParamStore) -> tuple[float, float, float]:
    """The air-mass velocity [m/s; NED]: SIM_WIND_N/E/D plus SIM_WIND_SPD blowing from
    SIM_WIND_DIR (a wind from the south, 180 deg, blows towards the north)."""
    spd, towards = params["SIM_WIND_SPD"], math.radians(params["SIM_WIND_DIR"] + 180.0)
    return (params["SIM_WIND_N"] + spd * math.cos(towards),
            params["SIM_WIND_E"] + spd * math.sin(towards), params["SIM_WIND_D"])


def plant_config_from_params(params: ParamStore) -> PlantConfig:
    return PlantConfig(model=MODEL_NAMES[int(params["SIM_MODEL"])],
                       wind_xyz_m_s=frames.paper_from_ned(*wind_ned_m_s(params)),
                       turbulence_sigma_m_s=params["SIM_TURB_SIGMA"] + params["SIM_WIND_TURB"],
                       turbulence_tau_s=params["SIM_TURB_TAU"])


def apply_to_plant(params: ParamStore, plant: Plant) -> None:
    """Set the plant's truth from the SIM_* parameters (the vehicle keeps its state)."""
    af = replace(plant.airframe, kd_x_n_s_m=params["SIM_DRAG_X"], kd_y_n_s_m=params["SIM_DRAG_Y"],
                 kd_z_n_s_m=params["SIM_DRAG_Z"], rotor_inertia_kg_m2=params["SIM_ROTOR_INER"],
                 motor_tau_s=params["SIM_MOT_TAU"], thrust_to_weight=params["SIM_TW_RATIO"])
    plant.set_truth(af, plant_config_from_params(params))
    spd, tilt = params["SIM_CRASH_SPD"], params["SIM_CRASH_TILT"]
    plant.crash_limits(spd if spd > 0.0 else math.inf,
                       math.radians(tilt) if 0.0 < tilt < 180.0 else math.pi)


def bind_plant(params: ParamStore, plant: Plant) -> None:
    """Apply now and after every SIM_* change."""
    if "SIM_MODEL" not in params:
        params.add(SIM_PARAMS)
    apply_to_plant(params, plant)
    params.subscribe(lambda name, _v: apply_to_plant(params, plant) if name.startswith("SIM_") else None)
