"""The MAVLink handler fuzzed in process, short (the long coverage-guided run is
tools/fuzz_mavlink.py): hypothesis inputs through tests/support/fuzz_target.py (frames
packed by pymavlink, parsed by the vehicle's link, handled by the Autopilot of `mavquad
run`'s session, physics stepped), and every input in tests/fuzz_corpus/ -- each one failed
once -- replayed on a fresh vehicle."""
from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from support.fuzz_target import _CLASSES, STEP_EVERY, FuzzVehicle, frames_from_input

CORPUS = os.path.join(os.path.dirname(__file__), "fuzz_corpus")


@pytest.fixture(scope="module", params=["ardupilot", "px4"])
def vehicle(request):
    v = FuzzVehicle(request.param)
    yield v
    v.close()


_message = st.tuples(st.integers(0, len(_CLASSES)), st.sampled_from([0, 1]), st.integers(0, 255),
                     st.integers(0, 255), st.binary(max_size=120))


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(_message, min_size=1, max_size=4))
def test_no_input_faults_the_vehicle(vehicle, messages):
    data = b"".join(bytes([sel, flags, s, c]) + body for sel, flags, s, c, body in messages)
    for _ in range(STEP_EVERY // 4):            # steps the physics now and then
        vehicle.feed(data)


def test_inputs_become_frames_the_vehicle_parses():
    """The harness really reaches the handlers: a COMMAND_LONG input is answered."""
    v = FuzzVehicle()
    try:
        sel = [c.msgname for c in _CLASSES].index("COMMAND_LONG")
        import struct
        payload = struct.pack("<7fHBBB", 0, 0, 0, 0, 0, 0, 0, 512, 1, 1, 0)
        v.link.feed(frames_from_input(bytes([sel, 1, 255, 190]) + payload))
        v.loop.receive()
        from pymavlink.dialects.v20 import all as mavlink
        parser = mavlink.MAVLink(None)
        got = [m.get_type() for m in parser.parse_buffer(bytes(v.link.outbox)) or ()]
        assert "COMMAND_ACK" in got
    finally:
        v.close()


def test_every_input_that_once_failed():
    """Each file of tests/fuzz_corpus/ (an input tools/fuzz_mavlink.py or this file's run
    once failed on), on a fresh vehicle of each profile."""
    names = sorted(n for n in os.listdir(CORPUS) if not n.endswith(".md"))
    for name in names:
        with open(os.path.join(CORPUS, name), "rb") as f:
            data = f.read()
        for profile in ("ardupilot", "px4"):
            v = FuzzVehicle(profile)
            try:
                for _ in range(STEP_EVERY):
                    v.feed(data)
            finally:
                v.close()
