"""ArduCopter's FOLLOW (mode 23; modes/follow_lead.py) on the real vehicle in memory: a lead
vehicle (another MAVLink system) streams GLOBAL_POSITION_INT, the vehicle follows it at the
FOLL_OFS_* offset.  Checked against ArduCopter 4.5's ArduCopter/mode_follow.cpp and
libraries/AP_Follow/AP_Follow.cpp (FOLL_* semantics, AP_FOLLOW_TIMEOUT_MS 3000, the
"Set FOLL_ENABLE = 1" refusal, offsets captured when all zero, own-sysid and FOLL_SYSID
filtering, FOLL_DIST_MAX)."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from support.mavlink_fakes import Client, of_type
from support.stack import HOME, Stack

M = mavlink
NAN = math.nan


class Lead:
    """Another vehicle: where it is [m; NED about home], how it moves [m/s], its heading."""

    def __init__(self, s, sysid=2, compid=1, n=0.0, e=0.0, up=0.0, vn=0.0, ve=0.0, hdg_deg=None, amsl_up=None):
        self.s = s
        self.client = Client(sysid=sysid, compid=compid, peer=f"lead{sysid}.{compid}")
        self.n, self.e, self.up, self.vn, self.ve = n, e, up, vn, ve
        self.hdg_deg = hdg_deg
        self.amsl_up = amsl_up            # its altitude AMSL minus home's, when not `up`

    def send(self):
        lat, lon, _ = frames.global_from_ned(self.n, self.e, 0.0, *HOME)
        alt_mm = round((HOME[2] + (self.up if self.amsl_up is None else self.amsl_up)) * 1000)
        hdg = 65535 if self.hdg_deg is None else round(self.hdg_deg % 360 * 100)
        msg = self.client.mav.global_position_int_encode(
            self.s.t_us // 1000, round(lat * 1e7), round(lon * 1e7), alt_mm, round(self.up * 1000),
            round(self.vn * 100), round(self.ve * 100), 0, hdg)
        self.client.send(self.s.ep, msg, self.s.t_us)

    def step(self, dt):
        self.n += self.vn * dt
        self.e += self.ve * dt


def fly(s, seconds, *leads, every=0.1):
    """Leads move and report at 10 Hz while the vehicle flies."""
    for _ in range(round(seconds / every)):
        for lead in leads:
            lead.step(every)
            lead.send()
        s.run(every)


def airborne(**params):
    """Hovering 10 m above home in GUIDED (arming in FOLLOW is refused), FOLL_* set."""
    s = Stack("ardupilot")
    s.run(0.5)
    assert s.cmd(176, 1, 4)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(400, 1)[0].result == M.MAV_RESULT_ACCEPTED
    assert s.cmd(22, 0, 0, 0, NAN, NAN, NAN, 10.0)[0].result == M.MAV_RESULT_ACCEPTED
    s.run(8.0)
    for name, value in {"FOLL_ENABLE": 1, **params}.items():
        s.session.params.set(name, value)
    return s


def follow(s):
    ack, out = s.cmd(176, 1, 23)
    assert ack.result == M.MAV_RESULT_ACCEPTED, [m.text for m in of_type(out, "STATUSTEXT")]
    assert s.session.commander.mode == "FOLLOW"
    return out


def state(s):
    st = s.session.commander.status()
    return st.pos_ned_m, st.vel_ned_m_s, st.yaw_rad


def test_follow_refused_until_foll_enable_and_never_armable():
    s = Stack("ardupilot")
    s.run(0.5)
    ack, out = s.cmd(176, 1, 23)
    assert ack.result == M.MAV_RESULT_FAILED
    said = [(m.severity, m.text) for m in of_type(out, "STATUSTEXT")]
    assert said == [(M.MAV_SEVERITY_WARNING, "Set FOLL_ENABLE = 1"),        # ModeFollow::init
                    (M.MAV_SEVERITY_WARNING, "Mode change to FOLLOW failed: init failed")]
    assert s.session.commander.mode == "STABILIZE"
    s.session.params.set("FOLL_ENABLE", 1)
    follow(s)                                                               # on the ground, as GUIDED
    ack, out = s.cmd(400, 1)
    assert ack.result == M.MAV_RESULT_FAILED                                # allows_arming false
    assert "Arm: FOLLOW mode not armable" in [m.text for m in of_type(out, "STATUSTEXT")]


def test_follows_a_lead_driving_east_at_the_offset():
    s = airborne(FOLL_OFS_X=-10.0, FOLL_OFS_Y=0.0, FOLL_OFS_Z=-10.0)       # 10 m south, 10 m above
    lead = Lead(s, n=10.0, ve=3.0)
    lead.send()
    follow(s)
    fly(s, 60.0, lead)
    (n, e, d), (vn, ve, _), yaw = state(s)
    assert abs(n - (lead.n - 10.0)) < 0.5 and abs(e - lead.e) < 1.0, (n, e, lead.n, lead.e)
    assert lead.e > 170.0 and abs(d + 10.0) < 0.5
    assert abs(ve - 3.0) < 0.2 and abs(vn) < 0.2
    assert abs(frames.wrap_pi(yaw)) < math.radians(10)                      # FOLL_YAW_BEHAVE 1: faces it (north)
    hb = s.last["HEARTBEAT"]                                                # GUIDED's controller: guided flag
    assert hb.custom_mode == 23 and hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED


def test_offsets_relative_to_the_leads_heading():
    """FOLL_OFS_TYPE 1: x forward, y right of the lead's heading (hdg 90: east) -- 10 m behind
    is 10 m west, not south."""
    s = airborne(FOLL_OFS_TYPE=1, FOLL_OFS_X=-10.0, FOLL_OFS_Z=-10.0)
    lead = Lead(s, e=10.0, ve=2.0, hdg_deg=90.0)
    lead.send()
    follow(s)
    fly(s, 50.0, lead)
    (n, e, _), _, _ = state(s)
    assert abs(n - lead.n) < 1.0 and abs(e - (lead.e - 10.0)) < 1.0, (n, e, lead.e)


def test_zero_offsets_keep_the_station_the_vehicle_had():
    """All FOLL_OFS_* zero: the offset at the start is captured ("N-E-D follow offset
    loaded"), the parameters stay 0, and leaving FOLLOW forgets it."""
    s = airborne()
    lead = Lead(s, n=20.0, e=5.0, vn=2.0)
    lead.send()
    follow(s)
    out = s.run(0.1)
    assert "N-E-D follow offset loaded" in [m.text for m in of_type(out, "STATUSTEXT")]
    fly(s, 30.0, lead)
    (n, e, d), _, _ = state(s)
    assert abs(n - (lead.n - 20.0)) < 1.0 and abs(e - (lead.e - 5.0)) < 0.5 and abs(d + 10.0) < 0.5
    assert [s.session.params[f"FOLL_OFS_{a}"] for a in "XYZ"] == [0.0, 0.0, 0.0]
    assert s.cmd(176, 1, 5)[0].result == M.MAV_RESULT_ACCEPTED              # LOITER, then back
    fly(s, 5.0, lead)
    here, _, _ = state(s)
    gap = lead.n - here[0]                                                  # the new station
    assert gap > 25.0
    follow(s)
    fly(s, 8.0, lead)
    (n, e, _), _, _ = state(s)
    assert abs((lead.n - n) - gap) < 1.5 and abs(e - here[1]) < 0.5, (n, lead.n, gap)


def test_foll_sysid_picks_the_lead_and_0_locks_onto_the_first():
    east, north = 3.0, 3.0

    def flown(sysid_param, first):
        s = airborne(FOLL_SYSID=sysid_param)
        own = Lead(s, sysid=1, compid=154, vn=-north)            # our own system (a companion): never the lead
        a = Lead(s, sysid=2, e=10.0, ve=east)
        b = Lead(s, sysid=3, n=10.0, vn=north)
        leads = [own] + ([a, b] if first == 2 else [b, a])
        for lead in leads:
            lead.send()
        follow(s)
        fly(s, 15.0, *leads)
        return state(s)[1]

    vn, ve, _ = flown(3, first=2)                                 # FOLL_SYSID 3: b, north
    assert abs(vn - north) < 0.3 and abs(ve) < 0.3, (vn, ve)
    vn, ve, _ = flown(0, first=2)                                 # 0: the first heard, a, east
    assert abs(ve - east) < 0.3 and abs(vn) < 0.3, (vn, ve)
    vn, ve, _ = flown(0, first=3)
    assert abs(vn - north) < 0.3 and abs(ve) < 0.3, (vn, ve)


def test_a_lead_beyond_foll_dist_max_is_not_followed():
    s = airborne(FOLL_OFS_X=-10.0, FOLL_OFS_Z=-10.0)
    lead = Lead(s, n=150.0, ve=3.0)                               # FOLL_DIST_MAX 100 m
    lead.send()
    follow(s)
    fly(s, 10.0, lead)
    (n, e, _), vel, _ = state(s)
    assert math.hypot(n, e) < 0.5 and math.hypot(*vel[:2]) < 0.1
    s.session.params.set("FOLL_DIST_MAX", 200.0)
    fly(s, 10.0, lead)
    (n, e, _), vel, _ = state(s)
    assert n > 5.0 and vel[1] > 2.0, (n, vel)


@pytest.mark.parametrize("behave, want_deg", [(0, 0.0), (1, 90.0), (2, -90.0), (3, 180.0)])
def test_yaw_behaviours(behave, want_deg):
    """The lead is east of the vehicle, both drive south at 2 m/s, the lead heading west:
    0 keeps north, 1 faces east, 2 west (the lead's heading), 3 south (the course)."""
    s = airborne(FOLL_YAW_BEHAVE=behave)
    assert abs(state(s)[2]) < math.radians(3)
    lead = Lead(s, e=20.0, vn=-2.0, hdg_deg=270.0)
    lead.send()
    follow(s)
    fly(s, 12.0, lead)
    _, vel, yaw = state(s)
    assert vel[0] < -1.8
    assert abs(frames.wrap_pi(yaw - math.radians(want_deg))) < math.radians(5), math.degrees(yaw)


def test_lost_lead_stops_after_three_seconds_and_is_followed_again():
    s = airborne(FOLL_OFS_X=-10.0, FOLL_OFS_Z=-10.0)
    lead = Lead(s, n=10.0, ve=3.0)
    lead.send()
    follow(s)
    fly(s, 20.0, lead)
    assert abs(state(s)[1][1] - 3.0) < 0.2
    s.run(2.5)                                                    # silent, projected: still following
    assert abs(state(s)[1][1] - 3.0) < 0.2
    s.run(3.0)                                                    # > AP_FOLLOW_TIMEOUT_MS: stop
    (n0, e0, _), vel, _ = state(s)
    assert math.hypot(*vel[:2]) < 0.2 and s.session.commander.mode == "FOLLOW"
    s.run(5.0)
    (n1, e1, _), _, _ = state(s)
    assert math.hypot(n1 - n0, e1 - e0) < 0.5                     # hovering
    lead.e += 10.5 * 3.0                                          # it drove on meanwhile
    behind = lead.e - e1
    fly(s, 20.0, lead)
    (_, e2, _), (_, ve, _), _ = state(s)
    assert 3.0 < ve < 4.5 and lead.e - e2 < behind / 3.0, (ve, behind, lead.e - e2)   # catching up


def test_foll_alt_type_reads_relative_alt_or_amsl():
    """A lead 20 m above our home AMSL whose own home is there (relative_alt 0): with
    FOLL_ALT_TYPE 1 it counts as at our home's height, with 0 as 20 m up."""
    for alt_type, climbs in ((1, False), (0, True)):
        s = airborne(FOLL_ALT_TYPE=alt_type, FOLL_OFS_X=-10.0, FOLL_OFS_Z=-10.0)
        lead = Lead(s, n=10.0, amsl_up=20.0)
        lead.send()
        follow(s)
        fly(s, 8.0, lead)
        (_, _, d), (_, _, vd), _ = state(s)
        assert (-d > 12.0 and vd < -0.5) if climbs else (abs(d + 10.0) < 0.3), (alt_type, d, vd)


def test_follow_target_messages_lead_too_with_the_heading_of_their_attitude():
    """AP_Follow::handle_follow_target_message: FOLLOW_TARGET counts as a lead report (alt
    AMSL), its heading from attitude_q when est_capabilities bit 3 says so."""
    s = airborne(FOLL_OFS_TYPE=1, FOLL_OFS_X=-10.0, FOLL_OFS_Z=-10.0, FOLL_YAW_BEHAVE=2)
    lead = Client(sysid=7, compid=1, peer="ground station follow-me")
    q = frames.quaternion_from_ned_euler(0.0, 0.0, math.radians(90.0))    # facing east
    east = 10.0

    def report():
        lat, lon, _ = frames.global_from_ned(0.0, east, 0.0, *HOME)
        lead.send(s.ep, lead.mav.follow_target_encode(s.t_us // 1000, 1 | 2 | 8, round(lat * 1e7),
                                                      round(lon * 1e7), HOME[2], [0.0, 2.0, 0.0], [0.0] * 3,
                                                      list(q), [0.0] * 3, [0.0] * 3, 0), s.t_us)
    report()
    follow(s)
    for _ in range(400):
        east += 0.2
        report()
        s.run(0.1)
    (n, e, d), _, yaw = state(s)
    assert abs(n) < 1.0 and abs(e - (east - 10.0)) < 1.0 and abs(d + 10.0) < 0.5, (n, e, east)
    assert abs(frames.wrap_pi(yaw - math.radians(90.0))) < math.radians(5)


def test_px4_follow_me_takes_no_global_position_int():
    """PX4's Follow Me follows FOLLOW_TARGET only: a vehicle's GLOBAL_POSITION_INT is no target."""
    s = Stack("px4")
    s.run(0.5)
    s.cmd(400, 1)
    s.cmd(22, 0, 0, 0, NAN, NAN, NAN, HOME[2] + 5.0)
    s.run(8.0)
    lead = Lead(s, n=10.0, vn=2.0)
    lead.send()
    assert s.cmd(176, 1, 4, 8)[0].result == M.MAV_RESULT_ACCEPTED
    fly(s, 10.0, lead)
    (n, e, _), vel, _ = state(s)
    assert math.hypot(n, e) < 0.5 and math.hypot(*vel[:2]) < 0.1                # holds
