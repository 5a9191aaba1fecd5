"""`--params FILE`: parameters loaded at start and saved on change, in the .parm format
pymavlink's `mavparm` reads and writes (`NAME VALUE` per line, `#` comments).

Saving is atomic (a temporary file in the same directory, fsync, rename) so a crash or a
Ctrl-C mid-write never leaves a truncated file. Values are written with repr() precision,
so a gain like 1.2345678e-07 survives the round trip (mavparm's own float format, "%f",
would write it as 0.000000); mavparm reads both.
"""
from __future__ import annotations

import contextlib
import io
import os
import tempfile
from pathlib import Path

from firmware_sim.params import PARAM_TYPE_INT, ParamStore


class ParamFileError(ValueError):
    """A parameter file that cannot be read; the message says why."""


def _mavparm():
    from pymavlink import mavparm        # imports mavutil: only when a file is used
    return mavparm


def read_param_file(path: str | os.PathLike) -> dict[str, float]:
    """NAME -> value as mavparm reads the file."""
    p = Path(path)
    if not p.is_file():
        raise ParamFileError(f"{p}: no such parameter file")
    d = _mavparm().MAVParmDict()
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):     # mavparm prints "Loaded N parameters"
            ok = d.load(str(p), use_excludes=False)
    except (ValueError, UnicodeDecodeError) as e:
        raise ParamFileError(f"{p}: not a parameter file ({e})") from None
    if not ok:
        raise ParamFileError(f"{p}: cannot read ({out.getvalue().strip()})")
    return {str(k): float(v) for k, v in d.items()}


def load_params(store: ParamStore, path: str | os.PathLike) -> list[str]:
    """Apply a file's values to `store`; returns warnings (unknown names, refused values).

    A missing file is not an error: it is created at the first save."""
    if not Path(path).exists():
        return []
    warnings = []
    for name, value in read_param_file(path).items():
        if name not in store:
            warnings.append(f"{path}: unknown parameter {name} ignored")
            continue
        reason = store.check(name, value)
        if reason is not None:
            warnings.append(f"{path}: {reason}; default kept")
            continue
        store.set(name, value)
    return warnings


def _format(store: ParamStore, name: str) -> str:
    v = store[name]
    if store.definition(name).type == PARAM_TYPE_INT:
        return str(int(v))
    return repr(float(v))


def save_params(store: ParamStore, path: str | os.PathLike) -> None:
    """Write every parameter atomically (temp file + rename) through mavparm."""
    p = Path(path)
    d = _mavparm().MAVParmDict()
    for definition in store.definitions():
        # strings are written verbatim by MAVParmDict.save (floats would get "%f")
        d[definition.name] = _format(store, definition.name)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    os.close(fd)
    try:
        d.save(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class ParamFile:
    """Save `store` to `path` after changes, at most every `min_interval_s` (wall time),
    and once more at close: a full parameter upload writes the file once, not per value."""

    def __init__(self, store: ParamStore, path: str | os.PathLike, min_interval_s: float = 1.0):
        self.store = store
        self.path = Path(path)
        self.min_interval_s = min_interval_s
        self.dirty = not self.path.exists()       # a new file is written at once
        self._last_save = float("-inf")
        self.saves = 0
        store.subscribe(self._changed)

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
        save_params(self.store, self.path)
        self.saves += 1

    def close(self) -> None:
        if self.dirty:
            self.save()
