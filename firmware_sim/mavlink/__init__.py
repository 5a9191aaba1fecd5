"""The firmware's MAVLink protocol layer: decoded messages in, messages to send out.

See endpoint.py for the interface the host uses; param_defs.MAVLINK_PARAMS for the
parameters this layer adds to the store.
"""
from .endpoint import MavlinkEndpoint, Sender
from .param_defs import MAVLINK_PARAMS

__all__ = ["MavlinkEndpoint", "Sender", "MAVLINK_PARAMS"]
