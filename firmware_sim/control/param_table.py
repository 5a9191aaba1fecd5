"""The firmware's parameter definitions for the cascade: gains, the airframe the
controller believes in (Table 3.1 by default), limits and loop rates.

Other parts add their own lists (the MAVLink layer's stream rates, the commander's
limits, the host's SIM_* plant parameters); `ParamStore.add()` joins them.
"""
from __future__ import annotations

from firmware_sim.airframe import TABLE_3_1
from firmware_sim.control.gains import TUNED, gain_param_names
from firmware_sim.params import PARAM_TYPE_FLOAT as F, PARAM_TYPE_INT as I, ParamDef
from firmware_sim.rate_group import MAX_LOOP_HZ, loop_rate_rule


def _gain_defs() -> list[ParamDef]:
    defs = []
    for name in gain_param_names():
        loop = "position (eq. 45)" if name.startswith("PSC") else "attitude (eq. 46)"
        axis = name.split("_")[1]
        term = {"P": "proportional", "I": "integral", "D": "derivative"}[name[-1]]
        unit = ("1/s^2", "1/s^3", "1/s")["PID".index(name[-1])]
        defs.append(ParamDef(name, F, TUNED[name], unit, 0.0, 1e6,
                             f"{loop} loop, {axis} axis, {term} gain"))
    return defs


af = TABLE_3_1
CASCADE_PARAMS: list[ParamDef] = _gain_defs() + [
    ParamDef("PSC_XY_IMAX", F, 2.0, "m/s^2", 0.0, 1e7, "limit of the x/y position integrators"),
    ParamDef("PSC_Z_IMAX", F, 4.0, "m/s^2", 0.0, 1e7, "limit of the z position integrator"),
    ParamDef("PSC_I_ZONE", F, 0.1, "m", 0.0, 1e6,
             "position integrators run only while the error is within this band"),
    ParamDef("ATC_IMAX", F, 20.0, "rad/s^2", 0.0, 1e7, "limit of the attitude integrators"),
    ParamDef("ATC_I_ZONE", F, 0.05, "rad", 0.0, 1e6,
             "attitude integrators run only while the error is within this band"),
    ParamDef("PSC_D_FLT_HZ", F, 0.0, "Hz", 0.0, 500.0,
             "low-pass cut-off on the measured velocity in the position D term (0 = none)"),
    ParamDef("ATC_D_FLT_HZ", F, 80.0, "Hz", 0.0, 1000.0,
             "low-pass cut-off on the measured angle rates in the attitude D term (0 = none)"),
    ParamDef("PSC_D_ON_ERR", I, 0, "", 0, 1,
             "1: position D term on the error's derivative (eq. 42 as printed, with the "
             "filter PSC_D_FLT_N); 0: on the measured velocity (no kick on a step)"),
    ParamDef("ATC_D_ON_ERR", I, 0, "", 0, 1,
             "1: attitude D term on the error's derivative (eq. 42 as printed, with the "
             "filter ATC_D_FLT_N); 0: on the measured angle rates"),
    ParamDef("PSC_D_FLT_N", F, 100.0, "1/s", 0.0, 1e5,
             "filter coefficient N of the position D term on the error, N s / (s + N) as "
             "Simulink's PID block (0 = none)"),
    ParamDef("ATC_D_FLT_N", F, 100.0, "1/s", 0.0, 1e5,
             "filter coefficient N of the attitude D term on the error (0 = none)"),
    ParamDef("PSC_Z_I_HOVER", I, 0, "", 0, 1,
             "1: the z integrator starts (at every reset) at the value that holds hover "
             "in the mixer's units, g (b_mixer / FRAME_B - 1): 0 in SI, g/b - g in eq. 49's"),
    ParamDef("CTRL_MIX_UNLIM", I, 0, "", 0, 1,
             "1: eq. 41/49 without limits (w^2 as computed, negative or beyond the motor "
             "limit) and no thrust limit in eq. 44: the idealised Simulink reading"),
    ParamDef("ANGLE_MAX_DEG", F, 35.0, "deg", 5.0, 80.0, "tilt limit of the position loop"),
    ParamDef("CTRL_MIX_UNITY", I, 0, "", 0, 1,
             "1: the mixer uses l = b = d = 1 (eq. 49, the paper's pseudo units)"),
    ParamDef("FRAME_MASS", F, af.mass_kg, "kg", 0.05, 100.0, "vehicle mass m (Table 3.1)"),
    ParamDef("FRAME_B", F, af.b_n_s2, "N s^2", 1e-9, 1.0, "rotor lift coefficient b (Table 3.1)"),
    ParamDef("FRAME_D", F, af.d_nm_s2, "N m s^2", 1e-11, 1.0, "rotor drag coefficient d (Table 3.1)"),
    ParamDef("FRAME_L", F, af.arm_m, "m", 0.01, 5.0, "motor to centre distance l (Table 3.1)"),
    ParamDef("FRAME_IXX", F, af.ixx_kg_m2, "kg m^2", 1e-6, 100.0, "inertia about x (Table 3.1)"),
    ParamDef("FRAME_IYY", F, af.iyy_kg_m2, "kg m^2", 1e-6, 100.0, "inertia about y (Table 3.1)"),
    ParamDef("FRAME_IZZ", F, af.izz_kg_m2, "kg m^2", 1e-6, 100.0, "inertia about z (Table 3.1)"),
    ParamDef("MOT_TW_RATIO", F, af.thrust_to_weight, "", 1.05, 10.0,
             "thrust-to-weight ratio the mixer assumes (motor speed limit)"),
    # ranges and rule as the start-up check (rate_group.validate_rates): a whole-us period,
    # position <= attitude <= the 1 kHz physics tick
    ParamDef("ATT_RATE_HZ", I, 400, "Hz", 10, MAX_LOOP_HZ,
             "attitude loop rate; must divide 1000000 (a whole-microsecond period) and be at "
             "least POS_RATE_HZ", reboot_required=True, rule=loop_rate_rule),
    ParamDef("POS_RATE_HZ", I, 50, "Hz", 1, MAX_LOOP_HZ,
             "position loop rate; must divide 1000000 and be at most ATT_RATE_HZ",
             reboot_required=True, rule=loop_rate_rule),
]
