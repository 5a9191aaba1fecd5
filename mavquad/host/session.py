"""What `mavquad run` assembles: the parameter store (every table, the --params file),
the plant landed at home, the flight controller (one firmware_sim.autopilot.Autopilot:
firmware, commander and MAVLink endpoint), the vehicle that steps both, the links, the
.tlog and the run loop; and the orderly shutdown (parameters saved, log closed, sockets
closed).  The loop talks to the Autopilot only: update() on the tick, handle()/poll() on
the links.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np

from firmware_sim.airframe import TABLE_3_1
from firmware_sim.autopilot import Autopilot
from firmware_sim.commander.commander import Commander, commander_tables
from firmware_sim.commander.param_defs import with_profile_defaults
from firmware_sim.estimator import ESTIMATOR_PARAMS
from firmware_sim.mavlink.endpoint import MavlinkEndpoint
from firmware_sim.mavlink.param_defs import MAVLINK_PARAMS
from firmware_sim.mavlink.profile_params import PROFILE_PARAMS
from firmware_sim.params import ParamStore
from firmware_sim.rate_group import validate_rates
from mavquad.io.log_files import LogDirSource
from mavquad.io.mission_file import MissionFileError, read_mission_file
from mavquad.host.console import Console
from mavquad.host.plan_store import PlanStore
from mavquad.sim.battery import BATTERY_PARAMS, Battery, config_from_params
from mavquad.sim.failures import FAILURE_PARAMS, Failures
from mavquad.io.param_file import ParamFile, ParamFileError, load_params
from mavquad.io.atomic import check_parent
from mavquad.io.signing_file import SigningFileError, SigningState, load_signing_file, write_signing_file
from mavquad.sim.plant import Plant, PlantConfig, hover_state
from mavquad.host.runtime import RunLoop, RunStats
from mavquad.sim.sim_params import SIM_PARAMS, bind_plant
from mavquad.io.tlog import TlogWriter, log_directory, tlog_path
from mavquad.transports.signing import ALLOW_UNSIGNED, TICKS_PER_S, SigningGuard
from mavquad.sim.sensors import SENSOR_MODES, SENSOR_PARAMS
from mavquad.sim.vehicle import DEFAULT_PHYSICS_HZ, Vehicle, build_sensors, cascade_params


# PX4 SITL's default home (Zurich, Irchel park): lat, lon [deg], altitude AMSL [m]
DEFAULT_HOME = (47.397742, 8.545594, 488.0)
# The sensors `mavquad run` flies on when neither --sensors nor a SIM_SENSORS in --params
# says (and so the API's Vehicle, Fleet, connect and connect_fleet): the sensor models and
# the estimator, as SITL flies on its simulated sensors and EKF.  `sim`, `paper` and `tune`
# fly on the truth (the paper's experiment); so does a bare VehicleAssembly/Session.
RUN_SENSORS = "realistic"
# the QGC .params header's "# Stack:" line, as QGroundControl names the firmware
STACK_NAMES = {"ardupilot": "ArduPilot", "px4": "PX4 Pro"}
# the signing timestamp is saved when it is this far past the saved one, and at exit (the
# MAVLink guide asks at least once a minute; ArduPilot's save_signing_timestamp saves every
# 30 s to flash; a small file once a second keeps signing.RESTART_MARGIN short)
SIGNING_SAVE_EVERY = 1 * TICKS_PER_S


class SessionError(RuntimeError):
    """Cannot start (bad parameter file, unwritable log directory...): one-line reason."""


def build_params(profile: str = "ardupilot") -> ParamStore:
    """Every parameter table the vehicle has, at its defaults (tuned gains) and the profile's
    own defaults of the shared ones (commander/param_defs.py PROFILE_DEFAULTS), with the
    profile's own inert parameters (mavlink/profile_params.py)."""
    store = cascade_params("tuned", profile)
    for table in (commander_tables(profile), MAVLINK_PARAMS, BATTERY_PARAMS, SIM_PARAMS,
                  FAILURE_PARAMS, SENSOR_PARAMS, ESTIMATOR_PARAMS, PROFILE_PARAMS.get(profile, [])):
        store.add([d for d in with_profile_defaults(table, profile) if d.name not in store])
    return store


