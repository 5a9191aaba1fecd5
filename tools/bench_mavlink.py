#!/usr/bin/env python3
"""Benchmarks of `mavquad run` over MAVLink (figures printed, nothing asserted):

1. time from starting the command to the first HEARTBEAT at a listening station;
2. COMMAND_LONG -> COMMAND_ACK round trip at 1x (median, p99 over N commands);
3. the real-time factor `run` holds with its default streams and one client, landed and
   hovering, at the highest --speed it keeps up with (achieved >= 95 % of asked), and what
   it reaches flat out (--speed 1000);
4. tick lateness at 1x with three clients (the loop's own measurement, --stats).

With --against DIR (another checkout, e.g. `git worktree add /tmp/base <commit>`), only
section 3, for both trees in the same run, their runs interleaved (base, this, base, ...),
--reps times each: the held and flat-out factors, the vehicle process's CPU time per vehicle
second (user + system, from /proc: less sensitive than wall time to other load on the
machine), medians and the ratio this / base.

Sensors: every run flies on `--sensors realistic` (run's default since issue 11: the sensor
models and the estimator), or on what --sensors says (ideal: the true state, the cheaper
loop).  With --against each tree runs on its own default unless --this-args says more: a
base from before issue 11 flies ideal, so '--this-args "--sensors ideal"' compares like with
like, and the default compares this tree's realistic run with the old ideal one (the issue
11 cost figure).

Usage: python tools/bench_mavlink.py [--quick] [--commands N] [--sensors ideal|realistic]
       [--against DIR [--reps N] [--this-args ARGS]]
"""
from __future__ import annotations

import argparse
import json
import os
import select
import signal
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink import mavutil  # noqa: E402

from mavquad.host.run_process import RunProcess, free_udp_port, run_command  # noqa: E402

mavlink = mavutil.mavlink


def _client(port: int, sysid: int = 255):
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                   source_component=190, dialect="all")
    c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:
        m = c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if m is not None and m.get_srcComponent() == 1:
            c.target_system = m.get_srcSystem()
            return c
        c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    raise RuntimeError("no heartbeat")


