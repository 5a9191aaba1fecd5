"""Each profile's defaults of the shared parameters, as a client reads them
(PARAM_REQUEST_READ over the in-process lockstep connection), against the imitated
autopilot's sources (commander/param_defs.py PROFILE_DEFAULTS; docs/BEHAVIOUR.md row 41):

- PX4 release/1.15: src/modules/navigator/rtl_params.c (RTL_RETURN_ALT 60 m),
  src/modules/mc_pos_control/multicopter_autonomous_params.c (MPC_XY_CRUISE 5 m/s,
  MPC_Z_V_AUTO_UP 3 m/s, MPC_ACC_HOR 3 m/s^2), multicopter_position_control_limits_params.c
  (MPC_TILTMAX_AIR 45 deg, MPC_XY_VEL_MAX 12 m/s), multicopter_altitude_mode_params.c
  (MPC_ACC_UP_MAX 4 m/s^2), multicopter_position_mode_params.c (MPC_VEL_MANUAL 10 m/s),
  multicopter_takeoff_land_params.c (MPC_LAND_SPEED 0.7 m/s), src/modules/commander/
  commander_params.c (COM_DL_LOSS_T 10 s, COM_DISARM_LAND 2 s, COM_DISARM_PRFLT 10 s).
- ArduCopter 4.5/4.6: libraries/AC_WPNav/AC_WPNav.cpp (WPNAV_SPEED 1000 cm/s,
  WPNAV_SPEED_UP 250, WPNAV_SPEED_DN 150, WPNAV_ACCEL_Z 100 cm/s^2), libraries/AC_WPNav/
  AC_Loiter.cpp (LOIT_SPEED 1250 cm/s), ArduCopter/Parameters.cpp (RTL_ALT 1500 cm,
  LAND_SPEED 50 cm/s, ANGLE_MAX DEFAULT_ANGLE_MAX 3000 cdeg from ArduCopter/config.h).

And a parameter file (or --params / a mapping) still overrides a profile's default.
"""
from __future__ import annotations

import struct

import pytest
from pymavlink.dialects.v20 import all as mavlink

import mavquad

# (client's name, the autopilot's default in the client's unit)
SOURCES = {
    "px4": [("RTL_RETURN_ALT", 60.0), ("MPC_XY_CRUISE", 5.0), ("MPC_Z_V_AUTO_UP", 3.0),
            ("MPC_ACC_HOR", 3.0), ("MPC_ACC_UP_MAX", 4.0), ("MPC_VEL_MANUAL", 10.0),
            ("MPC_LAND_SPEED", 0.7), ("MPC_TILTMAX_AIR", 45.0), ("MPC_XY_VEL_MAX", 12.0),
            ("COM_DL_LOSS_T", 10.0), ("COM_DISARM_LAND", 2.0), ("COM_DISARM_PRFLT", 10.0)],
    "ardupilot": [("RTL_ALT", 1500.0), ("WPNAV_SPEED", 1000.0), ("WPNAV_SPEED_UP", 250.0),
                  ("WPNAV_SPEED_DN", 150.0), ("WPNAV_ACCEL_Z", 100.0), ("LOIT_SPEED", 1250.0),
                  ("LAND_SPEED", 50.0), ("ANGLE_MAX", 3000.0)],
}


def read(c, name: str) -> float:
    """PARAM_REQUEST_READ by name; the PARAM_VALUE's value (PX4 sends an INT32 parameter's
    bytes in the float, MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE: decoded here)."""
    c.mav.param_request_read_send(c.target_system, c.target_component, name.encode(), -1)
    m = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=2,
                     condition=f"PARAM_VALUE.param_id == '{name}'")
    assert m is not None, name
    if c.messages["HEARTBEAT"].autopilot == mavlink.MAV_AUTOPILOT_PX4 \
            and m.param_type == mavlink.MAV_PARAM_TYPE_INT32:
        return float(struct.unpack("<i", struct.pack("<f", m.param_value))[0])
    return m.param_value


@pytest.mark.parametrize("profile", ["px4", "ardupilot"])
def test_a_client_reads_the_imitated_autopilots_defaults(profile):      # BEHAVIOUR row 41
    c = mavquad.connect(profile=profile)
    try:
        c.wait_heartbeat(timeout=2)
        for name, default in SOURCES[profile]:
            assert read(c, name) == pytest.approx(default, rel=1e-6), name
    finally:
        c.close()


