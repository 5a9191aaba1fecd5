"""Navigation: where the vehicle should be.  The trajectory generator (a moving setpoint with
speed and acceleration limits, corners), the mission/fence/rally store and its item rules,
the geofence geometry and rally-point choice.  Paper frame; pure of MAVLink I/O (pymavlink
is used only for its MAV_CMD / MAV_FRAME constants and the mission file format).

Imports firmware_sim's top-level modules only.
"""
