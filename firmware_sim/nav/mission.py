"""The vehicle's mission, fence and rally store, and the rule of what an item may be.

Items are kept as MAVLink gives them (MAV_CMD, MAV_FRAME, params 1-4, x/y/z) with x/y in
degrees for the global frames (MISSION_ITEM_INT's 1e-7 integers converted once, here), so
a download gives back what was uploaded.  The store knows nothing of flight: AUTO
(modes/auto.py) reads it.  Unsupported items are refused at upload (`check_item`), never
skipped in flight.

Seq 0 (docs/MISSIONS.md): with `home_at_0` (the ardupilot profile) seq 0 is home, as in
ArduPilot's AP_Mission (read_cmd_from_storage: "special handling for command #0 which is
home"): whatever a client uploads as item 0 is kept in its slot but never flown, and a
download reads it as the current home (the MAVLink layer builds it).  AUTO starts at 1.
Clients written for ArduPilot (MAVProxy, QGC, Mission Planner, DroneKit, MAVSDK's ArduPilot
path) upload a home placeholder there.  In the px4 profile item 0 is the first item flown.

Files (QGC WPL 110, .plan) are the host's: mavquad/io/mission_file.py.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames

M = mavlink
MISSION, FENCE, RALLY = M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY
TYPES = (MISSION, FENCE, RALLY)
MAX_ITEMS = {MISSION: 700, FENCE: 100, RALLY: 20}
MAX_ALT_M = 20000.0

GLOBAL_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                 M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
NAV_FRAMES = GLOBAL_FRAMES + (M.MAV_FRAME_LOCAL_NED,)
REL_FRAMES = (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
# commands that fly somewhere (need a position frame) / that only act or wait
NAV_COMMANDS = frozenset({M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME,
                          M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF,
                          M.MAV_CMD_NAV_DELAY})
OTHER_COMMANDS = frozenset({M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_DO_JUMP, M.MAV_CMD_DO_SET_HOME,
                            M.MAV_CMD_CONDITION_DELAY, M.MAV_CMD_CONDITION_YAW})
# camera and gimbal items: accepted and passed over in AUTO (mavquad has neither), as PX4's
# mavlink_mission.cpp accepts them (format_mavlink_mission_item's MAV_FRAME_MISSION list) and
# ArduCopter's AP_Mission most of them: MAVSDK's mission examples put a gimbal item in
PAYLOAD_COMMANDS = frozenset({
    M.MAV_CMD_DO_CONTROL_VIDEO, M.MAV_CMD_DO_DIGICAM_CONTROL, M.MAV_CMD_DO_MOUNT_CONFIGURE,
    M.MAV_CMD_DO_MOUNT_CONTROL, M.MAV_CMD_DO_SET_CAM_TRIGG_DIST, M.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,
    M.MAV_CMD_DO_TRIGGER_CONTROL, M.MAV_CMD_IMAGE_START_CAPTURE, M.MAV_CMD_IMAGE_STOP_CAPTURE,
    M.MAV_CMD_VIDEO_START_CAPTURE, M.MAV_CMD_VIDEO_STOP_CAPTURE, M.MAV_CMD_SET_CAMERA_MODE,
    M.MAV_CMD_SET_CAMERA_ZOOM, M.MAV_CMD_SET_CAMERA_FOCUS, M.MAV_CMD_SET_CAMERA_SOURCE,
    M.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, M.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE})
# fence and rally items (the geofence and RTL's rally points use them)
TYPE_COMMANDS = {
    MISSION: NAV_COMMANDS | OTHER_COMMANDS | PAYLOAD_COMMANDS,
    FENCE: frozenset({M.MAV_CMD_NAV_FENCE_RETURN_POINT, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                      M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                      M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION}),
    RALLY: frozenset({M.MAV_CMD_NAV_RALLY_POINT}),
}
# a NAV item whose lat/lon may be 0 / NaN ("here")
HERE_OK = frozenset({M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_LOITER_UNLIM,
                     M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_DELAY})


class Item(NamedTuple):
    command: int
    frame: int
    p1: float
    p2: float
    p3: float
    p4: float
    x: float            # latitude [deg] in the global frames, north [m] in LOCAL_NED
    y: float
    z: float            # altitude [m] (AMSL or above home, per frame); LOCAL_NED: down [m]
    autocontinue: int = 1


def item_position_paper(item: Item, origin, home_alt_m: float) -> tuple[float, float, float] | None:
    """An item's point in the paper frame (mission, fence and rally items alike): lat/lon
    [deg] with the altitude AMSL (GLOBAL) or above home (RELATIVE_ALT), or north/east/down
    [m] about the origin (LOCAL_NED).  None without a usable horizontal position (not
    finite, lat/lon out of range, another frame); z is NaN when the altitude is not finite.
    origin: (lat, lon, alt AMSL) of the local frame; home_alt_m: home's altitude AMSL."""
    if not (math.isfinite(item.x) and math.isfinite(item.y)):
        return None
    alt_ok = math.isfinite(item.z)
    if item.frame in GLOBAL_FRAMES:
        if abs(item.x) > 90.0 or abs(item.y) > 180.0:
            return None
        alt = item.z + (home_alt_m if item.frame in REL_FRAMES else 0.0) if alt_ok else origin[2]
        ned = frames.ned_from_global(item.x, item.y, alt, *origin)
    elif item.frame == M.MAV_FRAME_LOCAL_NED:
        ned = (item.x, item.y, item.z if alt_ok else 0.0)
    else:
        return None
    x, y, z = frames.paper_from_ned(*ned)
    return x, y, (z if alt_ok else math.nan)


