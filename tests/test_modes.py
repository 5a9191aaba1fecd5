"""Flight modes as objects (firmware_sim/modes/): the registry per profile, the arbiter's
ownership rule, and the mission interpreter shared by AUTO and `mavquad mission check`."""
import inspect
import math

import pytest
from pymavlink.dialects.v20 import all as M

from firmware_sim.commander.api import MODES
from firmware_sim.commander.arbiter import PILOT, ModeArbiter
from firmware_sim.commander.commander import Commander
from firmware_sim.control.param_table import CASCADE_PARAMS
from firmware_sim.firmware import Firmware
from firmware_sim.modes.base import Mode
from firmware_sim.modes.registry import mode_registry
from firmware_sim.nav.mission import Item
from firmware_sim.params import ParamStore
from firmware_sim.types import Estimate, SensorSample
from mavquad.experiments.mission_report import estimate

HOME = (47.397742, 8.545594, 488.0)


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_registry_has_one_object_per_firmware_mode_each_class_in_its_own_file(profile):
    modes = mode_registry(profile)
    assert tuple(modes) == MODES
    files = set()
    for name, mode in modes.items():
        assert isinstance(mode, Mode) and mode.name == name
        files.add(inspect.getsourcefile(type(mode)))
    assert len(files) == len(MODES)                 # no two modes share a file
    assert modes["GUIDED"].offboard is (profile == "px4")
    assert mode_registry(profile)["AUTO"] is not modes["AUTO"]     # per vehicle, no shared state
    with pytest.raises(ValueError):
        mode_registry("inav")


def test_mode_attributes_replace_the_string_lists():
    modes = mode_registry()
    assert {n for n, m in modes.items() if not m.armable} == {"RTL", "LAND", "BRAKE", "CIRCLE", "FOLLOW"}
    assert {n for n, m in mode_registry("px4").items() if not m.armable} == {"RTL", "LAND", "CIRCLE", "FOLLOW"}
    assert {n for n, m in modes.items() if m.manual_throttle} == {"STABILIZE"}
    assert {n for n, m in modes.items() if m.pilot_climb} == {"ALT_HOLD", "LOITER", "POSHOLD"}
    assert {n for n, m in modes.items() if m.keeps_takeoff} == {"GUIDED"}


class Rig:
    def __init__(self, **kw):
        self.params = ParamStore(CASCADE_PARAMS)
        self.fw = Firmware(self.params)
        self.c = Commander(self.params, *HOME, firmware=self.fw, **kw)
        self.t_us = 0
        self.z = 0.0

    def run(self, seconds=0.1):
        for _ in range(int(round(seconds / 0.02))):
            e = Estimate(0.0, 0.0, self.z, 0, 0, 0, 0, 0, 0, 0, 0, 0)
            self.fw.update(SensorSample(self.t_us, e, self.z <= 0.0, 16.8, 0.3), self.t_us)
            self.t_us += 20_000
            sp = self.fw.position_setpoint       # a vehicle that is where its setpoint is
            if sp is not None and math.isfinite(sp.z_m):
                self.z = max(0.0, sp.z_m)


def test_arbiter_switch_records_owner_and_calls_exit_then_enter():
    calls = []

    class Probe(Mode):
        def __init__(self, name):
            self.name = name

        def enter(self, ctx):
            calls.append(("enter", self.name))

        def exit(self, ctx):
            calls.append(("exit", self.name))

    r = Rig()
    r.run()
    arb = ModeArbiter({"A": Probe("A"), "B": Probe("B")}, r.c.ctx, "A")
    token = object()
    arb.switch("B", by=token)
    assert calls == [("exit", "A"), ("enter", "B")] and arb.owner is token and r.c.ctx.mode == "B"
    arb.switch("B", by=PILOT)                       # already active: nothing, owner kept
    assert len(calls) == 2 and arb.owner is token
    arb.switch("B", by=PILOT, force=True)           # arming restarts the mode: no exit
    assert calls[2:] == [("enter", "B")] and arb.owner is PILOT


def test_failsafe_lets_go_once_somebody_else_switched_even_back_to_its_mode():
    r = Rig()
    r.run()
    r.params.set("FS_GCS_ENABLE", 5)                # LAND on GCS loss
    r.c.gcs_heartbeat()
    assert r.c.set_mode("GUIDED") is None and r.c.arm() is None and r.c.takeoff(5.0) is None
    r.run(1.0)
    assert r.c.flying and r.z > 0.5
    r.run(r.params["FS_GCS_TIMEOUT"] + 0.5)
    assert r.c.mode == "LAND" and r.c.failsafe is not None
    # the pilot chooses LOITER and then LAND again before the next update: the failsafe
    # no longer owns the mode (it was the pilot's choice), so it lets go
    r.c.set_mode("LOITER")
    r.c.set_mode("LAND")
    r.run(0.04)
    assert r.c.mode == "LAND" and r.c.failsafe is None


def _item(cmd, lat=0.0, lon=0.0, alt=10.0, p1=0.0, p2=0.0, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT):
    return Item(cmd, frame, p1, p2, 0.0, 0.0, lat, lon, alt, 1)


def _square(hold_s):
    d = 40.0 / 111_320.0
    lon_d = 40.0 / (111_320.0 * math.cos(math.radians(HOME[0])))
    corners = [(d, 0), (d, lon_d), (0, lon_d), (0, 0)]
    items = [_item(M.MAV_CMD_NAV_WAYPOINT, *HOME[:2], HOME[2], frame=M.MAV_FRAME_GLOBAL),
             _item(M.MAV_CMD_NAV_TAKEOFF)]
    items += [_item(M.MAV_CMD_NAV_WAYPOINT, HOME[0] + a, HOME[1] + b, p1=hold_s, p2=2.0) for a, b in corners]
    return items + [_item(M.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0)]


