"""The commander: arming and its checks, home, the mode arbiter, the failsafes and the geofence
monitor, the land detector and the telemetry snapshot (VehicleStatus).  api.py is the seam the
MAVLink layer calls (CommanderAPI), in NED/FRD.

Imports modes/, nav/, control/ and the top-level modules; never mavlink/.
"""
from firmware_sim.commander.commander import COMMANDER_TABLES, Commander

__all__ = ["COMMANDER_TABLES", "Commander"]
