"""The emulator that hosts the firmware (firmware_sim): the plant, the clocks, the links, the
run loop, the experiments and the `mavquad` command.

Packages:
- sim/          the simulated hardware: the model (eq. 36 / 39), plant (rotors, ground, wind),
                battery, SIM_* parameters, one vehicle (plant + firmware), the batch simulator
- host/         clocks, the fixed-rate scheduler, the `mavquad run` loop and session, a child
                process on loopback for tests
- transports/   UDP, TCP and serial links, one channel per peer
- experiments/  the step experiment, the paper's experiment, the tuner, step-response metrics
- io/           files: .tlog, CSV flight logs, .parm parameter files, mission files and reports,
                plots
- cli/          the `mavquad` command (click), one module per sub-command group
- api/          the Python API for users' own tests: connect() (lockstep), Vehicle (a child
                process), Fleet and connect_fleet() (many vehicles), Truth;
                pytest_plugin.py is the pytest plugin built on it

sim/ imports firmware_sim and nothing else of mavquad; host/ and experiments/ build on sim/,
io/ and transports/; cli/ on all of them.

`mavquad.connect`, `mavquad.Vehicle`, `mavquad.Fleet`, `mavquad.Truth` (and the rest of mavquad.api) are
imported on first use (PEP 562), so `import mavquad` -- and `mavquad run`'s start-up --
costs nothing more.
"""
from __future__ import annotations

_API = ("connect", "LockstepConnection", "LockstepTimeout", "Vehicle", "VehicleError", "Truth",
        "Fleet", "FleetMember", "connect_fleet", "LockstepFleet")
__all__ = list(_API)


def __getattr__(name: str):
    if name in _API:
        import mavquad.api
        return getattr(mavquad.api, name)
    raise AttributeError(f"module 'mavquad' has no attribute {name!r}")

