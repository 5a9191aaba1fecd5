"""Atomic replacement of the files the vehicle writes (parameters, mission, fence, rally,
signing state).

A reader, or the vehicle started again after a crash, a kill -9 or a power cut, finds
either the old file or the new one, never a torn mix: the new bytes go to a temporary file
in the same directory (os.replace is atomic only within one file system), are flushed and
fsync'ed, the temporary file is renamed over the target and the directory is fsync'ed so
the rename itself survives a power cut (POSIX: a rename is durable once its directory is).

A write killed before the rename leaves its temporary file (`.NAME.<8 hex digits>.tmp`) behind;
`clean_stale(path)` removes those at start.  `keep_aside(path)` keeps a file the vehicle
could not read whole as `NAME.bad` before the vehicle writes its own version over it.
"""
from __future__ import annotations

import contextlib
import os
import re
import secrets
import shutil
from pathlib import Path


def _prefix(path: Path) -> str:
    return f".{path.name}."


def _fsync_dir(directory: Path) -> None:
    # O_DIRECTORY fsync is POSIX; Windows cannot open a directory (and needs no fsync here)
    try:
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass            # some file systems (e.g. certain network mounts) refuse it: best effort
    finally:
        os.close(fd)


def atomic_write(path: str | os.PathLike, data: str | bytes, encoding: str = "utf-8",
                 mode: int | None = None) -> None:
    """Replace `path` by `data` atomically.  The parent directory must exist (it is never
    created: a typo in a path should be an error, not a new directory tree).  On any
    failure the old file is untouched and the temporary file removed; the error is raised.
    mode: the file's permissions, whatever the old file had (a secret: 0o600)."""
    p = Path(path)
    raw = data.encode(encoding) if isinstance(data, str) else bytes(data)
    directory = p.parent if str(p.parent) else Path(".")
    # O_EXCL on a random name (not mkstemp, whose 0600 would make every saved file private):
    # a new file gets the umask's mode as open() would give it, a replaced one keeps its mode
    tmp = directory / f"{_prefix(p)}{secrets.token_hex(4)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0),
                 0o666 if mode is None else mode)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        if mode is None:
            with contextlib.suppress(OSError):
                shutil.copymode(p, tmp)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(directory)


def stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Temporary files an interrupted atomic_write(path) left behind."""
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    try:
        names = os.listdir(directory)
    except OSError:
        return []
    # exactly atomic_write's names: `.NAME.` + 8 hex digits + `.tmp` (a bare prefix test would
    # take `.v.parm.fence.<hex>.tmp`, the fence file's, for one of `v.parm`'s)
    pattern = re.compile(re.escape(_prefix(p)) + r"[0-9a-f]{8}\.tmp")
    return sorted(directory / n for n in names if pattern.fullmatch(n))


def clean_stale(path: str | os.PathLike) -> list[Path]:
    """Remove the temporaries of interrupted writes of `path`; the ones removed."""
    removed = []
    for tmp in stale_temporaries(path):
        with contextlib.suppress(OSError):
            tmp.unlink()
            removed.append(tmp)
    return removed


def keep_aside(path: str | os.PathLike) -> Path:
    """Copy `path` to `path.bad` (atomically, replacing an older .bad) and return it: the
    file stays where it is until the vehicle saves over it, and its content is not lost."""
    p = Path(path)
    bad = p.with_name(p.name + ".bad")
    atomic_write(bad, p.read_bytes())
    with contextlib.suppress(OSError):
        shutil.copymode(p, bad)
    return bad


def check_parent(path: str | os.PathLike) -> str | None:
    """Why `path` cannot be created (its directory is missing or not a directory), or None."""
    parent = Path(os.path.abspath(path)).parent
    if not parent.exists():
        return f"{path}: directory {parent} does not exist"
    if not parent.is_dir():
        return f"{path}: {parent} is not a directory"
    return None
