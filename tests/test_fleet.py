"""A fleet in one process (issue 12 part 1): the instance conventions (host/instances.py),
the batched physics (sim/fleet_physics.py), the routing of one loop over N vehicles
(host/fleet.py) through the lockstep fleet (api/lockstep_fleet.py), in process and on
vehicle time; the `mavquad run --count` command line's refusals."""
from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner
from pymavlink import mavutil

from firmware_sim import frames
from firmware_sim.airframe import TABLE_3_1
from firmware_sim.types import MotorCommand
from mavquad.api.lockstep_fleet import connect_fleet
from mavquad.cli.run import run as run_command
from mavquad.host.instances import FleetError, layout_fleet
from mavquad.sim.fleet_physics import BATCH_MIN_VEHICLES, FleetPhysics
from mavquad.sim.plant import Plant, PlantConfig, hover_state

mavlink = mavutil.mavlink
HOME = (47.397742, 8.545594, 488.0)


# --- instance conventions -----------------------------------------------------------------
def ports(member):
    return [str(s) for s in member.links]


def test_px4_instances_send_to_the_gcs_port_and_to_14540_plus_i():
    # PX4 SITL: MAV_SYS_ID = 1 + instance, GCS 14550, offboard/MAVSDK 14540 + instance
    ms = layout_fleet(count=3, profile="px4", home=HOME)
    assert [m.sysid for m in ms] == [1, 2, 3]
    assert ports(ms[2]) == ["udpout:127.0.0.1:14550", "udpout:127.0.0.1:14542"]


def test_ardupilot_instance_has_serial0_on_tcp_5760_plus_10_i():
    (m,) = layout_fleet(count=1, profile="ardupilot", home=HOME, instance=3)
    assert m.sysid == 4 and m.instance == 3
    assert ports(m) == ["tcpin:127.0.0.1:5790", "udpout:127.0.0.1:14550", "udpout:127.0.0.1:14543"]


def test_given_links_move_by_the_port_step_and_port_0_stays_free():
    ms = layout_fleet(count=3, profile="px4", home=HOME, port_step=10,
                      links=["udpin:127.0.0.1:14560", "tcpin:127.0.0.1:0"])
    assert [ports(m) for m in ms] == [
        ["udpin:127.0.0.1:14560", "tcpin:127.0.0.1:0"],
        ["udpin:127.0.0.1:14570", "tcpin:127.0.0.1:0"],
        ["udpin:127.0.0.1:14580", "tcpin:127.0.0.1:0"]]


def test_homes_lie_spacing_apart_due_east():
    ms = layout_fleet(count=4, profile="px4", home=HOME, spacing_m=7.5)
    for k, m in enumerate(ms):
        n, e, d = frames.ned_from_global(*m.home, *HOME)
        assert (n, e, d) == pytest.approx((0.0, 7.5 * k, 0.0), abs=1e-6)


def test_grid_layout_rows_north_columns_east():
    ms = layout_fleet(count=5, profile="px4", home=HOME, spacing_m=10, layout="grid")
    ne = [tuple(round(v, 3) for v in frames.ned_from_global(*m.home, *HOME)[:2]) for m in ms]
    assert ne == [(0, 0), (0, 10), (0, 20), (10, 0), (10, 10)]


def test_member_files_carry_the_sysid():
    ms = layout_fleet(count=2, profile="px4", home=HOME, params_path="/x/fleet.parm",
                      log_dir="/x/logs")
    assert [m.params_path for m in ms] == ["/x/fleet.1.parm", "/x/fleet.2.parm"]
    assert [m.log_dir for m in ms] == ["/x/logs/vehicle1", "/x/logs/vehicle2"]
    (one,) = layout_fleet(count=1, profile="px4", home=HOME, params_path="/x/v.parm")
    assert one.params_path == "/x/v.parm"        # one vehicle keeps its file's own name


@pytest.mark.parametrize("kwargs, words", [
    (dict(count=0), "--count 0"),
    (dict(count=251), "1 to 250"),
    (dict(count=3, links=["udpin:127.0.0.1:14560"], port_step=0), "ports collide"),
    (dict(count=2, links=["tcpin:127.0.0.1:5760", "tcpin:127.0.0.1:5770"], port_step=10),
     "ports collide"),
    (dict(count=2, links=["serial:/dev/ttyUSB0:57600"]), "serial port cannot serve a fleet"),
    (dict(count=3, sysid=244), "include 245"),
    (dict(count=2, instance=-1), "numbered from 0"),
    (dict(count=2, spacing_m=math.nan), "--spacing"),
    (dict(count=2, links=["udpin:127.0.0.1:65530"], port_step=10), "outside 1..65535"),
])
def test_fleets_that_cannot_be_laid_out_are_refused_in_one_line(kwargs, words):
    with pytest.raises(FleetError) as e:
        layout_fleet(profile="px4", home=HOME, **kwargs)
    assert words in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("args, words", [
    (["--count", "0"], "--count 0"),
    (["--count", "3", "--link", "udpin:127.0.0.1:14560", "--port-step", "0"], "ports collide"),
])
def test_run_refuses_a_bad_fleet_before_opening_anything(args, words):
    r = CliRunner().invoke(run_command, args + ["--quiet"])
    assert r.exit_code != 0
    assert words in r.output and "Traceback" not in r.output


# --- batched physics ----------------------------------------------------------------------
class _V:
    """The part of mavquad.sim.vehicle.Vehicle FleetPhysics reads."""

    def __init__(self, plant, cmd):
        self.plant, self.motor_command, self.dt_s = plant, cmd, 1e-3


