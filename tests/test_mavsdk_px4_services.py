"""MAVSDK 4.x (the native `mavsdk` package, a real client) against `mavquad run --profile
px4 --log DIR`: LogFiles lists and downloads the run's own tlog, Shell talks to the
NuttShell over SERIAL_CONTROL -- the calls MAVSDK-Python's logfile_download.py and
shell.py make (tools/run_examples.py runs those programs themselves).  Tune is not here:
the native package's TuneDescription.to_c_struct() raises TypeError on any tune (int() of
the song list) before anything is sent (/tmp/gm/repro_native_tune.py);
tests/test_mavlink_px4_services.py decodes PLAY_TUNE_V2 as MAVSDK's C++ core packs it."""
from __future__ import annotations

import glob
import importlib.util
import os
import subprocess
import sys

import pytest

from mavquad.host.run_process import RunProcess, free_udp_port
from support.mavsdk_session import PREAMBLE, read_steps

pytestmark = [pytest.mark.blackbox,
              pytest.mark.skipif(importlib.util.find_spec("mavsdk") is None,
                                 reason="MAVSDK (the mavsdk package) is not installed")]

SESSION = PREAMBLE + r'''
import os, threading
from mavsdk.plugins.log_files import LogFiles
from mavsdk.plugins.shell import Shell, Device
out_dir = sys.argv[2]

logs = LogFiles(system)
entries = logs.get_entries()
say(step="entries", n=len(entries), ids=[e.id for e in entries], sizes=[e.size_bytes for e in entries])
done = threading.Event()
progress = []
def on_progress(result, data, _ud):
    progress.append((result.name, data.progress))
    if result.name != "NEXT":
        done.set()
path = os.path.join(out_dir, "log0.ulog")
logs.download_log_file_async(entries[0], path, on_progress)
done.wait(60)
say(step="download", last=progress[-1][0] if progress else None, path=path)

shell = Shell(system)
got = []
shell.subscribe_receive(lambda r, _ud: got.append(r.data))
# MAVSDK asks for a response (SERIAL_CONTROL_FLAG_RESPOND) only once it sees the
# subscription, which a send right after subscribing may precede: then PX4 (and mavquad)
# run the line and close the shell unheard.  Send again until it answers.
for _ in range(5):
    shell.send("ver all", Device.SHELL)
    if until(lambda: "PX4 version" in "".join(got), 2):
        break
shell.send("param show MIS_TAKEOFF_ALT", Device.SHELL)
until(lambda: "MIS_TAKEOFF_ALT" in "".join(got), 10)
shell.send("no_such_command", Device.SHELL)
until(lambda: "command not found" in "".join(got), 10)
say(step="shell", text="".join(got))
sdk.destroy()
'''


def test_mavsdk_log_files_shell_and_tune(tmp_path):
    port = free_udp_port()
    logdir = tmp_path / "logs"
    logdir.mkdir()
    rp = RunProcess("--link", f"udpout:127.0.0.1:{port}", "--profile", "px4", "--log", str(logdir))
    try:
        out = subprocess.run([sys.executable, "-c", SESSION, f"udpin://127.0.0.1:{port}", str(tmp_path)],
                             capture_output=True, text=True, timeout=240)
    finally:
        rp.stop()
    steps, report = read_steps(out, rp)
    entries = steps.get("entries", {})
    assert entries.get("ids") == [0], report               # PX4 numbers logs from 0
    assert steps.get("download", {}).get("last") == "SUCCESS", report
    tlog, = glob.glob(str(logdir / "*.tlog"))
    with open(tmp_path / "log0.ulog", "rb") as f, open(tlog, "rb") as g:
        body = f.read()
        assert len(body) == entries["sizes"][0] and body == g.read(len(body)), report
    text = steps.get("shell", {}).get("text", "")
    assert "NuttShell (NSH)" in text and "PX4 version: 1.15.0" in text, report
    assert "MIS_TAKEOFF_ALT" in text and "nsh: no_such_command: command not found" in text, report
