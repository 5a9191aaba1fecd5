"""`mavquad plot LOG [-o OUT.png]`: a flight log as one PNG.

- A CSV of `mavquad sim` (mavquad.flight_log): position against setpoint (N, E, D),
  attitude against the attitude target (roll, pitch, yaw), rotor speeds; with
  `--sensors realistic` the estimator's position and attitude beside the truth.
- A .tlog of `mavquad run` (read with pymavlink): LOCAL_POSITION_NED against
  POSITION_TARGET_LOCAL_NED, ATTITUDE against ATTITUDE_TARGET, SERVO_OUTPUT_RAW, and the
  ground track from GLOBAL_POSITION_INT with the mission items (MISSION_ITEM_INT) drawn;
  the vehicle's flight mode (a tint) and armed time (a red bar) along the time axes, from
  its HEARTBEATs.
The time panels zoom together; the ground track has its own axes (metres on both).
matplotlib comes with the `plot` extra (require_matplotlib, here).
"""
from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

import numpy as np

from firmware_sim import frames


class MissingMatplotlib(RuntimeError):
    pass


def require_matplotlib():
    """pyplot on the Agg backend, or MissingMatplotlib with the install hint."""
    try:
        import matplotlib
    except ImportError:
        raise MissingMatplotlib("plotting needs matplotlib: pip install 'mavquad[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


RAD_TO_DEG = 180.0 / math.pi
TLOG_TYPES = ("LOCAL_POSITION_NED", "POSITION_TARGET_LOCAL_NED", "ATTITUDE", "ATTITUDE_TARGET",
              "SERVO_OUTPUT_RAW", "GLOBAL_POSITION_INT", "MISSION_ITEM_INT", "MISSION_ITEM", "HEARTBEAT")
MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, MAV_MODE_FLAG_SAFETY_ARMED = 6, 8, 128


class LogError(ValueError):
    """A log that cannot be plotted; the message says why."""


def plot_log(path: str, out: str | None = None) -> str:
    """Plot a sim CSV or a tlog; returns the PNG path (default: LOG with .png)."""
    p = Path(path)
    if not p.is_file():
        raise LogError(f"{p}: no such file")
    out = out or str(p.with_suffix(".png"))
    plt = require_matplotlib()
    if p.suffix.lower() == ".csv":
        plot_csv(plt, str(p), out)
    else:
        plot_tlog(plt, str(p), out)
    return out


# --- sim CSV -------------------------------------------------------------------------

def plot_csv(plt, path: str, out: str) -> None:
    from mavquad.io.flight_log import read_csv
    try:
        c = read_csv(path)
    except (ValueError, IndexError, OSError) as e:
        raise LogError(f"{path}: not a mavquad sim CSV ({e})") from None
    need = ("t_s", "north_m", "east_m", "down_m", "roll_rad", "pitch_rad", "yaw_rad")
    missing = [k for k in need if k not in c]
    if missing or len(c["t_s"]) == 0:
        raise LogError(f"{path}: not a mavquad sim CSV (missing {', '.join(missing) or 'rows'})")
    t = c["t_s"]
    fig, ax = plt.subplots(3, 3, figsize=(12, 8))
    _share_time_axis(ax)
    for i, (col, sp, label) in enumerate((("north_m", "sp_north_m", "north [m]"),
                                          ("east_m", "sp_east_m", "east [m]"),
                                          ("down_m", "sp_down_m", "down [m]"))):
        ax[0, i].plot(t, c[col], label="vehicle")
        if _has_estimate(c, col):
            ax[0, i].plot(t, c["est_" + col], lw=1, alpha=0.8, label="estimate")
        if sp in c:
            ax[0, i].plot(t, c[sp], "k--", lw=1, label="setpoint")
        ax[0, i].set_ylabel(label)
    for i, (col, sp, label) in enumerate((("roll_rad", "roll_sp_rad", "roll [deg]"),
                                          ("pitch_rad", "pitch_sp_rad", "pitch [deg]"),
                                          ("yaw_rad", "sp_yaw_rad", "yaw [deg]"))):
        ax[1, i].plot(t, c[col] * RAD_TO_DEG, label="vehicle")
        if _has_estimate(c, col):
            ax[1, i].plot(t, c["est_" + col] * RAD_TO_DEG, lw=1, alpha=0.8, label="estimate")
        if sp in c:
            ax[1, i].plot(t, c[sp] * RAD_TO_DEG, "k--", lw=1, label="target")
        ax[1, i].set_ylabel(label)
    for k in range(1, 5):
        if f"w{k}_rad_s" in c:
            ax[2, 0].plot(t, c[f"w{k}_rad_s"], lw=1, label=f"rotor {k}")
    ax[2, 0].set_ylabel("rotor speed [rad/s]")
    ax[2, 0].legend(fontsize=7)
    if "thrust_sp_n" in c:
        ax[2, 1].plot(t, c["thrust_sp_n"])
        ax[2, 1].set_ylabel("thrust setpoint U1 [N]")
    ax[2, 2].plot(c["east_m"], c["north_m"])
    ax[2, 2].set_xlabel("east [m]")
    ax[2, 2].set_ylabel("north [m]")
    ax[2, 2].set_title("ground track", fontsize=9)
    for a in ax.ravel():
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].legend(fontsize=7)
    for a in ax[2, :2]:
        a.set_xlabel("time [s]")
    _save(plt, fig, path, out)