def item_from_message(msg) -> Item:
    """An Item from MISSION_ITEM_INT (x/y 1e-7 deg in global frames) or MISSION_ITEM."""
    x, y = float(msg.x), float(msg.y)
    if msg.get_type() == "MISSION_ITEM_INT" and msg.frame in GLOBAL_FRAMES + (M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                                                                         M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT):
        x, y = msg.x * 1e-7, msg.y * 1e-7
    elif msg.get_type() == "MISSION_ITEM_INT" and msg.frame == M.MAV_FRAME_LOCAL_NED:
        x, y = msg.x * 1e-4, msg.y * 1e-4
    return Item(msg.command, msg.frame, float(msg.param1), float(msg.param2), float(msg.param3),
                float(msg.param4), x, y, float(msg.z), int(msg.autocontinue))


def check_item(item: Item, mission_type: int, seq: int, count: int) -> tuple[int, str | None]:
    """(MAV_MISSION_RESULT, reason) for one uploaded item: ACCEPTED, None when it can be flown."""
    if item.command not in TYPE_COMMANDS.get(mission_type, ()):
        return M.MAV_MISSION_UNSUPPORTED, f"mission item {seq}: command {item.command} not supported"
    if item.command in NAV_COMMANDS or mission_type != MISSION:
        if item.frame not in NAV_FRAMES and item.command not in (M.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                                                                 M.MAV_CMD_NAV_DELAY):
            return M.MAV_MISSION_UNSUPPORTED_FRAME, f"mission item {seq}: frame {item.frame} not supported"
        if item.command not in HERE_OK and mission_type == MISSION:
            if not (math.isfinite(item.x) and math.isfinite(item.y)):
                return M.MAV_MISSION_INVALID_PARAM5_X, f"mission item {seq}: position not given"
            if not math.isfinite(item.z):
                return M.MAV_MISSION_INVALID_PARAM7, f"mission item {seq}: altitude not given"
        if math.isfinite(item.z) and abs(item.z) > MAX_ALT_M:
            return M.MAV_MISSION_INVALID_PARAM7, f"mission item {seq}: altitude {item.z:g} m out of range"
        if item.frame in GLOBAL_FRAMES and math.isfinite(item.x) and math.isfinite(item.y):
            if abs(item.x) > 90.0 or abs(item.y) > 180.0:
                return M.MAV_MISSION_INVALID_PARAM5_X, f"mission item {seq}: latitude/longitude out of range"
    if item.command == M.MAV_CMD_DO_JUMP:
        if not (math.isfinite(item.p1) and 0 <= item.p1 < count and int(item.p1) != seq):
            return M.MAV_MISSION_INVALID_PARAM1, f"mission item {seq}: DO_JUMP target {item.p1:g} not in the mission"
    if item.command in (M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_CONDITION_DELAY, M.MAV_CMD_NAV_DELAY):
        if not (math.isfinite(item.p1) and item.p1 >= 0.0):
            return M.MAV_MISSION_INVALID_PARAM1, f"mission item {seq}: time {item.p1:g} s not valid"
    return M.MAV_MISSION_ACCEPTED, None


class MissionStore:
    """Mission, fence and rally items; the current mission item; progress for telemetry."""

    def __init__(self, home_at_0: bool = True):
        self.home_at_0 = home_at_0
        self.items: dict[int, list[Item]] = {t: [] for t in TYPES}
        self.current = 0
        self.chosen = False                   # current set by a client since the last upload
        self.state = M.MISSION_STATE_NO_MISSION
        self.reached: list[int] = []          # MISSION_ITEM_REACHED seqs not yet sent
        self.version = 0                      # bumped at every change of the mission
        # the host's storage (mission, fence and rally files): saver(type) writes a type
        # (MAV_MISSION_TYPE_ALL: every type) and returns why it could not, None once it is
        # on disk; the protocol calls it before its MISSION_ACK (ACCEPTED means stored)
        self.saver: Callable[[int], str | None] | None = None

    @property
    def mission(self) -> list[Item]:
        return self.items[MISSION]

    def replace(self, mission_type: int, items: list[Item]) -> None:
        self.items[mission_type] = list(items)
        if mission_type == MISSION:
            self.version += 1
            self.current = self.first_seq()
            self.chosen = False
            self.state = M.MISSION_STATE_NOT_STARTED if self.flyable() else M.MISSION_STATE_NO_MISSION
            self.reached.clear()

    def save(self, mission_type: int) -> str | None:
        """Store a changed type with the host (no saver: nothing to do); why it failed."""
        return self.saver(mission_type) if self.saver is not None else None

    def clear(self, mission_type: int) -> None:
        for t in (TYPES if mission_type == M.MAV_MISSION_TYPE_ALL else (mission_type,)):
            if t in self.items:
                self.replace(t, [])

    def is_home_item(self, seq: int) -> bool:
        """Seq 0 of the ardupilot profile: the home slot (the module docstring)."""
        return self.home_at_0 and seq == 0

    def first_seq(self) -> int:
        """The first item AUTO flies (1 when seq 0 is home, see the module docstring)."""
        return 1 if self.home_at_0 else 0

    def flyable(self) -> bool:
        return len(self.mission) > self.first_seq()

    def set_current(self, seq: int) -> str | None:
        if self.home_at_0 and seq == 0 and self.flyable():
            seq = 1     # AP_Mission::set_current_cmd: 0 restarts the mission at its first item
        if not self.first_seq() <= seq < len(self.mission):
            return f"mission item {seq} does not exist"
        self.current = seq
        self.chosen = True
        if self.state == M.MISSION_STATE_COMPLETE:
            self.state = M.MISSION_STATE_NOT_STARTED
        return None

    def mark_reached(self, seq: int) -> None:
        if len(self.reached) < 64:
            self.reached.append(seq)

    def pop_reached(self) -> list[int]:
        out, self.reached = self.reached, []
        return out
