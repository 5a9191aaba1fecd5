"""Instance conventions of a fleet (`mavquad run --count N`, `--instance I`), as PX4 SITL
(`px4 -i I`, Tools/simulation/sitl_multiple_run.sh) and ArduPilot SITL (`sim_vehicle.py -I I`,
`--count N --auto-sysid --auto-offset-line`) number their vehicles:

- sysid = I + 1 (PX4: MAV_SYS_ID = 1 + instance, ROMFS px4-rc.params; ArduPilot:
  sim_vehicle.py's --auto-sysid);
- PX4 profile: telemetry to the ground station on udp 14550 from every instance (the GCS
  link of px4-rc.mavlink), and the offboard/MAVSDK link to udp 14540 + I;
- ArduPilot profile: the same two, plus SERIAL0 as a TCP server on 5760 + 10 I (SITL's
  `-I`: every port of an instance moves by 10), where Mission Planner, MAVProxy and
  DroneKit connect with tcp:127.0.0.1:5760;
- homes: the first at --home, the others on a line due east `spacing` metres apart (as
  sim_vehicle.py's --auto-offset-line 90,SPACING), or on a grid (north rows, east columns);
- files: with --params FILE, vehicle K of a fleet keeps FILE's name with its sysid before
  the suffix (fleet.parm -> fleet.2.parm); with --log DIR, its .tlog goes into DIR/vehicleK/.

Explicit --link URLs with --count are the first vehicle's; vehicle k (0-based) gets every
port moved by k x `port_step` (default 10, ArduPilot's spacing; 1 gives PX4's 14540 + I), a
port 0 stays 0 (each vehicle binds its own free port).  Ports a fleet would bind twice are
refused before anything is opened.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

from firmware_sim import frames
from mavquad.transports.url import LinkSpec, LinkURLError, parse_link_url

GCS_UDP_PORT = 14550                 # QGroundControl's listening port (both autopilots)
OFFBOARD_UDP_PORT = 14540            # PX4's offboard/MAVSDK remote port, + instance
ARDUPILOT_TCP_PORT = 5760            # ArduPilot SITL SERIAL0, + 10 x instance
ARDUPILOT_PORT_STEP = 10
DEFAULT_PORT_STEP = 10
DEFAULT_SPACING_M = 5.0
MAX_COUNT = 250                      # sysids 1..250 stay clear of 245 only with a check below
RESERVED_SYSIDS = (0, 245, 255)      # broadcast, MAVSDK, QGC/MAVProxy
BIND_KINDS = ("udpin", "tcpin", "serial")   # kinds that take a port or device for themselves


class FleetError(ValueError):
    """A fleet that cannot be laid out (count, sysids, colliding ports): one line."""


@dataclass(frozen=True)
class Member:
    """One vehicle of a fleet: its instance number, sysid, home, links and files."""
    instance: int
    sysid: int
    home: tuple[float, float, float]
    links: tuple[LinkSpec, ...]
    params_path: str | None
    log_dir: str | None


def instance_links(profile: str, instance: int) -> list[str]:
    """The links of instance I under the profile's SITL conventions (module docstring)."""
    links = [f"udpout:127.0.0.1:{GCS_UDP_PORT}", f"udpout:127.0.0.1:{OFFBOARD_UDP_PORT + instance}"]
    if profile == "ardupilot":
        links.insert(0, f"tcpin:127.0.0.1:{ARDUPILOT_TCP_PORT + ARDUPILOT_PORT_STEP * instance}")
    return links


def shifted(spec: LinkSpec, by: int) -> LinkSpec:
    """The link moved by `by` ports (port 0 stays 0: the system picks a free one)."""
    if spec.kind == "serial" or spec.port == 0 or by == 0:
        return spec
    port = spec.port + by
    if not 0 < port <= 65535:
        raise FleetError(f"--link {spec}: moved by {by} ports, the port {port} is outside 1..65535")
    return spec._replace(port=port, url=f"{spec.kind}:{spec.host}:{port}")


