"""Run the client libraries' own published example programs, unmodified, against `mavquad run`,
and print what each program did and what the vehicle did.

    python tools/run_examples.py mavsdk-grpc DIR   # MAVSDK-Python's examples/ (the gRPC API)
    python tools/run_examples.py mavsdk DIR        # MAVSDK's py/mavsdk/examples (native 4.x)
    python tools/run_examples.py dronekit DIR      # DroneKit-Python's examples/
    options: --only NAME[,NAME...]  --jobs N  --logs DIR

DIR is a checkout of the client's repository folder (the programs are not shipped in the
PyPI packages, so CI cannot run them; the tests cover the same calls with scripts of ours).
Each program runs in a network namespace of its own (`unshare -n`, as root), so the fixed
ports they bind (14540, 14550, 50051, 5760) never collide and `--jobs` can run several.

Verdict of a program: its exit status, and for a program that flies, the vehicle's own
record (the .tlog of `mavquad run --log`): it armed, climbed at least CLIMB_M, and ended
landed and disarmed (or, for programs that leave the vehicle flying, whatever the table
says).  The programs' connection strings are theirs: MAVSDK's udpin://0.0.0.0:14540 is
served by mavquad's default udpout links; DroneKit's programs get `--connect` as they ask.

`mavsdk-grpc` form: MAVSDK-Python's programs say `from mavsdk import System`; the package is
now `mavsdk-grpc`, imported as `mavsdk_grpc` (the native `mavsdk` 4.x has another API), so
the child runs with a sitecustomize that makes `mavsdk` and `mavsdk.*` name `mavsdk_grpc`
and `mavsdk_grpc.*`: the migration the package's own message recommends, with the program's
text untouched.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

CLIMB_M = 1.0
SETTLE_S = 90.0       # how long the vehicle may take to land and disarm after the program ends
CMAC = "-35.363261,149.165230,584"      # ArduPilot SITL's default home (DroneKit's examples)
ZURICH = "47.397742,8.545594,488.0"     # PX4 SITL's default home


@dataclasses.dataclass(frozen=True)
class Example:
    flies: bool = False                 # it arms and takes off
    lands: bool = True                  # ... and ends landed and disarmed
    args: tuple[str, ...] = ()
    timeout_s: float = 240.0
    run: tuple[str, ...] = ()           # extra `mavquad run` options
    stdin: str = ""                     # what the program reads from its standard input


FLY = Example(flies=True)
RUNS = Example()

# Every program in the folder is either run (its expectation) or skipped (the reason).
MAVSDK_GRPC = {
    "all_params.py": RUNS, "calibration.py": RUNS, "do_orbit.py": FLY,
    "failure_injection.py": Example(flies=True, lands=False),
    "firmware_version.py": RUNS, "follow_me_example.py": FLY,
    "ftp_download_file.py": Example(args=("@PARAM/param.pck", "{tmp}", "--use-burst")),
    "ftp_list_dir.py": Example(args=("@PARAM",)),
    "geofence.py": RUNS, "goto.py": FLY, "highres_imu.py": RUNS,
    "logfile_download.py": RUNS, "manual_control.py": FLY,
    "mavlink_direct_receive.py": RUNS, "mavlink_direct_send.py": RUNS,
    "mission.py": FLY, "mission_import.py": Example(flies=True),
    "mission_raw.py": RUNS,
    "offboard_attitude.py": FLY, "offboard_position_ned.py": FLY,
    "offboard_position_velocity_ned.py": FLY, "offboard_velocity_body.py": FLY,
    "offboard_velocity_ned.py": FLY, "send_status_message.py": RUNS, "shell.py": RUNS,
    "show_debug_output.py": RUNS, "takeoff_and_land.py": FLY, "telemetry.py": RUNS,
    "telemetry_flight_mode.py": RUNS, "telemetry_is_armed_is_in_air.py": RUNS,
    "telemetry_status_text.py": RUNS, "telemetry_takeoff_and_land.py": FLY,
    "tune.py": RUNS, "upload_params.py": RUNS,
}
MAVSDK_GRPC_SKIPPED = {
    "camera.py": "camera", "camera_params.py": "camera", "gimbal.py": "gimbal",
    "gripper.py": "gripper", "winch.py": "winch", "rtcm.py": "RTK", "rtk_base_ublox.py": "RTK",
    "transponder.py": "ADS-B transponder",
    "px4_ev_automation.py": "external vision (a mocap / VIO source)",
    "px4_ev_automation_keyboard.py": "external vision (a mocap / VIO source), a keyboard",
}
MAVSDK_NATIVE = {"calibration.py": RUNS, "mission.py": FLY, "params.py": RUNS,
                 "takeoff_and_land.py": FLY, "telemetry.py": RUNS}
MAVSDK_NATIVE_SKIPPED = {"camera-client.py": "camera", "camera-server.py": "camera"}
DK = dict(args=("--connect", "tcp:127.0.0.1:5760"), run=("--link", "tcpin:127.0.0.1:5760",
                                                         "--home", CMAC))
DRONEKIT = {
    "channel_overrides/channel_overrides.py": Example(**DK),
    "create_attribute/create_attribute.py": Example(**DK),
    "guided_set_speed_yaw/guided_set_speed_yaw.py": Example(flies=True, **DK),
    "mission_basic/mission_basic.py": Example(flies=True, **DK),
    "mission_import_export/mission_import_export.py": Example(**DK),
    "performance_test/performance_test.py": Example(**DK),
    "play_tune/play_tune.py": Example(**DK),
    "reboot/reboot.py": Example(**DK),
    "set_attitude_target/set_attitude_target.py": Example(flies=True, **DK),
    "simple_goto/simple_goto.py": Example(flies=True, lands=False, **DK),
    "vehicle_state/vehicle_state.py": Example(**DK),
}
DRONEKIT_SKIPPED = {
    "drone_delivery/drone_delivery.py": "a web server and a browser (CherryPy, Mapbox)",
    "flight_replay/flight_replay.py": "a tlog of a real flight and a network map service",
    "follow_me/follow_me.py": "a GPS receiver on gpsd",
    "gcs/microgcs.py": "a ground-station GUI (Tk, a display)",
}
CLIENTS = {"mavsdk-grpc": ("px4", MAVSDK_GRPC, MAVSDK_GRPC_SKIPPED),
           "mavsdk": ("px4", MAVSDK_NATIVE, MAVSDK_NATIVE_SKIPPED),
           "dronekit": ("ardupilot", DRONEKIT, DRONEKIT_SKIPPED)}

ALIAS = '''import importlib, importlib.abc, importlib.util, sys
class _GrpcAlias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """`mavsdk` and `mavsdk.X` are `mavsdk_grpc` and `mavsdk_grpc.X` (tools/run_examples.py)."""
    def find_spec(self, name, path=None, target=None):
        if name == "mavsdk" or name.startswith("mavsdk."):
            return importlib.util.spec_from_loader(name, self)
    def create_module(self, spec):
        return importlib.import_module("mavsdk_grpc" + spec.name[len("mavsdk"):])
    def exec_module(self, module):
        pass
sys.meta_path.insert(0, _GrpcAlias())
'''


def isolated_prefix() -> list[str]:
    """`unshare -n` with the loopback up: a namespace of its own (root only)."""
    if os.geteuid() != 0 or not shutil.which("unshare") or not shutil.which("ip"):
        sys.exit("run_examples needs root, unshare and ip (each program gets its own loopback)")
    return ["unshare", "-n", "sh", "-c", 'ip link set lo up && exec "$@"', "sh"]


def vehicle_record(tlog_dir: str) -> dict:
    """What the vehicle did, from its own .tlog: armed, highest altitude, how it ended."""
    from pymavlink import mavutil
    rec = {"armed": False, "max_alt_m": 0.0, "end_armed": None, "end_landed": None,
           "modes": []}
    for path in sorted(glob.glob(os.path.join(tlog_dir, "*.tlog"))):
        log = mavutil.mavlink_connection(path)
        while (m := log.recv_match(type=["HEARTBEAT", "GLOBAL_POSITION_INT",
                                         "EXTENDED_SYS_STATE"])) is not None:
            if m.get_srcSystem() != 1 or m.get_srcComponent() != 1:
                continue                              # the client's own messages
            kind = m.get_type()
            if kind == "HEARTBEAT":
                armed = bool(m.base_mode & 128)
                rec["armed"] |= armed
                rec["end_armed"] = armed
                mode = log.flightmode
                if not rec["modes"] or rec["modes"][-1] != mode:
                    rec["modes"].append(mode)
            elif kind == "GLOBAL_POSITION_INT":
                rec["max_alt_m"] = max(rec["max_alt_m"], m.relative_alt / 1000.0)
            else:
                rec["end_landed"] = m.landed_state == 1      # MAV_LANDED_STATE_ON_GROUND
    return rec


def run_one(client: str, folder: str, name: str, logs: str) -> dict:
    """Inside the namespace: the vehicle, then the program, then the vehicle's record."""
    profile, table, _ = CLIENTS[client]
    ex = table[name]
    work = tempfile.mkdtemp(prefix="mavquad-example-")
    tlogs = os.path.join(work, "tlog")
    os.mkdir(tlogs)
    home = CMAC if profile == "ardupilot" else ZURICH
    run = ["--profile", profile, "--log", tlogs, "--home", home, *ex.run]
    vehicle_log = os.path.join(logs, _stem(name) + ".vehicle.log")
    vehicle = subprocess.Popen([sys.executable, "-m", "mavquad", "run", *run],
                               stdout=open(vehicle_log, "w"), stderr=subprocess.STDOUT)
    time.sleep(1.5)
    env = dict(os.environ)
    if client == "mavsdk-grpc":
        alias = os.path.join(work, "alias")
        os.mkdir(alias)
        with open(os.path.join(alias, "sitecustomize.py"), "w") as f:
            f.write(ALIAS)
        env["PYTHONPATH"] = os.pathsep.join([alias, env.get("PYTHONPATH", "")])
    args = [a.replace("{tmp}", work) for a in ex.args]
    path = os.path.join(folder, name)
    t0 = time.monotonic()
    try:
        done = subprocess.run([sys.executable, os.path.basename(path), *args],
                              cwd=os.path.dirname(path), env=env, input=ex.stdin, text=True,
                              capture_output=True, timeout=ex.timeout_s)
        rc, out = done.returncode, done.stdout + done.stderr
    except subprocess.TimeoutExpired as e:
        rc = "timeout"
        out = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) \
            else (e.stdout or "")
    took = time.monotonic() - t0
    with open(os.path.join(logs, _stem(name) + ".log"), "w") as f:
        f.write(out)
    if rc == 0 and ex.flies and ex.lands:      # a program may end on "land" and not wait
        _wait_for(vehicle_log, "] disarmed in ", SETTLE_S)
    vehicle.send_signal(signal.SIGINT)
    try:
        vehicle.wait(15)
    except subprocess.TimeoutExpired:
        vehicle.kill()
    rec = vehicle_record(tlogs)
    shutil.rmtree(work, ignore_errors=True)
    return {"name": name, "rc": rc, "took_s": round(took, 1), **rec,
            "verdict": verdict(ex, rc, rec), "tail": out.strip().splitlines()[-3:]}