class VehicleAssembly:
    """One vehicle's own parts, without links or a loop: its parameter store and --params
    file, plant, battery, flight controller (the Autopilot), the Vehicle that steps both,
    the mission, fence and rally kept beside the parameters, and its .tlog.  `Session`
    serves one over its links; mavquad.host.fleet.FleetSession serves several in one loop.

    home: (lat, lon, alt AMSL); None: a .plan mission's plannedHomePosition (where QGC
    planned the take-off), else DEFAULT_HOME.  log_dir: the directory of its .tlog (created
    if missing, its parent must exist).  sensors: "ideal" or "realistic" sets SIM_SENSORS
    (over a --params file's value); None keeps a SIM_SENSORS the --params file holds, else
    sets `sensors_default` (`mavquad run` and the API pass RUN_SENSORS), else keeps the
    parameter's default (0, ideal).  `sensors_from` says which: "chosen", "file",
    "default" or "parameter".
    signing_path: the signing state file (io/signing_file.py); None: FILE.signing beside
    params_path, else in memory only; the host hands the vehicle's SigningGuard to its
    links with use_links()."""

    def __init__(self, *, sysid: int = 1, profile: str = "ardupilot", home=None,
                 params_path=None, seed: int = 0, log_dir=None, mission_path=None,
                 sensors: str | None = None, signing_path=None,
                 sensors_default: str | None = None):
        self.warnings: list[str] = []
        self.report_error = _report_to_stderr   # the loop's reporter, once there is one
        self.log_line = _line_to_stderr         # the loop's log, once there is one
        if home is None:
            home = planned_home(mission_path) if mission_path else None
            if home is not None:
                self.warnings.append(f"home from the plan's plannedHomePosition: "
                                     f"{home[0]:.7f},{home[1]:.7f},{home[2]:g} m")
            else:
                home = DEFAULT_HOME
        self.home = home
        self.params = build_params(profile)
        self.param_file = None
        self.sysid = sysid
        self.profile = profile
        if params_path:
            self.param_file = ParamFile(self.params, params_path, sysid=sysid,
                                        stack=STACK_NAMES.get(profile))
            try:
                self.warnings += self.param_file.load()
            except (ParamFileError, OSError) as e:
                raise SessionError(str(e)) from None
        self._init_signing(profile, signing_path or (f"{params_path}.signing" if params_path else None))
        self.tlog = None
        folder = None
        if log_dir:
            try:
                folder, created = log_directory(log_dir)
                if created:
                    self.warnings.append(f"created the log directory {folder}")
                self.tlog = TlogWriter(tlog_path(folder))
            except OSError as e:
                raise SessionError(f"--log {log_dir}: {e.strerror or e}") from None
            except ValueError as e:
                raise SessionError(f"--log {e}") from None
        self._choose_sensors(sensors, sensors_default)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.plant = Plant(TABLE_3_1, PlantConfig(), self.rng)
        bind_plant(self.params, self.plant)       # SIM_* parameters: model, drag, wind...
        self.battery = Battery(TABLE_3_1.d_nm_s2, config_from_params(self.params))
        self.failures = Failures(self.plant, self.battery, self.params,
                                 sensor_suite=lambda: getattr(self, "vehicle", None) and self.vehicle.sensors)
        # the vehicle's rate check, before the firmware's rate groups are built from them
        # (the table's ranges and rules hold the same: a value that breaks it was refused
        # when set or loaded, so this is a one-line error, never a traceback)
        try:
            validate_rates(DEFAULT_PHYSICS_HZ, self.params["ATT_RATE_HZ"], self.params["POS_RATE_HZ"])
        except ValueError as e:
            raise SessionError(f"loop rates: {e}") from None
        self.autopilot = Autopilot(self.params, home, profile, sysid=sysid,
                                   on_reboot=self._land_at_home,
                                   save_params=self._save_params if params_path else None,
                                   load_params=self._load_params if params_path else None,
                                   log_files=LogDirSource(folder) if folder else None,
                                   failures=self.failures)
        self.vehicle = Vehicle(self.params, self.plant, battery=self.battery, controller=self.autopilot,
                               sensors=self._sensors())
        self._land_at_home()
        self._init_mission(params_path, mission_path)

    # --- the Autopilot's parts, read-only (tests and tools inspect them) ----------------
    @property
    def commander(self) -> Commander:
        return self.autopilot.commander

    @property
    def endpoint(self) -> MavlinkEndpoint:
        return self.autopilot.endpoint

    def _init_signing(self, profile: str, path: str | None) -> None:
        """The vehicle's SigningGuard (transports/signing.py), restored from its file."""
        self.signing = SigningGuard(ALLOW_UNSIGNED.get(profile, ALLOW_UNSIGNED["ardupilot"]),
                                    log=lambda text: self.log_line(text))
        self.signing_path = path
        self._signing_saved = 0
        if path is None:
            return
        reason = check_parent(path)
        if reason:
            raise SessionError(reason)
        try:
            state, notes = load_signing_file(path)
        except SigningFileError as e:
            raise SessionError(f"{e} (the vehicle does not start unsigned from a damaged key file)") from None
        self.warnings += notes
        if state is not None:
            self.signing.restore(state.key, state.timestamp)
            if state.key is not None:
                # the raised floor goes to disk at once: the vehicle signs above it and its
                # stations sync up to it, so until the clock passes it nothing newer would be
                # saved, and a kill -9 in that time would restart on the old floor, below
                # what this run accepted (a replay of it would pass)
                try:
                    self._save_signing()
                except OSError as e:
                    raise SessionError(f"{path}: {e.strerror or e}") from None
            self._signing_saved = self.signing.timestamp
            self.warnings.append(f"signing {'on' if state.key else 'off'}: {path}")
        self.signing.on_change = self._save_signing

    def use_links(self, links) -> None:
        """The vehicle's links share its signing state (one key, one replay table); in the
        ardupilot profile its UDP links pack the messages of a poll into one datagram per
        peer, as ArduPilot SITL's do (mavquad/transports/udp.py)."""
        for link in links:
            link.use_signing(self.signing)
            if hasattr(link, "packetise"):
                link.packetise = self.profile == "ardupilot"

    def _save_signing(self) -> None:
        """Write the key and the timestamp now (OSError propagates)."""
        if self.signing_path is None:
            return
        g = self.signing
        g.refresh()
        write_signing_file(self.signing_path, SigningState(g.key, g.timestamp))
        self._signing_saved = g.timestamp

    def _signing_housekeeping(self) -> None:
        g = self.signing
        g.refresh()
        if g.key is not None and g.timestamp - self._signing_saved >= SIGNING_SAVE_EVERY:
            try:
                self._save_signing()
            except OSError as e:
                self.report_error("signing save", e)

    def _init_mission(self, params_path, mission_path) -> None:
        """The mission, fence and rally kept beside --params, then --mission FILE over them
        (plan_store.py)."""
        self.plans = PlanStore(self.autopilot.mission, params_path)
        try:
            self.warnings += self.plans.load(mission_path)
        except MissionFileError as e:
            raise SessionError(str(e)) from None
        self.autopilot.mission_loaded()
        if params_path:
            self.autopilot.mission.saver = self.plans.save_type   # MISSION_ACK after the write

    def _save_mission(self) -> None:
        try:
            self.plans.save_changed()
        except OSError as e:
            self.report_error("mission save", e)

    def _choose_sensors(self, sensors: str | None, default: str | None) -> None:
        """SIM_SENSORS at start: `sensors` (the --sensors flag, the API's sensors=) over the
        --params file's SIM_SENSORS, over `default` (run's RUN_SENSORS), over the table."""
        for given in (sensors, default):
            if given is not None and given not in SENSOR_MODES:
                raise SessionError(f"sensors must be one of {', '.join(SENSOR_MODES)}, got {given!r}")
        in_file = self.param_file is not None and "SIM_SENSORS" in self.param_file.loaded
        if sensors is not None:
            choice, self.sensors_from = sensors, "chosen"
        elif in_file:
            choice, self.sensors_from = None, "file"
            self.warnings.append(f"sensors {SENSOR_MODES[int(self.params['SIM_SENSORS'])]}: "
                                 f"SIM_SENSORS in {self.param_file.path} (--sensors overrides it)")
        elif default is not None:
            choice, self.sensors_from = default, "default"
        else:
            choice, self.sensors_from = None, "parameter"
        if choice is not None:
            dirty = self.param_file.dirty if self.param_file is not None else False
            self.params.set("SIM_SENSORS", SENSOR_MODES.index(choice))
            if self.param_file is not None:
                self.param_file.dirty = dirty   # a start-up choice is no change to save

    @property
    def sensors(self) -> str:
        """The sensors flown: "ideal" or "realistic" (SIM_SENSORS at start or the last reboot)."""
        return SENSOR_MODES[int(self.params["SIM_SENSORS"])]

    def _sensors(self):
        """A fresh sensor suite for SIM_SENSORS (None: ideal), seeded from the run's seed."""
        return build_sensors(self.params, self.sensors, self.seed, self.home)

    def _land_at_home(self) -> None:
        """Landed, level, rotors stopped, at the origin (the battery full again, injected
        failures cleared: PX4 SITL's simulator restarts with the autopilot).  At a reboot
        the sensors start again too (SIM_SENSORS is read here) and the estimator with them,
        as on a board that powers up."""
        self.plant.reset(hover_state(0.0, 0.0, 0.0), on_ground=True)
        self.battery.reset()
        self.failures.reset()
        vehicle = getattr(self, "vehicle", None)
        if vehicle is not None:
            vehicle.sensors = self._sensors()
            self.autopilot.firmware.estimator = None

    def _save_params(self) -> str | None:
        """PREFLIGHT_STORAGE save: write the --params file now."""
        if self.param_file is None:
            return "no parameter file: start with --params FILE"
        try:
            self.param_file.save(time.monotonic())
        except OSError as e:
            return f"cannot save parameters: {e.strerror or e}"
        return None

    def _load_params(self) -> str | None:
        """PREFLIGHT_STORAGE load: read the --params file again."""
        if self.param_file is None:
            return "no parameter file: start with --params FILE"
        try:
            warnings = load_params(self.params, self.param_file.path, self.sysid)
        except (ParamFileError, OSError) as e:
            return str(e)
        return warnings[0] if warnings else None

    def save_files(self) -> None:
        """The slow chores of the vehicle's files (the host's housekeeping, ~100 ms):
        changed mission and parameters saved, the signing timestamp every second, the tlog
        flushed."""
        self._signing_housekeeping()
        self._save_mission()
        if self.param_file is not None:
            try:
                self.param_file.maybe_save(time.monotonic())
            except OSError as e:
                self.report_error("params save", e)
        if self.tlog is not None:
            self.tlog.flush()

    def close_files(self) -> None:
        """Save parameters, mission and the signing state, close the log (each step even if
        one fails)."""
        try:
            self._save_mission()
            if self.param_file is not None:
                self.param_file.close()
            if self.signing.key is not None or (self.signing_path and os.path.exists(self.signing_path)):
                self._save_signing()           # the last timestamp, at exit (the guide)
        finally:
            if self.tlog is not None:
                self.tlog.close()


