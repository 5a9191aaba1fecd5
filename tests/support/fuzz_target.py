"""The in-process fuzz target of the MAVLink handler: bytes in, through pymavlink's parser
into the vehicle's endpoint (the Autopilot of `mavquad run`'s session, on a lockstep loop
and an in-memory link), with the physics stepped between inputs.  tools/fuzz_mavlink.py
drives it coverage-guided (atheris) for millions of inputs; tests/test_fuzz_mavlink.py for
a short hypothesis run and to replay every input that ever failed (tests/fuzz_corpus/).

An input is read as up to MAX_MESSAGES messages, each:
    selector (1 byte)  which handled message type (HANDLED_TYPES), or >= their count: the
                       rest of the input goes to the parser as raw bytes (garbage, torn
                       frames, bad CRCs)
    flags (1 byte)     bit 0: address it to the vehicle (target_system/component 1/1)
    source (2 bytes)   the sender's sysid, compid
    payload            the message's wire-length payload (short: zero-filled, as MAVLink 2
                       truncates); the field values are whatever the bytes say -- NaN,
                       inf, any enum
(SETUP_SIGNING is left out: the link applies it, and one random key would leave every
later input unsigned and refused; tools/signing_attacks.py attacks signing), so coverage
guidance works on field values instead of fighting CRCs: pymavlink packs the
frame (header, CRC with CRC_EXTRA) from the payload, the vehicle's link parses it back.

A failure is anything the vehicle must never do with any input: an exception out of the
loop or the endpoint, a handler fault (the endpoint's "internal error" path), a telemetry
message it cannot build, a non-finite number in the physics.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import all as mavlink

import firmware_sim.mavlink  # noqa: F401  (adds PLAY_TUNE_V2 to the dialect: extra_messages.py)

MAX_MESSAGES = 4
STEP_EVERY = 32             # inputs between physics steps ...
STEP_US = 20_000            # ... of this much vehicle time
HANDLED_TYPES = sorted({
    "COMMAND_LONG", "COMMAND_INT", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
    "FILE_TRANSFER_PROTOCOL", "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT",
    "SET_ATTITUDE_TARGET", "MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE", "SET_MODE",
    "REQUEST_DATA_STREAM", "PING", "TIMESYNC", "HEARTBEAT", "FOLLOW_TARGET",
    "GLOBAL_POSITION_INT", "PLAY_TUNE", "PLAY_TUNE_V2", "SERIAL_CONTROL", "LOG_REQUEST_LIST",
    "LOG_REQUEST_DATA", "LOG_REQUEST_END", "LOG_ERASE", "MISSION_COUNT", "MISSION_ITEM",
    "MISSION_ITEM_INT", "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_REQUEST_LIST",
    "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "MISSION_WRITE_PARTIAL_LIST",
    "MISSION_REQUEST_PARTIAL_LIST",
})
_BY_NAME = {cls.msgname: cls for cls in mavlink.mavlink_map.values()}
_CLASSES = [_BY_NAME[n] for n in HANDLED_TYPES]


class FuzzFailure(AssertionError):
    """The vehicle did what it must never do with any input."""


def frames_from_input(data: bytes) -> bytes:
    """The wire bytes an input stands for (see the module), packed by pymavlink."""
    out = bytearray()
    i = 0
    for _ in range(MAX_MESSAGES):
        if i + 4 > len(data):
            break
        selector, flags, src_sys, src_comp = data[i], data[i + 1], data[i + 2], data[i + 3]
        i += 4
        if selector >= len(_CLASSES):
            out += data[i:]
            break
        cls = _CLASSES[selector]
        size = cls.unpacker.size
        payload = data[i:i + size].ljust(size, b"\0")
        i += size
        mav = mavlink.MAVLink(None, srcSystem=src_sys, srcComponent=src_comp)
        msg = cls.__new__(cls)
        mavlink.MAVLink_message.__init__(msg, cls.id, cls.msgname)
        frame = msg._pack(mav, cls.crc_extra, payload)
        if flags & 1 and ("target_system" in cls.fieldnames or "target" in cls.fieldnames):
            parser = mavlink.MAVLink(None)
            parser.robust_parsing = True
            parsed = parser.parse_char(frame)
            if parsed is not None and parsed.get_type() == cls.msgname:
                for name in ("target_system", "target", "target_component"):
                    if name in cls.fieldnames:
                        setattr(parsed, name, 1)
                frame = parsed.pack(mav)
        out += frame
    return bytes(out)


class FuzzVehicle:
    """`mavquad run`'s session in process (lockstep loop, memory link), fed inputs."""

    def __init__(self, profile: str = "ardupilot"):
        from mavquad.host.lockstep import LockstepLoop
        from mavquad.host.session import Session
        from mavquad.transports.memory import MemoryLink
        self.link = MemoryLink(1)
        self.session = Session([self.link], profile=profile, log=lambda text: None,
                               loop_cls=LockstepLoop)
        self.session.console.sent = lambda out, t_us: None      # no per-text log lines
        self.loop = self.session.loop
        self.loop.watch = None
        self.loop.start()
        self.inputs = 0

    def feed(self, data: bytes) -> None:
        """One input; raises FuzzFailure (or the exception itself) on a failure."""
        ep = self.session.endpoint
        before = (ep.handler_errors, ep.build_errors, self.loop.stats.handler_errors)
        self.link.feed(frames_from_input(data))
        self.loop.receive()
        self.inputs += 1
        if self.inputs % STEP_EVERY == 0:
            self.loop.run_until(self.session.vehicle.t_us + STEP_US)
            state = self.session.plant.state
            if not all(math.isfinite(v) for v in state):
                raise FuzzFailure(f"non-finite plant state {state}")
        self.link.outbox.clear()
        after = (ep.handler_errors, ep.build_errors, self.loop.stats.handler_errors)
        if after != before:
            raise FuzzFailure(f"handler fault (handler, build, loop errors {before} -> {after}): "
                              f"{ep.last_handler_error!r}")

    def close(self) -> None:
        self.session.close()
