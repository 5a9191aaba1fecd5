"""MAVLink common messages that pymavlink 2.4.50's dialects lack, added to its `all` dialect
so the transports decode them (with their CRC) instead of counting them as UNKNOWN_n errors.

- PLAY_TUNE_V2 (400, common.xml): MAVSDK's Tune plugin sends it (tune_impl.cpp,
  TUNE_FORMAT_QBASIC1_1); PX4 plays it (mavlink_receiver.cpp handle_message_play_tune_v2).
  Wire order format (uint32), target_system, target_component, tune (char[248]); CRC extra
  110 (computed by pymavlink.generator.mavparse from the common.xml definition).

Imported by firmware_sim.mavlink (package __init__), so any user of the endpoint or the
transports sees the same dialect.
"""
from __future__ import annotations

import struct

from pymavlink.dialects.v20 import all as mavlink

MAVLINK_MSG_ID_PLAY_TUNE_V2 = 400
TUNE_FORMAT_QBASIC1_1 = 1
TUNE_FORMAT_MML_MODERN = 2


class MAVLink_play_tune_v2_message(mavlink.MAVLink_message):
    """Play vehicle tone/tune (buzzer). Supersedes PLAY_TUNE."""

    id = MAVLINK_MSG_ID_PLAY_TUNE_V2
    msgname = "PLAY_TUNE_V2"
    fieldnames = ["target_system", "target_component", "format", "tune"]
    ordered_fieldnames = ["format", "target_system", "target_component", "tune"]
    fieldtypes = ["uint8_t", "uint8_t", "uint32_t", "char"]
    fielddisplays_by_name = {"format": "bitmask"}
    fieldenums_by_name = {"format": "TUNE_FORMAT"}
    fieldunits_by_name: dict = {}
    native_format = bytearray(b"<IBBc")
    orders = [1, 2, 0, 3]
    lengths = [1, 1, 1, 1]
    array_lengths = [0, 0, 0, 248]
    crc_extra = 110
    unpacker = struct.Struct("<IBB248s")
    instance_field = None
    instance_offset = -1

    def __init__(self, target_system: int, target_component: int, format: int, tune: bytes):
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self._instance_field = self.instance_field
        self._instance_offset = self.instance_offset
        self.target_system = target_system
        self.target_component = target_component
        self.format = format
        if isinstance(tune, str):
            tune = tune.encode("ascii", errors="replace")
        self._tune_raw = tune
        self.tune = tune.split(b"\x00", 1)[0].decode("ascii", errors="replace")

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.format, self.target_system, self.target_component, self._tune_raw),
            force_mavlink1=force_mavlink1)


def install() -> None:
    """Add the messages to the `all` dialect (idempotent)."""
    if MAVLINK_MSG_ID_PLAY_TUNE_V2 not in mavlink.mavlink_map:
        mavlink.mavlink_map[MAVLINK_MSG_ID_PLAY_TUNE_V2] = MAVLink_play_tune_v2_message
        mavlink.MAVLINK_MSG_ID_PLAY_TUNE_V2 = MAVLINK_MSG_ID_PLAY_TUNE_V2
        mavlink.MAVLink_play_tune_v2_message = MAVLink_play_tune_v2_message


install()
