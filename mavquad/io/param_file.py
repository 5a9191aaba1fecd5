"""`--params FILE`: parameters loaded at start and saved on change, in the file's own format
(MAVProxy/mavparm `.parm` or QGroundControl `.params`, param_formats.py; told by content).

What a user gets from a file that is not all good:
- a missing file is created at the first save (its directory must exist: a mistyped path is
  an error, never a new directory tree);
- a file from which no parameter can be read (empty, binary, another kind of file) is an
  error and the vehicle does not start: nothing would be gained by starting from defaults
  and writing over a file the user meant to load;
- otherwise the vehicle starts with every value that is good; each line that is not (bad
  syntax, a value out of range) is reported once, `FILE:LINE: why`, and the file is first
  copied to FILE.bad (atomic.keep_aside), so the next save loses nothing the user wrote;
- parameters the vehicle does not have (a real ArduCopter file has hundreds) are reported in
  one line and written back unchanged at every save, so the file still fits the real vehicle.

Saving is atomic (atomic.py); values are written with repr() precision, so a gain like
1.2345678e-07 survives the round trip.
"""
from __future__ import annotations

import os
from pathlib import Path

from firmware_sim.params import PARAM_TYPE_INT, ParamStore
from mavquad.io import param_formats as pf
from mavquad.io.atomic import atomic_write, check_parent, clean_stale, keep_aside


class ParamFileError(ValueError):
    """A parameter file that cannot be used; the message (one line) says why."""


def read_param_file(path: str | os.PathLike) -> dict[str, float]:
    """NAME -> value of an existing file (.parm or QGC); ParamFileError if it holds no
    parameter or cannot be read, or has a bad line (for files a tool reads whole, such as
    `tune --airframe`: a half-read airframe would be a wrong airframe)."""
    parsed = parse_param_file(path)
    if parsed.errors:
        raise ParamFileError(parsed.errors[0])
    return {e.name: e.value for e in parsed.entries}


