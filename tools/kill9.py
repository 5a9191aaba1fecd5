#!/usr/bin/env python3
"""kill -9 of a writing `mavquad run`, N times per file kind; prints torn and lost counts.

For each kind a client keeps the vehicle writing one file and the vehicle is killed with
SIGKILL at a random moment (0.2-1.5 s into the writes); the next iteration starts the
vehicle again on the same files, so each start also reads what the kill left.

  params   PARAM_SET of PSC_XY_IMAX to 1000, 1001, ... (each acknowledged by PARAM_VALUE)
           -> FILE (the --params .parm)
  mission  uploads of [home, waypoint at latitude LAT + k * 1e-7] -> FILE.mission
  fence    uploads of a 4-vertex inclusion polygon, one vertex moved by k -> FILE.fence
  rally    uploads of one rally point at LAT + k * 1e-7 -> FILE.rally
  signing  SETUP_SIGNING with key k (signed with key k-1), acknowledged by a PARAM_VALUE
           signed with key k -> FILE.signing

After each kill the file is read as the vehicle reads it:
  torn     it exists but is not a whole version (unreadable, or a version never sent);
  lost     it holds a version older than the last one the vehicle acknowledged (for
           params: older than the last one acknowledged more than --bound-s before the kill;
           values acknowledged inside that window are counted as `in window`);
  cut      saves the kill interrupted (their temporary file was there after the kill);
  temps    temporary files of an interrupted save still there after the next start
           (the start must remove them);
  starts   starts that failed (no banner, or the vehicle exited).

Figures only (nothing asserted); tests/test_kill9.py runs a short variant and asserts.
Usage: python tools/kill9.py [-n 40] [--kinds params,mission,fence,rally,signing] [--seed 1]
(MAVQUAD_TREE=DIR runs the `mavquad run` of another checkout, e.g. the tree before a change.)
"""
from __future__ import annotations

import argparse
import hashlib
import os
import random
import signal
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pymavlink import mavutil  # noqa: E402

from mavquad.host.run_process import RunProcess  # noqa: E402
from mavquad.io.atomic import stale_temporaries  # noqa: E402

mavlink = mavutil.mavlink
KINDS = ("params", "mission", "fence", "rally", "signing")
PARAM = "PSC_XY_IMAX"
LAT, LON = 473977420, 85455940          # the default home [1e-7 deg]
WAIT_S = 3.0                            # wall guard for one answer (never a figure)
BOUND_S = 1.0                           # the PARAM_SET durability bound (param_file.DURABLE_WITHIN_S)
SUFFIX = {"params": "", "mission": ".mission", "fence": ".fence", "rally": ".rally",
          "signing": ".signing"}
TYPE = {"mission": 0, "fence": 1, "rally": 2}


def key_of(k: int) -> bytes:
    return hashlib.sha256(f"mavquad kill9 key {k}".encode()).digest()


@dataclass
class Tally:
    kind: str
    iterations: int = 0
    torn: int = 0
    lost: int = 0
    in_window: int = 0            # params acknowledged < bound before the kill, not on disk
    temps: int = 0
    temps_at_kill: int = 0        # temporaries the kills left (a save was cut): cleaned at start?
    starts_failed: int = 0
    acked: int = 0                # acknowledged writes in all iterations
    notes: list = field(default_factory=list)

    def line(self) -> str:
        extra = f", {self.in_window} in the {BOUND_S:g} s window" if self.kind == "params" else ""
        return (f"{self.kind:8s} {self.iterations:3d} kills: {self.torn} torn, {self.lost} lost{extra}, "
                f"{self.temps_at_kill} saves cut by a kill, {self.temps} temps left after the next start, "
                f"{self.starts_failed} failed starts "
                f"({self.acked} acknowledged writes)")


# --- the client ------------------------------------------------------------------------
def _connect(port: int, key: bytes | None = None):
    """A client of the udpin link; with `key` it signs (a signed vehicle takes no unsigned
    peer), retrying while a restarted vehicle's floor refuses its clock's timestamps."""
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                   source_component=190, dialect="all")
    if key is not None:
        c.mav.signing.secret_key, c.mav.signing.sign_outgoing = key, True
        c.mav.signing.timestamp = _now_ts()
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        c.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        m = c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if m is not None and m.get_srcComponent() == 1:
            c.target_system = m.get_srcSystem()
            return c
    return None


