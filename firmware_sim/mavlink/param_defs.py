"""The MAVLink layer's parameters: the default rate of every telemetry stream and the pace
of parameter lists.  The host adds `MAVLINK_PARAMS` to the store (`ParamStore.add`).
"""
from __future__ import annotations

from firmware_sim.params import PARAM_TYPE_FLOAT as F, ParamDef
from firmware_sim.mavlink.streams import STREAMS

PARAM_LIST_RATE = "SR_PARAM_LIST"

MAVLINK_PARAMS: list[ParamDef] = [
    ParamDef(s.param, F, s.default_hz, "Hz",
             0.2 if s.name == "HEARTBEAT" else 0.0, 50.0,
             f"(mavquad) default rate of {s.name} (0: off); SET_MESSAGE_INTERVAL overrides it")
    for s in STREAMS
] + [
    ParamDef(PARAM_LIST_RATE, F, 500.0, "1/s", 10.0, 10000.0,
             "(mavquad) PARAM_VALUE messages per second while answering PARAM_REQUEST_LIST"),
]
