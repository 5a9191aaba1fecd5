"""pytest configuration for tests/: an audit of the `blackbox` marker.

`blackbox` (registered in pyproject.toml) marks a test that starts a child process
(`mavquad run`, a CLI run, MAVSDK, MAVProxy) or exchanges data over network sockets;
`python -m pytest -m "not blackbox"` is the quick in-process subset.  Modules mark
themselves (`pytestmark`), modules with both kinds mark their tests one by one.

To check the marking, run with MAVQUAD_AUDIT_BLACKBOX=FILE (works under xdist): Python's
audit hooks record each test's creation of AF_INET/AF_INET6 sockets and of processes
(including what its fixtures did when they were set up), and every test whose use
disagrees with its marker is written to FILE and listed at the end of the run.
"""
from __future__ import annotations

import os
import socket
import sys

import pytest

_AUDIT_FILE = os.environ.get("MAVQUAD_AUDIT_BLACKBOX")
_PROCESS_EVENTS = {"subprocess.Popen", "os.posix_spawn", "os.spawn", "os.fork", "os.exec",
                   "os.system"}
_collectors: list[set[str]] = []          # what the running test and fixture setups used
_fixture_use: dict[int, set[str]] = {}    # id(fixturedef) -> what its setup used


def _audit_hook(event: str, args) -> None:
    if not _collectors:
        return
    if event == "socket.__new__":
        if args[1] in (socket.AF_INET, socket.AF_INET6):
            kind = "socket"
        else:
            return
    elif event in _PROCESS_EVENTS:
        kind = "process"
    else:
        return
    for used in _collectors:
        used.add(kind)


def _pop(used: set[str]) -> None:
    for i, c in enumerate(_collectors):
        if c is used:                  # by identity: empty sets are all equal
            del _collectors[i]
            return


def pytest_configure(config):
    if _AUDIT_FILE:
        if not hasattr(config, "workerinput"):          # the controller starts the file
            open(_AUDIT_FILE, "w").close()
        sys.addaudithook(_audit_hook)


if _AUDIT_FILE:
    @pytest.hookimpl(wrapper=True)
    def pytest_fixture_setup(fixturedef, request):
        used: set[str] = set()
        _collectors.append(used)
        try:
            return (yield)
        finally:
            _pop(used)
            if used:
                _fixture_use.setdefault(id(fixturedef), set()).update(used)

    @pytest.hookimpl(wrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        used: set[str] = set()
        _collectors.append(used)
        try:
            return (yield)
        finally:
            _pop(used)
            _report(item, used)

    def _report(item, used: set[str]) -> None:
        info = getattr(item, "_fixtureinfo", None)          # fixtures set up by earlier tests
        for defs in (info.name2fixturedefs.values() if info is not None else ()):
            for fixturedef in defs:
                used |= _fixture_use.get(id(fixturedef), set())
        marked = item.get_closest_marker("blackbox") is not None
        if bool(used) != marked:
            what = ",".join(sorted(used)) or "nothing"
            line = (f"{'marked blackbox, used' if marked else 'NOT marked blackbox, used'} "
                    f"{what}: {item.nodeid}\n")
            with open(_AUDIT_FILE, "a") as f:
                f.write(line)

    def pytest_terminal_summary(terminalreporter, exitstatus, config):
        if hasattr(config, "workerinput"):
            return
        with open(_AUDIT_FILE) as f:
            lines = f.read().splitlines()
        terminalreporter.section("blackbox marker audit")
        terminalreporter.write_line(f"{len(lines)} test(s) disagree with their marker"
                                    + (":" if lines else ""))
        for line in sorted(lines):
            terminalreporter.write_line("  " + line)
