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
says), and the program's own expectation where the table has one (`check`: the orbit's
radius and height, the goto target reached, the mode flown).  A program that runs until
Ctrl-C (goto.py, manual_control.py: `while True`) gets SIGINT after `endless_s` seconds and
is judged by what the vehicle did by then.  A program that raised an exception and then did
not exit is reported as such: MAVSDK-Python's mavsdk_server log thread is not a daemon and
the server is stopped only in System.__del__, which the traceback keeps from running, so
such a program hangs at exit: SIGINT after timeout_s, reported as "hung at exit after ...".
geofence.py always ends so: mavsdk_server 4.0.5 refuses its upload locally (INVALID_ARGUMENT,
nothing sent) because of the radius-0 Circle(Point(0, 0), 0) the program adds as "unused".  The programs' connection strings are theirs: MAVSDK's udpin://0.0.0.0:14540 is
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
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable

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
    # A program that never ends by itself (a telemetry printing loop, `while True` sticks or
    # goto) gets Ctrl-C after endless_s and is judged by what it printed (`expect`, a regex,
    # at least expect_n times: still printing the right data when stopped) and what the
    # vehicle did by then.
    endless_s: float | None = None
    expect: str = ""
    expect_n: int = 1
    # The program connects to a mavsdk_server it expects to be running already
    # (System(mavsdk_server_address="localhost", port=50051)): the runner starts one on
    # udpin://0.0.0.0:14540, as MAVSDK-Python's README says to.
    server: bool = False
    files: tuple[tuple[str, str], ...] = ()   # (name, text) written to {tmp} for its args
    # A program whose demand neither mavquad nor PX4 SITL can meet (the vehicle turned by
    # hand, a file only a Pixhawk with an IO board has): XFAIL when its output holds
    # this regex (the refusal it gets), FAIL otherwise.
    xfail: str = ""
    why: str = ""
    tlog_has: str = ""                  # a message type the vehicle's tlog must hold from the client
    workdir: bool = False               # run in a fresh directory (it writes files to its cwd)
    produces: str = ""                  # a file (glob, in workdir) it must write: the tlog's first bytes
    client_bug: str = ""                # why it fails in the client itself (a FAIL, said so)
    check: Callable[[dict], str | None] | None = None    # the program's own expectation
    params: tuple[tuple[str, float], ...] = ()  # the vehicle's parameters (a --params file)


FLY = Example(flies=True)
RUNS = Example()
HOVERS = Example(flies=True, lands=False)     # ends with the vehicle holding in the air

