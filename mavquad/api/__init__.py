"""mavquad's Python API, for a user's own tests and scripts:

- `connect(...)` -> LockstepConnection: an in-process vehicle behind pymavlink's mavfile,
  on vehicle time only (lockstep.py)
- `Vehicle(...)`: `mavquad run` in a child process on free loopback ports (process.py)
- `Fleet(n, ...)`: `mavquad run --count n` in a child process, `fleet[i]` each vehicle's
  ports and truth (process.py); `connect_fleet(n)`: n lockstep connections on one
  in-process fleet (lockstep_fleet.py)
- `Truth`: position, velocity, attitude in NED (truth.py)

The pytest plugin (pytest_plugin.py) builds its fixtures on these.  Names are imported on
first use (PEP 562): importing this package, or the plugin, imports neither pymavlink nor
the vehicle, so a pytest run that does not use mavquad pays nothing for it.
"""
from __future__ import annotations

_LOCKSTEP = ("connect", "LockstepConnection", "LockstepTimeout")
_PROCESS = ("Vehicle", "VehicleError", "Fleet", "FleetMember")
_FLEET_LOCKSTEP = ("connect_fleet", "LockstepFleet")
__all__ = [*_LOCKSTEP, *_PROCESS, *_FLEET_LOCKSTEP, "Truth"]


def __getattr__(name: str):
    if name in _LOCKSTEP:
        from mavquad.api import lockstep as module
    elif name in _PROCESS:
        from mavquad.api import process as module
    elif name in _FLEET_LOCKSTEP:
        from mavquad.api import lockstep_fleet as module
    elif name == "Truth":
        from mavquad.api import truth as module
    else:
        raise AttributeError(f"module 'mavquad.api' has no attribute {name!r}")
    return getattr(module, name)
