"""`mavquad run` refuses what it cannot do with one clear line and no traceback."""
from __future__ import annotations

import socket
import subprocess

import pytest

from mavquad.host.run_process import run_command

pytestmark = pytest.mark.blackbox


def _run(*args, timeout=30):
    return subprocess.run(run_command(*args), capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def _error_line(result):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = [l for l in result.stderr.splitlines() if l.startswith("Error")]
    assert len(lines) == 1, result.stderr
    return lines[0]


@pytest.mark.parametrize("url, words", [
    ("bogus:127.0.0.1:5", "unknown kind"),
    ("udpout:127.0.0.1", "expected"),
    ("udpin:127.0.0.1:99999", "outside"),
    ("tcpin:127.0.0.1:x", "not a number"),
])
def test_bad_url(url, words):
    assert words in _error_line(_run("--link", url))


def test_port_in_use_udp():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    try:
        line = _error_line(_run("--link", f"udpin:127.0.0.1:{s.getsockname()[1]}"))
        assert "already in use" in line
    finally:
        s.close()


def test_port_in_use_tcp():
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    try:
        line = _error_line(_run("--link", f"tcpin:127.0.0.1:{s.getsockname()[1]}"))
        assert "already in use" in line
    finally:
        s.close()


def test_missing_serial_device(tmp_path):
    line = _error_line(_run("--link", f"{tmp_path}/ttyNONE,57600"))
    assert "ttyNONE" in line and "No such file" in line


@pytest.mark.parametrize("args, words", [
    (("--home", "91,0,0"), "out of range"),
    (("--home", "1,2"), "LAT,LON,ALT_M"),
    (("--sysid", "245"), "reserved"),
    (("--speed", "0"), "speed"),
])
def test_bad_options(args, words):
    assert words in _error_line(_run(*args, "--link", "udpin:127.0.0.1:0"))


@pytest.mark.parametrize("option, rel, words", [
    ("--params", "missing/x.parm", "missing does not exist"),
    ("--log", "missing/logs", "missing does not exist"),
    ("--params", "empty.params", "no parameters in this file"),
])
def test_bad_files_and_missing_directories_one_line_nothing_created(tmp_path, option, rel, words):
    (tmp_path / "empty.params").write_text("")
    (tmp_path / "bad.waypoints").write_text("QGC WPL 110\n0\t1\t0\t16\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    line = _error_line(_run(option, str(tmp_path / rel), "--link", "udpin:127.0.0.1:0"))
    assert words in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == before
