"""The commander: arming, home, the mode arbiter and the components that request modes
(failsafes, geofence); the firmware's setpoint source.  It implements CommanderAPI (api.py)
for the MAVLink layer, which speaks NED/FRD; the flight modes (firmware_sim/modes/) work in
the paper frame on one explicit ModeContext that the commander keeps.

Wiring:  fw = Firmware(params);  cmd = Commander(params, lat, lon, alt, firmware=fw)
(which sets fw.setpoint_source = cmd).  Firmware.update() calls cmd.update(sample, t_us)
at the position-loop rate; the answer is a PositionSetpoint (full cascade), an
AttitudeSetpoint (attitude loop alone) or None (disarmed).  API calls between updates act
on the next update; every delay counts in the vehicle time of the samples.

One update: the land detector, then (armed) the failsafes, the geofence, the auto-disarm,
and the active mode's run().
"""
from __future__ import annotations

import math
from typing import Callable

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.commander.api import MODES, VehicleStatus
from firmware_sim.commander.arbiter import PILOT, ModeArbiter
from firmware_sim.commander.arming import Reason, prearm_reason
from firmware_sim.commander.crash_check import CRASH_PARAMS, CrashCheck
from firmware_sim.commander.failsafes import FAILSAFE_PARAMS, Failsafes
from firmware_sim.commander.fence_monitor import FenceMonitor
from firmware_sim.commander.home import Home
from firmware_sim.commander.land_detector import LandDetector
from firmware_sim.commander.param_defs import COMMANDER_PARAMS, with_profile_defaults
from firmware_sim.commander.status import AccelEstimate, BatteryEstimate, vehicle_status
from firmware_sim import frames
from firmware_sim.modes.circle import Orbit
from firmware_sim.modes.context import FlightState, ModeContext, NoCascade
from firmware_sim.modes.registry import mode_params, mode_registry
from firmware_sim.nav.geofence import FENCE_PARAMS
from firmware_sim.nav.mission import MissionStore
from firmware_sim.nav.rally import RALLY_PARAMS
from firmware_sim.params import ParamStore
from firmware_sim.types import AttitudeSetpoint, PositionSetpoint, SensorSample

# MAVLink severities, for pop_messages()
SEV_CRITICAL, SEV_WARNING, SEV_NOTICE, SEV_INFO = 2, 4, 5, 6
MAX_MESSAGES = 32

# What each autopilot says when the motors start or stop (ArduCopter SITL's
# AP_Arming::send_arm_disarm_statustext; PX4 Commander.cpp "Armed by %s" / "Disarmed by %s"
# with arm_disarm_reason_str).  Keys: armed, disarmed (a command), landed (touchdown in a
# landing mode), idle (landed and idle for DISARM_DELAY).
ARM_TEXTS = {
    "ardupilot": {"armed": "Arming motors", "disarmed": "Disarming motors",
                  "landed": "Disarming motors", "idle": "Disarming motors"},
    "px4": {"armed": "Armed by external command", "disarmed": "Disarmed by external command",
            "landed": "Disarmed by landing", "idle": "Disarmed by auto preflight disarming"},
}

# Every parameter table of the commander and its components; the Commander adds what a
# store lacks, and a host that reads a parameter file first builds its store with all of them.
COMMANDER_TABLES = COMMANDER_PARAMS + FAILSAFE_PARAMS + FENCE_PARAMS + RALLY_PARAMS


def commander_tables(profile: str) -> list:
    """COMMANDER_TABLES, the profile's crash check and its modes' parameters (modes/registry.py),
    at the profile's defaults (param_defs.py PROFILE_DEFAULTS)."""
    return with_profile_defaults(COMMANDER_TABLES + CRASH_PARAMS[profile] + mode_params(profile), profile)