def _has_estimate(c, col: str) -> bool:
    """The log has the estimate of `col` and it is not the truth (--sensors realistic)."""
    est = c.get("est_" + col)
    return est is not None and not np.array_equal(est, c[col])


def _share_time_axis(ax) -> None:
    """The eight time panels zoom together; the ground track (ax[2, 2], metres against
    metres) keeps its own axes."""
    time_axes = [a for a in ax.ravel() if a is not ax[2, 2]]
    for a in time_axes[1:]:
        a.sharex(time_axes[0])


def _save(plt, fig, path, out) -> None:
    fig.suptitle(Path(path).name)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)


# --- tlog ----------------------------------------------------------------------------

def read_tlog(path: str) -> dict[str, list]:
    """The plotted message types of a tlog: type -> [(t_s, msg)], t from the tlog stamps."""
    from pymavlink import mavutil
    try:
        conn = mavutil.mavlink_connection(path, notimestamps=False)
    except Exception as e:           # pymavlink raises many kinds on a foreign file
        raise LogError(f"{path}: cannot open as a tlog ({e})") from None
    out: dict[str, list] = defaultdict(list)
    try:
        while True:
            msg = conn.recv_match(type=list(TLOG_TYPES))
            if msg is None:
                break
            out[msg.get_type()].append((float(getattr(msg, "_timestamp", 0.0)), msg))
    finally:
        conn.close()
    return out


def plot_tlog(plt, path: str, out: str) -> None:
    msgs = read_tlog(path)
    if not any(v for k, v in msgs.items() if k != "HEARTBEAT"):
        raise LogError(f"{path}: no position, attitude or motor messages in this tlog")
    t0 = min(v[0][0] for v in msgs.values() if v)
    series = lambda typ, *fields: _series(msgs.get(typ, []), t0, fields)   # noqa: E731
    fig, ax = plt.subplots(3, 3, figsize=(12, 8))
    _share_time_axis(ax)
    t, x, y, z = series("LOCAL_POSITION_NED", "x", "y", "z")
    ts, sx, sy, sz = series("POSITION_TARGET_LOCAL_NED", "x", "y", "z")
    for i, (v, sv, label) in enumerate(((x, sx, "north [m]"), (y, sy, "east [m]"), (z, sz, "down [m]"))):
        ax[0, i].plot(t, v, label="LOCAL_POSITION_NED")
        if len(ts):
            ax[0, i].plot(ts, sv, "k--", lw=1, label="POSITION_TARGET_LOCAL_NED")
        ax[0, i].set_ylabel(label)
    ta, roll, pitch, yaw = series("ATTITUDE", "roll", "pitch", "yaw")
    tt, q = _quaternions(msgs.get("ATTITUDE_TARGET", []), t0)
    target = np.array([frames.ned_euler_from_quaternion(*qq) for qq in q]) if len(q) else np.zeros((0, 3))
    for i, (v, label) in enumerate(((roll, "roll [deg]"), (pitch, "pitch [deg]"), (yaw, "yaw [deg]"))):
        ax[1, i].plot(ta, np.asarray(v) * RAD_TO_DEG, label="ATTITUDE")
        if len(tt):
            ax[1, i].plot(tt, target[:, i] * RAD_TO_DEG, "k--", lw=1, label="ATTITUDE_TARGET")
        ax[1, i].set_ylabel(label)
    tm, *servos = series("SERVO_OUTPUT_RAW", "servo1_raw", "servo2_raw", "servo3_raw", "servo4_raw")
    for k, s in enumerate(servos, start=1):
        ax[2, 0].plot(tm, s, lw=1, label=f"servo{k}")
    ax[2, 0].set_ylabel("SERVO_OUTPUT_RAW [us]")
    ax[2, 0].legend(fontsize=7)
    tg, lat, lon, rel = series("GLOBAL_POSITION_INT", "lat", "lon", "relative_alt")
    ax[2, 1].plot(tg, np.asarray(rel) / 1000.0)
    ax[2, 1].set_ylabel("relative altitude [m]")
    track = ax[2, 2]
    wps = _mission(msgs)
    if len(lat) or wps:
        # metres north/east of the first fix (or of the first mission item)
        lat0, lon0 = (lat[0] / 1e7, lon[0] / 1e7) if len(lat) else wps[0]
        ne = lambda la, lo: frames.ned_from_global(la, lo, 0.0, lat0, lon0, 0.0)[:2]   # noqa: E731
        if len(lat):
            n, e = zip(*(ne(a / 1e7, o / 1e7) for a, o in zip(lat, lon)))
            track.plot(e, n, label="track")
        if wps:
            wn, we = zip(*(ne(a, o) for a, o in wps))
            track.plot(we, wn, "r--o", ms=4, lw=1, label="mission")
        track.set_aspect("equal", adjustable="datalim")
    track.set_xlabel("east of first fix [m]")
    track.set_ylabel("north of first fix [m]")
    track.set_title("ground track (GLOBAL_POSITION_INT)", fontsize=9)
    track.legend(fontsize=7)
    for a in ax.ravel():
        a.grid(alpha=0.3)
    for a in list(ax[0]) + list(ax[1]) + list(ax[2, :2]):
        a.set_xlabel("time [s]")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].legend(fontsize=7)
    _mode_bands(fig, ax, mode_segments(msgs.get("HEARTBEAT", []), t0))
    _save(plt, fig, path, out)


