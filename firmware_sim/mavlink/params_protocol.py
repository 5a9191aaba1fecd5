"""The MAVLink parameter protocol over the one parameter table (firmware_sim.params).

- PARAM_REQUEST_LIST: every parameter once, to the requester, indices dense 0..count-1 and
  param_count constant; sent paced (SR_PARAM_LIST per second of vehicle time) so a burst
  does not overflow a client's socket.  A new request from the same peer starts over.
- PARAM_REQUEST_READ by name or index: one PARAM_VALUE to the requester (PARAM_ERROR if
  there is no such parameter).
- PARAM_SET: PARAM_VALUE with the same name and type to every peer; a refused value is
  answered with the unchanged value, a STATUSTEXT saying why and a PARAM_ERROR.
- Profile aliases (commander_params.PROFILE_ALIASES): extra entries after the table, e.g.
  PILOT_TKOFF_ALT [cm] for ardupilot or MIS_TAKEOFF_ALT [m] for px4, each a scaled view of
  one of our parameters.  Setting either name updates both on the wire.

Values travel as float32.  Integers are encoded the way the profile's autopilot does it,
because clients decide by the autopilot, not only by the capability bit: ArduPilot C-casts
them (1 -> 1.0; MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST), PX4 sends the int32's bytes in
the float field (1 -> 1.4e-45; PARAM_ENCODE_BYTEWISE), which MAVSDK and QGC always expect
from a PX4 autopilot.  pymavlink has no helper for the bytewise form; struct does it.
"""
from __future__ import annotations

import math
import struct
from collections import OrderedDict
from typing import NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.params import PARAM_TYPE_INT, ParamError, ParamStore
from firmware_sim.mavlink.outbox import SEVERITY_WARNING, Outbox
from firmware_sim.mavlink.param_defs import PARAM_LIST_RATE

try:                                   # the commander's alias table (B2's module)
    from firmware_sim.commander.param_defs import PROFILE_ALIASES
except ImportError:                    # pragma: no cover - the table is optional
    PROFILE_ALIASES = {}

INT_WIRE_TYPES = (mavlink.MAV_PARAM_TYPE_INT8, mavlink.MAV_PARAM_TYPE_INT16, mavlink.MAV_PARAM_TYPE_INT32,
                  mavlink.MAV_PARAM_TYPE_UINT8, mavlink.MAV_PARAM_TYPE_UINT16, mavlink.MAV_PARAM_TYPE_UINT32)
MAX_BURST = 20                         # PARAM_VALUEs in one poll at most


class WireParam(NamedTuple):
    name: str        # name on the wire
    internal: str    # name in the store
    scale: float     # wire value = store value * scale


def _wire_type(param_type: str) -> int:
    return mavlink.MAV_PARAM_TYPE_INT32 if param_type == PARAM_TYPE_INT else mavlink.MAV_PARAM_TYPE_REAL32


BYTEWISE_PROFILES = ("px4",)


def int_to_bytewise(value: int) -> float:
    """An int32 carried in PARAM_VALUE's float field, bit for bit (PX4's encoding)."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def int_from_bytewise(wire: float) -> int:
    return struct.unpack("<i", struct.pack("<f", wire))[0]


def capability(profile: str) -> int:
    """The AUTOPILOT_VERSION bit that names this profile's integer encoding."""
    return (mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE if profile in BYTEWISE_PROFILES
            else mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)