def _fleet(n, turbulence=0.0):
    vs = []
    h = TABLE_3_1.hover_w_sq
    for k in range(n):
        p = Plant(TABLE_3_1, PlantConfig(turbulence_sigma_m_s=turbulence, merge_held_steps=False),
                  np.random.default_rng(k))            # a step per tick, as the batch
        p.reset(hover_state(0.0, 0.0, 5.0 + k), on_ground=False)
        cmd = MotorCommand(h * (1.0 + 0.01 * k), h, h * (1.0 - 0.005 * k), h)
        vs.append(_V(p, cmd))
    return vs


def test_batched_plants_fly_as_their_scalar_twins():
    batched, alone = _fleet(20), _fleet(20)
    fb, fs = FleetPhysics(batched, batch_min=1), FleetPhysics(alone, batch_min=10_000)
    assert fb.batched == 20 and fs.batched == 0
    for i in range(2000):
        if i == 700:                                   # a new command for some
            for vs in (batched, alone):
                vs[3].motor_command = MotorCommand(*(0.9 * q for q in vs[3].motor_command))
        fb.step()
        fs.step()
    for a, b in zip(batched, alone):
        assert np.allclose(a.plant.state, b.plant.state, rtol=1e-9, atol=1e-9)
        assert a.plant.on_ground == b.plant.on_ground
    assert batched[3].plant.state[2] < alone[4].plant.state[2]        # it did change


def test_a_plant_reset_or_given_turbulence_leaves_the_batch_correctly():
    vs = _fleet(20)
    f = FleetPhysics(vs, batch_min=16)
    f.step()
    vs[5].plant.reset(hover_state(1.0, 2.0, 0.0), on_ground=True)      # a reboot
    vs[5].motor_command = MotorCommand(0.0, 0.0, 0.0, 0.0)              # motors off
    f.step()
    assert vs[5].plant.state[:3] == (1.0, 2.0, 0.0) and vs[5].plant.on_ground
    vs[6].plant.set_truth(TABLE_3_1, PlantConfig(turbulence_sigma_m_s=1.0))
    f.step()
    assert vs[6] in f.solo and f.batched == 19


# --- the fleet served: lockstep -------------------------------------------------------------
def _guided_takeoff(c, alt_m):
    c.mav.set_mode_send(c.target_system, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    for _ in range(20):
        c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                1, 0, 0, 0, 0, 0, 0)
        ack = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=2,
                           condition=f"COMMAND_ACK.command=={mavlink.MAV_CMD_COMPONENT_ARM_DISARM}")
        if ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED:
            break
        c.advance(0.5)
    else:
        pytest.fail("arming refused")
    c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0,
                            0, 0, 0, 0, 0, 0, alt_m)
    ack = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=2,
                       condition=f"COMMAND_ACK.command=={mavlink.MAV_CMD_NAV_TAKEOFF}")
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED


def test_each_vehicle_answers_on_its_own_link_and_flies_alone():
    with connect_fleet(3, profile="ardupilot") as fleet:
        for k, c in enumerate(fleet):
            hb = c.wait_heartbeat(timeout=2)
            assert hb.get_srcSystem() == k + 1
            assert c.target_system == k + 1
        # the second takes off; the others stay on the ground at their own homes
        _guided_takeoff(fleet[1], 8.0)
        got = fleet.advance(15.0)
        assert fleet[1].truth.altitude_m == pytest.approx(8.0, abs=0.3)
        for i in (0, 2):
            assert fleet[i].truth.on_ground and fleet[i].truth.altitude_m == 0.0
        # every message a vehicle's connection got came from that vehicle only
        for k, msgs in enumerate(got):
            assert msgs and {m.get_srcSystem() for m in msgs} == {k + 1}
        # homes 5 m apart due east (the lat/lon each vehicle reports)
        lat1, lon1 = fleet[0].truth.lat_deg, fleet[0].truth.lon_deg
        n, e, _ = frames.ned_from_global(fleet[2].truth.lat_deg, fleet[2].truth.lon_deg,
                                         HOME[2], lat1, lon1, HOME[2])
        assert (n, e) == pytest.approx((0.0, 10.0), abs=1e-3)
        assert fleet.time_s == pytest.approx(fleet[0].time_s)


def test_a_fleet_is_deterministic_for_a_seed():
    def flight():
        with connect_fleet(2, profile="px4", seed=7) as fleet:
            for c in fleet:
                c.wait_heartbeat(timeout=2)
            fleet[0].mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                           1, 0, 0, 0, 0, 0, 0)
            got = fleet.advance(3.0)
            return [[m.get_msgbuf() for m in msgs] for msgs in got]
    assert flight() == flight()


def test_large_fleets_batch_their_physics():
    with connect_fleet(BATCH_MIN_VEHICLES, profile="px4") as fleet:
        assert fleet.physics_batched == BATCH_MIN_VEHICLES
        fleet.advance(1.5)                  # the stream phases are spread over 1 s
        assert all(c.messages.get("HEARTBEAT") for c in fleet)
        assert fleet.by_sysid(BATCH_MIN_VEHICLES) is fleet[-1]


def test_a_fleet_with_realistic_sensors_each_vehicle_its_own_noise():
    with connect_fleet(2, profile="px4", sensors="realistic") as fleet:
        fleet.advance(6.0)
        for c in fleet:
            hb = c.messages["HEARTBEAT"]
            assert hb.get_srcSystem() in (1, 2)
            assert c.messages["GPS_RAW_INT"].fix_type >= 3
        a, b = (c.messages["HIGHRES_IMU"] for c in fleet)
        assert (a.xgyro, a.ygyro) != (b.xgyro, b.ygyro)      # seeded seed + k: not the same noise
        for v in fleet._session.vehicles:
            assert v.autopilot.firmware.estimator_status(v.vehicle.t_us).pos_horiz_ok
