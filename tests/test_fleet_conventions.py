"""Black-box: `mavquad run --count 3` with no --link, on the SITL conventions' fixed ports, in
a network namespace of its own (unshare -n: the fixed ports cannot collide with anything):
every vehicle's telemetry reaches one ground station on udp 14550 (as PX4 multi-vehicle SITL
sends it), vehicle k's also udp 14540 + k, and in the ardupilot profile each vehicle serves
tcp 5760 + 10 k (SITL -I k's SERIAL0), answering there as its own sysid."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.blackbox

PROBE = r'''
import json, socket, subprocess, sys, time
from pymavlink import mavutil
profile = sys.argv[1]
socks = {}
for port in (14550, 14540, 14541, 14542):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port)); s.setblocking(False); socks[port] = s
proc = subprocess.Popen([sys.executable, "-m", "mavquad.cli", "run", "--count", "3", "--profile",
                         profile, "--speed", "2", "--quiet"], stderr=subprocess.PIPE, text=True)
seen = {p: set() for p in socks}
parsers = {p: mavutil.mavlink.MAVLink(None) for p in socks}
for p in parsers.values():
    p.robust_parsing = True
deadline = time.monotonic() + 20
while time.monotonic() < deadline and not all(len(v) >= (3 if p == 14550 else 1) for p, v in seen.items()):
    for port, s in socks.items():
        try:
            while True:
                data = s.recv(65536)
                for m in parsers[port].parse_buffer(data) or []:
                    if m.get_type() == "HEARTBEAT":
                        seen[port].add(m.get_srcSystem())
        except BlockingIOError:
            pass
    time.sleep(0.02)
tcp = {}
if profile == "ardupilot":
    for k in range(3):
        c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{5760 + 10 * k}", source_system=255, retries=20)
        hb = c.wait_heartbeat(timeout=10)
        tcp[5760 + 10 * k] = hb.get_srcSystem() if hb else None
        c.close()
proc.terminate()
proc.wait(20)
print(json.dumps({"udp": {p: sorted(v) for p, v in seen.items()}, "tcp": tcp, "rc": proc.returncode}))
'''


def _isolated() -> list[str] | None:
    if os.geteuid() == 0 and shutil.which("unshare") and shutil.which("ip"):
        if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0:
            return ["unshare", "-n", "sh", "-c", 'ip link set lo up && exec "$@"', "sh"]
    return None


@pytest.mark.parametrize("profile", ["px4", "ardupilot"])
def test_fleet_default_links_follow_the_sitl_instance_conventions(profile):
    prefix = _isolated()
    if prefix is None:
        pytest.skip("needs a network namespace of its own (root and unshare): the ports are fixed")
    out = subprocess.run(prefix + [sys.executable, "-c", PROBE, profile], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-3000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["udp"]["14550"] == [1, 2, 3], r            # one ground station hears all three
    assert [r["udp"][str(14540 + k)] for k in range(3)] == [[1], [2], [3]], r
    if profile == "ardupilot":
        assert r["tcp"] == {"5760": 1, "5770": 2, "5780": 3}, r
    assert r["rc"] == 0, r