class Commander:
    def __init__(self, params: ParamStore, home_lat_deg: float, home_lon_deg: float, home_alt_m: float,
                 firmware=None, on_reboot: Callable[[], None] | None = None,
                 initial_mode: str = "STABILIZE", guided_is_offboard: bool = False):
        """params: the firmware's store (commander_tables(profile) are added if missing).
        home_*: the boot position, also the origin of the local NED frame [deg, deg, m AMSL].
        firmware: the Firmware whose cascade this commands (hover/max thrust, telemetry).
        on_reboot: called by reboot() for the host to reset the physics.
        guided_is_offboard: the px4 profile's modes (GUIDED behaves as PX4's OFFBOARD: it
        needs a setpoint stream to enter, and losing the stream is a failsafe)."""
        self.guided_is_offboard = bool(guided_is_offboard)
        self.profile = "px4" if self.guided_is_offboard else "ardupilot"
        missing = [d for d in commander_tables(self.profile) if d.name not in params]
        if missing:
            params.add(missing)
        if initial_mode not in MODES:
            raise ValueError(f"unknown mode {initial_mode}")
        self.params = params
        self.origin = (float(home_lat_deg), float(home_lon_deg), float(home_alt_m))
        self.on_reboot = on_reboot
        self.initial_mode = initial_mode
        self._arm_texts = ARM_TEXTS[self.profile]
        self.firmware = None
        self._prearm_hooks: list[Callable[[], str | None]] = []
        self._messages: list[tuple[int, str]] = []
        self.land_detector = LandDetector()
        self.mission = MissionStore()            # kept across reboots (as the parameters)
        self.ctx = ModeContext(params, self.origin, NoCascade(params), self.land_detector,
                               self.mission, self.message, self.profile)
        self.modes = mode_registry(self.profile)
        self.arbiter = ModeArbiter(self.modes, self.ctx, initial_mode)
        self._guided = self.modes["GUIDED"]
        self._auto = self.modes["AUTO"]
        self.failsafes = Failsafes(
            self.ctx, self.arbiter, self._guided, self._disarm,
            estimator_status=lambda t: self.firmware.estimator_status(t) if self.firmware else None,
            profile=self.profile)
        self.fence_monitor = FenceMonitor(self.ctx, self.arbiter)
        self.crash_check = CrashCheck(self.profile, params, self.message,
                                      lambda: self._disarm(self._arm_texts["disarmed"]))
        self._home = Home(self.ctx)
        self._wire_context()
        self._configure_land_detector()
        params.subscribe(lambda name, _v: name.startswith("LAND_DET") and self._configure_land_detector())
        self._boot()
        if firmware is not None:
            self.attach(firmware)

    def _wire_context(self) -> None:
        """What the modes may ask of the commander and its components."""
        ctx = self.ctx
        self._wire_request_mode()
        ctx.set_home = self.set_home
        ctx.set_home_current = self.set_home_current
        ctx.enabled_fence = self.fence_monitor.enabled_fence
        ctx.rtl_z_cap = self.fence_monitor.rtl_z_cap

    def _wire_request_mode(self) -> None:
        """A mode's own request: the switch is that mode's hand-over."""
        self.ctx.request_mode = lambda name: self.arbiter.switch(name, by=self.arbiter.active)

    def attach(self, firmware) -> None:
        """Command this Firmware (and become its setpoint source)."""
        self.firmware = firmware
        self.ctx.cascade = firmware
        firmware.setpoint_source = self

    def add_prearm_check(self, check: Callable[[], str | None]) -> None:
        """An extra pre-arm check (returns the refusal reason or None), e.g. gain sanity."""
        self._prearm_hooks.append(check)

    def _boot(self) -> None:
        ctx = self.ctx
        self.arbiter.reset(self.initial_mode)
        ctx.armed = False
        ctx.flight = FlightState()
        self._home.reset()
        ctx.t_us = 0
        ctx.sample = None
        ctx.sticks.last = None
        ctx.speed_h = ctx.speed_v = None
        self._last_t_us: int | None = None
        self._xy_resets = self._z_resets = 0      # the estimator's reset counts seen
        self._idle_since_us = None
        self._arm_us = 0
        self.accel = AccelEstimate()
        self.battery = BatteryEstimate()
        self.failsafes.reset()
        self.crash_check.reset()
        self._guided.reset()
        self.land_detector.reset(landed=True)
        self._auto.reset(ctx)

    def _configure_land_detector(self) -> None:
        p = self.params
        self.land_detector.configure(p["LAND_DET_THR"], p["LAND_DET_VZ"], p["LAND_DET_TIME"])

    def message(self, severity: int, text: str) -> None:
        """Queue a STATUSTEXT for the MAVLink layer (pop_messages)."""
        if len(self._messages) < MAX_MESSAGES:
            self._messages.append((severity, text))

    def pop_messages(self) -> list[tuple[int, str]]:
        """Messages since the last call: (MAV_SEVERITY, text)."""
        out, self._messages = self._messages, []
        return out

    # --- state the MAVLink layer, the host and tests read ----------------------------------
    @property
    def mode(self) -> str:
        return self.arbiter.mode

    @property
    def armed(self) -> bool:
        return self.ctx.armed

    @property
    def flying(self) -> bool:
        return self.ctx.flight.flying

    @property
    def takeoff_z(self) -> float | None:
        """A take-off in progress: its altitude [m, up; paper frame], or None."""
        return self.ctx.flight.takeoff_z

    @property
    def sample(self) -> SensorSample | None:
        """The last sensor sample."""
        return self.ctx.sample

    @property
    def traj(self):
        return self.ctx.traj

    @property
    def guided(self):
        """GUIDED's current target (modes/guided.py GuidedTarget)."""
        return self._guided.target

    @property
    def failsafe(self):
        """The active failsafe (failsafes.py Failsafe), or None."""
        return self.failsafes.active

    @property
    def home(self) -> tuple[float, float, float]:
        return self.ctx.home

    @property
    def home_pos(self) -> tuple[float, float, float]:
        return self.ctx.home_pos

    # --- the setpoint source ---------------------------------------------------------
    def update(self, sample: SensorSample, t_us: int) -> PositionSetpoint | AttitudeSetpoint | None:
        ctx = self.ctx
        if self._last_t_us is None or t_us <= self._last_t_us:
            dt = 1.0 / self.params["POS_RATE_HZ"] if "POS_RATE_HZ" in self.params else 0.02
        else:
            dt = min(0.1, (t_us - self._last_t_us) / 1e6)
        self._last_t_us = ctx.t_us = t_us
        ctx.sample = sample
        fw = self.firmware
        resets = fw.estimator_resets() if fw is not None else None
        if resets is not None and (resets.xy_count != self._xy_resets or resets.z_count != self._z_resets):
            self._estimator_reset(resets)
        est = sample.estimate
        self.accel.track(est, dt)
        self.battery.track(sample, dt)
        fw_att = ctx.cascade.attitude_setpoint
        demand = fw_att.thrust_n if (ctx.armed and fw_att is not None) else 0.0
        if self.crash_check.motors_locked:
            demand = 0.0                           # the outputs are off
        self.land_detector.update(t_us, sample.on_ground, est.vz_m_s, demand, ctx.hover_n(),
                                  math.cos(est.phi_rad) * math.cos(est.theta_rad))
        if ctx.flight.flying and not self.land_detector.landed:
            ctx.flight.left_ground = True
        if not ctx.armed:
            return None
        throttle = (fw_att.thrust_n / fw.max_thrust_n if fw is not None and fw_att is not None
                    and fw.max_thrust_n > 0 else 0.0)
        self.crash_check.update(t_us, est, self.land_detector.landed, self.mode, fw_att,
                                self.accel.acc, throttle,
                                fw.motor_command if fw is not None else ())
        if not ctx.armed:                          # the crash check disarmed
            return None
        if self.crash_check.motors_locked:         # px4 lockdown: armed, motors stopped
            self._locked_disarm(t_us)
            return None
        self.failsafes.check()
        self.fence_monitor.update(est)
        if self._auto_disarm():
            return None
        return self.arbiter.active.run(ctx, dt)

    def _estimator_reset(self, r) -> None:
        """The estimator reset its position since the last update (its counts moved,
        estimator/status.py PositionResets): the active mode moves what it flies by the jump
        as the profile's autopilot does (modes/base.py Mode.estimator_reset), before any
        failsafe or switch of this update (a mode entered now starts from the new estimate).
        Disarmed, the counts are only taken (as PX4's FlightTask::_checkEkfResetCounters and
        ArduCopter's init_ekf_xy_reset at a controller's start)."""
        dxy = (r.dx_m, r.dy_m) if r.xy_count != self._xy_resets else None
        dz = r.dz_m if r.z_count != self._z_resets else None
        self._xy_resets, self._z_resets = r.xy_count, r.z_count
        if self.ctx.armed:
            self.arbiter.active.estimator_reset(self.ctx, dxy, dz)

    def _locked_disarm(self, t_us: int) -> None:
        """Motors stopped by the failure detector: once the land detector sees the vehicle
        down, it disarms after COM_DISARM_LAND (LAND_DISARM_S) as after any landing."""
        f = self.ctx.flight
        if not self.land_detector.landed:
            f.landed_since_us = None
            return
        if f.landed_since_us is None:
            f.landed_since_us = t_us
            f.flying = False
        if t_us - f.landed_since_us >= self.params["LAND_DISARM_S"] * 1e6:
            self._disarm(self._arm_texts["landed"])

    def _auto_disarm(self) -> bool:
        p, ctx = self.params, self.ctx
        t, f = ctx.t_us, ctx.flight
        if f.flying or not self.land_detector.landed:
            self._idle_since_us = None
            return False
        mode = self.arbiter.active
        if mode.lands(ctx):
            since = max(f.touchdown_us, self._arm_us)
            if t - since >= p["LAND_DISARM_S"] * 1e6:
                self._disarm(self._arm_texts["landed"])
                return True
            return False
        if p["DISARM_DELAY"] <= 0:
            return False
        if mode.manual_throttle:
            fw_att = ctx.cascade.attitude_setpoint
            idle = (fw_att is None or fw_att.thrust_n <= 1.01 * p["MOT_SPIN_ARM"] * ctx.hover_n())
            if not idle:
                self._idle_since_us = None
                return False
        if self._idle_since_us is None:
            self._idle_since_us = t
        if t - self._idle_since_us >= p["DISARM_DELAY"] * 1e6:
            self._disarm(self._arm_texts["idle"])
            return True
        return False

    # --- arming ---------------------------------------------------------------------
    def prearm_reason(self) -> str | None:
        """Why arming would be refused now, or None (also SYS_STATUS's PREARM_CHECK bit)."""
        fw = self.firmware
        est = fw.estimator_status(self.ctx.t_us) if fw is not None else None
        return prearm_reason(self.ctx, self.arbiter.active, self.fence_monitor, self._prearm_hooks, est)

    def arm(self, force: bool = False) -> str | None:
        ctx = self.ctx
        if ctx.armed:
            return None
        if ctx.sample is None:
            return Reason("no sensor data yet", "no_data")
        if not force and self.params["ARMING_CHECK"]:
            reason = self.prearm_reason()
            if reason:
                return reason
        ctx.armed = True
        self.crash_check.reset()
        self._arm_us = ctx.t_us
        self._idle_since_us = None
        ctx.speed_h = ctx.speed_v = None
        self.failsafes.armed()
        if not self._home.locked:
            self._home.set_here()
        ctx.flight.flying = False
        ctx.flight.takeoff_z = None
        ctx.cascade.reset_cascade()
        self.arbiter.switch(self.mode, by=PILOT, force=True, at_arming=True)
        self.message(SEV_INFO, self._arm_texts["armed"])
        return None

    def disarm(self, force: bool = False) -> str | None:
        if not self.ctx.armed:
            return None
        if not force and not self.land_detector.landed:
            return Reason("in flight: land first (or force)", "flying")
        self._disarm(self._arm_texts["disarmed"])
        return None

    def _disarm(self, text: str) -> None:
        ctx = self.ctx
        ctx.armed = False
        ctx.flight.flying = False
        ctx.flight.takeoff_z = None
        self._guided.target.clear_to_hold()
        self._idle_since_us = None
        self.message(SEV_INFO, text)

    # --- modes ----------------------------------------------------------------------
    def set_mode(self, mode: str) -> str | None:
        """A mode asked for by a command: refused with the mode's own reason, else switched."""
        mode = str(mode).upper()
        if mode not in MODES:
            return f"unknown mode {mode}"
        if mode == self.mode:
            return None
        reason = self.modes[mode].entry_reason(self.ctx)
        if reason:
            return reason
        self.arbiter.switch(mode, by=PILOT)
        return None

    def takeoff(self, alt_m: float | None) -> str | None:
        return self._commanded(lambda: self._guided_now().takeoff(self.ctx, alt_m))

    def _commanded(self, step: Callable[[], str | None]) -> str | None:
        """Run a command's step on a mode: a mode switch it makes (GUIDED for a take-off or a
        reposition) is the command's (owner PILOT), not the mode's own hand-over."""
        ctx = self.ctx
        ctx.request_mode = lambda name: self.arbiter.switch(name, by=PILOT)
        try:
            return step()
        finally:
            self._wire_request_mode()

    def land(self) -> str | None:
        return self.set_mode("LAND")

    def return_to_launch(self) -> str | None:
        return self.set_mode("RTL")

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        vals = (x, y, z, r)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
            return
        c = lambda v, lo: min(1.0, max(lo, float(v)))
        self.ctx.sticks.set(c(x, -1.0), c(y, -1.0), c(z, 0.0), c(r, -1.0), self.ctx.t_us)

    def _guided_now(self):
        """The GUIDED mode targets go to: GUIDED_NOGPS while it flies (ArduCopter's mode 20,
        attitude targets only), else GUIDED."""
        nogps = self.modes.get("GUIDED_NOGPS")
        return nogps if nogps is not None and self.mode == "GUIDED_NOGPS" else self._guided

    # --- FOLLOW (modes/follow.py) -------------------------------------------------------
    def follow_target(self, report) -> None:
        """CommanderAPI.follow_target: to the profile's FOLLOW, which keeps what it follows."""
        if not all(math.isfinite(v) for v in report.pos_ned_m):
            return
        if report.above_home_m is not None and not math.isfinite(report.above_home_m):
            return
        self.modes["FOLLOW"].set_target(self.ctx, report)

    # --- CIRCLE (modes/circle.py) -------------------------------------------------------
    def orbit(self, centre_ned_m, radius_m, speed_m_s, yaw_behaviour, down_m) -> str | None:
        """MAV_CMD_DO_ORBIT (CommanderAPI.orbit): validated by the MAVLink layer."""
        circle = self.modes["CIRCLE"]
        reason = circle.entry_reason(self.ctx)
        if reason:
            return reason
        est = self.ctx.est
        if centre_ned_m is None:
            cx, cy = est.x_m, est.y_m
        else:
            cx, cy, _ = frames.paper_from_ned(centre_ned_m[0], centre_ned_m[1], 0.0)
        z = est.z_m if down_m is None else -down_m
        speed = 1.0 if speed_m_s is None else speed_m_s          # PX4's default orbit speed
        if yaw_behaviour is None:        # UNCHANGED: the orbit flown's, else MC_ORBIT_YAW_MOD
            flown = circle.orbit if self.mode == "CIRCLE" else None
            yaw_behaviour = flown.yaw_behaviour if flown is not None else self.params["MC_ORBIT_YAW_MOD"]
        circle.set_orbit(Orbit((cx, cy), abs(radius_m), radius_m > 0, speed, z, int(yaw_behaviour)))
        if self.mode != "CIRCLE":
            self.arbiter.switch("CIRCLE", by=PILOT)
        return None

    # --- GUIDED targets (modes/guided.py) ----------------------------------------------
    def reposition(self, pos_ned_m, yaw_rad) -> str | None:
        return self._commanded(lambda: self._guided_now().reposition(self.ctx, pos_ned_m, yaw_rad))

    def set_position_target(self, pos_ned_m, vel_ned_m_s, acc_ned_m_s2, yaw_rad, yaw_rate_rad_s) -> str | None:
        return self._guided_now().set_position_target(self.ctx, pos_ned_m, vel_ned_m_s, acc_ned_m_s2,
                                                yaw_rad, yaw_rate_rad_s)

    def set_attitude_target(self, roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s, thrust_fraction,
                            climb_rate_m_s=None) -> str | None:
        climb = None if climb_rate_m_s is None else -climb_rate_m_s     # NED down -> paper up
        return self._guided_now().set_attitude_target(self.ctx, roll_rad, pitch_rad, yaw_rad, yaw_rate_rad_s,
                                                thrust_fraction, climb)

    def set_speed(self, horizontal_m_s, vertical_m_s) -> str | None:
        for v, what in ((horizontal_m_s, "horizontal"), (vertical_m_s, "vertical")):
            if v is not None and not math.isfinite(v):
                return f"{what} speed not finite"
        for v, top, what in ((horizontal_m_s, 30.0, "horizontal"), (vertical_m_s, 10.0, "vertical")):
            if v is not None and math.isfinite(v) and v > top:
                return f"{what} speed {v:g} m/s above {top:g}"
        if horizontal_m_s is not None and math.isfinite(horizontal_m_s) and horizontal_m_s > 0:
            self.ctx.speed_h = float(horizontal_m_s)
        if vertical_m_s is not None and math.isfinite(vertical_m_s) and vertical_m_s > 0:
            self.ctx.speed_v = float(vertical_m_s)
        return None

    # --- the mission (modes/auto.py) ----------------------------------------------------
    def mission_start(self, first: int | None = None) -> str | None:
        """MAV_CMD_MISSION_START: start or resume; does not restart a running mission."""
        auto, ctx = self._auto, self.ctx
        reason = auto.check(ctx)
        if reason:
            return reason
        st = self.mission
        running = self.mode == "AUTO" and st.state == mavlink.MISSION_STATE_ACTIVE
        if first is not None and not running:
            reason = st.set_current(first)
            if reason:
                return reason
            auto.restart_here()
        if self.mode != "AUTO":
            return self.set_mode("AUTO")
        if st.state == mavlink.MISSION_STATE_COMPLETE and not running:
            auto.enter(ctx)
        return None

    def mission_set_current(self, seq: int) -> str | None:
        return self._auto.set_current(self.ctx, seq)

    def mission_reset_jumps(self) -> None:
        self._auto.reset_jumps()

    def mission_loaded(self) -> None:
        """A host replaced the mission (a mission file): its progress starts over."""
        self._auto.reset(self.ctx)


    # --- the geofence (fence_monitor.py) ------------------------------------------------
    def fence(self):
        """The fence as it stands (nav/geofence.py Fence)."""
        return self.fence_monitor.fence()

    def fence_enable(self, enable: bool) -> str | None:
        return self.fence_monitor.enable(enable)

    def gcs_heartbeat(self) -> None:
        """A ground station's HEARTBEAT arrived (the GCS-link failsafe, failsafes.py)."""
        self.failsafes.gcs_heartbeat()

    # --- home, reboot -----------------------------------------------------------------
    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> str | None:
        return self._home.set(lat_deg, lon_deg, alt_m)

    def set_home_current(self) -> str | None:
        """DO_SET_HOME with param1 = 1: here."""
        return self._home.set_current()

    def reboot(self) -> str | None:
        if self.ctx.armed:
            return "disarm first"
        self._boot()
        if self.on_reboot is not None:
            self.on_reboot()
        return None

    # --- telemetry --------------------------------------------------------------------
    def status(self) -> VehicleStatus:
        return vehicle_status(self)


