"""Mission files, read and written for the vehicle and for `mavquad mission check`:

- `run --mission FILE`: QGC WPL 110 (wpl_file.py) or a QGC `.plan` (plan_file.py), told by
  the content.  A .plan is the whole plan: its mission, geofence and rally points replace
  the vehicle's, as QGC's upload of the plan would; a WPL file holds the mission only.
- the files kept beside `--params FILE`: FILE.mission, FILE.fence and FILE.rally, each QGC
  WPL 110 with the items of its type (the layout of MAVProxy's `wp save`, `fence save` and
  `rally save`), written atomically (atomic.py) whenever the vehicle's copy changes.

Each of mission, fence and rally is taken whole or not at all: a mission with one bad item
is not flown without it (its DO_JUMP targets and the item numbers a client sees would shift).
Errors name the line (WPL) or the item (.plan): `FILE:LINE: why`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.nav.geofence import zones_from_items
from firmware_sim.nav.mission import FENCE, MISSION, RALLY, Item, check_item
from mavquad.io.atomic import atomic_write
from mavquad.io.plan_file import PlanError, parse_plan
from mavquad.io.wpl_file import WplError, format_wpl, is_wpl, parse_wpl

M = mavlink
TYPE_NAMES = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}


class MissionFileError(ValueError):
    """The file cannot be read or holds an item the vehicle does not take: one-line reason;
    .errors: every reason, one line each."""

    def __init__(self, message: str, errors: list[str] | None = None):
        super().__init__(message)
        self.errors = errors or [message]


@dataclass
class MissionFile:
    path: str
    kind: str                                   # "wpl" or "plan"
    items: dict[int, list[Item]]                # by mission type: MISSION always, FENCE/RALLY in a .plan
    labels: dict[int, list[str]] = field(default_factory=dict)   # where each item is in the file
    home: tuple[float, float, float] | None = None               # a .plan's plannedHomePosition
    notes: list[str] = field(default_factory=list)

    @property
    def mission(self) -> list[Item]:
        return self.items[MISSION]


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except UnicodeDecodeError:
        raise MissionFileError(f"{path}:1: not a text file (neither QGC WPL 110 nor a .plan)") from None
    except OSError as e:
        raise MissionFileError(f"{path}: {e.strerror or e}") from None


def read_mission_file(path: str | os.PathLike, mission_type: int = MISSION) -> MissionFile:
    """The file's items, unchecked (check_items says what the vehicle would refuse).
    mission_type: what a WPL file holds (a .plan says it itself).  MissionFileError."""
    path = str(path)
    text = _read_text(path)
    if text.lstrip("\ufeff \t\r\n").startswith("{"):
        try:
            plan = parse_plan(text, path)
        except PlanError as e:
            raise MissionFileError(str(e)) from None
        return MissionFile(path, "plan", {MISSION: plan.mission, FENCE: plan.fence, RALLY: plan.rally},
                           {MISSION: plan.labels}, plan.home, plan.notes)
    if not is_wpl(text):
        raise MissionFileError(f"{path}:1: neither QGC WPL 110 nor a .plan file")
    try:
        items, numbers = parse_wpl(text, path)
    except WplError as e:
        raise MissionFileError(str(e), e.errors) from None
    return MissionFile(path, "wpl", {mission_type: items}, {mission_type: [f"{path}:{n}" for n in numbers]})


def check_items(mf: MissionFile) -> list[str]:
    """Why the vehicle would refuse items of the file, one line each (empty: all taken):
    the upload rule (mission.check_item) per item, and the fence's polygon structure."""
    out = []
    for mission_type, items in mf.items.items():
        labels = mf.labels.get(mission_type) or [f"{mf.path}: {TYPE_NAMES[mission_type]}"] * len(items)
        for seq, it in enumerate(items):
            _, reason = check_item(it, mission_type, seq, len(items))
            if reason:
                out.append(f"{labels[seq]}: {reason}")
        if mission_type == FENCE and items and not out:
            _, invalid = zones_from_items(items, (items[0].x, items[0].y, 0.0))
            if invalid:
                out.append(f"{mf.path}: fence {invalid}")
    return out


def read_checked(path: str | os.PathLike, mission_type: int = MISSION) -> MissionFile:
    """read_mission_file, and MissionFileError (every reason in .errors) if the vehicle
    would refuse any item."""
    mf = read_mission_file(path, mission_type)
    reasons = check_items(mf)
    if reasons:
        more = f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else ""
        raise MissionFileError(reasons[0] + more, reasons)
    return mf


def describe(mf: MissionFile) -> str:
    """One line: what the file holds."""
    parts = [f"{len(mf.mission)} mission items"]
    if FENCE in mf.items:
        parts.append(f"{len(mf.items[FENCE])} fence items")
    if RALLY in mf.items:
        parts.append(f"{len(mf.items[RALLY])} rally points")
    return ", ".join(parts)


def as_uploaded(mf: MissionFile, home_at_0: bool) -> list[Item]:
    """The mission as a client made for the profile uploads the file.  A .plan lists no
    home item; QGC's ArduPilot plugin uploads the planned home at seq 0, which ArduPilot
    keeps as its home slot (nav/mission.py), so with home_at_0 it goes there ((0, 0, 0)
    when the plan has none) and DO_JUMP targets move up by one.  A WPL file holds its home
    item already and is uploaded as written."""
    items = list(mf.mission)
    if mf.kind != "plan" or not home_at_0:
        return items
    lat, lon, alt = mf.home or (0.0, 0.0, 0.0)
    shifted = [it._replace(p1=it.p1 + 1.0) if it.command == M.MAV_CMD_DO_JUMP else it for it in items]
    return [Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, 0.0, 0.0, 0.0, 0.0, lat, lon, alt, 1)] + shifted


def save_items(path: str | os.PathLike, items: list[Item]) -> None:
    """One type's items as QGC WPL 110, atomically."""
    atomic_write(path, format_wpl(items))
