"""The virtual file system MAVLink FTP serves: a fixed set of top-level directories
("areas"), each of one kind, and nothing else.  No client path reaches the host's disk
except through a host-provided `FileSource` (the `--log` directory), which lists and reads
regular files by name only.

Paths are resolved lexically, never by a file system: components are split on "/" (empty
and "." components dropped, so "/", "" and "." are the root), and any ".." or a name with
characters outside the area's alphabet is refused as FileNotFound -- a path that leaves
the tree names nothing in it.  There are no links, so nothing can point outside.
Only the scratch area (scratch.py) and the uploads an area names (@PARAM/param.pck) are
writable; writing anywhere else is FileProtected.

Every error is an `FsError` carrying the NAK code of pymavlink.mavftp.FtpError (and an
errno for FailErrno), so the protocol layer only packs it.
"""
from __future__ import annotations

import errno as E
import struct
from typing import Callable, NamedTuple, Protocol

from pymavlink.mavftp import FtpError

MAX_FILE_BYTES = 0xFFFFFFFF          # offsets and sizes are uint32 on the wire


class FsError(Exception):
    """A refused operation: the FTP error code (and errno for FailErrno)."""

    def __init__(self, code: FtpError, err: int = 0, why: str = ""):
        super().__init__(why or code.name)
        self.code = code
        self.errno = err


def errno_error(err: int) -> FsError:
    """FailErrno with `err`: a refusal the spec has no code for."""
    return FsError(FtpError.FailErrno, err, E.errorcode.get(err, str(err)))


NOT_FOUND = FtpError.FileNotFound
PROTECTED = FtpError.FileProtected


class Entry(NamedTuple):
    name: str
    is_dir: bool
    size: int = 0


def split_path(path: str) -> tuple[list[str], str | None]:
    """(components, query) of a client path; raises FileNotFound for one that leaves the
    tree.  The query is what follows "?" (ArduPilot's `param.pck?withdefaults=1`)."""
    query = None
    if "?" in path:
        path, query = path.split("?", 1)
    parts = [p for p in path.split("/") if p not in ("", ".")]
    for p in parts:
        if p == ".." or "\\" in p or not p.isprintable():
            raise FsError(NOT_FOUND, why=f"path outside the tree: {path!r}")
    return parts, query


class ReadHandle:
    """An open file for reading: its size fixed at open, reads within it."""

    def __init__(self, size: int, reader: Callable[[int, int], bytes]):
        self.size = min(size, MAX_FILE_BYTES)
        self._reader = reader

    def read(self, offset: int, n: int) -> bytes:
        if offset >= self.size or n <= 0:
            return b""
        return self._reader(offset, min(n, self.size - offset))


def snapshot(data: bytes) -> ReadHandle:
    """A file whose bytes are taken at open, so every re-read of a lost packet sees the
    same bytes (ArduPilot pads param.pck for the same reason: it regenerates on read)."""
    data = bytes(data)
    return ReadHandle(len(data), lambda offset, n: data[offset:offset + n])


class Area:
    """One top-level directory.  Read-only unless a subclass says otherwise."""
    writable = False

    def list(self, parts: list[str]) -> list[Entry]:
        raise FsError(NOT_FOUND)

    def open_read(self, parts: list[str], query: str | None) -> ReadHandle:
        raise FsError(NOT_FOUND)

    # --- writes: refused here ------------------------------------------------------
    def _protected(self, parts: list[str]):
        self.list(parts[:-1])                # a missing parent is FileNotFound first
        raise FsError(PROTECTED)

    def open_write(self, parts: list[str], truncate: bool):
        self._protected(parts)

    def mkdir(self, parts: list[str]) -> None:
        self._protected(parts)

    def rmdir(self, parts: list[str]) -> None:
        self._protected(parts)

    def remove(self, parts: list[str]) -> None:
        self._protected(parts)

    def truncate(self, parts: list[str], length: int) -> None:
        self._protected(parts)

    def rename(self, old: list[str], new: list[str]) -> None:
        self._protected(old)


