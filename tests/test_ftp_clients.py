"""Black-box: MAVLink FTP against `mavquad run` with real clients, unmodified: pymavlink's
MAVFTP (list, get, put), MAVProxy (`ftp list`, `ftp get`, `param ftp`, `param ftpload`,
`wp ftp`) and
MAVSDK 4.x native (`ftp.list_directory`, `download_async` with and without burst,
`upload_async`, `are_files_identical`, which checks our CRC32 against MAVSDK's own).
What they got is compared with what the vehicle holds, read another way (PARAM_VALUE, the
mission protocol, the log file on disk)."""
from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import PREAMBLE
from support.pymavlink_client import connect_udp, recv, wait_vehicle_heartbeat

pytestmark = pytest.mark.blackbox

WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488.0\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10\t1
2\t0\t3\t16\t0\t0\t0\t0\t47.3985\t8.5460\t15\t1
3\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1
"""


def param_count(c) -> int:
    c.mav.param_request_read_send(1, 1, b"", 0)
    m = recv(c, "PARAM_VALUE", cond=lambda m: m.param_index == 0)
    assert m is not None
    return m.param_count


def tlogs(d: Path) -> list[Path]:
    return sorted(d.glob("*.tlog"))


# --- pymavlink mavftp --------------------------------------------------------------------
def test_pymavlink_mavftp_list_get_put(tmp_path):
    from pymavlink.mavftp import MAVFTP, FtpError
    logs = tmp_path / "logs"
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--log", str(logs))
    try:
        c = connect_udp(rp.port(0))
        assert wait_vehicle_heartbeat(c) is not None, rp.stderr
        count = param_count(c)
        ftp = MAVFTP(c, target_system=1, target_component=1)
        root = ftp.cmd_list(["/"])
        assert root.error_code == FtpError.Success
        assert {(e.name, e.is_dir) for e in root.directory_listing} == {
            ("@PARAM", True), ("@MISSION", True), ("logs", True), ("scratch", True)}
        listed = ftp.cmd_list(["logs"]).directory_listing
        assert [e.name for e in listed] == [p.name for p in tlogs(logs)] and listed[0].size_b > 0

        local = tmp_path / "param.pck"
        assert ftp.cmd_get(["@PARAM/param.pck", str(local)]).error_code == FtpError.Success
        assert ftp.process_ftp_reply("OpenFileRO", timeout=60).error_code == FtpError.Success
        decoded = MAVFTP.ftp_param_decode(local.read_bytes())
        assert decoded is not None and len(decoded.params) == count

        content = bytes(range(256)) * 9 + b"tail"                      # 2308 bytes, 10 writes
        src = tmp_path / "upload.bin"
        src.write_bytes(content)
        assert ftp.cmd_put([str(src), "scratch/upload.bin"]).error_code == FtpError.Success
        assert ftp.process_ftp_reply("CreateFile", timeout=60).error_code == FtpError.Success
        back = tmp_path / "back.bin"
        ftp.cmd_get(["scratch/upload.bin", str(back)])
        assert ftp.process_ftp_reply("OpenFileRO", timeout=60).error_code == FtpError.Success
        assert back.read_bytes() == content
        # the bad inputs, through the same client
        assert ftp.cmd_list(["../.."]).error_code == FtpError.FileNotFound
        assert ftp.cmd_rm(["@PARAM/param.pck"]).error_code == FtpError.FileProtected
        assert ftp.cmd_mkdir(["scratch/../../d"]).error_code == FtpError.FileNotFound
        # (not `put` to a protected path: MAVFTP's idle task starts writing before the
        # CreateFile reply is in, so it reports the writes' InvalidSession instead -- the
        # client's race, seen against ArduPilot the same way)
    finally:
        rp.stop()


# --- MAVProxy ----------------------------------------------------------------------------
mavproxy = pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None, reason="MAVProxy is not installed")


@mavproxy
def test_mavproxy_ftp_list_get_and_param_ftp_and_wp_ftp(tmp_path):
    from MAVProxy.modules.lib import param_ftp
    from support.mavproxy_driver import MavProxy
    mission = tmp_path / "m.txt"
    mission.write_text(WPL)
    logs = tmp_path / "logs"
    port = free_udp_port()
    mp = MavProxy(f"udpin:127.0.0.1:{port}", tmp_path)
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--link", "udpin:127.0.0.1:0",
                    "--log", str(logs), "--mission", str(mission))
    try:
        assert mp.expect("online system 1"), "\n".join(mp.lines) + rp.stderr
        obs = connect_udp(rp.port(1), source_system=200)
        assert wait_vehicle_heartbeat(obs) is not None
        count = param_count(obs)
        # MAVProxy fetches the parameters by itself at connect, through @PARAM/param.pck
        line = mp.expect("parameters (ftp)", timeout=30)
        assert line is not None and int(line.split("Received")[1].split()[0]) == count, "\n".join(mp.lines)
        mp.send("param ftp")
        assert mp.expect(f"Received {count} parameters (ftp)", timeout=30), "\n".join(mp.lines)

        mp.send("ftp list /")
        seen = set()
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not {"@PARAM", "@MISSION", "logs", "scratch"} <= seen:
            got = mp.expect(" D ", timeout=2)
            if got:
                seen.add(got.split(" D ", 1)[1].strip())
        assert {"@PARAM", "@MISSION", "logs", "scratch"} <= seen, "\n".join(mp.lines)
        mp.send("ftp list logs")
        name = tlogs(logs)[0].name
        assert mp.expect(name, timeout=20), "\n".join(mp.lines)

        mp.send("ftp get @PARAM/param.pck got.pck")
        wrote = mp.expect("Wrote", timeout=30)
        assert wrote and "got.pck" in wrote, "\n".join(mp.lines)
        # printed before MAVProxy closes the file; searched for in the line, which once began
        # with other output (MAVProxy's stdout interleaves its prompt and printed texts)
        size = int(re.search(r"Wrote (\d+)", wrote).group(1))
        deadline = time.monotonic() + 10
        while (tmp_path / "got.pck").stat().st_size < size and time.monotonic() < deadline:
            time.sleep(0.05)
        data = (tmp_path / "got.pck").read_bytes()
        assert len(param_ftp.ftp_param_decode(data).params) == count

        parm = tmp_path / "new.parm"
        parm.write_text("WP_SPD 7.5\nDISARM_DELAY 15\n")
        mp.send(f"param ftpload {parm}")              # an upload of @PARAM/param.pck
        assert mp.expect("Parameter upload done", timeout=30), "\n".join(mp.lines)
        assert mp.expect("param.pck: 2 of 2 set", timeout=10), "\n".join(mp.lines)
        for name, value in (("WP_SPD", 7.5), ("DISARM_DELAY", 15)):
            obs.mav.param_request_read_send(1, 1, name.encode(), -1)
            pv = recv(obs, "PARAM_VALUE", cond=lambda m, n=name: m.param_id == n)
            assert pv is not None and pv.param_value == pytest.approx(value), name

        mp.send("wp ftp")
        assert mp.expect("22 3 0.0000000000 0.0000000000 10.000000", timeout=30), "\n".join(mp.lines)
        assert mp.expect("16 3 47.3985000000 8.5460000000 15.000000", timeout=10), "\n".join(mp.lines)
    finally:
        mp.close()
        rp.stop()


# --- MAVSDK 4.x --------------------------------------------------------------------------
SESSION = PREAMBLE + r'''
import os
from mavsdk.plugins.ftp import Ftp, FtpResult
ftp = Ftp(system)
out_dir, upload, remote_file = sys.argv[2], sys.argv[3], sys.argv[4]
try:
    entries = ftp.list_directory("/").entries
    say(step="list", entries=sorted([e.name, int(e.entry_type), e.size_bytes] for e in entries))
    logs_dir = [e.name for e in entries if e.name in ("logs", "log")][0]
    say(step="list_logs", entries=[[e.name, e.size_bytes] for e in ftp.list_directory(logs_dir).entries])
except Exception as exc:
    say(step="list", error=repr(exc))

def transfer(start, name):
    done = {}
    def cb(result, progress, _ud):
        if result != FtpResult.NEXT:
            done["result"] = result.name
    start(cb)
    until(lambda: done, 60)
    say(step=name, result=done.get("result"))

for burst in (True, False):
    sub = os.path.join(out_dir, "burst" if burst else "plain")
    os.makedirs(sub)        # MAVSDK's burst download does not create it (its plain one does)
    transfer(lambda cb: ftp.download_async(remote_file, sub, burst, cb), f"download_{burst}")
transfer(lambda cb: ftp.upload_async(upload, "scratch", cb), "upload")
try:
    say(step="identical", same=ftp.are_files_identical(upload, "scratch/" + os.path.basename(upload)))
except Exception as exc:
    say(step="identical", error=repr(exc))
sdk.destroy()
'''


@pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None, reason="mavsdk is not installed")
@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
def test_mavsdk_ftp_list_download_upload_crc(tmp_path, profile):
    logs = tmp_path / "logs"
    port = free_udp_port()
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--profile", profile, "--log", str(logs))
    upload = tmp_path / "upload.bin"
    upload.write_bytes(bytes((i * 31) % 256 for i in range(3000)))
    try:
        deadline = time.monotonic() + 20
        while not tlogs(logs) and time.monotonic() < deadline:
            time.sleep(0.1)
        log = tlogs(logs)[0]
        remote = "@PARAM/param.pck" if profile == "ardupilot" else f"log/{log.name}"
        out = subprocess.run([sys.executable, "-c", SESSION, f"udpin://127.0.0.1:{port}", str(tmp_path / "dl"),
                              str(upload), remote], capture_output=True, text=True, timeout=240)
        steps = {}
        for line in out.stdout.splitlines():
            if line.startswith("{"):
                d = json.loads(line)
                steps[d.pop("step")] = d
        report = f"{steps}\n{out.stderr[-3000:]}\n{rp.stderr}"
        assert steps.get("autopilot", {}).get("ok"), report
        names = {e[0]: e[1] for e in steps["list"].get("entries", [])}
        expected = {"@PARAM", "@MISSION", "logs", "scratch"} if profile == "ardupilot" else {"log", "scratch"}
        assert set(names) == expected and set(names.values()) == {2}, report     # DIRECTORY
        assert [e[0] for e in steps["list_logs"]["entries"]] == [log.name], report
        for burst in ("burst", "plain"):
            assert steps[f"download_{burst == 'burst'}"]["result"] == "SUCCESS", report
            got = (tmp_path / "dl" / burst / Path(remote).name).read_bytes()
            if profile == "ardupilot":
                from pymavlink.mavftp import MAVFTP
                assert len(MAVFTP.ftp_param_decode(got).params) > 100, report
            else:
                assert len(got) > 0 and log.read_bytes()[:len(got)] == got, report   # a growing log
        assert steps["upload"]["result"] == "SUCCESS", report
        assert steps["identical"].get("same") is True, report
    finally:
        rp.stop()


# --- MAVSDK-Python over gRPC (mavsdk_grpc, the API of most tutorials) -----------------------
GRPC_SESSION = r'''
import asyncio, json, sys
from mavsdk_grpc import System

async def main():
    drone = System(port=int(sys.argv[2]))       # its own mavsdk_server on a free port
    await drone.connect(system_address=sys.argv[1])
    async for state in drone.core.connection_state():
        if state.is_connected:
            break
    data = await drone.ftp.list_directory("/")
    print(json.dumps({"entries": sorted([e.name, e.entry_type.name] for e in data.entries)}), flush=True)
    data = await drone.ftp.list_directory("scratch")
    print(json.dumps({"scratch": [e.name for e in data.entries]}), flush=True)
    async for _progress in drone.ftp.download(sys.argv[3], sys.argv[4], False):
        pass                                     # returns at SUCCESS, raises FtpError otherwise
    print(json.dumps({"downloaded": True}), flush=True)

asyncio.run(asyncio.wait_for(main(), 90))
'''


@pytest.mark.skipif(importlib.util.find_spec("mavsdk_grpc") is None, reason="mavsdk-grpc is not installed")
def test_mavsdk_grpc_ftp_list_and_download(tmp_path):
    import socket
    port = free_udp_port()
    with socket.socket() as s:                  # a free TCP port for its gRPC server
        s.bind(("127.0.0.1", 0))
        grpc_port = s.getsockname()[1]
    logs = tmp_path / "logs"
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--profile", "px4", "--log", str(logs))
    try:
        deadline = time.monotonic() + 20
        while not tlogs(logs) and time.monotonic() < deadline:
            time.sleep(0.1)
        log = tlogs(logs)[0]
        out = subprocess.run([sys.executable, "-c", GRPC_SESSION, f"udpin://127.0.0.1:{port}", str(grpc_port),
                              f"log/{log.name}", str(tmp_path / "dl")], capture_output=True, text=True, timeout=150)
        lines = [json.loads(x) for x in out.stdout.splitlines() if x.startswith("{")]
        report = f"{out.stdout}\n{out.stderr[-3000:]}\n{rp.stderr}"
        assert lines and lines[0]["entries"] == [["log", "DIRECTORY"], ["scratch", "DIRECTORY"]], report
        assert lines[1]["scratch"] == [] and lines[2]["downloaded"], report
        got = (tmp_path / "dl" / log.name).read_bytes()
        assert len(got) > 0 and log.read_bytes()[:len(got)] == got, report
    finally:
        rp.stop()
