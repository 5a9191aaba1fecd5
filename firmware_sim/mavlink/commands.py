"""COMMAND_LONG and COMMAND_INT: one COMMAND_ACK each, from 1/1, addressed to the sender.

- A retransmission (COMMAND_LONG with a higher `confirmation`, same command and parameters
  from the same sender within RETRANSMIT_WINDOW_US) gets the first answer again and is not
  executed a second time (MAVSDK retries three times, 0.5 s apart).
- Unknown commands: MAV_RESULT_UNSUPPORTED, never silence; so is a command whose commander
  method raises NotImplementedError (a vehicle without that feature, e.g. a test double
  without a fence: every member used is declared on CommanderAPI and called directly).
  Invalid parameters: DENIED; a commander refusal: TEMPORARILY_REJECTED; both with a
  STATUSTEXT giving the reason.
- Unused parameters arrive as NaN (MAVSDK) or 0 (MAVProxy); both are read as "not given"
  wherever 0 is not a meaningful value.  An infinite number is never "not given": a
  command with +-inf in a parameter it reads is DENIED with the reason (never ACCEPTED
  and ignored); NaN is refused too where MAVLink gives it no meaning (DO_CHANGE_SPEED's
  speed: -1 and -2 are its markers).
- Altitudes: COMMAND_INT says its frame; COMMAND_LONG NAV_TAKEOFF's param7 is relative to
  home for ardupilot and AMSL for px4 (as each autopilot reads it); other COMMAND_LONG
  positions (DO_REPOSITION, DO_SET_HOME) are AMSL.  The px4 profile reads DO_REPOSITION's
  and DO_ORBIT's altitude as AMSL in COMMAND_INT too, whatever its frame: PX4's
  mavlink_receiver.cpp handle_message_command_int copies z into param7 without looking at
  the frame, and Navigator (navigator_main.cpp, DO_REPOSITION: rep->current.alt =
  cmd.param7) and FlightTaskOrbit::applyCommandParameters (_center(2) = _global_local_alt0
  - param7) read param7 as AMSL.  MAVSDK relies on it: its do_orbit sends the absolute
  altitude in a COMMAND_INT left at the default frame GLOBAL_RELATIVE_ALT
  (action_impl.cpp do_orbit_async; mavlink_command_sender.hpp CommandInt::frame).
- COMMAND_INT x = y = INT32_MAX: no position given (MAVLink's COMMAND_INT; PX4 reads it as
  NaN latitude and longitude).
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.params import ParamError
from firmware_sim.mavlink.outbox import SEVERITY_DEBUG, SEVERITY_INFO, SEVERITY_WARNING
from firmware_sim.mavlink.telemetry import global_position, origin_of

RETRANSMIT_WINDOW_US = 3_000_000
FORCE_CODES = (21196.0, 2989.0)       # MAVLink's magic force value and MAVProxy's
INT32_MAX = 2**31 - 1

R = mavlink
ACCEPTED, DENIED, UNSUPPORTED = R.MAV_RESULT_ACCEPTED, R.MAV_RESULT_DENIED, R.MAV_RESULT_UNSUPPORTED
REJECTED, FAILED = R.MAV_RESULT_TEMPORARILY_REJECTED, R.MAV_RESULT_FAILED

GLOBAL_AMSL = (R.MAV_FRAME_GLOBAL, R.MAV_FRAME_GLOBAL_INT)
GLOBAL_REL = (R.MAV_FRAME_GLOBAL_RELATIVE_ALT, R.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
LOCAL_FRAMES = (R.MAV_FRAME_LOCAL_NED, R.MAV_FRAME_LOCAL_OFFSET_NED, R.MAV_FRAME_BODY_NED,
                R.MAV_FRAME_BODY_OFFSET_NED)


class Cmd(NamedTuple):
    """A command from either message, params 5-7 as floats (lat/lon in degrees)."""
    command: int
    p1: float
    p2: float
    p3: float
    p4: float
    p5: float
    p6: float
    p7: float
    frame: int | None           # None for COMMAND_LONG
    confirmation: int


def cmd_from_message(msg) -> Cmd:
    if msg.get_type() == "COMMAND_LONG":
        return Cmd(msg.command, msg.param1, msg.param2, msg.param3, msg.param4, msg.param5,
                   msg.param6, msg.param7, None, msg.confirmation)
    if msg.x == INT32_MAX and msg.y == INT32_MAX:       # "no position" (PX4: NaN)
        x = y = math.nan
    elif msg.frame in GLOBAL_AMSL + GLOBAL_REL + (R.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                                                   R.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT):
        x, y = msg.x * 1e-7, msg.y * 1e-7
    elif msg.frame in LOCAL_FRAMES:
        x, y = msg.x * 1e-4, msg.y * 1e-4         # COMMAND_INT: local metres * 1e4
    else:
        x, y = float(msg.x), float(msg.y)
    return Cmd(msg.command, msg.param1, msg.param2, msg.param3, msg.param4, x, y, msg.z,
               msg.frame, 0)


def _same_params(a: Cmd, b: Cmd) -> bool:
    """Equal parameters, NaN equal to NaN (MAVSDK fills unused ones with NaN)."""
    return all(x == y or (x != x and y != y) for x, y in zip(a[1:8], b[1:8]))


def _given(v: float) -> bool:
    """A latitude/longitude/altitude-like parameter that was set (not NaN, not 0)."""
    return math.isfinite(v) and v != 0.0


def _infinite(c: Cmd, *names: str) -> str | None:
    """The first of the named parameters that is +-inf (NaN is "not given"), or None."""
    for name in names:
        if math.isinf(getattr(c, name)):
            return {"p1": "param1", "p2": "param2", "p3": "param3", "p4": "param4",
                    "p5": "latitude", "p6": "longitude", "p7": "altitude"}[name]
    return None


def global_target(c: Cmd, status) -> tuple[float, float, float]:
    """(n, e, d) about the origin of a command's lat/lon/alt (p5, p6, p7; the frame says
    whether alt is AMSL or relative to home); NaN components = keep the current one."""
    origin = origin_of(status)
    lat, lon, alt = c.p5, c.p6, c.p7
    here_lat, here_lon, here_alt = global_position(status)
    horiz = _given(lat) and _given(lon)
    if horiz and not (abs(lat) <= 90.0 and abs(lon) <= 180.0):
        raise ValueError("latitude/longitude out of range")
    if math.isfinite(alt) and c.frame in GLOBAL_REL:
        alt += status.home_alt_m
    n, e, d = frames.ned_from_global(lat if horiz else here_lat, lon if horiz else here_lon,
                                     alt if math.isfinite(alt) else here_alt, *origin)
    if not horiz:
        n = e = math.nan
    if not math.isfinite(alt):
        d = math.nan
    return n, e, d


class Outcome(NamedTuple):
    result: int
    reason: str | None = None
    follow: tuple = ()                   # messages to send after the ACK (to the sender)
    severity: int | None = None          # of the STATUSTEXT (default: INFO if accepted, else WARNING)
    broadcast: tuple = ()                # messages to send after the ACK to every peer


OK = Outcome(ACCEPTED)


def _commander(reason: str | None) -> Outcome:
    return OK if reason is None else Outcome(REJECTED, reason)


def _refusal(r) -> Outcome:
    """A personality.Refusal as the command's outcome."""
    return Outcome(r.result, r.text, severity=r.severity)


