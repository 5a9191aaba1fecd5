"""Start `mavquad run` as a child process on loopback and find its links: what the
black-box tests and tools/bench_mavlink.py share.

Ports are race-free: links are opened with port 0 where the vehicle listens, and the
actual ports are read from the banner the command prints on stderr
("mavquad: link udpin:127.0.0.1:40123"); for udpout the caller binds its station first
(`free_udp_station()`).
"""
from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time

_LINK_RE = re.compile(r"^mavquad: link (\S+)")
_FLEET_LINK_RE = re.compile(r"^mavquad: vehicle (\d+) link (\S+)")   # --count N: per sysid


def free_udp_port() -> int:
    """A loopback UDP port that was free a moment ago (prefer binding 0 where possible)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def run_command(*args: str) -> list[str]:
    """argv of `mavquad run ARGS` with this interpreter."""
    return [sys.executable, "-m", "mavquad.cli", "run", *args]


class RunProcess:
    """`mavquad run` in a child process; `links` lists the URLs it reported, in order."""

    def __init__(self, *args: str, env: dict | None = None, cwd: str | None = None,
                 banner_timeout_s: float = 10.0):
        self.args = args
        self.t_start = time.monotonic()
        self.proc = subprocess.Popen(
            run_command(*args), stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, env={**os.environ, **(env or {})}, cwd=cwd)
        self.links: list[str] = []
        self.vehicle_links: dict[int, list[str]] = {}      # a fleet's, by sysid
        self.stderr_lines: list[str] = []
        self._banner_done = threading.Event()
        self._reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._reader.start()
        self._banner_done.wait(banner_timeout_s)

    def _read_stderr(self) -> None:
        for line in self.proc.stderr:
            line = line.rstrip("\n")
            self.stderr_lines.append(line)
            m = _LINK_RE.match(line)
            f = _FLEET_LINK_RE.match(line)
            if m:
                self.links.append(m.group(1))
            elif f:
                self.vehicle_links.setdefault(int(f.group(1)), []).append(f.group(2))
            elif line.startswith("mavquad: serving"):
                self._banner_done.set()
        self._banner_done.set()

    def port(self, i: int, sysid: int | None = None) -> int:
        """The port of the i-th link the command reported (of vehicle `sysid` in a fleet)."""
        links = self.links if sysid is None else self.vehicle_links[sysid]
        return int(links[i].rsplit(":", 1)[1])

    @property
    def stderr(self) -> str:
        return "\n".join(self.stderr_lines)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 10.0) -> int:
        """Send `sig` and wait; returns the exit code (kills after the timeout)."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(2)
        if self.proc.stdout:
            self.proc.stdout.close()
        return self.proc.returncode

    def __enter__(self) -> "RunProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
