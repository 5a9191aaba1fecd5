"""What a mission file would fly, for `mavquad mission check FILE`: the items as the vehicle
would take them (read like mission_file.py reads them, checked with mission.check_item, the
upload rule), the seq-0 home rule per profile (MissionStore.first_seq), and an estimate of
the path length and the flight time with the commander's parameter defaults.

The estimate walks the items the way auto_mode.py flies them: an implicit take-off to
PILOT_TKO_ALT_M when the first flown item is not NAV_TAKEOFF, straight legs at WP_SPD
(DO_CHANGE_SPEED applied) with WP_ACC / WP_ACC_Z trapezoids, holds, loiter and delay
times, DO_JUMP repeats, LAND's two-rate descent and RTL's climb-return-land.  It is a
kinematic bound (no cascade lag, no acceptance radius), so the flown time is a little longer.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.commander.param_defs import COMMANDER_PARAMS
from firmware_sim.nav.mission import GLOBAL_FRAMES, MISSION, Item, MissionStore, check_item, item_from_message

from mavquad.io.mission_file import MissionFileError, _plan_items

M = mavlink
DEFAULT_HOME = (47.397742, 8.545594, 488.0)     # Session's default home
MAX_STEPS = 100_000                             # items walked (DO_JUMP loops are bounded)
REL = (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
GOTO = (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LOITER_UNLIM)


def read_items(path: str) -> list[Item]:
    """Every item of a QGC WPL 110 or .plan file, unchecked; MissionFileError if unreadable."""
    try:
        if str(path).endswith(".plan"):
            return _plan_items(path)
        with open(path, encoding="utf-8") as f:
            first = f.readline()
        if not first.startswith("QGC WPL 110"):
            raise MissionFileError(f"{path}: neither QGC WPL 110 nor a .plan file")
        from pymavlink import mavwp
        wp = mavwp.MAVWPLoader()
        wp.load(str(path))
        return [item_from_message(wp.wp(i)) for i in range(wp.count())]
    except MissionFileError:
        raise
    except OSError as e:
        raise MissionFileError(f"{path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise MissionFileError(f"{path}: not a text file") from None
    except Exception as e:         # mavwp.MAVWPError, json, bad numbers: one line, no traceback
        raise MissionFileError(f"{path}: {e}") from None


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


def trapezoid_s(dist_m: float, speed_m_s: float, acc_m_s2: float) -> float:
    """Time to cover dist from rest to rest at most speed, acceleration acc."""
    if dist_m <= 0.0:
        return 0.0
    if dist_m >= speed_m_s ** 2 / acc_m_s2:
        return dist_m / speed_m_s + speed_m_s / acc_m_s2
    return 2.0 * math.sqrt(dist_m / acc_m_s2)


@dataclass
class Estimate:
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


def estimate(items: list[Item], profile: str = "ardupilot", home=None,
             params: dict[str, float] | None = None) -> Estimate:
    p = {**defaults(), **(params or {})}
    store = MissionStore(home_at_0=(profile == "ardupilot"))
    store.replace(MISSION, items)
    first = store.first_seq()
    home = planned_home(items) if home is None else home
    est = Estimate(first, tuple(home))
    home_ned = [0.0, 0.0, 0.0]
    pos = [0.0, 0.0, 0.0]               # NED about the origin (= home at boot), on the ground
    spd = [p["WP_SPD"], p["WP_SPD_UP"], p["WP_SPD_DN"]]

    def point(it: Item) -> tuple[float, float, float]:
        here = not (math.isfinite(it.x) and math.isfinite(it.y)) or (it.x == 0.0 and it.y == 0.0)
        if it.frame == M.MAV_FRAME_LOCAL_NED:
            n, e, d = it.x, it.y, (it.z if math.isfinite(it.z) else pos[2])
        else:
            alt = it.z if math.isfinite(it.z) else 0.0
            if it.frame in REL:
                alt += home[2]
            n, e, d = frames.ned_from_global(it.x, it.y, alt, *home) if not here else (0, 0, home[2] - alt)
            if not math.isfinite(it.z):
                d = pos[2]
        if here:
            n, e = pos[0], pos[1]
        return (n, e, d)

    def move(to, speed_h=None) -> None:
        h = math.hypot(to[0] - pos[0], to[1] - pos[1])
        dz = to[2] - pos[2]
        v = spd[2] if dz > 0 else spd[1]
        t = max(trapezoid_s(h, speed_h or spd[0], p["WP_ACC"]), trapezoid_s(abs(dz), v, p["WP_ACC_Z"]))
        est.horizontal_m += h
        est.total_m += math.hypot(h, dz)
        est.time_s += t
        pos[:] = to

    def land() -> None:
        low = home_ned[2] - p["LAND_ALT_LOW_M"]
        high = p["LAND_SPD_HIGH_MS"] or spd[2]
        if pos[2] < low:
            d = low - pos[2]
            est.time_s += trapezoid_s(d, high, p["WP_ACC_Z"])
            est.total_m += d
            pos[2] = low
        d = max(0.0, home_ned[2] - pos[2])
        est.time_s += trapezoid_s(d, p["LAND_SPD_MS"], p["WP_ACC_Z"])
        est.total_m += d
        pos[2] = home_ned[2]

    def hold(s: float) -> None:
        if math.isfinite(s) and s > 0.0:
            est.time_s += s
            est.hold_s += s

    flying = False
    jumps: dict[int, int] = {}
    seq = first
    for _ in range(MAX_STEPS):
        if seq >= len(items):
            break
        it, c = items[seq], items[seq].command
        if not flying and (c in GOTO or c in (M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND)):
            flying = True
            if c != M.MAV_CMD_NAV_TAKEOFF:    # AUTO's implicit take-off
                move((pos[0], pos[1], home_ned[2] - p["PILOT_TKO_ALT_M"]))
        if c == M.MAV_CMD_NAV_TAKEOFF:
            alt_d = point(it)[2] if math.isfinite(it.z) and it.z > 0 else home_ned[2] - p["PILOT_TKO_ALT_M"]
            move((pos[0], pos[1], min(alt_d, pos[2])))
            est.flown.append(seq)
        elif c in GOTO:
            move(point(it))
            est.flown.append(seq)
            if c == M.MAV_CMD_NAV_LOITER_UNLIM:
                est.unbounded = f"item {seq} loiters for ever"
                est.ends = "loiters for ever"
                break
            hold(it.p1)
        elif c in (M.MAV_CMD_NAV_DELAY, M.MAV_CMD_CONDITION_DELAY):
            hold(it.p1)
            est.flown.append(seq)
        elif c == M.MAV_CMD_NAV_LAND:
            n, e, _ = point(it)
            move((n, e, pos[2]))
            land()
            est.flown.append(seq)
            est.ends = "lands"
            break
        elif c == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            alt = p["RTL_ALT_M"]
            if alt > 0.0:
                move((pos[0], pos[1], min(pos[2], home_ned[2] - alt)))
            move((home_ned[0], home_ned[1], pos[2]), p["RTL_SPEED_MS"] or None)
            land()
            est.flown.append(seq)
            est.ends = "returns to launch and lands"
            break
        elif c == M.MAV_CMD_DO_CHANGE_SPEED:
            if math.isfinite(it.p2) and it.p2 > 0.0:
                if int(it.p1) in (2, 3):
                    spd[1] = spd[2] = min(10.0, it.p2)
                else:
                    spd[0] = min(30.0, it.p2)
        elif c == M.MAV_CMD_DO_JUMP:
            done = jumps.get(seq, 0)
            if it.p2 < 0:
                est.unbounded = f"item {seq} jumps for ever"
                est.ends = "repeats for ever"
                break
            if done < it.p2:
                jumps[seq] = done + 1
                seq = int(it.p1)
                continue
        elif c == M.MAV_CMD_DO_SET_HOME:
            if it.p1 == 1.0:
                home_ned[:] = pos
            else:
                home_ned[:] = point(it)
        seq += 1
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
