"""What a mission file would fly, for `mavquad mission check FILE`: the items as the vehicle
would take them (read like mission_file.py reads them, checked with mission.check_item, the
upload rule), the seq-0 home rule per profile (MissionStore.first_seq), and an estimate of
the path length and the flight time with the commander's parameter defaults (the profile's:
commander/param_defs.py PROFILE_DEFAULTS).

The estimate is the firmware's own AUTO mode (firmware_sim/modes/auto.py, through the
Commander: implicit take-off, speed caps, pass-through corners, holds, DO_JUMP repeats,
DO_SET_HOME, LAND's two-rate descent, RTL's climb-return-land) flown on a kinematic vehicle
(mavquad/sim/kinematic.py) that is where its setpoint is: no cascade lag, so the flown time
is a little longer.  A timed hold at rest is skipped over (only the clock moves there), so
a long delay costs nothing to estimate; more than MAX_FLIGHT_S of flying is reported as
unbounded.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.commander.commander import Commander, commander_tables
from firmware_sim.commander.param_defs import COMMANDER_PARAMS
from firmware_sim.nav.geofence import POLYGON, Fence, Limits
from firmware_sim.nav.mission import (FENCE, GLOBAL_FRAMES, MISSION, RALLY, Item, check_item,
                                      item_position_paper)
from firmware_sim.nav.mission_walk import GOTO, WAIT
from firmware_sim.params import ParamStore

from mavquad.io.mission_file import MissionFile, read_mission_file
from mavquad.sim.kinematic import KinematicVehicle

M = mavlink
DEFAULT_HOME = (47.397742, 8.545594, 488.0)     # Session's default home
MAX_FLIGHT_S = 2 * 3600.0      # flown (not holding) longer than this: reported as unbounded
REL = (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)


def read_items(path: str) -> list[Item]:
    """Every mission item of a QGC WPL 110 or .plan file, unchecked; MissionFileError if
    unreadable."""
    return read_mission_file(path).mission


def refusals(items: list[Item]) -> dict[int, str]:
    """seq -> the upload's reason for each item the vehicle would refuse (empty: all accepted)."""
    out = {}
    for seq, it in enumerate(items):
        _, reason = check_item(it, MISSION, seq, len(items))
        if reason:
            out[seq] = reason
    return out


def defaults() -> dict[str, float]:
    return {d.name: d.default for d in COMMANDER_PARAMS}


@dataclass
class MissionEstimate:
    first_seq: int
    home: tuple[float, float, float]
    horizontal_m: float = 0.0
    total_m: float = 0.0
    time_s: float = 0.0
    hold_s: float = 0.0
    flown: list[int] = field(default_factory=list)
    unbounded: str | None = None      # why the time has no end (LOITER_UNLIM, DO_JUMP for ever)
    ends: str = "holds its last point"


def planned_home(items: list[Item]) -> tuple[float, float, float]:
    """Where the file means the vehicle to start: its home item (item 0, NAV_WAYPOINT in frame
    GLOBAL, AMSL), else the first item with a position (at ground level), else Session's
    default home.  The vehicle itself starts where it boots (`mavquad run --home`)."""
    if items and items[0].command == M.MAV_CMD_NAV_WAYPOINT and items[0].frame == M.MAV_FRAME_GLOBAL:
        return (items[0].x, items[0].y, items[0].z)
    for it in items:
        if (it.frame in GLOBAL_FRAMES and math.isfinite(it.x) and math.isfinite(it.y)
                and not (it.x == 0.0 and it.y == 0.0)):
            alt = DEFAULT_HOME[2] if it.frame in REL or not math.isfinite(it.z) else it.z
            return (it.x, it.y, alt)
    return DEFAULT_HOME


def _hold_s(it: Item) -> float:
    """The time an item holds when flown [s]: a waypoint's or loiter's param1, a delay."""
    if it.command in GOTO + WAIT and math.isfinite(it.p1) and it.p1 > 0.0:
        return it.p1
    return 0.0


def _skip_hold(auto, vehicle: KinematicVehicle, t_us: int, step_us: int) -> int:
    """During a timed hold (a waypoint's param1, a delay) with the vehicle at rest, nothing
    but the clock moves: jump to the step before it ends (a long hold costs no steps)."""
    until = auto.hold_until
    if (until is None or auto.kind not in ("goto", "wait") or (auto.kind == "goto" and not auto.reached)
            or any(v != 0.0 for v in vehicle.vel) or vehicle.psi_rate != 0.0):
        return t_us
    last = until - step_us - (until - t_us) % step_us      # on the step grid, before the end
    return max(t_us, last)


