"""Checks shared by the API's entry points: one clear error for a bad argument, before
anything is built or started."""
from __future__ import annotations

import math

PROFILES = ("ardupilot", "px4")
SENSORS = ("ideal", "realistic")
CLIENTS = ("pymavlink", "mavsdk", "mavproxy", "dronekit")


def check_profile(profile: str) -> str:
    if profile not in PROFILES:
        raise ValueError(f"unknown mavquad profile {profile!r} (choose from {', '.join(PROFILES)})")
    return profile


def check_home(home) -> tuple[float, float, float] | None:
    """None, or (lat, lon, alt AMSL) as floats in range."""
    if home is None:
        return None
    try:
        lat, lon, alt = (float(v) for v in home)
    except (TypeError, ValueError):
        raise ValueError(f"home must be (lat_deg, lon_deg, alt_m), got {home!r}") from None
    if not all(math.isfinite(v) for v in (lat, lon, alt)) or not (
            -90.0 < lat < 90.0 and -180.0 <= lon <= 180.0 and -500.0 <= alt <= 10000.0):
        raise ValueError(f"home {home!r} out of range (lat -90..90, lon -180..180, alt -500..10000 m)")
    return lat, lon, alt


def check_speed(speed: float) -> float:
    try:
        v = float(speed)
    except (TypeError, ValueError):
        raise ValueError(f"speed must be a number, got {speed!r}") from None
    if not 0.01 <= v <= 1000.0:
        raise ValueError(f"speed {speed!r} out of range (0.01 .. 1000 times real time)")
    return v


def check_sensors(sensors: str | None) -> str | None:
    """None (the command's default), "ideal" or "realistic"."""
    if sensors is not None and sensors not in SENSORS:
        raise ValueError(f"sensors must be one of {', '.join(SENSORS)}, got {sensors!r}")
    return sensors
