"""Shared fakes for the test_mavlink_* tests (no tests here): a CommanderAPI fake that
records calls, and a pymavlink client that round-trips every message through the wire
format in both directions, so what the endpoint emits is known to pack and decode."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.commander.api import MODES, VehicleStatus
from firmware_sim.mavlink import MAVLINK_PARAMS, MavlinkEndpoint
from firmware_sim.mavlink.telemetry import global_position
from firmware_sim.nav.mission import MissionStore
from firmware_sim.params import PARAM_TYPE_FLOAT, PARAM_TYPE_INT, ParamDef, ParamStore

HOME = (47.397742, 8.545594, 488.0)
NAN3 = (math.nan, math.nan, math.nan)


class FakeCommander:
    """Implements CommanderAPI; `refuse[name] = reason` makes a method refuse."""

    def __init__(self):
        self.calls: list[tuple] = []
        self.refuse: dict[str, str] = {}
        self.armed = False
        self.mode = "STABILIZE"
        self.landed = True
        self.in_takeoff = False
        self.in_landing = False
        self.t_us = 0
        self.pos = (0.0, 0.0, 0.0)
        self.vel = (0.0, 0.0, 0.0)
        self.rpy = (0.0, 0.0, 0.0)
        self.home = HOME
        self.home_ned = (0.0, 0.0, 0.0)
        self.motors = (0.0, 0.0, 0.0, 0.0)
        self.pos_sp = NAN3
        self.att_sp = NAN3
        self.prearm = None
        self.messages: list[tuple[int, str]] = []
        self.status_calls = 0
        self.mission = MissionStore()

    def _call(self, name, *args):
        self.calls.append((name,) + args)
        return self.refuse.get(name)

    def names(self):
        return [c[0] for c in self.calls]

    def status(self) -> VehicleStatus:
        self.status_calls += 1
        return VehicleStatus(
            t_us=self.t_us, armed=self.armed, mode=self.mode, landed=self.landed,
            in_takeoff=self.in_takeoff, in_landing=self.in_landing, pos_ned_m=self.pos,
            vel_ned_m_s=self.vel, acc_ned_m_s2=(0.0, 0.0, 0.0), roll_rad=self.rpy[0],
            pitch_rad=self.rpy[1], yaw_rad=self.rpy[2], rate_frd_rad_s=(0.0, 0.0, 0.0),
            motor_w_rad_s=self.motors, motor_max_rad_s=700.0, thrust_fraction=0.5,
            pos_sp_ned_m=self.pos_sp, vel_sp_ned_m_s=NAN3, yaw_sp_rad=math.nan,
            att_sp_rpy_rad=self.att_sp, thrust_sp_fraction=0.5,
            home_lat_deg=self.home[0], home_lon_deg=self.home[1], home_alt_m=self.home[2],
            battery_v=16.2, battery_a=12.5, battery_remaining_pct=87, battery_consumed_mah=250.0,
            origin_lat_deg=HOME[0], origin_lon_deg=HOME[1], origin_alt_m=HOME[2],
            home_ned_m=self.home_ned)

    def prearm_reason(self):
        return self.prearm

    def pop_messages(self):
        out, self.messages = self.messages, []
        return out

    def arm(self, force=False):
        r = self._call("arm", force)
        if r is None:
            self.armed = True
        return r

    def disarm(self, force=False):
        r = self._call("disarm", force)
        if r is None:
            self.armed = False
        return r

    def set_mode(self, mode):
        assert mode in MODES
        r = self._call("set_mode", mode)
        if r is None:
            self.mode = mode
        return r

    def takeoff(self, alt_m):
        assert alt_m is None or (math.isfinite(alt_m) and alt_m > 0)
        return self._call("takeoff", alt_m)

    def land(self):
        r = self._call("land")
        if r is None:
            self.mode = "LAND"
        return r

    def return_to_launch(self):
        r = self._call("return_to_launch")
        if r is None:
            self.mode = "RTL"
        return r

    def reposition(self, pos_ned_m, yaw_rad):
        assert len(pos_ned_m) == 3 and not any(math.isinf(c) for c in pos_ned_m)   # NaN = keep
        assert yaw_rad is None or math.isfinite(yaw_rad)
        return self._call("reposition", pos_ned_m, yaw_rad)

    def follow_target(self, report):
        assert len(report.pos_ned_m) == 3 and all(math.isfinite(v) for v in report.pos_ned_m)
        self.calls.append(("follow_target", report))

    def orbit(self, centre_ned_m, radius_m, speed_m_s, yaw_behaviour, down_m):
        r = self._call("orbit", centre_ned_m, radius_m, speed_m_s, yaw_behaviour, down_m)
        if r is None:
            self.mode = "CIRCLE"
        return r

    def set_speed(self, horizontal_m_s, vertical_m_s):
        for v in (horizontal_m_s, vertical_m_s):
            assert v is None or (math.isfinite(v) and v >= 0)
        return self._call("set_speed", horizontal_m_s, vertical_m_s)

    def set_home(self, lat_deg, lon_deg, alt_m):
        assert all(math.isfinite(v) for v in (lat_deg, lon_deg, alt_m))
        return self._call("set_home", lat_deg, lon_deg, alt_m)

    def set_position_target(self, pos_ned_m, vel_ned_m_s, acc_ned_m_s2, yaw_rad, yaw_rate_rad_s):
        for v in (pos_ned_m, vel_ned_m_s, acc_ned_m_s2):
            assert v is None or (len(v) == 3 and all(math.isfinite(c) for c in v))
        for v in (yaw_rad, yaw_rate_rad_s):
            assert v is None or math.isfinite(v)
        return self._call("set_position_target", pos_ned_m, vel_ned_m_s, acc_ned_m_s2, yaw_rad,
                          yaw_rate_rad_s)

    def set_attitude_target(self, roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s, thrust_fraction,
                            climb_rate_m_s=None):
        assert all(math.isfinite(v) for v in (roll_rad, pitch_rad, thrust_fraction))
        assert all(v is None or math.isfinite(v) for v in (yaw_rad, yaw_rate_rad_s, climb_rate_m_s))
        if climb_rate_m_s is not None:
            self.calls.append(("climb_rate", climb_rate_m_s))
        return self._call("set_attitude_target", roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s,
                          thrust_fraction)

    def manual_control(self, x, y, z, r):
        assert all(math.isfinite(v) for v in (x, y, z, r)) and 0 <= z <= 1
        self.calls.append(("manual_control", x, y, z, r))

    def reboot(self):
        return self._call("reboot")

    # the rest of CommanderAPI: a vehicle with a mission store but no AUTO, fence or GCS check
    def gcs_heartbeat(self):
        pass

    def set_home_current(self):
        """Home here: set_home at the snapshot's position (recorded as a set_home call)."""
        return self.set_home(*global_position(self.status()))

    def fence_enable(self, enable):
        raise NotImplementedError("no geofence")          # DO_FENCE_ENABLE: UNSUPPORTED

    def mission_start(self, first=None):
        return self._call("mission_start", first)

    def mission_set_current(self, seq):
        return self.mission.set_current(seq)

    def mission_reset_jumps(self):
        pass


