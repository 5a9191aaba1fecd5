"""Black-box fuzz: well-formed MAVLink messages with hostile field values (NaN, inf, huge,
random enums, wrong targets), of every type the vehicle handles, sent to a running
`mavquad run`; plus corrupted copies of them. The loop must keep serving, the protocol
layer must not fault (no "internal error" STATUSTEXT, no error report on stderr), and the
vehicle must still answer a plain command afterwards. Seeded: a failure reproduces.
"""
from __future__ import annotations

import math
import random
import socket
import time

import pytest
from pymavlink import mavutil

from mavquad.host.run_process import RunProcess

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink

TYPES = [
    "COMMAND_LONG", "COMMAND_INT", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
    "FILE_TRANSFER_PROTOCOL", "SET_POSITION_TARGET_LOCAL_NED",
    "SET_POSITION_TARGET_GLOBAL_INT", "SET_ATTITUDE_TARGET", "MANUAL_CONTROL",
    "RC_CHANNELS_OVERRIDE", "SET_MODE", "REQUEST_DATA_STREAM", "PING", "TIMESYNC",
    "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_LIST",
    "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_CLEAR_ALL",
    "MISSION_SET_CURRENT", "HEARTBEAT",
]
COMMANDS = [400, 22, 21, 20, 176, 192, 178, 179, 512, 511, 520, 245, 246, 300, 262, 31000, 0]
_INT_RANGES = {"uint8_t": (0, 255), "int8_t": (-128, 127), "uint16_t": (0, 65535),
               "int16_t": (-32768, 32767), "uint32_t": (0, 2**32 - 1),
               "int32_t": (-2**31, 2**31 - 1), "uint64_t": (0, 2**64 - 1),
               "int64_t": (-2**63, 2**63 - 1)}
_FLOATS = (math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 0.0, 1.0, -1.0, 1e-45)


def _value(rng: random.Random, ftype: str, name: str):
    if ftype in ("float", "double"):
        return rng.choice(_FLOATS) if rng.random() < 0.6 else rng.uniform(-1e4, 1e4)
    if ftype == "char":
        return bytes(rng.randrange(32, 127) for _ in range(rng.randrange(0, 17)))
    lo, hi = _INT_RANGES[ftype]
    if name == "command":
        return rng.choice(COMMANDS)
    if name in ("target_system", "target") and rng.random() < 0.8:
        return rng.choice((0, 1))
    if name == "target_component" and rng.random() < 0.8:
        return rng.choice((0, 1))
    return rng.choice((lo, hi, 0, 1, rng.randint(lo, hi)))


def random_message(rng: random.Random):
    name = rng.choice(TYPES)
    cls = mavlink.mavlink_map[getattr(mavlink, f"MAVLINK_MSG_ID_{name}")]
    args = []
    for fname, ftype, alen in zip(cls.fieldnames, cls.fieldtypes,
                                  [cls.array_lengths[cls.ordered_fieldnames.index(f)]
                                   for f in cls.fieldnames]):
        if alen and ftype != "char":
            args.append([_value(rng, ftype, fname) for _ in range(alen)])
        elif ftype == "char" and alen:
            args.append(bytes(rng.randrange(0, 256) for _ in range(rng.randrange(0, alen + 1))))
        else:
            args.append(_value(rng, ftype, fname))
    return cls(*args)


def drain(sock, counts: dict) -> None:
    """Count what the vehicle sent to `sock`, by type (each datagram parsed on its own)."""
    while True:
        try:
            data = sock.recv(65535)
        except BlockingIOError:
            return
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        for m in parser.parse_buffer(data) or ():
            counts[m.get_type()] = counts.get(m.get_type(), 0) + 1


@pytest.mark.parametrize("seed", [1, 2])
def test_hostile_messages_do_not_stop_or_fault_the_vehicle(seed):
    rng = random.Random(seed)
    rp = RunProcess("--link", "udpin:127.0.0.1:0", "--speed", "5")
    try:
        c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{rp.port(0)}", source_system=255,
                                       source_component=190, dialect="all")
        c.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert c.recv_match(type="HEARTBEAT", blocking=True, timeout=10) is not None
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        raw.setblocking(False)
        answers: dict[str, int] = {}
        packer = mavlink.MAVLink(None, 254, 190)
        texts = []
        sent = 0
        for i in range(600):
            msg = random_message(rng)
            try:
                data = bytearray(msg.pack(packer))
            except Exception:          # a value pymavlink itself cannot pack: not sent
                continue
            packer.seq = (packer.seq + 1) % 256
            if rng.random() < 0.2:      # a corrupted copy: flipped byte or cut short
                if rng.random() < 0.5:
                    data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
                else:
                    data = data[:rng.randrange(1, len(data))]
            raw.sendto(bytes(data), ("127.0.0.1", rp.port(0)))
            sent += 1
            if i % 50 == 0:
                time.sleep(0.02)
                drain(raw, answers)       # a full receive buffer would hide the answers
                while (m := c.recv_match(type="STATUSTEXT", blocking=False)) is not None:
                    texts.append(m.text)
        assert sent > 400
        time.sleep(0.5)
        # guard: the fuzz reached the handlers (the raw sender got answers as a peer)
        drain(raw, answers)
        assert answers.get("COMMAND_ACK", 0) >= 10, answers
        while (m := c.recv_match(type="STATUSTEXT", blocking=False)) is not None:
            texts.append(m.text)
        assert rp.alive(), rp.stderr
        # still serving: a plain request is answered
        c.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        deadline = time.monotonic() + 10
        ack = None
        while ack is None and time.monotonic() < deadline:
            m = c.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=1)
            if m is not None and m.get_type() == "STATUSTEXT":
                texts.append(m.text)
            elif m is not None and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
                ack = m
        assert ack is not None
        faults = [t for t in texts if "internal error" in t]
        assert not faults, faults
    finally:
        rp.stop()
    assert not [l for l in rp.stderr_lines if l.startswith("mavquad: error")], rp.stderr
    assert "Traceback" not in rp.stderr