@pytest.mark.parametrize("profile, name, default", [("ardupilot", "RTL_ALT_M", 15.0),
                                                    ("px4", "WP_SPD", 5.0)])
def test_the_other_profile_keeps_its_own_defaults(profile, name, default):
    """One profile's defaults do not leak into the other: the ardupilot profile's return
    altitude stays ArduCopter's 15 m, the px4 profile's cruise speed PX4's 5 m/s."""
    c = mavquad.connect(profile=profile)
    try:
        c.wait_heartbeat(timeout=2)
        assert read(c, name) == pytest.approx(default)
    finally:
        c.close()


def test_a_params_file_overrides_the_profile_default(tmp_path):
    path = tmp_path / "px4.parm"
    path.write_text("RTL_ALT_M 20\nANGLE_MAX_DEG 30\n", encoding="utf-8")
    c = mavquad.connect(profile="px4", params=path)
    try:
        c.wait_heartbeat(timeout=2)
        assert read(c, "RTL_RETURN_ALT") == pytest.approx(20.0)
        assert read(c, "MPC_TILTMAX_AIR") == pytest.approx(30.0)
        assert read(c, "MPC_XY_CRUISE") == pytest.approx(5.0)      # the rest at the profile's
    finally:
        c.close()
    c = mavquad.connect(profile="ardupilot", params={"WP_SPD": 4.0})
    try:
        c.wait_heartbeat(timeout=2)
        assert read(c, "WPNAV_SPEED") == pytest.approx(400.0)
    finally:
        c.close()


def test_profile_defaults_are_only_for_aliased_parameters_and_reach_the_store():
    """A profile's own default is for a parameter a client reads under that profile's name
    (PROFILE_ALIASES); the store's definition carries it (`mavquad params` shows it)."""
    from firmware_sim.commander.param_defs import PROFILE_ALIASES, PROFILE_DEFAULTS
    from mavquad.host.session import build_params
    for profile, own in PROFILE_DEFAULTS.items():
        assert set(own) <= {ours for _, ours, _ in PROFILE_ALIASES[profile]}, profile
        store = build_params(profile)
        for name, value in own.items():
            assert store.definition(name).default == value and store[name] == value, name


def test_px4s_tilt_limit_flies_the_tuned_cascade_stably():
    """MPC_TILTMAX_AIR's 45 deg (ANGLE_MAX_DEG; the shared default was 35) on the paper's
    tuned cascade: a 200 m GUIDED move at 20 m/s and 10 m/s^2 in turbulence saturates the
    tilt, brakes, flies back and lands, holding its altitude (the cascade is the same in
    both profiles; GUIDED here takes a bare position target)."""
    import math

    from test_lockstep import TURBULENT, goto, take_off
    params = dict(TURBULENT, ANGLE_MAX_DEG=45.0, WP_SPD=20.0, SPD_MAX_MS=20.0, WP_ACC=10.0)
    c = mavquad.connect(profile="ardupilot", params=params)
    try:
        take_off(c, 10.0)
        goto(c, 200.0, 0.0, -10.0)
        tilt, depth = [], []

        def fly(seconds):
            for m in c.advance(seconds):
                if m.get_type() == "ATTITUDE":
                    tilt.append(math.degrees(math.hypot(m.roll, m.pitch)))
                elif m.get_type() == "LOCAL_POSITION_NED":
                    depth.append(m.z)
        fly(15.0)
        c.set_mode("BRAKE")
        fly(8.0)
        c.set_mode("GUIDED")
        goto(c, 0.0, 0.0, -10.0)
        fly(25.0)
        assert 44.0 < max(tilt) <= 45.5                        # the limit reached and held
        assert max(abs(z + 10.0) for z in depth) < 1.5         # no altitude lost to it
        n, e, d = c.truth.position_ned_m
        assert math.hypot(n, e) < 0.5 and abs(d + 10.0) < 0.3
        c.set_mode("LAND")
        fly(30.0)
        assert c.truth.on_ground
    finally:
        c.close()