def first_heartbeat(runs: int, extra: tuple = ()) -> list[float]:
    times = []
    for _ in range(runs):
        port = free_udp_port()
        station = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="all")
        t0 = time.monotonic()
        proc = subprocess.Popen(run_command("--link", f"udpout:127.0.0.1:{port}", *extra),
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        m = station.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
        times.append(time.monotonic() - t0 if m is not None else float("nan"))
        proc.send_signal(signal.SIGINT)
        proc.wait(10)
        station.close()
    return times


def _wait_ack(c, cmd: int, timeout: float = 2.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=deadline - time.monotonic())
        if m is not None and m.command == cmd:
            return m
    return None


def ack_latency(n: int, extra: tuple = ()) -> list[float]:
    with RunProcess("--link", "udpin:127.0.0.1:0", *extra) as rp:
        c = _client(rp.port(0))
        cmd = mavlink.MAV_CMD_REQUEST_MESSAGE
        lat = []
        for i in range(n):
            t0 = time.perf_counter()
            c.mav.command_long_send(c.target_system, 1, cmd, 0,
                                    mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
            if _wait_ack(c, cmd) is not None:
                lat.append(time.perf_counter() - t0)
            time.sleep(0.005)
        return lat


def _guided(c, timeout_s: float = 10.0) -> bool:
    """GUIDED (custom mode 4), asked until a HEARTBEAT shows it: the mode is refused while
    the estimator has no position yet, and a take-off in STABILIZE would be refused too."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        c.mav.set_mode_send(c.target_system, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
        m = c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3)
        if m is not None and m.get_srcComponent() == 1 and m.custom_mode == 4:
            return True
    return False


def _take_off(c, alt_m: float = 5.0) -> bool:
    """GUIDED, armed, NAV_TAKEOFF accepted (each retried: at --speed 1000 a vehicle second
    is a few wall milliseconds, and an armed vehicle that has not taken off disarms after
    10 s of vehicle time), then the climb to alt_m."""
    for _ in range(10):
        if not _guided(c):
            return False
        for _ in range(20):
            c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                    1, 0, 0, 0, 0, 0, 0)
            ack = _wait_ack(c, mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
            if ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED:
                break
            time.sleep(0.2)
        c.mav.command_long_send(c.target_system, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0,
                                0, 0, 0, 0, 0, 0, alt_m)
        ack = _wait_ack(c, mavlink.MAV_CMD_NAV_TAKEOFF)
        if ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED:
            break
    else:
        return False
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        m = c.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1)
        if m is not None and m.relative_alt > (alt_m - 0.3) * 1000:
            return True
    return False


def _attitude_stamp(c):
    """(wall s, vehicle s) at the next ATTITUDE."""
    # _drain_raw read datagrams behind pymavlink's back: what its parser still holds of an
    # earlier datagram (the ardupilot profile packs several messages into one) is old
    c.mav.buf, c.mav.buf_index = bytearray(), 0
    while True:
        m = c.recv_match(type="ATTITUDE", blocking=True, timeout=5)
        if m is None:
            raise RuntimeError("no ATTITUDE")
        return time.monotonic(), m.time_boot_ms / 1000.0


def _drain_raw(c, wall_s: float) -> int:
    """Read and discard datagrams without decoding them: a client that costs little CPU,
    so the figure is the vehicle's, not pymavlink's."""
    sock = c.port
    n = 0
    t_end = time.monotonic() + wall_s
    while time.monotonic() < t_end:
        r, _, _ = select.select([sock], [], [], 0.1)
        if r:
            try:
                while True:
                    sock.recv(65535)
                    n += 1
            except BlockingIOError:
                pass
    return n


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far (Linux /proc)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def achieved_factor(speed: float, flying: bool, wall_s: float,
                    tree: str | None = None, extra: tuple = ()) -> tuple[float, dict]:
    """Vehicle seconds per wall second seen by a client, and the loop's own stats (with
    `cpu_ms_per_vehicle_s`).  tree: run that checkout's mavquad instead of this one;
    extra: more `mavquad run` arguments (e.g. --sensors realistic)."""
    env = {"PYTHONPATH": tree} if tree else None
    # cwd too: `python -m` puts the working directory first on sys.path, before PYTHONPATH,
    # so run from this checkout's root the "base" child would import this checkout
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--speed", f"{speed:g}", "--stats", *extra,
                    env=env, cwd=tree)
    try:
        c = _client(rp.port(0))
        if flying and not _take_off(c):
            return float("nan"), {}
        _drain_raw(c, 0.5)                      # let a take-off transient pass
        w0, v0 = _attitude_stamp(c)
        c0 = _cpu_s(rp.proc.pid)
        _drain_raw(c, wall_s)
        w1, v1 = _attitude_stamp(c)
        c1 = _cpu_s(rp.proc.pid)
    finally:
        rp.stop()
    stats = {}
    for line in rp.stderr_lines:
        if line.startswith("{"):
            stats = json.loads(line)
    stats["cpu_ms_per_vehicle_s"] = 1000.0 * (c1 - c0) / (v1 - v0)
    return (v1 - v0) / (w1 - w0), stats


def compare(against: str, reps: int, wall_s: float, this_args: tuple = ()) -> None:
    """Section 3 for the base tree and this one, interleaved, with medians and ratios;
    this_args: extra `run` arguments for this tree only (the base may not know them)."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees = {"base": os.path.abspath(against), "this": here}
    print(f"base: {trees['base']}\nthis: {here} {' '.join(this_args)}")
    speeds = (10, 20, 30, 40, 50, 60, 80, 100, 150, 200)
    for flying in (False, True):
        what = "hovering at 5 m" if flying else "landed"
        held = {k: [] for k in trees}
        flat = {k: [] for k in trees}
        cpu = {k: [] for k in trees}
        for _ in range(reps):
            for name, tree in trees.items():
                best = None
                extra = this_args if name == "this" else ()
                for sp in speeds:
                    f, _ = achieved_factor(sp, flying, wall_s, tree, extra)
                    if not (f == f and f >= 0.95 * sp):
                        break
                    best = f
                held[name].append(best or float("nan"))
                f, st = achieved_factor(1000.0, flying, wall_s, tree, extra)
                flat[name].append(f)
                cpu[name].append(st.get("cpu_ms_per_vehicle_s", float("nan")))
        for label, d, unit in (("held", held, "x"), ("flat out", flat, "x"),
                               ("CPU per vehicle second", cpu, " ms")):
            ok = {k: [x for x in v if x == x] for k, v in d.items()}    # a run that failed: NaN
            if not (ok["base"] and ok["this"]):
                print(f"{what}: {label}: no finite runs")
                continue
            b, t = statistics.median(ok["base"]), statistics.median(ok["this"])
            n = f"{len(ok['base'])} / {len(ok['this'])}"
            print(f"{what}: {label}: base {b:.1f}{unit}, this {t:.1f}{unit} (median of {n} runs; "
                  f"this / base {t / b:.3f}); runs base {[round(x, 1) for x in d['base']]}, "
                  f"this {[round(x, 1) for x in d['this']]}")


def max_speed(flying: bool, speeds, wall_s: float, extra: tuple = ()):
    best = None
    rows = []
    for s in speeds:
        f, st = achieved_factor(s, flying, wall_s, extra=extra)
        rows.append((s, f, st.get("late_p99_us"), st.get("slips")))
        if f == f and f >= 0.95 * s:
            best = (s, f)
        else:
            break
    return best, rows


def lateness_three_clients(wall_s: float, extra: tuple = ()) -> dict:
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--link", "tcpin:127.0.0.1:0", "--stats", *extra)
    try:
        clients = [_client(rp.port(0), 255), _client(rp.port(0), 254),
                   mavutil.mavlink_connection(f"tcp:127.0.0.1:{rp.port(1)}", source_system=253,
                                              dialect="all")]
        socks = [c.port for c in clients]
        t_end = time.monotonic() + wall_s
        next_hb = 0.0
        while time.monotonic() < t_end:
            if time.monotonic() >= next_hb:          # stations send 1 Hz heartbeats
                for c in clients:
                    c.mav.heartbeat_send(6, 8, 0, 0, 0)
                next_hb = time.monotonic() + 1.0
            r, _, _ = select.select(socks, [], [], 0.1)
            for sock in r:
                try:
                    while sock.recv(65535):
                        pass
                except (BlockingIOError, OSError):
                    pass
    finally:
        rp.stop()
    for line in rp.stderr_lines:
        if line.startswith("{"):
            return json.loads(line)
    return {}


def _pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer runs, shorter windows")
    ap.add_argument("--sensors", choices=["ideal", "realistic"], default="realistic",
                    help="what every run flies on (without --against) [realistic: run's default]")
    ap.add_argument("--commands", type=int, default=200)
    ap.add_argument("--against", metavar="DIR", help="compare section 3 with this checkout")
    ap.add_argument("--reps", type=int, default=3, help="runs per tree with --against")
    ap.add_argument("--this-args", default="", metavar="ARGS",
                    help="with --against: extra `run` arguments for this tree, e.g. '--sensors ideal' "
                         "(each tree otherwise flies on its own default: this one realistic)")
    args = ap.parse_args()
    window = 3.0 if args.quick else 6.0
    if args.against:
        compare(args.against, args.reps, window, tuple(args.this_args.split()))
        return

    extra = ("--sensors", args.sensors)
    print(f"mavquad run --sensors {args.sensors}")
    hb = first_heartbeat(3 if args.quick else 5, extra)
    print(f"first HEARTBEAT after start: median {statistics.median(hb) * 1000:.0f} ms, "
          f"max {max(hb) * 1000:.0f} ms over {len(hb)} starts")

    lat = ack_latency(args.commands, extra)
    print(f"COMMAND_LONG -> COMMAND_ACK at 1x: median {statistics.median(lat) * 1000:.2f} ms, "
          f"p99 {_pct(lat, 0.99) * 1000:.2f} ms, max {max(lat) * 1000:.2f} ms "
          f"over {len(lat)} commands")

    speeds = (10, 20, 30, 40, 50, 60, 80, 100, 150, 200)
    for flying in (False, True):
        best, rows = max_speed(flying, speeds, window, extra)
        what = "hovering at 5 m" if flying else "landed"
        for s, f, p99, slips in rows:
            print(f"  {what}: --speed {s:g} -> achieved {f:.1f}x (tick lateness p99 "
                  f"{p99} us, slips {slips})")
        print(f"real-time factor held ({what}, default streams, one client): "
              + (f"{best[1]:.1f}x at --speed {best[0]:g}" if best else "below 10x"))
        ceiling, _ = achieved_factor(1000.0, flying, window, extra=extra)
        print(f"  {what}: --speed 1000 (flat out) -> achieved {ceiling:.1f}x")

    st = lateness_three_clients(window * 2, extra)
    print(f"tick lateness at 1x, three clients (2 UDP, 1 TCP), {st.get('wall_s')} s: "
          f"mean {st.get('late_mean_us')} us, p50 {st.get('late_p50_us')} us, "
          f"p99 {st.get('late_p99_us')} us, max {st.get('late_max_us')} us, "
          f"slips {st.get('slips')}")


if __name__ == "__main__":
    main()