def home_offset_m(k: int, count: int, spacing_m: float, layout: str) -> tuple[float, float]:
    """(north, east) of the k-th home from the first [m]."""
    if layout == "line":
        return 0.0, k * spacing_m
    columns = math.ceil(math.sqrt(count))
    return (k // columns) * spacing_m, (k % columns) * spacing_m


def member_file(path: str | None, sysid: int, fleet: bool) -> str | None:
    """A fleet member's --params file: the sysid before the suffix (fleet.parm -> fleet.2.parm)."""
    if path is None or not fleet:
        return path
    root, ext = os.path.splitext(path)
    return f"{root}.{sysid}{ext}"


def member_log_dir(log_dir: str | None, sysid: int, fleet: bool) -> str | None:
    if log_dir is None or not fleet:
        return log_dir
    return os.path.join(log_dir, f"vehicle{sysid}")


def layout_fleet(*, count: int, profile: str, home, links: list[str] | None = None,
                 instance: int = 0, sysid: int | None = None, spacing_m: float = DEFAULT_SPACING_M,
                 layout: str = "line", port_step: int = DEFAULT_PORT_STEP,
                 params_path: str | None = None, log_dir: str | None = None) -> list[Member]:
    """The members of a fleet of `count` starting at `instance` (sysids from `sysid`, by
    default instance + 1).  FleetError names the first problem."""
    if not 1 <= count <= MAX_COUNT:
        raise FleetError(f"--count {count}: a fleet has 1 to {MAX_COUNT} vehicles")
    if instance < 0:
        raise FleetError(f"--instance {instance}: instances are numbered from 0")
    if not (math.isfinite(spacing_m) and spacing_m >= 0.0):
        raise FleetError(f"--spacing {spacing_m}: a distance in metres, 0 or more")
    if layout not in ("line", "grid"):
        raise FleetError(f"--layout {layout!r}: line or grid")
    first = instance + 1 if sysid is None else sysid
    sysids = list(range(first, first + count))
    bad = [s for s in sysids if s in RESERVED_SYSIDS or not 1 <= s <= 254]
    if bad:
        raise FleetError(f"sysids {sysids[0]}..{sysids[-1]} include {bad[0]}, which is reserved "
                         "or out of range (0 broadcast, 245 MAVSDK, 255 QGC and MAVProxy; 1..254)")
    fleet = count > 1
    try:
        given = [parse_link_url(u) for u in links] if links else None
    except LinkURLError as e:
        raise FleetError(str(e)) from None
    if given is not None and fleet and any(s.kind == "serial" for s in given):
        raise FleetError("--link: a serial port cannot serve a fleet (one device per vehicle); "
                         "use udp or tcp links with --count")
    members = []
    lat0, lon0, alt0 = home
    for k, sid in enumerate(sysids):
        inst = instance + k
        if given is None:
            try:
                specs = tuple(parse_link_url(u) for u in instance_links(profile, inst))
            except LinkURLError as e:
                raise FleetError(f"instance {inst}: {e}") from None
        else:
            specs = tuple(shifted(s, k * port_step) for s in given)
        n_m, e_m = home_offset_m(k, count, spacing_m, layout)
        lat, lon, alt = frames.global_from_ned(n_m, e_m, 0.0, lat0, lon0, alt0) if (n_m or e_m) \
            else (lat0, lon0, alt0)
        members.append(Member(inst, sid, (lat, lon, alt), specs,
                              member_file(params_path, sid, fleet), member_log_dir(log_dir, sid, fleet)))
    check_collisions(members)
    return members


def check_collisions(members: list[Member]) -> None:
    """No port a vehicle binds (udpin, tcpin; serial devices) is bound twice in the fleet."""
    seen: dict[tuple, int] = {}
    for m in members:
        for spec in m.links:
            if spec.kind not in BIND_KINDS or (spec.kind != "serial" and spec.port == 0):
                continue
            key = (spec.kind[:3], spec.device) if spec.kind == "serial" else \
                (spec.kind[:3], spec.host, spec.port)
            if key in seen:
                raise FleetError(
                    f"ports collide: vehicle sysid {m.sysid}'s link {spec} is also vehicle sysid "
                    f"{seen[key]}'s (with --count, give a --port-step that moves each vehicle's "
                    "ports apart, or port 0)")
            seen[key] = m.sysid