def estimate(items: list[Item], profile: str = "ardupilot", home=None,
             params: dict[str, float] | None = None, rally: list[Item] = ()) -> MissionEstimate:
    """Fly the mission with the vehicle's AUTO mode on a kinematic vehicle, from landed and
    armed at `home` (default: planned_home) until it ends, loiters or repeats for ever.
    rally: rally items (a .plan's), where its RTL goes by the vehicle's rule (rally.py)."""
    home = planned_home(items) if home is None else home
    store = ParamStore(commander_tables(profile))          # at the profile's defaults
    for name, value in (params or {}).items():
        store.set(name, value)
    vehicle = KinematicVehicle()
    c = Commander(store, *home, firmware=vehicle, guided_is_offboard=(profile == "px4"))
    c.mission.home_at_0 = profile == "ardupilot"
    c.mission.replace(MISSION, items)
    c.mission.replace(RALLY, list(rally))
    c.mission_loaded()
    est = MissionEstimate(c.mission.first_seq(), tuple(home))
    step_us = int(round(1e6 / store["POS_RATE_HZ"])) if "POS_RATE_HZ" in store else 20_000
    t_us = 0
    c.update(vehicle.sample(t_us), t_us)
    c.arm(force=True)
    reason = c.mission_start()
    if reason:
        est.ends = f"is not flown: {reason}"
        return est
    mission, auto = c.mission, c.modes["AUTO"]
    seen = auto.started
    for _ in range(int(MAX_FLIGHT_S * 1e6 / step_us)):
        t_us = _skip_hold(auto, vehicle, t_us, step_us) + step_us
        before = list(vehicle.pos)
        vehicle.follow(c.update(vehicle.sample(t_us), t_us))
        c.pop_messages()
        h = math.hypot(vehicle.pos[0] - before[0], vehicle.pos[1] - before[1])
        est.horizontal_m += h
        est.total_m += math.hypot(h, vehicle.pos[2] - before[2])
        est.time_s = t_us / 1e6
        if auto.started != seen:                     # a NAV item began this step
            seen = auto.started
            est.flown.append(mission.current)
            est.hold_s += _hold_s(mission.mission[mission.current])
        it = mission.mission[mission.current] if mission.current < len(mission.mission) else None
        forever = [seq for seq in auto.jumps if mission.mission[seq].p2 < 0]
        if forever:
            est.unbounded = f"item {forever[0]} jumps for ever"
            est.ends = "repeats for ever"
            break
        if it is not None and it.command == M.MAV_CMD_NAV_LOITER_UNLIM and auto.reached:
            est.unbounded = f"item {mission.current} loiters for ever"
            est.ends = "loiters for ever"
            break
        if c.mode != "AUTO":
            est.ends = f"stops in {c.mode}"
            break
        if mission.state == M.MISSION_STATE_COMPLETE:
            if not c.flying:
                last = it.command if it is not None else None
                est.ends = ("returns to launch and lands" if last == M.MAV_CMD_NAV_RETURN_TO_LAUNCH
                            else "lands")
            break
    else:
        est.unbounded = f"still flying after {MAX_FLIGHT_S / 3600:g} h of flight"
    return est


def item_row(seq: int, it: Item) -> tuple[str, str, str]:
    """(command name, frame name, position text) for the table."""
    cmd = M.enums["MAV_CMD"].get(it.command)
    name = cmd.name.replace("MAV_CMD_", "") if cmd is not None else str(it.command)
    fr = M.enums["MAV_FRAME"].get(it.frame)
    frame = fr.name.replace("MAV_FRAME_", "") if fr is not None else str(it.frame)
    if it.frame == M.MAV_FRAME_LOCAL_NED:
        where = f"N {it.x:.2f} E {it.y:.2f} D {it.z:.2f} m"
    elif it.x == 0.0 and it.y == 0.0 or not (math.isfinite(it.x) and math.isfinite(it.y)):
        where = f"here {it.z:.1f} m" if math.isfinite(it.z) else "here"
    else:
        where = f"{it.x:.7f} {it.y:.7f} {it.z:.1f} m"
    return name, frame, where


def fence_rally_lines(mf: MissionFile, home, items: list[Item] | None = None) -> list[str]:
    """What a .plan's geofence and rally points are, seen from `home` [deg, deg, m AMSL]: the
    fence's zones, home and each mission point the item fence would call outside (the
    vehicle accepts such a mission; with FENCE_ENABLE on, AUTO would meet the breach), and
    each rally point's distance from home.  items: the mission as numbered for the vehicle
    (mission_file.as_uploaded; default the file's)."""
    lines = []
    origin = tuple(home)
    fence_items = mf.items.get(FENCE)
    if fence_items:
        fence = Fence(fence_items, origin, (0.0, 0.0, 0.0), Limits(types=POLYGON))
        if fence.invalid:
            lines.append(f"fence: {len(fence_items)} items, invalid: {fence.invalid}")
        else:
            lines.append(f"fence: {', '.join(zn.name for zn in fence.zones)}")
            bits, text = fence.breach((0.0, 0.0, 0.0))
            if bits:
                lines.append(f"fence: home is {text}")
            for seq, it in enumerate(mf.mission if items is None else items):
                pos = item_position_paper(it, origin, origin[2])
                if (pos is None or (it.x == 0.0 and it.y == 0.0 and it.frame != M.MAV_FRAME_LOCAL_NED)
                        or (items is not None and seq < len(items) - len(mf.mission))):   # the home slot
                    continue
                bits, text = fence.breach(pos)
                if bits:
                    lines.append(f"fence: item {seq} is {text}")
    elif FENCE in mf.items:
        lines.append("fence: none")
    rally = mf.items.get(RALLY)
    if rally:
        for seq, it in enumerate(rally):
            pos = item_position_paper(it, origin, origin[2])
            where = f"{math.hypot(pos[0], pos[1]):.1f} m from home" if pos else "no position"
            lines.append(f"rally point {seq}: {it.x:.7f} {it.y:.7f}, {it.z:g} m, {where}")
    elif RALLY in mf.items:
        lines.append("rally: none")
    return lines