def _recv(c, mtype, cond=lambda m: True, timeout=WAIT_S):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type=mtype, blocking=True, timeout=min(0.2, max(deadline - time.monotonic(), 0.01)))
        if m is not None and cond(m):
            return m
    return None


def _items(kind: str, k: int) -> list[tuple]:
    """(frame, command, p1, lat, lon, alt) of version k of a kind."""
    if kind == "mission":
        return [(0, 16, 0.0, LAT, LON, 0.0), (6, 16, 0.0, LAT + k, LON, 10.0)]
    if kind == "fence":
        d = 2000
        return [(0, 5001, 4.0, LAT - d - k, LON - d, 0.0), (0, 5001, 4.0, LAT - d, LON + d, 0.0),
                (0, 5001, 4.0, LAT + d, LON + d, 0.0), (0, 5001, 4.0, LAT + d, LON - d, 0.0)]
    return [(6, 5100, 0.0, LAT + k, LON, 20.0)]


def _upload(c, kind: str, k: int) -> bool:
    mt = TYPE[kind]
    items = _items(kind, k)
    c.mav.mission_count_send(c.target_system, 1, len(items), mt)
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        m = c.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True,
                         timeout=0.2)
        if m is None or getattr(m, "mission_type", 0) != mt:
            continue
        if m.get_type() == "MISSION_ACK":
            return m.type == mavlink.MAV_MISSION_ACCEPTED
        frame, command, p1, lat, lon, alt = items[m.seq]
        c.mav.mission_item_int_send(c.target_system, 1, m.seq, frame, command, 0, 1, p1, 0, 0, 0,
                                    lat, lon, alt, mt)
    return False


class Writer:
    """Sends version after version of one kind; `acked` holds (k, wall time of the ack)."""

    def __init__(self, kind: str, c, k0: int, signed_with: int | None):
        self.kind, self.c, self.k = kind, c, k0
        self.acked: list[tuple[int, float]] = []
        self.signed_with = signed_with          # the key the vehicle has (signing kind)
        if kind == "signing" and signed_with is not None:
            self._use(key_of(signed_with))
            # after a restart the vehicle signs above its floor (saved + 60 s): a client
            # takes its timestamp from the vehicle's signed HEARTBEAT before it is heard
            _recv(c, "HEARTBEAT", lambda m: m.get_signed(), timeout=5.0)

    def _use(self, key: bytes) -> None:
        """Sign with `key` from now on, keeping the timestamp (mavutil's setup_signing would
        set it back to the clock, below what the vehicle has accepted)."""
        s = self.c.mav.signing
        s.secret_key, s.sign_outgoing = key, True
        s.timestamp = max(s.timestamp, _now_ts())

    def step(self) -> None:
        self.k += 1
        k, c = self.k, self.c
        if self.kind == "params":
            c.mav.param_set_send(c.target_system, 1, PARAM.encode(), float(1000 + k),
                                 mavlink.MAV_PARAM_TYPE_REAL32)
            m = _recv(c, "PARAM_VALUE", lambda m: m.param_id == PARAM and m.param_value == 1000 + k)
            ok = m is not None
        elif self.kind == "signing":
            c.mav.setup_signing_send(c.target_system, 1, list(key_of(k)), max(_now_ts(), c.mav.signing.timestamp))
            self._use(key_of(k))                     # the answer must verify with key k
            c.mav.param_request_read_send(c.target_system, 1, PARAM.encode(), -1)
            ok = _recv(c, "PARAM_VALUE", lambda m: m.get_signed()) is not None
            if ok:
                self.signed_with = k
        else:
            ok = _upload(c, self.kind, k)
        if ok:
            self.acked.append((k, time.monotonic()))


def _now_ts() -> int:
    return int((time.time() - 1420070400) * 100_000)