def _wait_for(path: str, text: str, timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        with open(path) as f:
            if text in f.read():
                return
        time.sleep(0.5)


def verdict(ex: Example, rc, rec: dict) -> str:
    if rc != 0:
        return f"FAIL (exit {rc})"
    if ex.flies and not (rec["armed"] and rec["max_alt_m"] >= CLIMB_M):
        return f"FAIL (vehicle did not fly: max {rec['max_alt_m']:.1f} m)"
    if ex.flies and ex.lands and not (rec["end_landed"] and rec["end_armed"] is False):
        return "FAIL (vehicle did not end landed and disarmed)"
    return "OK"


def _stem(name: str) -> str:
    return os.path.splitext(os.path.basename(name))[0]


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "_one":           # inside the namespace
        client, folder, name, logs = sys.argv[2:6]
        print(json.dumps(run_one(client, folder, name, logs)))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("client", choices=sorted(CLIENTS))
    ap.add_argument("folder")
    ap.add_argument("--only", default="")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--logs", default=None, help="keep each program's and vehicle's output here")
    a = ap.parse_args()
    _, table, skipped = CLIENTS[a.client]
    folder = os.path.abspath(a.folder)
    names = [n for n in table if not a.only or _stem(n) in a.only.split(",") or n in a.only]
    missing = [n for n in names if not os.path.exists(os.path.join(folder, n))]
    if missing:
        sys.exit(f"not in {folder}: {', '.join(missing)}")
    logs = os.path.abspath(a.logs or tempfile.mkdtemp(prefix="mavquad-examples-"))
    os.makedirs(logs, exist_ok=True)
    prefix = isolated_prefix()
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([here, os.environ.get("PYTHONPATH", "")]))

    def one(name: str) -> dict:
        out = subprocess.run(prefix + [sys.executable, os.path.abspath(__file__), "_one",
                                       a.client, folder, name, logs],
                             capture_output=True, text=True, env=env)
        try:
            return json.loads(out.stdout.strip().splitlines()[-1])
        except (IndexError, json.JSONDecodeError):
            return {"name": name, "verdict": "FAIL (runner)", "tail": out.stderr[-400:]}

    results = []
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        for r in pool.map(one, names):
            results.append(r)
            alt = f"{r.get('max_alt_m', 0):5.1f} m" if "max_alt_m" in r else ""
            print(f"{r['verdict']:<48} {r['name']:<44} {r.get('took_s', '')!s:>6} s {alt}",
                  flush=True)
    for n in sorted(skipped):
        print(f"{'skipped: needs ' + skipped[n]:<48} {n}")
    ok = sum(r["verdict"] == "OK" for r in results)
    print(f"{ok} of {len(results)} programs OK ({len(skipped)} skipped); logs in {logs}")
    return 0 if ok == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