class Writer:
    """An open file for writing."""

    def write(self, offset: int, data: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        """Called once when the session ends; FsError if what was written is refused."""


class UploadHandle(Writer):
    """A generated file written whole and applied when closed (ArduPilot takes an upload
    of @PARAM/param.pck this way: AP_Filesystem_Param.cpp write() then finish_upload())."""

    def __init__(self, limit: int, apply: Callable[[bytes], None]):
        self._limit, self._apply = limit, apply
        self._data = bytearray()
        self._closed = False

    def write(self, offset: int, data: bytes) -> None:
        end = offset + len(data)
        if end > self._limit:
            raise errno_error(E.EINVAL)             # ArduPilot: the header counts in uint16
        if end > len(self._data):
            self._data.extend(bytes(end - len(self._data)))
        self._data[offset:end] = data

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._apply(bytes(self._data))


class GeneratedArea(Area):
    """Flat files made from the vehicle's state when opened (@PARAM/param.pck,
    @MISSION/mission.dat), read-only but for the names in `uploads` (name ->
    (size limit, apply(data)), the upload applied when its session closes)."""

    def __init__(self, files: dict[str, Callable[[str | None], bytes]],
                 uploads: dict[str, tuple[int, Callable[[bytes], None]]] | None = None):
        self._files = files
        self._uploads = uploads or {}

    def open_write(self, parts, truncate):
        if len(parts) == 1 and parts[0] in self._uploads:
            return UploadHandle(*self._uploads[parts[0]])
        self._protected(parts)

    def list(self, parts):
        if parts:
            raise FsError(NOT_FOUND) if parts[0] not in self._files else errno_error(E.ENOTDIR)
        return [Entry(name, False, self._size(make)) for name, make in sorted(self._files.items())]

    @staticmethod
    def _size(make) -> int:
        try:
            return len(make(None))
        except (ValueError, struct.error):
            return 0

    def open_read(self, parts, query):
        if len(parts) != 1 or parts[0] not in self._files:
            raise FsError(NOT_FOUND)
        try:
            return snapshot(self._files[parts[0]](query))
        except (ValueError, struct.error) as exc:     # a query it does not take, no content
            raise errno_error(E.EINVAL) from exc


class FileSource(Protocol):
    """A host directory of regular files, read-only (the `--log` directory)."""

    def entries(self) -> list[tuple[str, int]]:
        """(name, size [bytes]) of each regular file; no directories, no links."""

    def read(self, name: str, offset: int, n: int) -> bytes:
        """Up to n bytes of `name` from offset; OSError when it cannot."""

    def mtime(self, name: str) -> int:
        """Modification time of `name` [s since 1970, UTC]; OSError when it cannot
        (the log download protocol's LOG_ENTRY.time_utc, log_transfer.py)."""


class SourceArea(Area):
    """A flat, read-only view of a host FileSource."""

    def __init__(self, source: FileSource):
        self._source = source

    def _entries(self) -> dict[str, int]:
        try:
            return dict(self._source.entries())
        except OSError as exc:
            raise errno_error(exc.errno or E.EIO) from exc

    def list(self, parts):
        files = self._entries()
        if parts:
            raise FsError(NOT_FOUND) if parts[0] not in files else errno_error(E.ENOTDIR)
        return [Entry(name, False, size) for name, size in sorted(files.items())]

    def open_read(self, parts, query):
        files = self._entries()
        if len(parts) != 1 or parts[0] not in files or query is not None:
            raise FsError(NOT_FOUND)
        name, source = parts[0], self._source

        def reader(offset: int, n: int) -> bytes:
            try:
                return source.read(name, offset, n)
            except OSError as exc:
                raise errno_error(exc.errno or E.EIO) from exc
        return ReadHandle(files[name], reader)


class VirtualFS:
    """The tree: area name -> Area at the top, nothing else."""

    def __init__(self, areas: dict[str, Area]):
        self.areas = dict(areas)

    def _resolve(self, path: str) -> tuple[Area | None, list[str], str | None]:
        parts, query = split_path(path)
        if not parts:
            return None, [], query
        area = self.areas.get(parts[0])
        if area is None:
            raise FsError(NOT_FOUND)
        return area, parts[1:], query

    def list(self, path: str) -> list[Entry]:
        area, parts, query = self._resolve(path)
        if query is not None:
            raise FsError(NOT_FOUND)
        if area is None:
            return [Entry(name, True) for name in self.areas]
        return area.list(parts)

    def open_read(self, path: str) -> ReadHandle:
        area, parts, query = self._resolve(path)
        if area is None:
            raise errno_error(E.EISDIR)
        return area.open_read(parts, query)

    def _writable(self, path: str, creating: bool = False) -> tuple[Area, list[str]]:
        parts, _ = split_path(path)
        if creating and len(parts) == 1 and parts[0] not in self.areas:
            raise FsError(PROTECTED)          # the top level is fixed
        area, parts, query = self._resolve(path)
        if area is None or query is not None:
            raise FsError(PROTECTED if area is None else NOT_FOUND)
        return area, parts

    def open_write(self, path: str, truncate: bool) -> Writer:
        area, parts = self._writable(path, creating=True)
        return area.open_write(parts, truncate)

    def mkdir(self, path: str) -> None:
        area, parts = self._writable(path, creating=True)
        area.mkdir(parts)

    def rmdir(self, path: str) -> None:
        area, parts = self._writable(path)
        area.rmdir(parts)

    def remove(self, path: str) -> None:
        area, parts = self._writable(path)
        area.remove(parts)

    def truncate(self, path: str, length: int) -> None:
        area, parts = self._writable(path)
        area.truncate(parts, length)

    def rename(self, old: str, new: str) -> None:
        area, parts = self._writable(old)
        area2, parts2 = self._writable(new, creating=True)
        if area2 is not area:
            area.list(parts[:-1])
            raise FsError(PROTECTED) if not (area.writable and area2.writable) else errno_error(E.EXDEV)
        area.rename(parts, parts2)