def _ne(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    """North, east [m] of (lat, lon) from (lat0, lon0): the project's geodesy (frames.py)."""
    from firmware_sim.frames import ned_from_global
    n, e, _ = ned_from_global(lat, lon, 0.0, lat0, lon0, 0.0)
    return n, e


def orbit_check(lat: float, lon: float, radius_m: float, height_m: float):
    """do_orbit.py: in Orbit (POSCTL/ORBIT) the vehicle flies round (lat, lon) at radius_m,
    height_m above home, once on the circle; nothing above the circle's height."""
    def check(rec: dict) -> str | None:
        track = [p for p in rec["track"] if p[1] == "ORBIT"]
        if not track:
            return "never in Orbit"
        on = [p for p in track if abs(math.hypot(*_ne(p[2], p[3], lat, lon)) - radius_m) < 1.0]
        if not on:
            return "never on the circle"
        after = track[track.index(on[0]):]
        radii = [math.hypot(*_ne(p[2], p[3], lat, lon)) for p in after]
        alts = [p[4] for p in after]
        top = max(p[4] for p in rec["track"] if p[1] in ("ORBIT", "TAKEOFF", "LOITER"))
        rec["figures"] = (f"orbit r {min(radii):.1f}..{max(radii):.1f} m, "
                          f"h {min(alts):.1f}..{max(alts):.1f} m")
        if max(abs(r - radius_m) for r in radii) > 1.5:
            return f"orbit radius {min(radii):.1f}..{max(radii):.1f} m, not {radius_m:g}"
        if max(abs(a - height_m) for a in alts) > 1.5 or top > height_m + 2.0:
            return f"orbit height {min(alts):.1f}..{max(alts):.1f} m (top {top:.1f}), not {height_m:g}"
        return None
    return check


def reach_check(lat: float, lon: float, height_m: float, within_m: float = 2.0):
    """goto.py and the like: the vehicle got to (lat, lon) height_m above home."""
    def check(rec: dict) -> str | None:
        best = min((math.hypot(*_ne(p[2], p[3], lat, lon)) + abs(p[4] - height_m), p)
                   for p in rec["track"]) if rec["track"] else None
        if best is None:
            return "no position"
        d = math.hypot(*_ne(best[1][2], best[1][3], lat, lon))
        rec["figures"] = f"closest {d:.1f} m from the target at {best[1][4]:.1f} m"
        if d > within_m or abs(best[1][4] - height_m) > within_m:
            return f"target not reached: {rec['figures']}"
        return None
    return check


def gps_loss_check(min_alt_m: float = 15.0):
    """failure_injection.py: after climbing, the GPS is switched off; PX4 (and the px4
    profile) fall back from the position mode to Land once the position estimate is gone."""
    def check(rec: dict) -> str | None:
        top = max(rec["track"], key=lambda p: p[4]) if rec["track"] else None
        if top is None or top[4] < min_alt_m:
            return f"never climbed to {min_alt_m:g} m"
        landing = [p for p in rec["track"] if p[0] > top[0] and p[1] == "LAND"]
        if not landing:
            return "no Land after the GPS failure"
        rec["figures"] = (f"Land from {landing[0][4]:.1f} m (the climb's top {top[4]:.1f} m), "
                          f"{landing[-1][4]:.1f} m when the program ended")
        return None
    return check


def mode_check(mode: str, min_s: float):
    """The vehicle flew in `mode` (the tlog's mode name) for at least min_s, airborne."""
    def check(rec: dict) -> str | None:
        pts = [p for p in rec["track"] if p[1] == mode and p[4] > 0.5]
        span = pts[-1][0] - pts[0][0] if pts else 0.0
        rec["figures"] = f"{span:.0f} s airborne in {mode}"
        return None if span >= min_s else f"only {span:.0f} s airborne in {mode}"
    return check


# Every program in the folder is either run (its expectation) or skipped (the reason).
def _loop(expect: str, n: int = 3, endless_s: float = 20.0) -> Example:
    return Example(endless_s=endless_s, expect=expect, expect_n=n)


UPLOAD_PARAMS = "# a QGC .params file (tab-separated) for upload_params.py\n" \
    "1\t1\tMIS_TAKEOFF_ALT\t3.5\t9\n1\t1\tMPC_XY_VEL_MAX\t8.0\t9\n" \
    "1\t1\tCOM_DISARM_PRFLT\t12\t6\n"

MAVSDK_GRPC = {
    "all_params.py": Example(expect=r"MPC_XY_VEL_MAX: ", expect_n=1),
    "calibration.py": Example(xfail=r"CalibrationError: (FAILED|COMMAND_DENIED).*calibrate_accelerometer",
                              why="the accelerometer calibration needs the vehicle turned "
                                  "by hand (PX4 SITL fails it too: 'timeout: no motion')",
                              timeout_s=60.0),
    "do_orbit.py": Example(flies=True, check=orbit_check(
        47.398036222362471, 8.5450146439425509, 10.0, 10.0)),
    # SYS_FAILURE_EN and MAV_CMD_INJECT_FAILURE (GPS off) are not simulated: the first
    # set_param_int raises DOES_NOT_EXIST, then the program hangs at exit (docstring)
    "failure_injection.py": Example(flies=True, lands=False, timeout_s=120.0,
                                    run=("--sensors", "realistic"), check=gps_loss_check()),
    "firmware_version.py": Example(expect=r"flight_sw_major: 1, flight_sw_minor: 15"),
    "follow_me_example.py": FLY,
    # both talk to a mavsdk_server the user started (their serial:// address is unused)
    "ftp_download_file.py": Example(server=True, xfail=r"FtpError: FILE_DOES_NOT_EXIST",
                                    why="/etc/extras/px4_io-v2_default.bin is the IO "
                                        "coprocessor's firmware of a Pixhawk with a px4io "
                                        "board (not in PX4 SITL either)", timeout_s=60.0),
    # it prints the entries' object reprs: two of them (log/ and scratch/ of the px4 tree)
    "ftp_list_dir.py": Example(server=True, expect=r"directory list ListDirectoryData: "
                                                   r"\[entries: \[<[^>]+>, <[^>]+>\]\]"),
    "geofence.py": Example(timeout_s=60.0, client_bug=(
        "mavsdk_server 4.0.5 refuses the fence itself (INVALID_ARGUMENT, nothing sent) for "
        "the radius-0 circle the program adds, then the program hangs at exit")),
    "goto.py": Example(flies=True, lands=False, endless_s=60.0,
                       check=reach_check(47.397606, 8.543060, 20.0)),
    "highres_imu.py": _loop(r"HIGHRES_IMU \(105\)\nTime \(us\): \d+\nX Acceleration", 50),
    # one log (the run's own tlog); its one chunk completes without a progress update, so
    # the program prints no percentage: the file it wrote must be the tlog's first bytes
    "logfile_download.py": Example(expect=r"Downloading: log 0 from \S+ to \./log-\S+\.ulog",
                                   workdir=True, produces="log-*.ulog"),
    # random sticks in Position mode, forever
    "manual_control.py": Example(flies=True, lands=False, endless_s=60.0,
                                 check=mode_check("POSCTL", 40.0)),
    "mavlink_direct_receive.py": _loop(r"ATTITUDE from 1/1:", 20),
    "mavlink_direct_send.py": Example(expect=r"Sending airspeed 19", tlog_has="AIRSPEED"),
    "mission.py": FLY,
    "mission_import.py": RUNS,                  # imports the .plan and uploads it, no flight
    "mission_raw.py": RUNS,
    # its thrusts are PX4 SITL's x500's (MPC_THR_HOVER 0.60, airframe 4001_gz_x500: "Hover at
    # 60% thrust"); the paper's airframe hovers at 0.5 (thrust-to-weight 2), so the vehicle
    # is given the x500's ratio, 1 / 0.6 (0.6 hovers, 0.7 climbs)
    "offboard_attitude.py": Example(flies=True, params=(("SIM_TW_RATIO", 1 / 0.6),
                                                        ("MOT_TW_RATIO", 1 / 0.6))),
    "offboard_position_ned.py": FLY,
    # land(), then offboard.stop(): MAVSDK's stop switches to Hold, so PX4 holds in the air
    "offboard_position_velocity_ned.py": Example(flies=True, lands=False, check=reach_check(
        47.397742 + math.degrees(50.0 / 6_378_137.0), 8.545594, 10.0, 3.0)),
    # both end with offboard.stop() in the air: Hold
    "offboard_velocity_body.py": HOVERS, "offboard_velocity_ned.py": HOVERS,
    "offboard_from_csv/offboard_from_csv.py": FLY,       # needs anyio
    "send_status_message.py": Example(tlog_has="STATUSTEXT"),
    # its run() returns right after printing the prompt; the stdin reader it adds fires
    # while asyncio.run() shuts down and calls Shell.send(command), which mavsdk_grpc 4.0.5
    # defines as send(command, device): a TypeError, and the process never exits
    # (/tmp/gm/repro_exit_hang.py reproduces it without mavquad)
    "shell.py": Example(stdin="ver all\n", expect=r"nsh> ", timeout_s=60.0,
                        client_bug="the example calls Shell.send(command); mavsdk_grpc "
                                   "4.0.5 wants send(command, device), and the process "
                                   "hangs at exit"),
    # it connects to an invalid URL on purpose and prints what mavsdk_server logs
    "show_debug_output.py": Example(expect=r"Unknown protocol"),
    "takeoff_and_land.py": FLY,
    "telemetry.py": _loop(r"Position: \[latitude_deg: 47\.39774"),
    "telemetry_flight_mode.py": _loop(r"FlightMode: HOLD"),
    "telemetry_is_armed_is_in_air.py": _loop(r"Is_armed: False", 1),
    "telemetry_status_text.py": _loop(r"-- Connected to drone!", 1, endless_s=10.0),
    "telemetry_takeoff_and_land.py": FLY,
    "tune.py": Example(expect=r"Tune played", tlog_has="PLAY_TUNE_V2"),
    "upload_params.py": Example(args=("udpin://0.0.0.0:14540", "{tmp}/upload.params"),
                                files=(("upload.params", UPLOAD_PARAMS),),
                                expect=r"Params uploaded!"),
}
MAVSDK_GRPC_SKIPPED = {
    "camera.py": "camera", "camera_params.py": "camera", "gimbal.py": "gimbal",
    "gripper.py": "gripper", "winch.py": "winch", "rtcm.py": "RTK", "rtk_base_ublox.py": "RTK",
    "transponder.py": "ADS-B transponder",
    "px4_ev_automation.py": "external vision (a mocap / VIO source)",
    "px4_ev_automation_keyboard.py": "external vision (a mocap / VIO source), a keyboard",
}
NATIVE_URL = "udpin://0.0.0.0:14540"
MAVSDK_NATIVE = {
    # it tries accel, gyro and mag and goes on after a refusal: accel and mag need the
    # vehicle turned (docs/BEHAVIOUR.md row 13), the gyro calibration must succeed
    "calibration.py": Example(expect=r"--- Calibration succeeded!"),     # the gyro's
    # its mission has gimbal (DO_GIMBAL_MANAGER_PITCHYAW) and camera items: accepted and
    # passed over, as PX4 does (docs/MISSIONS.md)
    "mission.py": Example(flies=True, args=(NATIVE_URL,)),
    "params.py": Example(args=(NATIVE_URL, "get_all"), expect=r"MPC_XY_VEL_MAX"),
    "takeoff_and_land.py": FLY, "telemetry.py": RUNS}
MAVSDK_NATIVE_SKIPPED = {"camera-client.py": "camera", "camera-server.py": "camera"}
DK = dict(args=("--connect", "tcp:127.0.0.1:5760"), run=("--link", "tcpin:127.0.0.1:5760",
                                                         "--home", CMAC))
DRONEKIT = {
    "channel_overrides/channel_overrides.py": Example(**DK),
    "create_attribute/create_attribute.py": Example(**DK),
    "guided_set_speed_yaw/guided_set_speed_yaw.py": Example(flies=True, client_bug=(
        "it hands pymavlink a float lat * 1e7 for an int32 field: struct.error at pack "
        "(tools/client_bugs/dronekit_examples.py)"), **DK),
    "mission_basic/mission_basic.py": Example(flies=True, **DK),
    "mission_import_export/mission_import_export.py": Example(**DK),
    "performance_test/performance_test.py": Example(**DK),
    "play_tune/play_tune.py": Example(client_bug=(
        "pymavlink 2.4.50's PLAY_TUNE refuses the str tune DroneKit passes "
        "(tools/client_bugs/dronekit_examples.py)"), **DK),
    "reboot/reboot.py": Example(**DK),
    "set_attitude_target/set_attitude_target.py": Example(flies=True, **DK),
    "simple_goto/simple_goto.py": Example(flies=True, lands=False, **DK),
    "vehicle_state/vehicle_state.py": Example(client_bug=(
        "it reads THR_MIN, which ArduCopter dropped in 3.4: a KeyError against a real "
        "ArduCopter 4.x too"), **DK),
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


def vehicle_record(tlog_dir: str, client_type: str = "") -> dict:
    """What the vehicle did, from its own .tlog: armed, highest altitude, how it ended, its
    track: (t [s], mode, lat, lon, altitude above home) at each GLOBAL_POSITION_INT;
    whether it received a `client_type` message from the program."""
    from pymavlink import mavutil
    import firmware_sim.mavlink.extra_messages  # noqa: F401 - PLAY_TUNE_V2 in the dialect
    rec = {"armed": False, "max_alt_m": 0.0, "end_armed": None, "end_landed": None,
           "modes": [], "tlog_has": False, "track": []}
    t0 = None
    types = ["HEARTBEAT", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE"] + \
        ([client_type] if client_type else [])
    for path in sorted(glob.glob(os.path.join(tlog_dir, "*.tlog"))):
        log = mavutil.mavlink_connection(path, dialect="all")
        while (m := log.recv_match(type=types)) is not None:
            if m.get_srcSystem() != 1 or m.get_srcComponent() != 1:
                if m.get_type() == client_type:
                    rec["tlog_has"] = True
                continue                              # the client's own messages
            kind = m.get_type()
            if kind == "HEARTBEAT":
                armed = bool(m.base_mode & 128)
                rec["armed"] |= armed
                rec["end_armed"] = armed
                mode = log.flightmode
                if m.autopilot == 12 and (m.custom_mode >> 16) & 0xFF == 3 and m.custom_mode >> 24 == 1:
                    mode = "ORBIT"          # PX4's POSCTL / ORBIT (pymavlink says POSCTL)
                if not rec["modes"] or rec["modes"][-1] != mode:
                    rec["modes"].append(mode)
            elif kind == "GLOBAL_POSITION_INT":
                alt = m.relative_alt / 1000.0
                rec["max_alt_m"] = max(rec["max_alt_m"], alt)
                t0 = m._timestamp if t0 is None else t0
                rec["track"].append((m._timestamp - t0, rec["modes"][-1] if rec["modes"] else "",
                                     m.lat * 1e-7, m.lon * 1e-7, alt))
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
    if ex.params:
        parm = os.path.join(work, "vehicle.parm")
        with open(parm, "w") as f:
            f.writelines(f"{k} {v}\n" for k, v in ex.params)
        run += ["--params", parm]
    vehicle_log = os.path.join(logs, _stem(name) + ".vehicle.log")
    vehicle = subprocess.Popen([sys.executable, "-m", "mavquad", "run", *run],
                               stdout=open(vehicle_log, "w"), stderr=subprocess.STDOUT)
    time.sleep(1.5)
    env = dict(os.environ)
    server = None
    if client == "mavsdk-grpc":
        alias = os.path.join(work, "alias")
        os.mkdir(alias)
        with open(os.path.join(alias, "sitecustomize.py"), "w") as f:
            f.write(ALIAS)
        env["PYTHONPATH"] = os.pathsep.join([alias, env.get("PYTHONPATH", "")])
        if ex.server:
            import mavsdk_grpc
            binary = os.path.join(os.path.dirname(mavsdk_grpc.__file__), "bin", "mavsdk_server")
            server = subprocess.Popen([binary, "-p", "50051", "udpin://0.0.0.0:14540"],
                                      stdout=open(os.path.join(logs, _stem(name) + ".server.log"), "w"),
                                      stderr=subprocess.STDOUT, start_new_session=True)
            time.sleep(2.0)
    for fname, text in ex.files:
        with open(os.path.join(work, fname), "w") as f:
            f.write(text)
    args = [a.replace("{tmp}", work) for a in ex.args]
    path = os.path.join(folder, name)
    cwd = os.path.dirname(path)
    if ex.workdir:
        cwd = os.path.join(work, "cwd")
        os.mkdir(cwd)
    t0 = time.monotonic()
    limit = ex.endless_s if ex.endless_s is not None else ex.timeout_s
    # its own session, so that a stop ends the program and the mavsdk_server it started
    prog = subprocess.Popen([sys.executable, path, *args], cwd=cwd, env=env, text=True,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        out, _ = prog.communicate(ex.stdin, timeout=limit)
        rc = prog.returncode
    except subprocess.TimeoutExpired:
        os.killpg(prog.pid, signal.SIGINT)              # Ctrl-C, as the programs say
        try:
            out, _ = prog.communicate(timeout=10)
        except subprocess.TimeoutExpired:               # hung at exit (see the docstring)
            os.killpg(prog.pid, signal.SIGKILL)
            out, _ = prog.communicate()
        rc = "stopped" if ex.endless_s is not None else "timeout"
    took = time.monotonic() - t0
    out = out or ""
    produced = None
    if ex.produces:
        made = sorted(glob.glob(os.path.join(cwd, ex.produces)))
        tlog = sorted(glob.glob(os.path.join(tlogs, "*.tlog")))
        if made and tlog:
            with open(made[0], "rb") as f, open(tlog[0], "rb") as g:
                body = f.read()
                produced = len(body) if body and g.read(len(body)) == body else 0
    with open(os.path.join(logs, _stem(name) + ".log"), "w") as f:
        f.write(out)
    if rc == 0 and ex.flies and ex.lands:      # a program may end on "land" and not wait
        _wait_for(vehicle_log, "] disarmed in ", SETTLE_S)
    if server is not None:
        os.killpg(server.pid, signal.SIGKILL)
        server.wait()
    vehicle.send_signal(signal.SIGINT)
    try:
        vehicle.wait(15)
    except subprocess.TimeoutExpired:
        vehicle.kill()
    rec = vehicle_record(tlogs, ex.tlog_has)
    # a TCP client that closed takes the tlog's view with it (no peer, nothing sent): the
    # vehicle's console still says when it disarmed (it disarms on the ground only)
    with open(vehicle_log) as f:
        events = re.findall(r"\] (armed|disarmed) in ", f.read())
    if events and events[-1] == "disarmed":
        rec["end_armed"], rec["end_landed"] = False, True
    for i, tlog in enumerate(sorted(glob.glob(os.path.join(tlogs, "*.tlog")))):
        shutil.copy(tlog, os.path.join(logs, _stem(name) + (f".{i}" if i else "") + ".tlog"))
    shutil.rmtree(work, ignore_errors=True)
    rec["produced_bytes"] = produced
    if rc == "timeout" and "Traceback (most recent call last)" in out:
        raised = [ln for ln in out.splitlines()
                  if re.match(r"[A-Za-z_][\w.]*(Error|Exception): ", ln)]
        rc = f"hung at exit after {raised[0] if raised else 'an exception'}"[:160]
    v = verdict(ex, rc, rec, out)
    end_s = rec["track"][-1][0] if rec["track"] else 0.0
    rec.pop("track")
    return {"name": name, "rc": rc, "took_s": round(took, 1), **rec, "vehicle_s": round(end_s, 1),
            "verdict": v, "tail": out.strip().splitlines()[-3:]}


def _wait_for(path: str, text: str, timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        with open(path) as f:
            if text in f.read():
                return
        time.sleep(0.5)


def verdict(ex: Example, rc, rec: dict, out: str = "") -> str:
    if ex.xfail:
        if re.search(ex.xfail, out):
            return f"XFAIL ({ex.why})"
        return f"FAIL (exit {rc}; expected /{ex.xfail}/)"
    if ex.client_bug and rc != 0:
        return f"FAIL (exit {rc}; client bug: {ex.client_bug})"
    if ex.endless_s is not None:
        if rc not in ("stopped", 0):
            return f"FAIL (exit {rc} before its {ex.endless_s:.0f} s)"
    elif rc != 0:
        return f"FAIL (exit {rc})"
    if ex.expect and len(re.findall(ex.expect, out)) < ex.expect_n:
        return f"FAIL (output has /{ex.expect}/ {len(re.findall(ex.expect, out))} of {ex.expect_n} times)"
    if ex.produces and not rec.get("produced_bytes"):
        return f"FAIL (no {ex.produces} holding the vehicle's log bytes)"
    if ex.tlog_has and not rec.get("tlog_has"):
        return f"FAIL (no {ex.tlog_has} from the program in the vehicle's tlog)"
    if ex.flies and not (rec["armed"] and rec["max_alt_m"] >= CLIMB_M):
        return f"FAIL (vehicle did not fly: max {rec['max_alt_m']:.1f} m)"
    if ex.flies and ex.lands and not (rec["end_landed"] and rec["end_armed"] is False):
        return "FAIL (vehicle did not end landed and disarmed)"
    if ex.flies and not ex.lands and rec["end_armed"] is False:
        return "FAIL (the vehicle should still be flying at the end)"
    if ex.check is not None:
        why = ex.check(rec)
        if why:
            return f"FAIL ({why})"
    if rc == 0 or not ex.expect:
        return "OK"
    return f"OK (printing for {ex.endless_s:.0f} s, then stopped)"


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
            print(f"{r['verdict']:<48} {r['name']:<44} {r.get('took_s', '')!s:>6} s {alt} "
                  f"{r.get('figures', '')}", flush=True)
    for n in sorted(skipped):
        print(f"{'skipped: needs ' + skipped[n]:<48} {n}")
    ok = sum(r["verdict"].startswith("OK") for r in results)
    xfail = sum(r["verdict"].startswith("XFAIL") for r in results)
    print(f"{ok} of {len(results)} programs OK, {xfail} XFAIL (a demand neither mavquad nor "
          f"PX4 SITL can meet) ({len(skipped)} skipped); logs in {logs}")
    return 0 if ok + xfail == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