class Commands:
    def __init__(self, endpoint, *, save_params: Callable[[], str | None] | None = None,
                 load_params: Callable[[], str | None] | None = None):
        self._ep = endpoint
        self._save = save_params
        self._load = load_params
        self._recent: dict[tuple, tuple[int, Cmd, Outcome]] = {}
        self._now_us = 0
        self._handlers = {
            R.MAV_CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
            R.MAV_CMD_NAV_TAKEOFF: self._takeoff,
            R.MAV_CMD_NAV_LAND: lambda c: _commander(self._ep.commander.land()),
            R.MAV_CMD_NAV_RETURN_TO_LAUNCH: lambda c: _commander(self._ep.commander.return_to_launch()),
            R.MAV_CMD_MISSION_START: lambda c: self._ep.missions.start(c.p1, c.p2),
            R.MAV_CMD_DO_SET_MISSION_CURRENT: lambda c: self._ep.missions.set_current_command(c.p1, c.p2),
            R.MAV_CMD_DO_SET_MODE: self._set_mode,
            R.MAV_CMD_DO_SET_STANDARD_MODE: self._set_standard_mode,
            R.MAV_CMD_DO_REPOSITION: self._reposition,
            R.MAV_CMD_DO_ORBIT: self._orbit,
            R.MAV_CMD_DO_CHANGE_SPEED: self._change_speed,
            R.MAV_CMD_DO_SET_HOME: self._set_home,
            R.MAV_CMD_DO_FENCE_ENABLE: self._fence_enable,
            R.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            R.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_message_interval,
            R.MAV_CMD_GET_MESSAGE_INTERVAL: self._get_message_interval,
            R.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._capabilities,
            R.MAV_CMD_GET_HOME_POSITION: lambda c: self._one_shot(R.MAVLINK_MSG_ID_HOME_POSITION, 0),
            R.MAV_CMD_PREFLIGHT_STORAGE: self._storage,
            R.MAV_CMD_PREFLIGHT_CALIBRATION: lambda c: self._calibration(self._ep.calibration.preflight, c),
            R.MAV_CMD_DO_START_MAG_CAL: lambda c: self._calibration(self._ep.calibration.start_mag, c),
            R.MAV_CMD_DO_ACCEPT_MAG_CAL: lambda c: self._calibration(self._ep.calibration.accept_mag, c),
            R.MAV_CMD_DO_CANCEL_MAG_CAL: lambda c: self._calibration(self._ep.calibration.cancel_mag, c),
            R.MAV_CMD_DO_SEND_BANNER: self._banner,
            R.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: self._reboot,
            R.MAV_CMD_INJECT_FAILURE: self._inject_failure,
        }

    # --- entry ---------------------------------------------------------------------
    def handle(self, msg, sender, now_us: int) -> None:
        self._now_us = now_us
        cmd = cmd_from_message(msg)
        key = (sender.peer, sender.sysid, sender.compid, cmd.command)
        prev = self._recent.get(key)
        if (prev is not None and cmd.frame is None and cmd.confirmation > prev[1].confirmation
                and _same_params(cmd, prev[1]) and 0 <= now_us - prev[0] < RETRANSMIT_WINDOW_US):
            self._recent[key] = (prev[0], cmd, prev[2])
            self._ack(cmd.command, prev[2].result, sender)     # same answer, not re-executed
            return
        try:
            handler = self._handlers.get(cmd.command)
            outcome = handler(cmd) if handler else Outcome(UNSUPPORTED)
        except NotImplementedError:            # a vehicle without the feature (api.py)
            outcome = Outcome(UNSUPPORTED)
        except (ValueError, OverflowError):    # e.g. int(NaN): a bad parameter
            outcome = Outcome(DENIED, f"command {cmd.command}: bad parameter")
        except Exception as exc:                      # noqa: BLE001 - still one ACK, never silence
            self._ep.handler_errors += 1
            self._ep.last_handler_error = exc
            outcome = Outcome(FAILED, f"command {cmd.command} failed: {type(exc).__name__}")
        self._remember(key, now_us, cmd, outcome)
        self._ack(cmd.command, outcome.result, sender)
        if outcome.reason:
            sev = outcome.severity if outcome.severity is not None else (
                SEVERITY_INFO if outcome.result == ACCEPTED else SEVERITY_WARNING)
            self._ep.outbox.statustext(outcome.reason, sev, now_us=now_us)
        for m in outcome.follow:
            self._ep.outbox.add(m, sender.peer)
        for m in outcome.broadcast:
            self._ep.outbox.add(m)

    def _ack(self, command: int, result: int, sender) -> None:
        self._ep.outbox.add(mavlink.MAVLink_command_ack_message(
            command, result, 0, 0, sender.sysid, sender.compid), sender.peer)

    def _remember(self, key, now_us: int, cmd: Cmd, outcome: Outcome) -> None:
        if len(self._recent) > 256:             # bounded: forget answers past the window
            self._recent = {k: v for k, v in self._recent.items()
                            if 0 <= now_us - v[0] < RETRANSMIT_WINDOW_US}
        self._recent[key] = (now_us, cmd, outcome)

    def forget_peer(self, peer) -> None:
        self._recent = {k: v for k, v in self._recent.items() if k[0] != peer}

    # --- arming, flight --------------------------------------------------------------
    def _arm_disarm(self, c: Cmd) -> Outcome:
        """Refusals in the profile's words and codes (personality.py): ArduCopter answers
        FAILED with "Arm: ...", PX4 TEMPORARILY_REJECTED with "Arming denied: ..."."""
        force = c.p2 in FORCE_CODES
        voice = self._ep.personality
        if c.p1 == 1.0:
            reason = self._ep.commander.arm(force=force)
            return OK if reason is None else _refusal(voice.arm_refused(reason))
        if c.p1 == 0.0:
            reason = self._ep.commander.disarm(force=force)
            return OK if reason is None else _refusal(voice.disarm_refused(reason))
        return Outcome(DENIED, "arm/disarm: param1 must be 1 or 0")

    def _takeoff(self, c: Cmd) -> Outcome:
        alt = c.p7
        if math.isinf(alt):
            return Outcome(DENIED, "take-off altitude not finite")
        voice = self._ep.personality
        if math.isnan(alt) or alt == 0.0:            # MAVSDK's NaN, MAVProxy's 0: the parameter
            reason = self._ep.commander.takeoff(None)
            return OK if reason is None else _refusal(voice.takeoff_refused(reason))
        amsl = c.frame in GLOBAL_AMSL or (c.frame is None and self._ep.identity.profile == "px4")
        if amsl:
            alt -= self._ep.commander.status().home_alt_m
        if not 0.0 < alt <= 10_000.0:
            return Outcome(DENIED, f"take-off altitude {alt:.1f} m above home refused")
        reason = self._ep.commander.takeoff(alt)
        return OK if reason is None else _refusal(voice.takeoff_refused(reason))

    def _set_mode(self, c: Cmd) -> Outcome:
        if not math.isfinite(c.p1) or not int(c.p1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return Outcome(DENIED, "set mode: only custom modes are supported")
        if not math.isfinite(c.p2) or c.p2 < 0:
            return Outcome(DENIED, "set mode: bad custom mode")
        sub = int(c.p3) if math.isfinite(c.p3) and c.p3 >= 0 else 0
        return self._ep.change_mode(int(c.p2), sub if self._ep.identity.profile == "px4" else None)

    def _set_standard_mode(self, c: Cmd) -> Outcome:
        if not math.isfinite(c.p1):
            return Outcome(DENIED, "standard mode not given")
        mode, reason = self._ep.identity.decode_standard_mode(int(c.p1), self._ep.commander.status().mode)
        if mode is None:
            return Outcome(DENIED, reason)
        return _commander(self._ep.commander.set_mode(mode))

    def _reposition(self, c: Cmd) -> Outcome:
        if c.frame is not None and c.frame not in GLOBAL_AMSL + GLOBAL_REL:
            return Outcome(DENIED, f"reposition: frame {c.frame} not supported")
        bad = _infinite(c, "p1", "p4", "p5", "p6", "p7")    # NaN: default speed, yaw, here
        if bad:
            return Outcome(DENIED, f"reposition: {bad} not finite")
        c = self._px4_amsl(c)
        status = self._ep.commander.status()
        pos = global_target(c, status)
        if any(math.isfinite(v) and abs(v) > 100_000.0 for v in pos):
            return Outcome(DENIED, "reposition target too far")
        # param4 yaw: radians in PX4 (Navigator: position_setpoint yaw; MAVSDK's goto_location
        # sends to_rad_from_deg(yaw_deg)); ArduCopter ignores it (GCS_MAVLink_Copter.cpp
        # handle_command_int_do_reposition: set_destination(loc, false, 0, ...), no yaw)
        yaw = c.p4 if (self._ep.identity.profile == "px4" and math.isfinite(c.p4)) else None
        if math.isfinite(c.p1) and c.p1 > 0:
            reason = self._ep.commander.set_speed(c.p1, None)
            if reason:
                return Outcome(REJECTED, reason)
        return _commander(self._ep.commander.reposition(pos, yaw))

    def _px4_amsl(self, c: Cmd) -> Cmd:
        """px4: a COMMAND_INT's z is AMSL whatever its frame says (module docstring)."""
        if self._ep.identity.profile == "px4" and c.frame in GLOBAL_REL:
            return c._replace(frame=R.MAV_FRAME_GLOBAL_INT)
        return c

    def _orbit(self, c: Cmd) -> Outcome:
        """MAV_CMD_DO_ORBIT, PX4's Orbit (Commander.cpp -> FlightTaskOrbit): p1 radius [m,
        positive clockwise], p2 tangential speed [m/s; NaN: 1 m/s], p3 yaw behaviour
        (ORBIT_YAW_BEHAVIOUR; NaN: front to the centre; 5, UNCHANGED: as flown), p5/p6 the
        centre (NaN: here), p7 its altitude (AMSL whatever the frame, as PX4 reads it; NaN:
        the current one).  ArduCopter has no DO_ORBIT: its CIRCLE mode (7) circles at
        CIRCLE_RADIUS_M, entered as any mode."""
        if self._ep.identity.profile != "px4":
            return Outcome(UNSUPPORTED)
        if c.frame is not None and c.frame not in GLOBAL_AMSL + GLOBAL_REL:
            return Outcome(DENIED, f"orbit: frame {c.frame} not supported")
        c = self._px4_amsl(c)
        r = c.p1
        if not (math.isfinite(r) and 1.0 <= abs(r) <= 1000.0):
            return Outcome(DENIED, "orbit: radius must be 1..1000 m")
        speed = c.p2 if math.isfinite(c.p2) else None
        if speed is not None and not 0.0 < abs(speed) <= 100.0:
            return Outcome(DENIED, "orbit: bad velocity")
        bad = _infinite(c, "p3", "p5", "p6", "p7")          # NaN: front to centre, here
        if bad:
            return Outcome(DENIED, f"orbit: {bad} not finite")
        if math.isfinite(c.p3) and not 0 <= c.p3 <= 5:
            return Outcome(DENIED, "orbit: bad yaw behaviour")
        yaw = round(c.p3) if math.isfinite(c.p3) else 0
        if yaw == R.ORBIT_YAW_BEHAVIOUR_UNCHANGED:
            yaw = None                   # the commander keeps the current one (FlightTaskOrbit)
        status = self._ep.commander.status()
        n, e, d = global_target(c, status)
        centre = (n, e) if math.isfinite(n) and math.isfinite(e) else None
        if centre is not None and math.hypot(*centre) > 100_000.0:
            return Outcome(DENIED, "orbit: centre too far")
        down = d if math.isfinite(d) else None
        if speed is not None and speed < 0:            # a negative speed turns the other way
            r, speed = -r, -speed
        return _commander(self._ep.commander.orbit(centre, r, speed, yaw, down))

    def _change_speed(self, c: Cmd) -> Outcome:
        kind, speed = c.p1, c.p2
        if not math.isfinite(speed):          # the spec's markers are -1 and -2, not NaN
            return Outcome(DENIED, "change speed: speed not finite")
        if math.isinf(kind):
            return Outcome(DENIED, "change speed: speed type not finite")
        if speed < 0:                                       # -1: no change, -2: default
            return OK
        if speed > 100.0:
            return Outcome(DENIED, f"speed {speed:g} m/s refused")
        if kind in (0.0, 1.0) or not math.isfinite(kind):
            return _commander(self._ep.commander.set_speed(speed, None))
        if kind in (2.0, 3.0):
            return _commander(self._ep.commander.set_speed(None, speed))
        return Outcome(DENIED, f"speed type {kind:g} not supported")

    def _set_home(self, c: Cmd) -> Outcome:
        status = self._ep.commander.status()
        if c.p1 == 1.0:
            return self._home_moved(self._ep.commander.set_home_current())
        lat, lon, alt = c.p5, c.p6, c.p7
        if not (math.isfinite(lat) and math.isfinite(lon) and math.isfinite(alt)
                and abs(lat) <= 90.0 and abs(lon) <= 180.0 and abs(alt) < 20_000.0):
            return Outcome(DENIED, "set home: bad latitude, longitude or altitude")
        if c.frame in GLOBAL_REL:
            alt += status.home_alt_m
        return self._home_moved(self._ep.commander.set_home(lat, lon, alt))

    def _home_moved(self, reason: str | None) -> Outcome:
        """Accepted: every client sees the new home at once (as ArduPilot sends it)."""
        if reason is not None:
            return Outcome(REJECTED, reason)
        home = self._ep.one_shot(R.MAVLINK_MSG_ID_HOME_POSITION) or ()
        return Outcome(ACCEPTED, broadcast=tuple(home))

    def _fence_enable(self, c: Cmd) -> Outcome:
        """param1 1 on, 0 off (sets FENCE_ENABLE); ArduPilot's 2 (floor only) has no floor here."""
        if c.p1 not in (0.0, 1.0):
            return Outcome(DENIED, "fence enable: param1 must be 0 or 1")
        reason = self._ep.commander.fence_enable(c.p1 == 1.0)
        return Outcome(ACCEPTED, "Fence enabled" if c.p1 == 1.0 else "Fence disabled") if reason is None \
            else Outcome(REJECTED, reason)

    # --- requests ------------------------------------------------------------------
    def _one_shot(self, msg_id: int, param2: float) -> Outcome:
        msgs = self._ep.one_shot(msg_id, param2)
        if msgs is None:
            # ground stations probe for optional messages at connect: say so, quietly
            return Outcome(DENIED, f"message {msg_id} not available", severity=SEVERITY_DEBUG)
        return Outcome(ACCEPTED, None, tuple(msgs))

    def _request_message(self, c: Cmd) -> Outcome:
        if not math.isfinite(c.p1) or c.p1 < 0:
            return Outcome(DENIED, "request message: bad message id")
        return self._one_shot(int(c.p1), c.p2)

    def _capabilities(self, c: Cmd) -> Outcome:
        return self._one_shot(R.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0)

    def _set_message_interval(self, c: Cmd) -> Outcome:
        if not math.isfinite(c.p1) or not math.isfinite(c.p2):
            return Outcome(DENIED, "message interval: bad parameters")
        reason = self._ep.streams.set_message_interval(int(c.p1), c.p2)
        return OK if reason is None else Outcome(DENIED, reason)

    def _get_message_interval(self, c: Cmd) -> Outcome:
        if not (math.isfinite(c.p1) and 0 <= c.p1 <= 0xFFFF):   # MESSAGE_INTERVAL's id is uint16
            return Outcome(DENIED, "message interval: bad message id")
        interval = self._ep.streams.interval_us(int(c.p1))
        value = 0 if interval is None else (interval if interval > 0 else -1)
        return Outcome(ACCEPTED, None, (mavlink.MAVLink_message_interval_message(int(c.p1), value),))

    # --- calibration, banner -----------------------------------------------------------
    def _calibration(self, step, c: Cmd) -> Outcome:
        result, text, severity = step(c, self._now_us)
        return Outcome(result, text, severity=severity)

    def _banner(self, c: Cmd) -> Outcome:
        """MAV_CMD_DO_SEND_BANNER: ArduPilot's version banner (GCS_MAVLINK::send_banner:
        the firmware string, then the frame); PX4 does not implement the command."""
        if self._ep.identity.profile != "ardupilot":
            return Outcome(UNSUPPORTED)
        for text in self._ep.banner():
            self._ep.outbox.statustext(text, SEVERITY_INFO, now_us=self._now_us)
        return OK

    # --- storage, reboot -------------------------------------------------------------
    def _storage(self, c: Cmd) -> Outcome:
        action = c.p1
        if action == R.PARAM_WRITE_PERSISTENT:
            return self._call(self._save, "save parameters")
        if action == R.PARAM_READ_PERSISTENT:
            return self._call(self._load, "load parameters")
        if action in (R.PARAM_RESET_FACTORY_DEFAULT, R.PARAM_RESET_ALL_DEFAULT):
            try:
                self._ep.params.reset_defaults()
            except ParamError as exc:
                return Outcome(FAILED, f"reset parameters: {exc}")
            if self._save is not None:
                return self._call(self._save, "save parameters")
            return Outcome(ACCEPTED, "parameters reset to defaults")
        if action == R.PARAM_RESET_SENSOR_DEFAULT:
            return OK        # no sensor calibration to reset; mission storage untouched
        return Outcome(DENIED, f"storage action {action:g} not supported")

    @staticmethod
    def _call(fn, what: str) -> Outcome:
        if fn is None:
            return Outcome(DENIED, f"{what}: no parameter file")
        try:
            reason = fn()
        except OSError as exc:
            return Outcome(FAILED, f"{what}: {exc}")
        return OK if not reason else Outcome(FAILED, f"{what}: {reason}")

    def _inject_failure(self, c: Cmd) -> Outcome:
        """MAV_CMD_INJECT_FAILURE (param1 unit, param2 type, param3 instance, rounded as PX4
        does: int(p + 0.5)).  px4: DENIED without a text while SYS_FAILURE_EN is 0
        (mavlink_receiver.cpp), else the simulator's answer (mavquad/sim/failures.py:
        ACCEPTED or UNSUPPORTED as PX4 SITL's handlers; where PX4 would send no ACK at
        all, for a unit nobody handles, mavquad answers UNSUPPORTED with the reason).
        ardupilot: UNSUPPORTED (ArduPilot has no handler; its SIM_* parameters do this)."""
        if self._ep.identity.profile != "px4":
            return Outcome(UNSUPPORTED)
        if not self._ep.params["SYS_FAILURE_EN"]:
            return Outcome(DENIED)
        bad = _infinite(c, "p1", "p2", "p3")
        if bad or not all(math.isfinite(v) for v in (c.p1, c.p2, c.p3)):
            return Outcome(DENIED, f"failure injection: {bad or 'unit, type and instance'} not finite")
        injector = self._ep.failures
        if injector is None:
            return Outcome(UNSUPPORTED, "failure injection: no simulator attached")
        result, reason = injector.inject(int(c.p1 + 0.5), int(c.p2 + 0.5), int(c.p3 + 0.5))
        return Outcome(result, reason)

    def _reboot(self, c: Cmd) -> Outcome:
        action = c.p1
        if action == 1.0:
            reason = self._ep.commander.reboot()
            if reason is None:
                self._ep.rebooted()
                return Outcome(ACCEPTED, "rebooting")
            return Outcome(REJECTED, reason)
        if math.isinf(action):
            return Outcome(DENIED, "reboot: param1 not finite")
        if action == 0.0 or math.isnan(action):
            return OK        # nothing asked of the autopilot (param2 is the companion)
        return Outcome(UNSUPPORTED)
