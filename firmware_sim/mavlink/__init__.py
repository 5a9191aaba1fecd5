"""The firmware's MAVLink protocol layer: decoded messages in, messages to send out.

It never touches a socket (mavquad.transports and the run loop do) and never flies
(firmware_sim.commander does, through firmware_sim.commander.api.CommanderAPI, in NED/FRD
and SI).  Every commander member this package uses is declared on CommanderAPI and called
directly: no `getattr` probe for optional features (a test double that lacks one raises
NotImplementedError, answered UNSUPPORTED).  Scaled MAVLink integers (degE7, mm, cdeg,
cm/s) exist only in this package; NED <-> WGS-84 goes through firmware_sim.frames.

A host does not build the endpoint itself: firmware_sim.autopilot.Autopilot builds it with
the firmware and the commander and forwards to it (tests drive it alone on a fake):

    ep = MavlinkEndpoint(commander, params, sysid=1, profile="ardupilot",
                         save_params=None, load_params=None, setup_signing=None)
    ep.handle(msg, peer, now_us)   # one decoded pymavlink message; peer: any hashable id
    ep.poll(now_us)                # -> [(message object, peer or None = every peer)]
    ep.count_comm_error(n)         # packets the transport dropped
    ep.peer_gone(peer)

Modules, one job each:
- endpoint.py        the interface above; dispatch, extra heartbeats, one-shot requests
                     (commander texts, armed/mode, prearm, GCS heartbeats: called directly)
- identity.py        HEARTBEAT, profile mode encodings, AVAILABLE_MODES / CURRENT_MODE, targets
- streams.py         default rates, SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM scheduling
- telemetry.py       VehicleStatus -> telemetry messages (the unit scaling)
- commands.py        COMMAND_LONG / COMMAND_INT, ACKs, retransmissions (DO_SET_HOME here
                     and DO_FENCE_ENABLE call the commander directly)
- setpoints.py       SET_POSITION_TARGET_*, SET_ATTITUDE_TARGET, MANUAL_CONTROL, RC override
- params_protocol.py PARAM_* over the one ParamStore, profile aliases, paced lists
- ftp/               MAVLink FTP server and its virtual file system (@PARAM/param.pck,
                     @MISSION, the host's logs read-only, a bounded scratch area)
- missions.py        the mission protocol (MISSION, FENCE, RALLY) on the commander's store
                     (CommanderAPI.mission) and its mission_* methods, called directly
- guided_item.py     ArduPilot's guided waypoint (MISSION_ITEM with current = 2)
- outbox.py          the send queue and STATUSTEXT (chunking, repeat hold-back)
- param_defs.py      this layer's parameters (stream rates, list pace)
- log_transfer.py    px4: LOG_REQUEST_* over the host's log directory (PX4's log handler)
- shell.py           px4: the MAVLink shell (SERIAL_CONTROL), a minimal NuttShell
- extra_messages.py  common messages pymavlink 2.4.50 lacks (PLAY_TUNE_V2), added to `all`
"""
from firmware_sim.mavlink.endpoint import MavlinkEndpoint, Sender
from firmware_sim.mavlink.param_defs import MAVLINK_PARAMS

__all__ = ["MavlinkEndpoint", "Sender", "MAVLINK_PARAMS"]
