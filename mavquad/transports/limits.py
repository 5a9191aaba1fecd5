"""The bounds a link keeps against clients that take more than their share: how many TCP
clients and UDP peers it serves, how long a silent one keeps its place.

Defaults are the `mavquad run` options' (docs/RUN.md, "Limits"): 16 TCP clients, a TCP
client that sends no valid MAVLink message for 60 s is closed, 16 UDP peers per udpin link,
and a new UDP peer past the limit takes the place of the one silent longest, if that one has
been silent for 5 s or more (a ground station sends a HEARTBEAT every second).  Times are
wall time: they bound sockets and memory, not flight behaviour.

Neither ArduPilot nor PX4 has these (a SITL TCP port takes one client, a PX4 UDP instance
one partner); mavquad serves several clients per link, so it needs its own bounds.
"""
from __future__ import annotations

from typing import NamedTuple


class LinkLimits(NamedTuple):
    tcp_max_clients: int = 16
    tcp_idle_timeout_s: float = 60.0     # no valid message for this long: closed (0: never)
    udp_max_peers: int = 16
    udp_evict_idle_s: float = 5.0        # a peer silent this long may be replaced by a new one


DEFAULT_LIMITS = LinkLimits()
NOTE_EVERY_S = 10.0                      # a repeated limit note is logged at most this often
