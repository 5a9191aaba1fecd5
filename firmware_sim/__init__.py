"""The flight controller: what would run on the board.  It reads sensor samples and a clock
and writes motor commands and MAVLink messages; it imports nothing from `mavquad`.

Packages, each importing only those listed before it (and the top-level modules):
- (top level)  types, frames (the one frame conversion), params (the one table), airframe,
               xp (array namespaces: one formula for one vehicle and for a batch),
               rate_group, firmware (the scheduler of the cascade; FlightController, what
               a host steps), autopilot (the facade a host builds in one line: firmware +
               commander + mavlink endpoint behind update/handle/poll; the one top-level
               module that imports the packages below)
- control/     the paper's cascade: PID, position loop, attitude loop, mixer, gains
- nav/         trajectory generator, mission store and interpreter, geofence, rally points
- modes/       one class per flight mode, its context, the registry per profile
- commander/   arming, home, the mode arbiter, failsafes, fence monitor, telemetry snapshot
- mavlink/     the MAVLink protocol layer: decoded messages in, messages out (no sockets)
"""
