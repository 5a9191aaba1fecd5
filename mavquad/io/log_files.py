"""A log directory lent read-only to the vehicle's MAVLink FTP server (firmware_sim's
FileSource): its regular files by name, nothing else.

Only plain names directly in the directory are served; directories, symbolic links and
anything else are not listed, and a read opens the name with O_NOFOLLOW after checking it
is still listed, so a link created later cannot lead outside.  Reads are short (one FTP
packet, or a CRC's 64 KiB chunk) and happen on the run loop's thread.
"""
from __future__ import annotations

import os
import re
import stat
from pathlib import Path

_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]*\Z")
MAX_FILES = 1000                 # a listing is bounded even in a crowded directory


class LogDirSource:
    def __init__(self, directory: str | os.PathLike):
        self.directory = Path(directory)

    def entries(self) -> list[tuple[str, int]]:
        out = []
        with os.scandir(self.directory) as it:
            for e in it:
                if not _NAME.match(e.name):
                    continue
                try:
                    st = e.stat(follow_symlinks=False)
                except OSError:
                    continue
                if stat.S_ISREG(st.st_mode):
                    out.append((e.name, st.st_size))
        out.sort()
        return out[:MAX_FILES]

    def mtime(self, name: str) -> int:
        """The file's modification time [s since 1970, UTC] (LOG_ENTRY.time_utc, as PX4)."""
        if not _NAME.match(name):
            raise FileNotFoundError(name)
        return int(os.stat(self.directory / name, follow_symlinks=False).st_mtime)

    def read(self, name: str, offset: int, n: int) -> bytes:
        if not _NAME.match(name):
            raise FileNotFoundError(name)
        fd = os.open(self.directory / name, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise FileNotFoundError(name)
            return os.pread(fd, n, offset)
        finally:
            os.close(fd)
