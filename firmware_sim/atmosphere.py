"""The ISA troposphere (ICAO standard atmosphere below 11 km): static pressure against
altitude, both ways.  The barometer model (mavquad/sim/sensors/baro.py) turns the true
altitude into a pressure with it, the estimator (firmware_sim/estimator) turns the reading
back into an altitude, as ArduPilot's AP_Baro::get_altitude_difference and PX4's
sensor_baro -> vehicle_air_data do with the same formula."""
from __future__ import annotations

SEA_LEVEL_PA = 101325.0
LAPSE_K_M = 0.0065            # temperature lapse rate [K/m]
SEA_LEVEL_K = 288.15
EXPONENT = 5.25588            # g M / (R L)


def pressure_pa(alt_m: float) -> float:
    """Static pressure at an altitude AMSL [Pa]."""
    return SEA_LEVEL_PA * (1.0 - LAPSE_K_M / SEA_LEVEL_K * alt_m) ** EXPONENT


def altitude_m(p_pa: float) -> float:
    """Altitude AMSL of a static pressure [m] (the inverse of pressure_pa)."""
    return SEA_LEVEL_K / LAPSE_K_M * (1.0 - (p_pa / SEA_LEVEL_PA) ** (1.0 / EXPONENT))


def temperature_c(alt_m: float) -> float:
    """ISA temperature at an altitude AMSL [deg C]."""
    return SEA_LEVEL_K - LAPSE_K_M * alt_m - 273.15
