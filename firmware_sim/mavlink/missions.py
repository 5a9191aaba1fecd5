"""The mission protocol for mission_type MISSION, FENCE and RALLY (firmware_sim/nav/mission.py
holds the items; AUTO flies them).

- Upload: MISSION_COUNT -> MISSION_REQUEST_INT for each seq in turn -> MISSION_ITEM_INT (or
  MISSION_ITEM) -> MISSION_ACK.  A request unanswered for REQUEST_TIMEOUT_US (vehicle time)
  is sent again, REQUEST_RETRIES times, then the upload is cancelled (OPERATION_CANCELLED).
  A duplicate of an item already taken is ignored; an item ahead of the one requested gets
  INVALID_SEQUENCE and the request stands.  The store changes only when the last item is in
  (a broken upload leaves the old mission).  The last item again after the final ACK (the
  client missed it) is answered with the ACK again.  The final ACCEPTED (and a clear's)
  goes only once the host has stored the change (MissionStore.save: on disk beside --params;
  MAV_MISSION_ERROR when it cannot write it).
- Refusals, each with a STATUSTEXT: NO_SPACE (count above the store's size), UNSUPPORTED
  (a command AUTO cannot fly, or an unknown mission_type), UNSUPPORTED_FRAME, INVALID_PARAM*
  (bad position, time, jump target), DENIED (another client's upload is in progress, or the
  mission would change while AUTO flies it).
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT; MISSION_REQUEST_INT / MISSION_REQUEST
  for a seq -> MISSION_ITEM_INT / MISSION_ITEM; a seq that does not exist: INVALID_SEQUENCE.
- MISSION_CLEAR_ALL (a type, or ALL), MISSION_SET_CURRENT and MAV_CMD_DO_SET_MISSION_CURRENT.
- MISSION_CURRENT (stream: seq, total, mission_state, mission_mode) and MISSION_ITEM_REACHED
  (when AUTO reaches an item), from poll().

The endpoint calls `handle(msg, sender, now_us)`, `poll(now_us)`, `next_wake_us`,
`mission_current(status)`, `start(first, last)` and `set_current_command(seq, reset)`.
The store is the commander's (`CommanderAPI.mission`); the current item, MISSION_START and
the jump counters go through the commander's mission_* methods, called directly.
"""
from __future__ import annotations

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.commander.api import CommanderAPI
from firmware_sim.nav.mission import MAX_ITEMS, MISSION, TYPES, Item, MissionStore, check_item, item_from_message
from firmware_sim.mavlink.outbox import SEVERITY_INFO, SEVERITY_WARNING, Outbox
from firmware_sim.mavlink.personality import Personality

UINT16_MAX = 0xFFFF
REQUEST_TIMEOUT_US = 500_000
REQUEST_RETRIES = 5
NEVER = 2 ** 62
M = mavlink


class _Upload:
    def __init__(self, sender, mission_type: int, count: int, now_us: int):
        self.sender, self.mission_type, self.count = sender, mission_type, count
        self.items: list = []
        self.sent_us = now_us
        self.retries = 0


