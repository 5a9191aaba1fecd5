"""The flight controller as one object: what a host builds, in one line, and talks to.

`Autopilot(params, home, profile)` builds what the board runs -- the Firmware (the cascade
on its rate groups), the Commander (arming, modes, failsafes, missions: the firmware's
setpoint source) and the MavlinkEndpoint (the protocol layer, which reaches the commander
only through commander/api.py's CommanderAPI) -- and wires them.  A host then calls:

    motors = ap.update(sample, t_us)     # a physics tick at or after ap.next_due_us
    ap.handle(msg, peer, t_us)           # each decoded MAVLink message from a link
    out = ap.poll(t_us)                  # [(message, peer or None = every peer)] to send
    ap.count_comm_error(n)               # packets a transport dropped
    ap.peer_gone(peer)                   # a client went away

and, outside its loop, `params`, `mission` with `mission_loaded()` (a mission file the host
read).  The parts stay reachable read-only (`firmware`, `commander`, `endpoint`) for tests
and tools that inspect them; the host's loop needs none of them.  All times are vehicle
time [us]; nothing here reads a clock.
"""
from __future__ import annotations

from typing import Callable

from firmware_sim.commander.commander import Commander
from firmware_sim.firmware import Firmware
from firmware_sim.mavlink.endpoint import MavlinkEndpoint
from firmware_sim.mavlink.ftp import FileSource
from firmware_sim.nav.mission import MissionStore
from firmware_sim.params import ParamStore
from firmware_sim.types import MotorCommand, SensorSample


class Autopilot:
    """Firmware + Commander + MAVLink endpoint behind the interface a host needs."""

    def __init__(self, params: ParamStore, home: tuple[float, float, float],
                 profile: str = "ardupilot", *, sysid: int = 1,
                 on_reboot: Callable[[], None] | None = None,
                 save_params: Callable[[], str | None] | None = None,
                 load_params: Callable[[], str | None] | None = None,
                 setup_signing: Callable[[bytes, int], None] | None = None,
                 log_files: FileSource | None = None, failures=None):
        """params: the one parameter store (the commander adds its tables if missing).
        home: the boot position, the origin of the local NED frame [deg, deg, m AMSL].
        profile: "ardupilot" or "px4" (mode encodings, parameter names; px4's GUIDED is
        OFFBOARD).  sysid: the MAVLink system id.
        on_reboot(): a reboot command was accepted: the host resets its physics.
        save_params() / load_params(): PREFLIGHT_STORAGE (None, or why it failed).
        setup_signing(key, initial_timestamp): a SETUP_SIGNING for us reached handle().
        log_files: a directory the host lends read-only to MAVLink FTP (its .tlogs).
        failures: the host's failure injector for MAV_CMD_INJECT_FAILURE (px4 profile,
        behind SYS_FAILURE_EN): `inject(unit, type, instance)` -> (MAV_RESULT, reason)."""
        self._params = params
        self._home = (float(home[0]), float(home[1]), float(home[2]))
        self._profile = profile
        self._firmware = Firmware(params, origin=self._home, gps_height_fallback=(profile == "px4"))
        # PX4 boots in Hold (with a position estimate: Commander's default nav_state; PX4 PR
        # 27641 made it COM_FLTMODE_BOOT, default Hold), ArduCopter in STABILIZE (INITIAL_MODE)
        self._commander = Commander(params, *self._home, firmware=self._firmware,
                                    on_reboot=on_reboot, guided_is_offboard=(profile == "px4"),
                                    initial_mode="BRAKE" if profile == "px4" else "STABILIZE")
        self._endpoint = MavlinkEndpoint(self._commander, params, sysid=sysid, profile=profile,
                                         save_params=save_params, load_params=load_params,
                                         setup_signing=setup_signing, log_files=log_files,
                                         failures=failures)

    # --- the hardware side: one physics tick ----------------------------------------------
    def update(self, sample: SensorSample, t_us: int) -> MotorCommand:
        """The sensor sample at vehicle time t_us in, the motor command out (held between
        the attitude loop's runs): rotor speeds squared [(rad/s)^2], as Firmware.update."""
        return self._firmware.update(sample, t_us)

    @property
    def next_due_us(self) -> int:
        """The next vehicle time [us] at which update() has work; before it, update()
        returns the held command, so a host may skip the call (and the sample)."""
        return self._firmware.next_due_us

    @property
    def motor_command(self) -> MotorCommand:
        """The command update() last returned (motors off before the first)."""
        return self._firmware.motor_command

    # --- the link side --------------------------------------------------------------------
    def handle(self, msg, peer, t_us: int) -> None:
        """One decoded pymavlink message from `peer` (any hashable id of the transport's)
        at vehicle time t_us [us]. Never raises for bad input."""
        self._endpoint.handle(msg, peer, t_us)

    def poll(self, t_us: int) -> list[tuple[object, object | None]]:
        """Messages to send now: (pymavlink message, peer), peer None meaning every peer."""
        return self._endpoint.poll(t_us)

    def count_comm_error(self, n: int = 1, peer=None) -> None:
        """A transport dropped `n` packets (bad CRC, garbage) from `peer` (a fleet routes
        by it; one vehicle counts them all): SYS_STATUS's drop rate."""
        self._endpoint.count_comm_error(n)

    def peer_gone(self, peer) -> None:
        """A client went away: forget its parameter list and command retransmissions."""
        self._endpoint.peer_gone(peer)

    # --- host services, outside the loop --------------------------------------------------
    @property
    def params(self) -> ParamStore:
        """The one parameter store (PARAM_* over MAVLink, the host's parameter file)."""
        return self._params

    @property
    def profile(self) -> str:
        return self._profile

    @property
    def sysid(self) -> int:
        return self._endpoint.sysid

    @property
    def home(self) -> tuple[float, float, float]:
        """The boot position given at construction [deg, deg, m AMSL]."""
        return self._home

    @property
    def mission(self) -> MissionStore:
        """The mission, fence and rally store (kept across reboots); a host that fills it
        from a file calls mission_loaded() afterwards."""
        return self._commander.mission

    def mission_loaded(self) -> None:
        """The host replaced the stored mission (e.g. `--mission FILE`): its progress
        starts over, as at boot (current item, state, jump counters)."""
        self._commander.mission_loaded()

    # --- the parts, read-only (tests and tools inspect them) ------------------------------
    @property
    def firmware(self) -> Firmware:
        return self._firmware

    @property
    def commander(self) -> Commander:
        return self._commander

    @property
    def endpoint(self) -> MavlinkEndpoint:
        return self._endpoint