class ParamProtocol:
    def __init__(self, params: ParamStore, profile: str, outbox: Outbox):
        self._params = params
        self._profile = profile
        self._bytewise = profile in BYTEWISE_PROFILES
        self._outbox = outbox
        self._table: list[WireParam] = []
        self._by_name: dict[str, int] = {}
        self._table_size = -1
        self._pending: OrderedDict[object, list[int]] = OrderedDict()  # peer -> indices left (reversed)
        self._tokens = 0.0
        self._last_us: int | None = None

    # --- the wire table ------------------------------------------------------------
    def _refresh(self) -> None:
        """(Re)build the wire table when the store grew (the host adds parameters late)."""
        if self._table_size == len(self._params):
            return
        table = [WireParam(d.name, d.name, 1.0) for d in self._params.definitions()]
        for alias, ours, scale in PROFILE_ALIASES.get(self._profile, []):
            if ours in self._params and alias not in self._params and math.isfinite(scale) and scale:
                table.append(WireParam(alias, ours, float(scale)))
        self._table = table
        self._by_name = {p.name: i for i, p in enumerate(table)}
        self._table_size = len(self._params)

    @property
    def count(self) -> int:
        self._refresh()
        return len(self._table)

    def names(self) -> list[str]:
        self._refresh()
        return [p.name for p in self._table]

    def wire_values(self) -> list[tuple[str, bool, float, float]]:
        """(wire name, is integer, value, default) of every parameter in index order, the
        values as PARAM_VALUE states them before encoding: @PARAM/param.pck (mavlink/ftp)."""
        self._refresh()
        out = []
        for p in self._table:
            d = self._params.definition(p.internal)
            out.append((p.name, d.type == PARAM_TYPE_INT, self._params[p.internal] * p.scale, d.default * p.scale))
        return out

    def apply(self, name: str, value: float) -> str | None:
        """Set a parameter by wire name to a wire value, as an uploaded param.pck does
        (mavlink/ftp): None, or why it was refused.  No PARAM_VALUE is sent, as ArduPilot
        sends none for an upload."""
        self._refresh()
        index = self._by_name.get(name)
        if index is None:
            return f"{name}: unknown parameter"
        p = self._table[index]
        try:
            self._params.set(p.internal, value / p.scale)
        except ParamError as exc:
            return str(exc) if p.name == p.internal else f"{p.name}: refused ({exc})"
        return None

    def value_message(self, index: int) -> mavlink.MAVLink_param_value_message:
        self._refresh()
        p = self._table[index]
        d = self._params.definition(p.internal)
        value = self._params[p.internal] * p.scale
        if self._bytewise and d.type == PARAM_TYPE_INT:
            value = int_to_bytewise(int(round(value)))
        return mavlink.MAVLink_param_value_message(
            p.name.encode("ascii"), value, _wire_type(d.type), len(self._table), index)

    def _decode(self, msg, param_type: str) -> float:
        """PARAM_SET's value as a number.  Bytewise profiles read an INT32 (or any integer
        type the client names) from the float's bits."""
        if self._bytewise and param_type == PARAM_TYPE_INT and msg.param_type in INT_WIRE_TYPES:
            return float(int_from_bytewise(msg.param_value))
        return float(msg.param_value)

    def _error(self, sender, name: str, index: int, code: int):
        return mavlink.MAVLink_param_error_message(
            sender.sysid, sender.compid, name.encode("ascii", errors="replace")[:16], index, code)

    # --- requests --------------------------------------------------------------------
    def request_list(self, sender) -> None:
        self._refresh()
        self._pending.pop(sender.peer, None)
        self._pending[sender.peer] = list(range(len(self._table) - 1, -1, -1))

    def request_read(self, msg, sender) -> None:
        self._refresh()
        if msg.param_index >= 0:
            index = msg.param_index if msg.param_index < len(self._table) else None
            name = str(msg.param_index)
        else:
            name = msg.param_id
            index = self._by_name.get(name)
        if index is None:
            self._outbox.add(self._error(sender, msg.param_id if msg.param_index < 0 else "",
                                         msg.param_index if msg.param_index >= 0 else -1,
                                         mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST), sender.peer)
            return
        self._outbox.add(self.value_message(index), sender.peer)

    def set(self, msg, sender, now_us: int) -> None:
        self._refresh()
        name = msg.param_id
        index = self._by_name.get(name)
        if index is None:
            self._outbox.add(self._error(sender, name, -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST),
                             sender.peer)
            self._outbox.refusal(f"unknown parameter {name}", SEVERITY_WARNING, peer=sender.peer,
                                 now_us=now_us)
            return
        p = self._table[index]
        try:
            d = self._params.definition(p.internal)
            self._params.set(p.internal, self._decode(msg, d.type) / p.scale)
        except ParamError as exc:
            # the unchanged value tells the client its set did not take
            self._outbox.add(self.value_message(index))
            self._outbox.add(self._error(sender, name, index, mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE),
                             sender.peer)
            reason = str(exc)
            if p.name != p.internal:
                reason = f"{p.name}: refused ({reason})"
            self._outbox.refusal(reason, SEVERITY_WARNING, peer=sender.peer, now_us=now_us)
            return
        self._outbox.add(self.value_message(index))
        for i, other in enumerate(self._table):        # the same value under its other names
            if other.internal == p.internal and i != index:
                self._outbox.add(self.value_message(i))

    def peer_gone(self, peer) -> None:
        self._pending.pop(peer, None)

    # --- paced list sending ---------------------------------------------------------
    def poll(self, now_us: int) -> list[tuple[object, object | None]]:
        if not self._pending:
            self._last_us = now_us
            return []
        rate = self._params[PARAM_LIST_RATE] if PARAM_LIST_RATE in self._params else 500.0
        if self._last_us is None:
            self._last_us = now_us
            self._tokens = 1.0
        else:
            self._tokens = min(float(MAX_BURST), self._tokens + (now_us - self._last_us) * 1e-6 * rate)
            self._last_us = now_us
        out = []
        while self._tokens >= 1.0 and self._pending:
            peer, left = next(iter(self._pending.items()))
            index = left.pop()
            if index < len(self._table):
                out.append((self.value_message(index), peer))
            self._tokens -= 1.0
            # round robin between peers that fetch at the same time
            self._pending.move_to_end(peer)
            if not left:
                del self._pending[peer]
        return out

    def next_wake_us(self, now_us: int) -> int:
        """When poll() has something to send next (far future when idle)."""
        if not self._pending:
            return 2 ** 62
        rate = self._params[PARAM_LIST_RATE] if PARAM_LIST_RATE in self._params else 500.0
        missing = max(0.0, 1.0 - self._tokens)
        return now_us + int(math.ceil(missing * 1e6 / rate))
