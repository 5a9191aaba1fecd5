#!/usr/bin/env python3
"""Coverage-guided fuzzing of the vehicle's MAVLink handler, in process (atheris, libFuzzer's
engine for Python): inputs become MAVLink frames packed by pymavlink, parsed by the
vehicle's own link and handled by `mavquad run`'s Autopilot on a lockstep loop, with the
physics stepped between inputs (tests/support/fuzz_target.py says how an input is read and
what counts as a failure).  Prints inputs/s every 100,000 inputs and the total at the end.

A failure stops the run with the traceback; atheris writes the input as crash-<sha1> (in
--artifacts).  Copy it into tests/fuzz_corpus/ (tests/test_fuzz_mavlink.py replays every
file there) and fix the vehicle.  Without atheris installed (`pip install -e .[fuzz]`), the
inputs are random bytes instead (no coverage guidance), said in the output.

Usage: python tools/fuzz_mavlink.py [--runs N] [--profile ardupilot|px4] [--corpus DIR]
                                    [--artifacts DIR] [--no-instrument]
"""
from __future__ import annotations

import argparse
import os
import random
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

REPORT_EVERY = 100_000


def _seeds(corpus: str, classes: int) -> None:
    """Every handled type once, addressed to the vehicle, zero payload; and the replayed
    failures of tests/fuzz_corpus: a start for the coverage search."""
    os.makedirs(corpus, exist_ok=True)
    if os.listdir(corpus):
        return
    for i in range(classes):
        with open(os.path.join(corpus, f"seed-{i:02d}"), "wb") as f:
            f.write(bytes([i, 1, 255, 190]) + b"\x01" * 8)
    regress = os.path.join(HERE, "..", "tests", "fuzz_corpus")
    for name in os.listdir(regress) if os.path.isdir(regress) else ():
        with open(os.path.join(regress, name), "rb") as src, \
                open(os.path.join(corpus, f"regress-{name}"), "wb") as dst:
            dst.write(src.read())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1_000_000, help="inputs to run")
    ap.add_argument("--profile", choices=("ardupilot", "px4"), default="ardupilot")
    ap.add_argument("--corpus", default="/tmp/mavquad-fuzz-corpus",
                    help="libFuzzer's working corpus (kept between runs)")
    ap.add_argument("--artifacts", default="/tmp/mavquad-fuzz-artifacts/",
                    help="where a failing input is written")
    ap.add_argument("--no-instrument", action="store_true",
                    help="no coverage instrumentation (faster, blind)")
    args = ap.parse_args()
    try:
        import atheris
    except ImportError:
        atheris = None

    if atheris is not None and not args.no_instrument:
        # everything the target runs is imported here, so all of it is instrumented
        with atheris.instrument_imports(include=["firmware_sim", "mavquad", "pymavlink"]):
            import mavquad.host.lockstep  # noqa: F401
            import mavquad.host.session  # noqa: F401
            import mavquad.transports.memory  # noqa: F401
            from support.fuzz_target import _CLASSES, FuzzVehicle
    else:
        from support.fuzz_target import _CLASSES, FuzzVehicle
    vehicle = FuzzVehicle(args.profile)
    state = {"n": 0, "t0": time.perf_counter(), "t_last": time.perf_counter()}

    def report(final: bool = False) -> None:
        now = time.perf_counter()
        n = state["n"]
        rate = n / (now - state["t0"])
        what = "total" if final else "so far"
        ep = vehicle.session.endpoint
        print(f"fuzz_mavlink: {n:,} inputs {what}, {rate:,.0f} inputs/s; {ep.received:,} messages "
              f"reached the handler, {ep.errors_comm:,} bad "
              f"({now - state['t0']:.1f} s; vehicle time {vehicle.session.vehicle.t_us / 1e6:.1f} s; "
              f"profile {args.profile}; {'atheris' if atheris else 'random bytes'}"
              f"{', instrumented' if atheris and not args.no_instrument else ''})", flush=True)

    def one_input(data: bytes) -> None:
        vehicle.feed(data)
        state["n"] += 1
        if state["n"] % REPORT_EVERY == 0:
            report()
        if state["n"] >= args.runs:
            report(final=True)
            os._exit(0)

    if atheris is None:
        rng = random.Random(0)
        print("fuzz_mavlink: atheris not installed: random inputs, no coverage guidance")
        while True:
            n = rng.randrange(4, 200)
            data = bytearray(rng.getrandbits(8) for _ in range(n))
            data[0] %= len(_CLASSES) + 1
            one_input(bytes(data))
    _seeds(args.corpus, len(_CLASSES))
    os.makedirs(args.artifacts, exist_ok=True)
    atheris.Setup([sys.argv[0], args.corpus, f"-artifact_prefix={args.artifacts}",
                   "-max_len=600", "-print_final_stats=1"], one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
