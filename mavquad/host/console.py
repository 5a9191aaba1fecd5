"""The console a person can follow: what the vehicle does, one line an event, with vehicle
time, through Python's `logging` (logger "mavquad.vehicle", INFO) so `mavquad run` prints it
on stderr ("mavquad: [  12.34 s] ...", silenced by --quiet) and the API and tests capture it
(pytest's caplog).

Events: a peer appearing on a link or going away; arming and disarming, with the mode; each
mode change with who asked (a command, a failsafe and its cause, the geofence, a mode's own
hand-over); every STATUSTEXT the vehicle sends (arming refusals, failsafes, take-off, mission
progress), long ones joined from their chunks.  Only the link's events and the commander's
state are read; nothing here changes the vehicle.
"""
from __future__ import annotations

import logging

from firmware_sim.commander.arbiter import PILOT
from firmware_sim.commander.failsafes import Failsafe
from firmware_sim.commander.fence_monitor import FenceMonitor
from firmware_sim.modes.base import Mode

LOG = logging.getLogger("mavquad.vehicle")
SEVERITY_LEVEL = {0: logging.CRITICAL, 1: logging.CRITICAL, 2: logging.CRITICAL, 3: logging.ERROR,
                  4: logging.WARNING, 5: logging.INFO, 6: logging.INFO, 7: logging.DEBUG}
TEXT_LEN = 50                       # STATUSTEXT's text field; a full one has a next chunk


def describe_owner(owner) -> str:
    """Who made a mode switch (commander/arbiter.py's owner token), in words."""
    if owner == PILOT:
        return "a command"
    if isinstance(owner, Failsafe):
        return f"failsafe: {owner.cause}"
    if isinstance(owner, FenceMonitor):
        return "the geofence"
    if isinstance(owner, Mode):
        return f"{owner.name} itself"
    return str(owner)


class Console:
    def __init__(self, links, commander, log: logging.Logger = LOG, who: str = ""):
        """who: put before each line (a fleet's "sysid 2: ")."""
        self._links = {link.link_id: link for link in links}
        self._who = who
        self._commander = commander
        self._log = log
        self._peers: set = set()
        self._state: tuple | None = None
        self._chunks: dict[int, list[str]] = {}

    def _say(self, t_us: int, text: str, level: int = logging.INFO) -> None:
        self._log.log(level, "[%8.2f s] %s%s", t_us / 1e6, self._who, text)

    # --- called by the host ---------------------------------------------------------------
    def tick(self, t_us: int) -> None:
        """Peers and the commander's state (the host's housekeeping, about every 100 ms)."""
        now = set()
        for link in self._links.values():
            for key in link.peers():
                now.add((link.link_id, key))
                if (link.link_id, key) not in self._peers:
                    self._say(t_us, f"peer {_peer(key)} on {link.describe()}")
        for link_id, key in self._peers - now:
            self._say(t_us, f"peer {_peer(key)} on {self._links[link_id].describe()} gone")
        self._peers = now
        c = self._commander
        state = (c.armed, c.mode)
        if state != self._state:
            if self._state is not None:
                was_armed, was_mode = self._state
                if state[0] != was_armed:
                    self._say(t_us, f"{'armed' if state[0] else 'disarmed'} in {state[1]}")
                if state[1] != was_mode:
                    self._say(t_us, f"mode {was_mode} -> {state[1]} ({describe_owner(c.arbiter.owner)})")
            self._state = state

    def sent(self, out, t_us: int) -> None:
        """The messages the vehicle sent: their STATUSTEXTs, joined from chunks."""
        for msg, _peer_ in out:
            if msg.get_type() != "STATUSTEXT":
                continue
            text = msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace")
            text = text.rstrip("\x00")
            chunk_id = getattr(msg, "id", 0)
            if chunk_id:
                parts = self._chunks.setdefault(chunk_id, [])
                parts.append(text)
                if len(text) >= TEXT_LEN and len(parts) < 10:
                    continue
                text = "".join(self._chunks.pop(chunk_id))
            self._say(t_us, f"says: {text}", SEVERITY_LEVEL.get(msg.severity, logging.INFO))


def _peer(key) -> str:
    """A transport's peer key in words: its (host, port), found inside the key's tuples
    (UDP keys are the address, TCP keys ("tcp", n, address)); else the key itself."""
    if isinstance(key, tuple):
        if len(key) == 2 and isinstance(key[0], str) and isinstance(key[1], int):
            return f"{key[0]}:{key[1]}"
        for part in key:
            if isinstance(part, tuple):
                return _peer(part)
    return str(key)