class Missions:
    MESSAGE_TYPES = frozenset({
        "MISSION_REQUEST_LIST", "MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_REQUEST_INT",
        "MISSION_REQUEST", "MISSION_SET_CURRENT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK",
    })

    def __init__(self, outbox: Outbox, commander: CommanderAPI, profile: str = "ardupilot"):
        self._outbox = outbox
        self._commander = commander
        self._voice = Personality(profile)
        self.store: MissionStore = commander.mission
        self.store.home_at_0 = profile == "ardupilot"
        self._upload: _Upload | None = None
        self._done: tuple | None = None          # (sender, type, count) of the last upload
        self._now_us = 0

    # --- helpers ---------------------------------------------------------------------
    def _ack(self, sender, result: int, mission_type: int) -> None:
        self._outbox.add(M.MAVLink_mission_ack_message(sender.sysid, sender.compid, result, mission_type),
                         sender.peer)

    def _refuse(self, sender, result: int, mission_type: int, reason: str) -> None:
        self._ack(sender, result, mission_type)
        self._outbox.refusal(reason, SEVERITY_WARNING, peer=sender.peer, now_us=self._now_us)

    def _ack_stored(self, sender, mission_type: int) -> bool:
        """ACCEPTED once the host has the change on disk (store.save); MAV_MISSION_ERROR with
        a text when it could not store it (the vehicle keeps the new items in memory, as
        ArduPilot's AP_Mission answers a failed write_cmd_to_storage with MAV_MISSION_ERROR)."""
        reason = self.store.save(mission_type)
        if reason is None:
            self._ack(sender, M.MAV_MISSION_ACCEPTED, mission_type)
            return True
        self._refuse(sender, M.MAV_MISSION_ERROR, mission_type, f"mission not stored: {reason}")
        return False

    def _flying_auto(self) -> bool:
        c = self._commander
        return bool(c.armed) and c.mode == "AUTO"

    def _request(self, up: _Upload) -> None:
        """Ask for the next item: MISSION_REQUEST as ArduPilot does (MissionItemProtocol::
        queued_request_send; DroneKit answers nothing else), MISSION_REQUEST_INT as PX4."""
        s = up.sender
        make = (M.MAVLink_mission_request_message if self._voice.mission_request == "MISSION_REQUEST"
                else M.MAVLink_mission_request_int_message)
        self._outbox.add(make(s.sysid, s.compid, len(up.items), up.mission_type), s.peer)
        up.sent_us = self._now_us

    # --- messages --------------------------------------------------------------------
    def handle(self, msg, sender, now_us: int) -> None:
        self._now_us = now_us
        kind = msg.get_type()
        mission_type = getattr(msg, "mission_type", MISSION)
        if kind == "MISSION_SET_CURRENT":
            reason = self._set_current(msg.seq)
            if reason:
                self._outbox.refusal(reason, SEVERITY_WARNING, peer=sender.peer, now_us=now_us)
            self._outbox.add(self.mission_current(None), sender.peer)
            return
        if kind == "MISSION_ACK":
            return                                   # the end of a download: nothing to do
        if mission_type not in TYPES and not (kind == "MISSION_CLEAR_ALL"
                                              and mission_type == M.MAV_MISSION_TYPE_ALL):
            self._refuse(sender, M.MAV_MISSION_UNSUPPORTED, mission_type,
                         f"mission type {mission_type} not supported")
            return
        if kind == "MISSION_REQUEST_LIST":
            self._outbox.add(M.MAVLink_mission_count_message(
                sender.sysid, sender.compid, len(self.store.items[mission_type]), mission_type), sender.peer)
        elif kind == "MISSION_COUNT":
            self._on_count(msg, sender, mission_type)
        elif kind == "MISSION_CLEAR_ALL":
            if mission_type in (MISSION, M.MAV_MISSION_TYPE_ALL) and self._flying_auto():
                self._refuse(sender, M.MAV_MISSION_DENIED, mission_type, "mission clear denied: flying AUTO")
                return
            self.store.clear(mission_type)
            self._ack_stored(sender, mission_type)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._send_item(msg.seq, sender, mission_type, as_int=kind == "MISSION_REQUEST_INT")
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._on_item(msg, sender, mission_type)

    def _on_count(self, msg, sender, mission_type: int) -> None:
        up = self._upload
        if up is not None and up.sender[1:] != sender[1:]:
            self._refuse(sender, M.MAV_MISSION_DENIED, mission_type, "mission upload denied: another one in progress")
            return
        self._upload = None
        if msg.count > MAX_ITEMS[mission_type]:
            self._refuse(sender, M.MAV_MISSION_NO_SPACE, mission_type,
                         f"mission too long: {msg.count} items, room for {MAX_ITEMS[mission_type]}")
            return
        if mission_type == MISSION and self._flying_auto():
            self._refuse(sender, M.MAV_MISSION_DENIED, mission_type, "mission upload denied: flying AUTO")
            return
        if msg.count == 0:
            self.store.clear(mission_type)
            self._ack_stored(sender, mission_type)
            return
        self._done = None
        self._upload = _Upload(sender, mission_type, msg.count, self._now_us)
        self._request(self._upload)

    def _on_item(self, msg, sender, mission_type: int) -> None:
        up = self._upload
        if up is None or up.sender[1:] != sender[1:] or up.mission_type != mission_type:
            done = self._done
            if done is not None and done[0][1:] == sender[1:] and done[1] == mission_type and msg.seq == done[2] - 1:
                self._ack(sender, M.MAV_MISSION_ACCEPTED, mission_type)      # the final ACK was lost
            return
        expected = len(up.items)
        if msg.seq < expected:
            return                                   # a duplicate: already taken
        if msg.seq > expected:
            self._refuse(sender, M.MAV_MISSION_INVALID_SEQUENCE, mission_type,
                         f"mission item {msg.seq} out of order: expected {expected}")
            return
        item = item_from_message(msg)
        result, reason = check_item(item, mission_type, msg.seq, up.count)
        if result != M.MAV_MISSION_ACCEPTED:
            self._upload = None
            self._refuse(sender, result, mission_type, reason)
            return
        up.items.append(item)
        up.retries = 0
        if len(up.items) < up.count:
            self._request(up)
            return
        self._upload = None
        self.store.replace(mission_type, up.items)
        self._done = (sender, mission_type, up.count)
        if not self._ack_stored(sender, mission_type):
            return
        what = {MISSION: "mission", 1: "fence", 2: "rally"}[mission_type]
        text = self._voice.mission_received(what, up.count) or f"{what}: {up.count} items received"
        self._outbox.statustext(text, SEVERITY_INFO, now_us=self._now_us)

    def _send_item(self, seq: int, sender, mission_type: int, as_int: bool) -> None:
        items = self.store.items[mission_type]
        home = mission_type == MISSION and self.store.is_home_item(seq)
        if not (0 <= seq < len(items) or home):
            self._refuse(sender, M.MAV_MISSION_INVALID_SEQUENCE, mission_type, f"mission item {seq} does not exist")
            return
        # ArduPilot reads seq 0 as home, even with no mission (MissionItemProtocol_Waypoints::
        # get_item: "always allow HOME to be read"; AP_Mission::read_cmd_from_storage)
        it = self.home_item() if home else items[seq]
        current = 1 if (mission_type == MISSION and seq == self.store.current) else 0
        if as_int:
            x, y = it.x, it.y
            if it.frame == M.MAV_FRAME_LOCAL_NED:
                x, y = round(x * 1e4), round(y * 1e4)
            elif it.frame in (0, 3, 5, 6, 10, 11):
                x, y = round(x * 1e7), round(y * 1e7)
            else:
                x, y = round(x), round(y)
            msg = M.MAVLink_mission_item_int_message(
                sender.sysid, sender.compid, seq, it.frame, it.command, current, it.autocontinue,
                it.p1, it.p2, it.p3, it.p4, int(x), int(y), it.z, mission_type)
        else:
            msg = M.MAVLink_mission_item_message(
                sender.sysid, sender.compid, seq, it.frame, it.command, current, it.autocontinue,
                it.p1, it.p2, it.p3, it.p4, it.x, it.y, it.z, mission_type)
        self._outbox.add(msg, sender.peer)

    def home_item(self) -> Item:
        """Home as ArduPilot gives it at seq 0: NAV_WAYPOINT, frame GLOBAL (AMSL)."""
        s = self._commander.status()
        return Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, 0.0, 0.0, 0.0, 0.0,
                    s.home_lat_deg, s.home_lon_deg, s.home_alt_m, 1)

    # --- current item, start -----------------------------------------------------------
    def _set_current(self, seq: int) -> str | None:
        return self._commander.mission_set_current(seq)

    def set_current_command(self, seq: float, reset: float):
        """MAV_CMD_DO_SET_MISSION_CURRENT: param1 seq (-1: keep), param2 1 = reset jumps."""
        from firmware_sim.mavlink.commands import ACCEPTED, DENIED, Outcome
        if seq != seq or seq < 0:
            seq = self.store.current
        reason = self._set_current(int(seq))
        if reason is None and reset == 1:
            self._commander.mission_reset_jumps()
        return Outcome(ACCEPTED) if reason is None else Outcome(DENIED, reason)

    def start(self, first: float, last: float):
        from firmware_sim.mavlink.commands import ACCEPTED, DENIED, REJECTED, Outcome
        if not self.store.flyable():
            return Outcome(DENIED, "no mission loaded")
        reason = self._commander.mission_start(int(first) if first == first and first > 0 else None)
        return Outcome(ACCEPTED) if reason is None else Outcome(REJECTED, reason)

    # --- telemetry --------------------------------------------------------------------
    def mission_current(self, status) -> mavlink.MAVLink_mission_current_message:
        s = self.store
        if not s.flyable():
            return M.MAVLink_mission_current_message(0, UINT16_MAX, M.MISSION_STATE_NO_MISSION, 0)
        in_mission = 1 if self._commander.mode == "AUTO" else 2
        seq = min(s.current, len(s.mission) - 1)
        if s.home_at_0 and s.state == M.MISSION_STATE_NOT_STARTED and not s.chosen:
            seq = 0     # AP_Mission.h get_current_nav_index(): 0 while no command is loaded
        return M.MAVLink_mission_current_message(seq, len(s.mission), s.state, in_mission)

    @property
    def next_wake_us(self) -> int:
        up = self._upload
        return NEVER if up is None else up.sent_us + REQUEST_TIMEOUT_US

    def poll(self, now_us: int) -> list:
        """MISSION_ITEM_REACHED for every item AUTO reached; re-requests of a stalled upload."""
        self._now_us = now_us
        out = [(M.MAVLink_mission_item_reached_message(seq), None) for seq in self.store.pop_reached()]
        up = self._upload
        if up is not None and now_us - up.sent_us >= REQUEST_TIMEOUT_US:
            if up.retries >= REQUEST_RETRIES:
                self._upload = None
                self._refuse(up.sender, M.MAV_MISSION_OPERATION_CANCELLED, up.mission_type,
                             f"mission upload timed out waiting for item {len(up.items)}")
            else:
                up.retries += 1
                self._request(up)
        return out
