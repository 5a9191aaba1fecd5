"""The commander: arming, home and the mode arbiter, with the components that request modes.

- commander.py     the Commander: the setpoint source of the firmware, CommanderAPI's side
- api.py           CommanderAPI and VehicleStatus: the seam the MAVLink layer calls (NED/FRD)
- arbiter.py       which mode is active and who chose it
- arming.py        the arming checks
- failsafes.py     ground-station link, offboard stream, battery, sticks
- fence_monitor.py the geofence in flight (breaches, actions, recovery)
- home.py          home and DO_SET_HOME
- land_detector.py landed or not
- status.py        the telemetry snapshot and the acceleration/battery estimates
- param_defs.py    the commander's parameter table

Imports modes/, nav/, control/ and the top-level modules; never mavlink/.
"""
from firmware_sim.commander.commander import COMMANDER_TABLES, Commander

__all__ = ["COMMANDER_TABLES", "Commander"]