class Session(VehicleAssembly):
    """`mavquad run`'s one vehicle served over its links by one loop (`loop_cls`: host/
    lockstep.py's LockstepLoop for an in-process client on vehicle time)."""

    def __init__(self, links, *, speed: float = 1.0, sysid: int = 1, profile: str = "ardupilot",
                 home=None, params_path=None, seed: int = 0,
                 log_dir=None, log=None, mission_path=None, loop_cls: type[RunLoop] = RunLoop,
                 sensors: str | None = None, signing_path=None,
                 sensors_default: str | None = None):
        super().__init__(sysid=sysid, profile=profile, home=home, params_path=params_path,
                         seed=seed, log_dir=log_dir, mission_path=mission_path, sensors=sensors,
                         signing_path=signing_path, sensors_default=sensors_default)
        self.links = links
        self.use_links(links)
        self.console = Console(links, self.autopilot.commander)
        self.loop = loop_cls(self.vehicle, self.autopilot, links, tick_us=self.vehicle.period_us,
                            speed=speed, tlog=self.tlog, housekeeping=self._housekeeping,
                            log=log, watch=self.console.sent)
        self.report_error = lambda what, e: self.loop._report(what, e, None)
        self.log_line = self.loop._log
        self.speed = speed

    def _housekeeping(self) -> None:
        self.console.tick(self.vehicle.t_us)
        self.save_files()

    def banner(self) -> list[str]:
        lines = [f"vehicle sysid {self.sysid}, profile {self.profile}, sensors {self.sensors}, home "
                 f"{self.home[0]:.7f},{self.home[1]:.7f},{self.home[2]:g} m, speed {self.speed:g}x"]
        lines += [f"link {link.describe()}" for link in self.links]
        lines += self.warnings
        if self.tlog is not None:
            lines.append(f"tlog {self.tlog.path}")
        if self.param_file is not None:
            lines.append(f"params {self.param_file.path}")
        lines.append("serving (Ctrl-C to stop)")
        return lines

    def run(self, should_stop) -> RunStats:
        return self.loop.run(should_stop)

    def close(self) -> None:
        """Save parameters, close the log and the sockets (each step even if one fails)."""
        try:
            self.close_files()
        finally:
            self.loop.close()


def _line_to_stderr(text: str) -> None:
    print(f"mavquad: {text}", file=sys.stderr, flush=True)


def _report_to_stderr(what: str, e: Exception) -> None:
    print(f"mavquad: error in {what}: {type(e).__name__}: {e} (kept running)", file=sys.stderr,
          flush=True)


def planned_home(mission_path: str) -> tuple[float, float, float] | None:
    """A .plan's plannedHomePosition, None for other files or unreadable ones (the mission's
    own load reports those)."""
    try:
        return read_mission_file(mission_path).home
    except MissionFileError:
        return None
