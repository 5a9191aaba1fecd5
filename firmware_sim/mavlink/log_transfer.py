"""The log download protocol (LOG_REQUEST_LIST / LOG_ENTRY / LOG_REQUEST_DATA / LOG_DATA /
LOG_REQUEST_END / LOG_ERASE) over the host's log directory: the `.tlog` files of `--log
DIR`, the same FileSource MAVLink FTP shows read-only (ftp/tree.py).

As PX4 1.15 answers it (src/modules/mavlink/mavlink_log_handler.cpp, the 2024 rewrite;
the listing rule for an empty directory from the handler it replaced):
- LOG_REQUEST_LIST: the log files are numbered 0..N-1 (PX4 numbers from 0, ArduPilot from
  1; MAVSDK's log_files plugin detects either), oldest first; one LOG_ENTRY per file from
  `start` with its size and time_utc (the file's mtime, as PX4's stat()), num_logs N and
  last_log_num = N when `end` is 0xFFFF (PX4's `_list_request.last_id`), else `end`.
  The sizes are taken at the listing and the downloads stop there (a log still being
  written keeps growing; the bytes up to the listed size never change).
- no logs: one LOG_ENTRY with num_logs 0 (PX4 before the rewrite and ArduPilot; the
  rewrite sends nothing and leaves the client to time out): MAVSDK reports NoLogfiles.
- LOG_REQUEST_DATA before a listing: ignored (PX4: "Logs not yet listed").
  Otherwise LOG_DATA of 90 bytes from `ofs` until `count` bytes are sent or the file ends,
  `ofs` in each; the last one is shorter when the file ends inside the request.
- LOG_REQUEST_DATA for an id that does not exist, or from an offset at or past the end:
  one LOG_DATA with count 0 (the spec's "zero for end of log"; PX4's older handler sent
  it past the end; PX4 and ArduPilot send nothing for an unknown id, and a client waits
  for its timeout).  MAVSDK ignores a LOG_DATA of another id.
- LOG_REQUEST_END: stops a transfer.  LOG_ERASE: refused -- the directory is the host's,
  lent read-only (PX4 deletes every log); a STATUSTEXT says so.
LOG_DATA goes out paced, LOG_DATA_PER_POLL messages per poll (PX4: as the send buffer
allows, at most 256 KiB a burst), to the client that asked.
"""
from __future__ import annotations

from pymavlink.dialects.v20 import all as mavlink

DATA_LEN = 90                    # LOG_DATA.data
LOG_DATA_PER_POLL = 40           # about 4 KB a tick: 4 MB/s at 1 kHz, below a UDP socket's buffer
LIST_PER_POLL = 40
END_ANY = 0xFFFF


class LogTransfer:
    def __init__(self, source, outbox):
        """`source`: the host's FileSource (entries(), read(), mtime()) or None."""
        self._source = source
        self._outbox = outbox
        self._listed: list[tuple[str, int, int]] | None = None   # (name, size, time_utc)
        self._listing: tuple[object, int, int, int] | None = None  # (sender, next, last, last_log_num)
        self._sending: tuple[object, int, int, int] | None = None  # (sender, id, offset, end)
        self.erase_refused = 0

    def _scan(self) -> list[tuple[str, int, int]]:
        if self._source is None:
            return []
        try:
            entries = self._source.entries()
        except OSError:
            return []
        out = []
        for name, size in entries:
            try:
                stamp = int(self._source.mtime(name))
            except OSError:
                continue
            out.append((name, int(size) & 0xFFFFFFFF, max(0, min(stamp, 0xFFFFFFFF))))
        return out

    # --- requests -----------------------------------------------------------------------
    def request_list(self, msg, sender) -> None:
        self._listed = self._scan()
        self._sending = None
        n = len(self._listed)
        if n == 0:
            self._outbox.add(mavlink.MAVLink_log_entry_message(0, 0, 0, 0, 0), sender.peer)
            self._listing = None
            return
        start = min(int(msg.start), n - 1)
        last = min(int(msg.end), n - 1)
        last_log_num = n if msg.end == END_ANY else int(msg.end)
        self._listing = (sender, start, last, last_log_num) if start <= last else None

    def request_data(self, msg, sender) -> None:
        if self._listed is None:
            return                                   # PX4: "Logs not yet listed"
        self._listing = None
        log_id, ofs, count = int(msg.id), int(msg.ofs), int(msg.count)
        if log_id >= len(self._listed) or ofs >= self._listed[log_id][1] or count == 0:
            self._sending = None
            self._outbox.add(mavlink.MAVLink_log_data_message(log_id, ofs, 0, [0] * DATA_LEN),
                             sender.peer)
            return
        end = min(self._listed[log_id][1], ofs + count)
        self._sending = (sender, log_id, ofs, end)

    def request_end(self, msg, sender) -> None:
        self._sending = None
        self._listing = None

    def erase(self, msg, sender) -> str:
        self.erase_refused += 1
        return "Log erase refused: the logs are the host's (--log), read-only"

    # --- output ---------------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self._listing is not None or self._sending is not None

    def poll(self) -> list:
        out = []
        if self._listing is not None:
            sender, nxt, last, last_log_num = self._listing
            n = len(self._listed)
            for _ in range(LIST_PER_POLL):
                _name, size, stamp = self._listed[nxt]
                out.append((mavlink.MAVLink_log_entry_message(nxt, n, last_log_num, stamp, size),
                            sender.peer))
                nxt += 1
                if nxt > last:
                    break
            self._listing = (sender, nxt, last, last_log_num) if nxt <= last else None
        if self._sending is not None:
            sender, log_id, ofs, end = self._sending
            name = self._listed[log_id][0]
            for _ in range(LOG_DATA_PER_POLL):
                want = min(DATA_LEN, end - ofs)
                try:
                    data = self._source.read(name, ofs, want)
                except OSError:
                    data = b""
                out.append((mavlink.MAVLink_log_data_message(
                    log_id, ofs, len(data), list(data.ljust(DATA_LEN, b"\0"))), sender.peer))
                ofs += len(data)
                if len(data) < want or ofs >= end:
                    ofs = end
                    break
            self._sending = (sender, log_id, ofs, end) if ofs < end else None
        return out
