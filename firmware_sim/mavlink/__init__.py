"""The firmware's MAVLink protocol layer: decoded messages in, messages to send out.

It never touches a socket (mavquad.transports and the run loop do) and never flies
(firmware_sim.commander does, through commander_api.CommanderAPI, in NED/FRD and SI).
Scaled MAVLink integers (degE7, mm, cdeg, cm/s) exist only in this package; NED <-> WGS-84
goes through firmware_sim.frames.

    ep = MavlinkEndpoint(commander, params, sysid=1, profile="ardupilot",
                         save_params=None, load_params=None, setup_signing=None)
    ep.handle(msg, peer, now_us)   # one decoded pymavlink message; peer: any hashable id
    ep.poll(now_us)                # -> [(message object, peer or None = every peer)]
    ep.count_comm_error(n)         # packets the transport dropped
    ep.peer_gone(peer)

Modules, one job each:
- endpoint.py        the interface above; dispatch, extra heartbeats, one-shot requests
- identity.py        HEARTBEAT, profile mode encodings, AVAILABLE_MODES / CURRENT_MODE, targets
- streams.py         default rates, SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM scheduling
- telemetry.py       VehicleStatus -> telemetry messages (the unit scaling)
- commands.py        COMMAND_LONG / COMMAND_INT, ACKs, retransmissions
- setpoints.py       SET_POSITION_TARGET_*, SET_ATTITUDE_TARGET, MANUAL_CONTROL, RC override
- params_protocol.py PARAM_* over the one ParamStore, profile aliases, paced lists
- ftp.py             MAVLink FTP: "file not found", so clients fall back to PARAM_* at once
- missions.py        the (empty) mission store: the seam for the missions issue
- guided_item.py     ArduPilot's guided waypoint (MISSION_ITEM with current = 2)
- outbox.py          the send queue and STATUSTEXT (chunking, repeat hold-back)
- param_defs.py      this layer's parameters (stream rates, list pace)
"""
from firmware_sim.mavlink.endpoint import MavlinkEndpoint, Sender
from firmware_sim.mavlink.param_defs import MAVLINK_PARAMS

__all__ = ["MavlinkEndpoint", "Sender", "MAVLINK_PARAMS"]