def parse_param_file(path: str | os.PathLike) -> pf.ParsedFile:
    """The rows of an existing file; ParamFileError if it holds none or cannot be read."""
    p = Path(path)
    if not p.is_file():
        raise ParamFileError(f"{p}: {'not a file' if p.exists() else 'no such parameter file'}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ParamFileError(f"{p}: not a text file (neither .parm nor QGC .params)") from None
    except OSError as e:
        raise ParamFileError(f"{p}: {e.strerror or e}") from None
    parsed = pf.parse(text, str(p))
    if not parsed.entries:
        if not parsed.errors:
            raise ParamFileError(f"{p}: no parameters in this file (remove it to start from the defaults)")
        raise ParamFileError(f"{p}: no parameter could be read ({len(parsed.errors)} bad lines; "
                             f"first: {parsed.errors[0].split(': ', 1)[-1]})")
    return parsed


def _apply(store: ParamStore, parsed: pf.ParsedFile, sysid: int | None):
    """Set the store from the rows; (warnings, refused: bool, unknown entries)."""
    warnings = list(parsed.errors) + list(parsed.notes)
    refused = bool(parsed.errors)
    unknown = []
    if sysid is not None and parsed.vehicle_ids and parsed.vehicle_ids != {sysid}:
        ids = ", ".join(map(str, sorted(parsed.vehicle_ids)))
        warnings.append(f"{parsed.path}: saved from system id {ids}, this vehicle is {sysid}: read anyway")
    waiting = []                # in range, refused by a rule over others (ParamDef.rule)
    for e in parsed.entries:
        where = f"{parsed.path}:{e.line}"
        if e.component != 1:
            warnings.append(f"{where}: {e.name} is for component {e.component}, not the autopilot (1): not used")
            unknown.append(e)
            continue
        if e.name not in store:
            unknown.append(e)
            continue
        reason = store.definition(e.name).check(e.value)
        if reason is not None:
            warnings.append(f"{where}: {reason}; default kept")
            refused = True
            continue
        if store.check(e.name, e.value) is not None:
            waiting.append(e)
            continue
        store.set(e.name, e.value)
    # a rule may hold once the rest of the file is in (POS_RATE_HZ 500 before ATT_RATE_HZ
    # 1000): retry until nothing more can be set; what is left cannot apply and is reported
    while waiting:
        left = [e for e in waiting if store.check(e.name, e.value) is not None]
        for e in waiting:
            if e not in left:
                store.set(e.name, e.value)
        if len(left) == len(waiting):
            break
        waiting = left
    for e in waiting:
        kept = ("default kept" if store[e.name] == store.definition(e.name).default
                else f"{store[e.name]:g} kept")
        warnings.append(f"{parsed.path}:{e.line}: {store.check(e.name, e.value)}; {kept}")
        refused = True
    foreign = [e for e in unknown if e.component == 1]
    if foreign:
        names = ", ".join(e.name for e in foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        warnings.append(f"{parsed.path}: {len(foreign)} parameters this vehicle does not have "
                        f"(kept in the file, not used): {names}")
    return warnings, refused, unknown


def load_params(store: ParamStore, path: str | os.PathLike, sysid: int | None = None) -> list[str]:
    """Apply a file's values to `store`; returns the warnings (one line each).

    A missing file is not an error (it is created at the first save); a missing directory
    is, and so is a file with no readable parameter (ParamFileError)."""
    if not Path(path).exists():
        reason = check_parent(path)
        if reason:
            raise ParamFileError(reason)
        return []
    return _apply(store, parse_param_file(path), sysid)[0]


def _definition_rows(store: ParamStore):
    for d in store.definitions():
        yield d.name, store[d.name], d.type == PARAM_TYPE_INT


def render(store: ParamStore, fmt: str, sysid: int = 1, stack: str | None = None,
           extra: list[pf.Entry] = ()) -> str:
    """The file text: every parameter of the store, then the rows kept from the file."""
    if fmt == pf.QGC:
        rows = [(name, value, pf.MAV_PARAM_TYPE_INT32 if integer else pf.MAV_PARAM_TYPE_REAL32)
                for name, value, integer in _definition_rows(store)]
        rows += [(e.name, e.value, e.mav_type or pf.MAV_PARAM_TYPE_REAL32, e.component) for e in extra]
        return pf.format_qgc(rows, sysid, stack=stack)
    # a .parm has no component column: only the autopilot's rows are written back
    rows = list(_definition_rows(store)) + [(e.name, e.value, float(e.value).is_integer())
                                             for e in extra if e.component == 1]
    return pf.format_parm(rows)


def save_params(store: ParamStore, path: str | os.PathLike, fmt: str | None = None, sysid: int = 1,
                stack: str | None = None, extra: list[pf.Entry] = ()) -> None:
    """Write every parameter atomically, as .parm or QGC (default: by the suffix)."""
    if fmt is None:
        fmt = pf.QGC if str(path).lower().endswith(".params") else pf.PARM
    atomic_write(path, render(store, fmt, sysid, stack, extra))


# How soon an acknowledged PARAM_SET is on disk [wall s]: the save throttle plus the run
# loop's housekeeping period (100 ms).  docs/RUN.md states it; tools/kill9.py measures it.
DURABLE_WITHIN_S = 1.0
HOUSEKEEPING_S = 0.1


class ParamFile:
    """The --params file of one vehicle: load() once at start, then save `store` after
    changes, at most every `min_interval_s` (wall time), and once more at close: a full
    parameter upload writes the file once, not per value.  With the run loop calling
    maybe_save() every HOUSEKEEPING_S, a changed value is on disk at most DURABLE_WITHIN_S
    after the change (plus the write itself)."""

    def __init__(self, store: ParamStore, path: str | os.PathLike,
                 min_interval_s: float = DURABLE_WITHIN_S - HOUSEKEEPING_S,
                 sysid: int = 1, stack: str | None = None):
        self.store = store
        self.path = Path(path)
        self.min_interval_s = min_interval_s
        self.sysid, self.stack = sysid, stack
        self.format = pf.QGC if self.path.suffix.lower() == ".params" else pf.PARM
        self.extra: list[pf.Entry] = []       # rows of names the vehicle does not have
        self.loaded: set[str] = set()         # the names whose value load() took from the file
        self.kept_aside: Path | None = None
        self.dirty = not self.path.exists()   # a new file is written at once
        self._last_save = float("-inf")
        self.saves = 0
        store.subscribe(self._changed)

    def load(self) -> list[str]:
        """Read the file into the store (see the module docstring); the warnings.
        ParamFileError when the vehicle should not start with it."""
        reason = check_parent(self.path)
        if reason:
            raise ParamFileError(reason)
        warnings = [f"{self.path}: removed {t.name}, left by an interrupted save"
                    for t in clean_stale(self.path)]
        if not self.path.exists():
            self.dirty = True
            return warnings
        parsed = parse_param_file(self.path)
        self.format = parsed.format
        more, refused, self.extra = _apply(self.store, parsed, self.sysid)
        self.loaded = {e.name for e in parsed.entries if e.component == 1 and e.name in self.store
                       and self.store[e.name] == e.value}
        warnings += more
        if refused:
            try:
                self.kept_aside = keep_aside(self.path)
                warnings.append(f"{self.path}: kept as {self.kept_aside.name} before the vehicle saves over it")
            except OSError as e:
                raise ParamFileError(f"{self.path}: has bad lines and cannot be kept aside "
                                     f"({e.strerror or e})") from None
        self.dirty = False
        return warnings

    def _changed(self, name: str, value: float) -> None:
        self.dirty = True

    def maybe_save(self, now_s: float) -> bool:
        if self.dirty and now_s - self._last_save >= self.min_interval_s:
            self.save(now_s)
            return True
        return False

    def save(self, now_s: float = 0.0) -> None:
        self.dirty = False
        self._last_save = now_s
        save_params(self.store, self.path, self.format, self.sysid, self.stack, self.extra)
        self.saves += 1

    def close(self) -> None:
        if self.dirty:
            self.save()