# --- what is on disk ---------------------------------------------------------------------
def on_disk(kind: str, path: Path, k_first: int) -> tuple[str, int | None]:
    """("absent" | "whole" | "torn", version or None) of the file of a kind."""
    if not path.exists():
        return "absent", None
    try:
        if kind == "params":
            from mavquad.io.param_file import parse_param_file
            parsed = parse_param_file(path)
            values = {e.name: e.value for e in parsed.entries}
            if parsed.errors or PARAM not in values or len(values) < 50:
                return "torn", None
            return "whole", int(round(values[PARAM])) - 1000
        if kind == "signing":
            from mavquad.io.signing_file import read_signing_file
            state = read_signing_file(path)
            for k in range(k_first, k_first + 100_000):
                if state.key == key_of(k):
                    return "whole", k
            return "torn", None
        from mavquad.io.mission_file import read_checked
        mf = read_checked(path, TYPE[kind])
        items = mf.items[TYPE[kind]]
        n = len(_items(kind, 0))
        if len(items) != n:
            return "torn", None
        lat = round(items[-1].x * 1e7) if kind != "fence" else round(items[0].x * 1e7)
        k = (lat - LAT) if kind != "fence" else (LAT - 2000 - lat)
        return "whole", k
    except Exception as e:                        # unreadable: torn
        return "torn", None


def run_kind(kind: str, n: int, workdir: Path, rng: random.Random, log=print,
             bound_s: float | None = BOUND_S) -> Tally:
    """n kills of a vehicle writing `kind`.  bound_s None: params are not judged lost (a
    wall-clock bound; tests check the bound on vehicle time instead)."""
    tally = Tally(kind)
    params = workdir / f"{kind}.parm"
    target = Path(str(params) + SUFFIX[kind])
    k = 0
    signed_with = None                   # the key the vehicle holds (signing)
    for _ in range(n):
        tally.iterations += 1
        rp = RunProcess("--link", "udpin:127.0.0.1:0", "--params", str(params), "--quiet",
                        cwd=os.environ.get("MAVQUAD_TREE"))     # another checkout: its `before`
        if not rp.links or not rp.alive():
            tally.starts_failed += 1
            tally.notes.append(rp.stderr[-300:])
            rp.stop(signal.SIGKILL)
            continue
        tally.temps += len(stale_temporaries(target))
        c = _connect(rp.port(0), key_of(signed_with) if signed_with is not None else None)
        if c is None:
            tally.starts_failed += 1
            rp.stop(signal.SIGKILL)
            continue
        w = Writer(kind, c, k, signed_with)
        k_first = k
        deadline = time.monotonic() + rng.uniform(0.2, 1.5)
        while time.monotonic() < deadline:
            w.step()
        t_kill = time.monotonic()
        os.kill(rp.proc.pid, signal.SIGKILL)
        rp.stop(signal.SIGKILL)
        c.close()
        k = w.k
        tally.acked += len(w.acked)
        tally.temps_at_kill += len(stale_temporaries(target))
        state, version = on_disk(kind, target, 0)
        if state == "torn":
            tally.torn += 1
            continue
        if kind == "params":
            durable = [a for a, t in w.acked if bound_s is not None and t < t_kill - bound_s]
            must = max(durable) if durable else None
            last = w.acked[-1][0] if w.acked else None
            behind = last is not None and (version is None or version < last)
            if behind and not (must is not None and (version is None or version < must)):
                tally.in_window += 1
        else:
            must = w.acked[-1][0] if w.acked else None
        if must is not None and (version is None or version < must):
            tally.lost += 1
            tally.notes.append(f"{kind}: acknowledged {must}, on disk {version}")
        if kind == "signing":
            # the key the next start holds: what is on disk (a lost key shows above)
            signed_with = version if version is not None and version >= k_first else signed_with
    return tally


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", type=int, default=40, help="kills per kind")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    print(f"kill -9 of a writing `mavquad run`, {args.n} per kind (seed {args.seed})")
    for kind in args.kinds.split(","):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.monotonic()
            tally = run_kind(kind, args.n, Path(d), rng)
            print(tally.line() + f" [{time.monotonic() - t0:.0f} s]", flush=True)
            for note in tally.notes[:5]:
                print("   ", note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