def test_mission_check_flies_the_auto_mode_pass_through_corners_cut_the_path():
    passing, holding = estimate(_square(0.0), home=HOME), estimate(_square(0.5), home=HOME)
    assert passing.ends == holding.ends == "lands" and passing.unbounded is None
    assert passing.flown == holding.flown == [1, 2, 3, 4, 5, 6]
    assert holding.hold_s == pytest.approx(4 * 0.5)
    # pass-through corners (arcs within 1 m of each waypoint) are shorter and faster than
    # stopping at each one: the walk this test checks is AUTO's own (modes/auto.py)
    assert holding.horizontal_m == pytest.approx(160.0, abs=0.2)
    # three corners (the fourth stops before the landing), about 1 m saved at each
    assert holding.horizontal_m - 4.0 < passing.horizontal_m < holding.horizontal_m - 2.0
    assert passing.time_s < holding.time_s - holding.hold_s - 2.0


def test_mission_check_reports_missions_that_never_end():
    loiter = _square(0.0)[:3] + [_item(M.MAV_CMD_NAV_LOITER_UNLIM)]
    e = estimate(loiter, home=HOME)
    assert e.unbounded == "item 3 loiters for ever" and e.ends == "loiters for ever"
    jump = _square(0.0)[:4] + [_item(M.MAV_CMD_DO_JUMP, p1=2, p2=-1)]
    e = estimate(jump, home=HOME)
    assert e.unbounded == "item 4 jumps for ever" and e.flown[:3] == [1, 2, 3]


def test_mission_check_vehicle_status_reads_like_a_flying_vehicle():
    """The kinematic vehicle offers what the commander reads of a firmware: a status taken
    mid-mission says AUTO, airborne, at the setpoint, motors unknown (0)."""
    from firmware_sim.params import ParamStore as Store
    from firmware_sim.commander.commander import COMMANDER_TABLES
    from mavquad.sim.kinematic import KinematicVehicle
    v = KinematicVehicle()
    c = Commander(Store(COMMANDER_TABLES), *HOME, firmware=v)
    c.mission.replace(0, _square(0.0))
    c.mission_loaded()
    t = 0
    c.update(v.sample(t), t)
    assert c.arm(force=True) is None and c.mission_start() is None
    for _ in range(500):
        t += 20_000
        v.follow(c.update(v.sample(t), t))
    s = c.status()
    assert s.mode == "AUTO" and s.armed and not s.landed and s.motor_w_rad_s == (0.0,) * 4
    assert s.pos_ned_m[2] == pytest.approx(-10.0, abs=0.5)
    assert s.pos_sp_ned_m[2] == pytest.approx(s.pos_ned_m[2], abs=0.2)


def test_mission_check_skips_long_holds_exactly(monkeypatch):
    """A careless file (a delay of 10^6 s) is estimated exactly: the hold at rest is skipped
    over, not stepped through at 50 Hz; and skipping changes no figure of a mission."""
    from mavquad.experiments import mission_report
    items = _square(0.0)[:2] + [_item(M.MAV_CMD_NAV_DELAY, p1=1e6)]
    e = estimate(items, home=HOME)
    assert e.hold_s == 1e6 and 1e6 < e.time_s < 1e6 + 30.0 and e.unbounded is None
    skipped = estimate(_square(7.0), home=HOME)
    monkeypatch.setattr(mission_report, "_skip_hold", lambda auto, vehicle, t_us, step_us: t_us)
    stepped = estimate(_square(7.0), home=HOME)
    assert skipped.hold_s == stepped.hold_s == pytest.approx(28.0)
    assert (skipped.time_s, skipped.horizontal_m, skipped.total_m, skipped.flown) == \
        (stepped.time_s, stepped.horizontal_m, stepped.total_m, stepped.flown)


@pytest.mark.parametrize("mode", [0, 2, 5])      # STABILIZE, ALT_HOLD, LOITER (ArduCopter numbers)
def test_yaw_stick_on_the_ground_does_not_wind_up_the_heading(mode):
    """Landed and armed with the yaw stick held full right for 3 s, then the throttle up: the
    vehicle leaves the ground at the heading it sat at, not 3 s x PILOT_Y_RATE round (as
    ArduCopter, which resets the yaw target while landed: Mode::make_safe_ground_handling)."""
    from support.stack import Stack
    s = Stack("ardupilot")
    s.run(0.5)
    assert s.cmd(176, 1, mode)[0].result == M.MAV_RESULT_ACCEPTED

    def sticks(z, r):
        s.send(s.gcs.mav.manual_control_encode(1, 0, 0, z, r, 0))
    psi0 = s.vehicle.plant.state[8]            # the paper's psi [rad]
    for _ in range(5):
        sticks(0, 0)
        s.run(0.1)
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    for _ in range(30):                        # 3 s, throttle low, yaw full right
        sticks(0, 1000)
        s.run(0.1)
    assert abs(s.vehicle.plant.state[8] - psi0) < math.radians(2)      # sat still on the ground
    for _ in range(30):                        # throttle up, yaw centred
        sticks(800, 0)
        s.run(0.1)
    assert s.vehicle.plant.state[2] > 0.5                               # airborne
    assert abs(s.vehicle.plant.state[8] - psi0) < math.radians(5)
    for _ in range(10):                        # the same stick in the air turns it
        sticks(500, 1000)
        s.run(0.1)
    assert abs(s.vehicle.plant.state[8] - psi0) > math.radians(20)