class Segment(NamedTuple):
    t0_s: float
    t1_s: float
    mode: str
    armed: bool


def mode_segments(heartbeats, t0: float) -> list[Segment]:
    """Runs of the vehicle's flight mode and armed state, from its HEARTBEATs [(t, msg)]:
    only the first vehicle's (not ground stations' or other components'), the mode named
    as mavutil names it for the heartbeat's autopilot (ArduPilot or PX4)."""
    from pymavlink import mavutil
    out: list[Segment] = []
    source = None
    for ts, m in heartbeats:
        if m.type == MAV_TYPE_GCS or m.autopilot == MAV_AUTOPILOT_INVALID:
            continue
        src = (m.get_srcSystem(), m.get_srcComponent())
        source = source or src
        if src != source:
            continue
        mode, armed, t = mavutil.mode_string_v10(m), bool(m.base_mode & MAV_MODE_FLAG_SAFETY_ARMED), ts - t0
        if out and (out[-1].mode, out[-1].armed) == (mode, armed):
            out[-1] = out[-1]._replace(t1_s=t)
        else:
            if out:
                out[-1] = out[-1]._replace(t1_s=t)
            out.append(Segment(t, t, mode, armed))
    return out


def _mode_bands(fig, ax, segments: list[Segment]) -> None:
    """Each mode a tint across the time panels, armed time a red bar along their tops, one
    legend for the figure."""
    if not segments:
        return
    from matplotlib.patches import Patch
    modes = list(dict.fromkeys(s.mode for s in segments))
    colours = {m: f"C{k % 10}" for k, m in enumerate(modes)}
    for a in [a for a in ax.ravel() if a is not ax[2, 2]]:
        for s in segments:
            a.axvspan(s.t0_s, s.t1_s, color=colours[s.mode], alpha=0.10, lw=0)
            if s.armed:
                a.axvspan(s.t0_s, s.t1_s, ymin=0.95, ymax=1.0, color="red", alpha=0.6, lw=0)
    handles = [Patch(color=colours[m], alpha=0.3, label=m) for m in modes]
    handles.append(Patch(color="red", alpha=0.6, label="armed"))
    fig.legend(handles=handles, loc="upper right", fontsize=7, ncol=len(handles), frameon=False)


def _series(items, t0, fields):
    t = np.array([ts - t0 for ts, _ in items])
    return (t, *(np.array([float(getattr(m, f)) for _, m in items]) for f in fields))


def _quaternions(items, t0):
    t = np.array([ts - t0 for ts, _ in items])
    q = [tuple(float(v) for v in m.q) for _, m in items]
    ok = [i for i, qq in enumerate(q) if all(math.isfinite(v) for v in qq) and any(qq)]
    return t[ok] if len(t) else t, [q[i] for i in ok]


def _mission(msgs) -> list[tuple[float, float]]:
    """(lat, lon) [deg] of the navigation items of the last mission seen, in seq order."""
    items = {}
    for typ, scale in (("MISSION_ITEM_INT", 1e7), ("MISSION_ITEM", 1.0)):
        for _, m in msgs.get(typ, []):
            if getattr(m, "mission_type", 0) != 0 or m.command not in (16, 17, 18, 19, 21, 22):
                continue       # only NAV_WAYPOINT/LOITER*/LAND/TAKEOFF of the main mission
            lat, lon = m.x / scale, m.y / scale
            if lat == 0.0 and lon == 0.0:
                continue
            items[m.seq] = (lat, lon)
    return [items[k] for k in sorted(items)]