def make_store(extra=()) -> ParamStore:
    defs = [
        ParamDef("ATC_RLL_P", PARAM_TYPE_FLOAT, 4.5, "1/s^2", 0.0, 100.0, "a gain"),
        ParamDef("DISARM_DELAY", PARAM_TYPE_INT, 10, "s", 0, 127, "an integer"),
        ParamDef("PILOT_TKO_ALT_M", PARAM_TYPE_FLOAT, 2.5, "m", 0.5, 500.0, "take-off altitude"),
    ]
    store = ParamStore(defs + list(extra))
    store.add(MAVLINK_PARAMS)
    return store


class Client:
    """A ground station: packs with its own ids, the vehicle side decodes (and back)."""

    def __init__(self, sysid=255, compid=190, peer="gcs"):
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.peer = peer
        self._vehicle_rx = mavlink.MAVLink(None)
        self._vehicle_tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self._rx = mavlink.MAVLink(None)

    def send(self, ep, msg, now_us=0, mavlink1=False):
        data = msg.pack(self.mav, force_mavlink1=mavlink1)
        decoded = self._vehicle_rx.parse_buffer(data)
        assert decoded and len(decoded) == 1, decoded
        ep.handle(decoded[0], self.peer, now_us)

    def wire(self, out):
        """Pack what poll() returned as the vehicle would, decode it as this client."""
        got = []
        for msg, peer in out:
            data = msg.pack(self._vehicle_tx)
            decoded = self._rx.parse_buffer(data)
            assert decoded and len(decoded) == 1, (msg, decoded)
            got.append((decoded[0], peer))
        return got


class Rig:
    """An endpoint on a fake commander with one client; helpers to step vehicle time."""

    def __init__(self, profile="ardupilot", sysid=1, store=None, **kw):
        self.commander = FakeCommander()
        self.params = store if store is not None else make_store()
        self.ep = MavlinkEndpoint(self.commander, self.params, sysid=sysid, profile=profile, **kw)
        self.gcs = Client()
        self.t_us = 0

    def send(self, msg, client=None, **kw):
        (client or self.gcs).send(self.ep, msg, self.t_us, **kw)

    def poll(self, client=None):
        return (client or self.gcs).wire(self.ep.poll(self.t_us))

    def run(self, seconds, step_us=2500, client=None):
        """Poll every step for `seconds` of vehicle time; all (msg, peer) sent."""
        out = []
        end = self.t_us + int(seconds * 1e6)
        while self.t_us < end:
            self.t_us += step_us
            self.commander.t_us = self.t_us
            out.extend(self.poll(client))
        return out

    def cmd(self, command, *params, confirmation=0, target=(1, 1), client=None):
        p = list(params) + [0.0] * (7 - len(params))
        c = client or self.gcs
        self.send(c.mav.command_long_encode(target[0], target[1], command, confirmation, *p), client=c)
        return self.poll(c)


def of_type(out, kind):
    return [m for m, _ in out if m.get_type() == kind]


def types(out):
    return [m.get_type() for m, _ in out]


def acks(out):
    return [m for m, _ in out if m.get_type() == "COMMAND_ACK"]
