"""The vehicle's MAVLink endpoint: decoded messages in, messages to send out.

It never touches a socket (transports do) and never flies (the commander does, through
firmware_sim.commander.api.CommanderAPI, in NED/FRD and SI; every member it uses is declared
there and called directly).  A host reaches it through firmware_sim.autopilot.Autopilot,
which forwards, from the host's one loop:

    endpoint.handle(msg, peer, now_us)   # each decoded message; peer: the transport's id
    endpoint.poll(now_us)                # -> [(message, peer or None = every peer)]
    endpoint.count_comm_error(n)         # packets the transport dropped (bad CRC, garbage)
    endpoint.peer_gone(peer)             # a client went away

Messages come back as pymavlink `all`-dialect objects, not yet packed: the transport packs
them with its own MAVLink(srcSystem=sysid, srcComponent=1) instance, MAVLink 2.  All times
are vehicle time [us] passed in; nothing here reads a clock.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim import frames
from firmware_sim.commander.api import CommanderAPI, LeadReport
from firmware_sim.params import ParamStore
from firmware_sim.mavlink.ftp import FileSource, FtpServer, build_tree
from firmware_sim.mavlink import telemetry
from firmware_sim.mavlink.calibration import Calibration
from firmware_sim.mavlink.profile_params import PROFILE_PARAMS
from firmware_sim.mavlink.commands import ACCEPTED, DENIED, REJECTED, Commands, Outcome
from firmware_sim.mavlink.guided_item import guided_item
from firmware_sim.mavlink import extra_messages
from firmware_sim.mavlink.log_transfer import LogTransfer
from firmware_sim.mavlink.shell import Shell
from firmware_sim.mavlink.identity import Identity
from firmware_sim.mavlink.missions import Missions
from firmware_sim.mavlink.outbox import SEVERITY_CRITICAL, SEVERITY_ERROR, SEVERITY_WARNING, Outbox
from firmware_sim.mavlink.params_protocol import ParamProtocol, capability as params_capability
from firmware_sim.mavlink.setpoints import Setpoints
from firmware_sim.mavlink.streams import StreamScheduler, sent_by

STATE_CHECK_US = 10_000        # arming/mode changes made by the firmware itself show this fast
NEVER = 2 ** 62

# (and the profile's parameter encoding: params_protocol.capability).  Both autopilots set
# MISSION_FLOAT, PARAM_FLOAT and MISSION_RALLY too (ArduCopter GCS_MAVLink_Copter.cpp
# capabilities(), GCS_Common.cpp; PX4 mavlink_main.cpp send_autopilot_capabilities): DroneKit's
# own suite checks mission_float, QGC offers rally points only with MISSION_RALLY.
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_FTP        # ftp/ (ArduPilot and PX4 both set it)
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)
# Version numbers clients parse (QGC warns below ArduCopter 4.0; MAVSDK logs PX4's).
SW_VERSION = {"ardupilot": (4, 5, 7), "px4": (1, 15, 0)}
UID_BASE = int.from_bytes(b"mavquad\x00", "big")


class Sender(NamedTuple):
    peer: object          # the transport's id for the client
    sysid: int
    compid: int


class MavlinkEndpoint:
    def __init__(self, commander: CommanderAPI, params: ParamStore, *, sysid: int = 1, profile: str = "ardupilot",
                 save_params: Callable[[], str | None] | None = None,
                 load_params: Callable[[], str | None] | None = None,
                 setup_signing: Callable[[bytes, int], None] | None = None,
                 log_files: FileSource | None = None, failures=None):
        """`commander` implements CommanderAPI; `params` the one parameter store (with
        param_defs.MAVLINK_PARAMS added for the stream rates; defaults apply without them).
        `save_params()` / `load_params()` serve PREFLIGHT_STORAGE (None or a reason);
        `setup_signing(key, initial_timestamp)` is called for a SETUP_SIGNING addressed to us.
        `log_files`: the host's log directory, shown read-only over MAVLink FTP.
        `failures`: the simulator's failure injector (`inject(unit, type, instance)` ->
        (MAV_RESULT, reason)) for MAV_CMD_INJECT_FAILURE, or None.
        """
        self.commander = commander
        self.failures = failures
        self.params = params
        self.identity = Identity(sysid, profile)
        missing = [d for d in PROFILE_PARAMS[profile] if d.name not in params]
        if missing:                                # the autopilot's own names (profile_params.py)
            params.add(missing)
        self.personality = self.identity.personality
        self.outbox = Outbox()
        self.streams = StreamScheduler(params, profile)
        self.param_protocol = ParamProtocol(params, profile, self.outbox)
        self.missions = Missions(self.outbox, commander, profile)
        self.commands = Commands(self, save_params=save_params, load_params=load_params)
        self.setpoints = Setpoints(commander, self.outbox, params, profile)
        self.calibration = Calibration(self.outbox, commander, profile, params)
        self.ftp = FtpServer(build_tree(profile, self.param_protocol.wire_values, commander.mission,
                                        log_files, set_params=self._upload_params,
                                        mission_items=self._mission_items), profile)
        # px4: the log download protocol over the same directory, and the MAVLink shell
        self.log_transfer = LogTransfer(log_files, self.outbox) if profile == "px4" else None
        self.shell = Shell(self.param_protocol, SW_VERSION[profile]) if profile == "px4" else None
        self.tunes: list[tuple[int, str]] = []    # (format, tune) played, the last TUNES_KEPT
        self._setup_signing = setup_signing
        self._next_state_check_us = 0
        self._next_prearm_report_us = self.personality.PREARM_REPORT_PERIOD_US
        self._shown_state: tuple | None = None
        self._full_check = True
        self._last_cheap = None
        self._next_wake_us = 0
        # comm counters: totals, and a window per SYS_STATUS for drop_rate_comm
        self.errors_comm = 0
        self.received = 0
        self._window_errors = 0
        self._window_received = 0
        # diagnostics for tests and logs: messages ignored as not for us, handler faults
        self.ignored_not_for_us = 0
        self.handler_errors = 0
        self.build_errors = 0
        self.last_handler_error: BaseException | None = None
        self._dispatch = {
            "COMMAND_LONG": self._on_command, "COMMAND_INT": self._on_command,
            "PARAM_REQUEST_LIST": self._on_param_request_list,
            "PARAM_REQUEST_READ": self._on_param_request_read,
            "PARAM_SET": self._on_param_set,
            "FILE_TRANSFER_PROTOCOL": self._on_ftp,
            "SET_POSITION_TARGET_LOCAL_NED": self._on_position_target,
            "SET_POSITION_TARGET_GLOBAL_INT": self._on_position_target,
            "SET_ATTITUDE_TARGET": self._on_attitude_target,
            "MANUAL_CONTROL": self._on_manual_control,
            "RC_CHANNELS_OVERRIDE": self._on_rc_override,
            "SET_MODE": self._on_set_mode,
            "REQUEST_DATA_STREAM": self._on_request_data_stream,
            "PING": self._on_ping,
            "TIMESYNC": self._on_timesync,
            "SETUP_SIGNING": self._on_setup_signing,
            "HEARTBEAT": self._on_heartbeat,
            "FOLLOW_TARGET": self._on_follow_target,
            "GLOBAL_POSITION_INT": self._on_global_position_int,
            "PLAY_TUNE": self._on_play_tune,
            "PLAY_TUNE_V2": self._on_play_tune,
        }
        if profile == "px4":
            self._dispatch.update({
                "SERIAL_CONTROL": self._on_serial_control,
                "LOG_REQUEST_LIST": self._on_log_request,
                "LOG_REQUEST_DATA": self._on_log_request,
                "LOG_REQUEST_END": self._on_log_request,
                "LOG_ERASE": self._on_log_request,
            })
        for kind in Missions.MESSAGE_TYPES:
            self._dispatch[kind] = self._on_mission
        self._builders = {
            mavlink.MAVLINK_MSG_ID_HEARTBEAT: self.identity.heartbeat,
            mavlink.MAVLINK_MSG_ID_SYS_STATUS: self._sys_status,
            mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: telemetry.gps_raw_int,
            mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: self.missions.mission_current,
            mavlink.MAVLINK_MSG_ID_ATTITUDE: telemetry.attitude,
            mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: telemetry.attitude_quaternion,
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: telemetry.local_position_ned,
            mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: telemetry.global_position_int,
            mavlink.MAVLINK_MSG_ID_VFR_HUD: telemetry.vfr_hud,
            mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: telemetry.extended_sys_state,
            mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: telemetry.battery_status,
            mavlink.MAVLINK_MSG_ID_HOME_POSITION: telemetry.home_position,
            mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: telemetry.servo_output_raw,
            mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: telemetry.attitude_target,
            mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: telemetry.position_target_local_ned,
            mavlink.MAVLINK_MSG_ID_HIGHRES_IMU: telemetry.highres_imu,
            mavlink.MAVLINK_MSG_ID_RAW_IMU: telemetry.raw_imu,
            mavlink.MAVLINK_MSG_ID_SCALED_IMU: telemetry.scaled_imu,
            mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE: telemetry.scaled_pressure,
            mavlink.MAVLINK_MSG_ID_CURRENT_MODE: self.identity.current_mode,
            mavlink.MAVLINK_MSG_ID_FENCE_STATUS: telemetry.fence_status,
            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self._autopilot_version,
            mavlink.MAVLINK_MSG_ID_RC_CHANNELS: lambda s: self.setpoints.rc_channels(s.t_us),
            mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: telemetry.ekf_status_report,
            mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: telemetry.estimator_status,
        }
        # what this profile's autopilot never sends (streams.py StreamDef.profiles, on_request)
        self._builders = {i: b for i, b in self._builders.items() if sent_by(i, profile)}

    @property
    def sysid(self) -> int:
        return self.identity.sysid

    @property
    def compid(self) -> int:
        return self.identity.compid

    # --- the interface ---------------------------------------------------------------
    def handle(self, msg, peer, now_us: int) -> None:
        """One decoded message from `peer`. Never raises for bad input."""
        kind = msg.get_type()
        if kind.startswith("UNKNOWN") or kind == "BAD_DATA":
            self.count_comm_error()               # pymavlink's unchecked unknown ids
            return
        self.received += 1
        self._window_received += 1
        sender = Sender(peer, msg.get_srcSystem(), msg.get_srcComponent())
        if sender.sysid == self.identity.sysid and sender.compid == self.identity.compid:
            return                                # our own packet echoed back
        handler = self._dispatch.get(kind)
        if handler is None:
            return                                # heartbeats of stations, telemetry, ...
        try:
            handler(msg, sender, now_us)
        except Exception as exc:                  # noqa: BLE001 - bad input never stops the loop
            self.handler_errors += 1
            self.last_handler_error = exc
            self.outbox.refusal(f"internal error on {kind}: {type(exc).__name__}", SEVERITY_ERROR,
                                peer=peer, now_us=now_us)
        self._next_wake_us = 0

    def poll(self, now_us: int) -> list[tuple[object, object | None]]:
        """Messages to send now: (message, peer) with peer None meaning every peer."""
        if now_us < self._next_wake_us and not self.outbox:
            return []
        status = None
        out = self.outbox.take()
        if now_us >= self._next_state_check_us:
            status = self._check_state(now_us, out)
        due = self.streams.due(now_us)
        if due:
            if status is None:
                status = self._status()
            for msg_id in due:
                msg = self._build(msg_id, status)
                if msg is not None:
                    out.append((msg, None))
        out.extend(self.param_protocol.poll(now_us))
        out.extend(self.missions.poll(now_us))
        out.extend(self.calibration.poll(now_us))
        busy = False
        if self.log_transfer is not None:
            out.extend(self.log_transfer.poll())
            out.extend(self.shell.poll())
            busy = self.log_transfer.busy or self.shell.busy
        out.extend(self.outbox.take())            # STATUSTEXTs queued while building
        self._next_wake_us = min(self.streams.next_wake_us, self._next_state_check_us,
                                 self.param_protocol.next_wake_us(now_us), self.missions.next_wake_us,
                                 self.calibration.next_wake_us, now_us if busy else NEVER)
        return out

    def _check_state(self, now_us: int, out: list):
        """Relay the commander's texts; an extra HEARTBEAT (and CURRENT_MODE) right after an
        arming or mode change.  Between commands the commander's `armed` and `mode` are
        checked, without building a whole status snapshot."""
        self._next_state_check_us = now_us + STATE_CHECK_US
        commander = self.commander
        self._relay_texts(now_us)
        if self.personality.ardupilot and now_us >= self._next_prearm_report_us:
            # AP_Arming::update(): a failing pre-arm check is reported every 30 s while disarmed
            self._next_prearm_report_us = now_us + self.personality.PREARM_REPORT_PERIOD_US
            reason = None if commander.armed else commander.prearm_reason()
            if reason:
                self.outbox.statustext(self.personality.prearm_report(reason), SEVERITY_CRITICAL,
                                       now_us=now_us)
        if not self._full_check:
            cheap = (commander.armed, commander.mode)
            if cheap == self._last_cheap:
                return None
            self._last_cheap = cheap
        self._full_check = False
        status = self._status()
        shown = (status.armed, self.identity.custom_mode(status))
        if shown != self._shown_state:
            if self._shown_state is not None:
                out.append((self.identity.heartbeat(status), None))
                out.append((self.identity.current_mode(status), None))
                if shown[0] != self._shown_state[0]:       # home is set again at arming
                    home = self._build(mavlink.MAVLINK_MSG_ID_HOME_POSITION, status)
                    if home is not None:
                        out.append((home, None))
            self._shown_state = shown
        return status

    def _relay_texts(self, now_us: int = 0) -> None:
        """The commander's queued texts, as STATUSTEXTs."""
        for severity, text in self.commander.pop_messages():
            self.outbox.statustext(text, severity, now_us=now_us)

    def count_comm_error(self, n: int = 1) -> None:
        """The transport dropped `n` packets (bad CRC, garbage, truncated, unknown id)."""
        if n > 0:
            self.errors_comm += n
            self._window_errors += n

    def peer_gone(self, peer) -> None:
        self.param_protocol.peer_gone(peer)
        self.commands.forget_peer(peer)
        self.ftp.forget(peer)

    # --- for the command handlers -----------------------------------------------------
    def change_mode(self, custom_mode: int, sub_mode: int | None = None) -> Outcome:
        status = self.commander.status()
        mode, reason = self.identity.decode_mode(custom_mode, status.mode, sub_mode,
                                                 shown=self.identity.custom_mode(status))
        voice = self.personality
        if mode is None:
            if voice.ardupilot:
                r = voice.unknown_mode(custom_mode)
                return Outcome(r.result, r.text, severity=r.severity)
            return Outcome(DENIED, reason)
        reason = self.commander.set_mode(mode)
        if reason is None:
            return Outcome(ACCEPTED)
        self._relay_texts()             # what the refusing mode said comes first (ModeFollow::init)
        r = voice.mode_refused(mode, reason)
        return Outcome(r.result, r.text, severity=r.severity)

    def one_shot(self, msg_id: int, param2: float = 0.0) -> list | None:
        """REQUEST_MESSAGE: the message(s), or None when not available."""
        if msg_id == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:
            index = int(param2) if math.isfinite(param2) and param2 > 0 else 0
            return self.identity.available_modes(index) or None
        if msg_id not in self._builders:
            return None
        msg = self._build(msg_id, self._status())
        return None if msg is None else [msg]

    def banner(self) -> list[str]:
        """ArduPilot's version banner: "ArduCopter V4.5.7 (mavquad)", "Frame: QUAD/PLUS"
        (AP_Vehicle's fw string and AP_MotorsMatrix's frame string; the paper's '+' frame)."""
        major, minor, patch = SW_VERSION[self.identity.profile]
        return [f"ArduCopter V{major}.{minor}.{patch} (mavquad)", "Frame: QUAD/PLUS"]

    def rebooted(self) -> None:
        """The commander reset the vehicle: streams back to their parameter rates."""
        self.streams.reset()
        self._force_state_check()

    def _force_state_check(self) -> None:
        self._next_state_check_us = 0
        self._full_check = True

    # --- builders ------------------------------------------------------------------
    def _status(self):
        return telemetry.sanitized(self.commander.status())

    def _build(self, msg_id: int, status):
        """The message, or None (nothing to say, or a snapshot it cannot be built from,
        e.g. an infinite angle from a diverged estimate: telemetry never stops the loop)."""
        builder = self._builders.get(msg_id)
        if builder is None:
            return None                           # not sent by this profile's autopilot
        try:
            return builder(status)
        except (ValueError, OverflowError, ZeroDivisionError) as exc:
            self.build_errors += 1
            self.last_handler_error = exc
            return None

    def _prearm_ok(self) -> bool:
        """SYS_STATUS's PREARM_CHECK health: the commander's prearm_reason()."""
        return self.commander.prearm_reason() is None

    def _sys_status(self, status):
        total = self._window_received + self._window_errors
        drop = int(round(10000.0 * self._window_errors / total)) if total else 0
        self._window_received = self._window_errors = 0
        return telemetry.sys_status(status, self._prearm_ok(), drop, self.errors_comm)

    def _autopilot_version(self, status):
        major, minor, patch = SW_VERSION[self.identity.profile]
        version = major << 24 | minor << 16 | patch << 8 | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL
        return mavlink.MAVLink_autopilot_version_message(
            CAPABILITIES | params_capability(self.identity.profile)
            | (mavlink.MAV_PROTOCOL_CAPABILITY_COMPASS_CALIBRATION if self.personality.ardupilot else 0),
            version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
            UID_BASE + self.identity.sysid)

    # --- handlers --------------------------------------------------------------------
    def _for_us(self, msg, system_field: str = "target_system",
                component_field: str | None = "target_component") -> bool:
        comp = getattr(msg, component_field) if component_field else None
        if self.identity.targets_us(getattr(msg, system_field), comp):
            return True
        self.ignored_not_for_us += 1
        return False

    def _on_command(self, msg, sender, now_us):
        if self._for_us(msg):
            self.commands.handle(msg, sender, now_us)
            self._force_state_check()           # show a mode/arming change at once

    def _on_param_request_list(self, msg, sender, now_us):
        if self._for_us(msg):
            self.param_protocol.request_list(sender)

    def _on_param_request_read(self, msg, sender, now_us):
        if self._for_us(msg):
            self.param_protocol.request_read(msg, sender)

    def _on_param_set(self, msg, sender, now_us):
        if self._for_us(msg):
            self.param_protocol.set(msg, sender, now_us)

    def _on_ftp(self, msg, sender, now_us):
        if self._for_us(msg):
            for payload in self.ftp.handle(bytes(bytearray(msg.payload)), sender, now_us):
                self.outbox.add(mavlink.MAVLink_file_transfer_protocol_message(
                    0, sender.sysid, sender.compid, list(payload)), sender.peer)

    def _mission_items(self, mission_type: int) -> list:
        """@MISSION/*.dat: the items a download returns, so seq 0 of the ardupilot mission
        is the current home, as Missions reads it (AP_Filesystem_Mission reads AP_Mission)."""
        items = list(self.commander.mission.items[mission_type])
        if mission_type == 0 and items and self.commander.mission.is_home_item(0):
            items[0] = self.missions.home_item()
        return items

    def _upload_params(self, entries: list[tuple[str, float]]) -> None:
        """An uploaded @PARAM/param.pck: every parameter it names, refusals said once."""
        refused = [r for r in (self.param_protocol.apply(n, v) for n, v in entries) if r]
        text = f"param.pck: {len(entries) - len(refused)} of {len(entries)} set"
        if refused:
            text += f"; refused {refused[0]}" + (f" and {len(refused) - 1} more" if len(refused) > 1 else "")
        self.outbox.statustext(text, SEVERITY_WARNING if refused else mavlink.MAV_SEVERITY_INFO)

    def _on_position_target(self, msg, sender, now_us):
        if self._for_us(msg):
            self.setpoints.position_target(msg, now_us)

    def _on_attitude_target(self, msg, sender, now_us):
        if self._for_us(msg):
            self.setpoints.attitude_target(msg, now_us)

    def _on_manual_control(self, msg, sender, now_us):
        if self._for_us(msg, "target", None):
            self.setpoints.manual_control(msg)

    def _on_follow_target(self, msg, sender, now_us):
        """FOLLOW_TARGET (MAVSDK's follow_me, QGC): the target's lat/lon [degE7], alt [m
        AMSL], vel [m/s NED]; est_capabilities bit 0 says the position is valid, bit 1 the
        velocity, bit 3 the attitude (ArduPilot takes the heading from its quaternion:
        AP_Follow::handle_follow_target_message)."""
        if not msg.est_capabilities & 1:
            return
        vel = tuple(float(v) for v in msg.vel) if msg.est_capabilities & 2 else (math.nan,) * 3
        heading = None
        if msg.est_capabilities & 8:
            try:
                heading = frames.ned_euler_from_quaternion(*msg.attitude_q)[2]
            except ValueError:
                # zero, not finite, or finite parts whose norm overflows (3e38 each) or
                # vanishes (1e-45): no usable attitude, the heading stays unknown
                # (found by tools/fuzz_mavlink.py: tests/fuzz_corpus/quaternion-*)
                heading = None
        self._lead_report("FOLLOW_TARGET", sender, msg.lat, msg.lon, float(msg.alt), vel, heading, None)

    def _on_global_position_int(self, msg, sender, now_us):
        """Another system's GLOBAL_POSITION_INT: a lead vehicle for ArduCopter's FOLLOW
        (AP_Follow::handle_global_position_int_message): lat/lon [degE7], alt and
        relative_alt [mm], vx/vy/vz [cm/s NED], hdg [cdeg; UINT16_MAX unknown]."""
        vel = (msg.vx * 0.01, msg.vy * 0.01, msg.vz * 0.01)
        heading = math.radians(msg.hdg * 0.01) if msg.hdg <= 36000 else None
        self._lead_report("GLOBAL_POSITION_INT", sender, msg.lat, msg.lon, msg.alt * 1e-3, vel, heading,
                          msg.relative_alt * 1e-3)

    def _lead_report(self, kind, sender, lat_e7, lon_e7, alt_m, vel, heading, above_home_m):
        """Both follow messages to the commander; a position of exactly 0, 0 (no fix) or off
        the globe is dropped, as AP_Follow drops lat = lon = 0.  ArduPilot skips our own
        system's, whatever the component (AP_Follow::should_handle_message); PX4 takes a
        FOLLOW_TARGET from its own companion computer too."""
        if lat_e7 == 0 and lon_e7 == 0:
            return
        if self.personality.ardupilot and sender.sysid == self.identity.sysid:
            return
        lat, lon = lat_e7 * 1e-7, lon_e7 * 1e-7
        if not (abs(lat) <= 90.0 and abs(lon) <= 180.0 and math.isfinite(alt_m) and abs(alt_m) < 20_000.0):
            return
        pos = frames.ned_from_global(lat, lon, alt_m, *telemetry.origin_of(self.commander.status()))
        self.commander.follow_target(LeadReport(kind, sender.sysid, pos, vel, heading, above_home_m))

    TUNES_KEPT = 16

    def _on_play_tune(self, msg, sender, now_us):
        """PLAY_TUNE (tune + tune2) and PLAY_TUNE_V2 (MAVSDK's Tune plugin): PX4 hands the
        string to its tune player (mavlink_receiver.cpp handle_message_play_tune_v2, no
        answer on the wire); mavquad has no buzzer, so it keeps the last TUNES_KEPT tunes
        (`endpoint.tunes`) and the host's log shows them."""
        if not self._for_us(msg):
            return
        if msg.get_type() == "PLAY_TUNE":
            fmt, tune = extra_messages.TUNE_FORMAT_QBASIC1_1, msg.tune + msg.tune2
        else:
            fmt, tune = int(msg.format), msg.tune
        self.tunes = (self.tunes + [(fmt, tune)])[-self.TUNES_KEPT:]

    def _on_serial_control(self, msg, sender, now_us):
        self.shell.handle(msg, sender)

    def _on_log_request(self, msg, sender, now_us):
        if not self._for_us(msg):
            return
        kind = msg.get_type()
        if kind == "LOG_REQUEST_LIST":
            self.log_transfer.request_list(msg, sender)
        elif kind == "LOG_REQUEST_DATA":
            self.log_transfer.request_data(msg, sender)
        elif kind == "LOG_REQUEST_END":
            self.log_transfer.request_end(msg, sender)
        else:
            self.outbox.refusal(self.log_transfer.erase(msg, sender), SEVERITY_WARNING,
                                peer=sender.peer, now_us=now_us)

    def _on_rc_override(self, msg, sender, now_us):
        if self._for_us(msg):
            self.setpoints.rc_override(msg, now_us)

    def _on_set_mode(self, msg, sender, now_us):
        if not self._for_us(msg, "target_system", None):
            return
        if not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            outcome = Outcome(DENIED, "set mode: only custom modes are supported")
        else:
            outcome = self.change_mode(msg.custom_mode)
        # ArduPilot answers SET_MODE with a COMMAND_ACK whose command is the message id
        self.outbox.add(mavlink.MAVLink_command_ack_message(
            mavlink.MAVLINK_MSG_ID_SET_MODE, outcome.result, 0, 0, sender.sysid, sender.compid),
            sender.peer)
        if outcome.reason:
            self.outbox.refusal(outcome.reason, SEVERITY_WARNING, peer=sender.peer, now_us=now_us)
        self._force_state_check()

    def _on_request_data_stream(self, msg, sender, now_us):
        if self._for_us(msg):
            self.streams.request_data_stream(msg.req_stream_id, msg.req_message_rate,
                                             bool(msg.start_stop))

    def _on_mission(self, msg, sender, now_us):
        if not self._for_us(msg):
            return
        if msg.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM") and msg.current in (2, 3):
            self._guided_item(msg, sender, now_us)
        else:
            self.missions.handle(msg, sender, now_us)

    def _guided_item(self, msg, sender, now_us):
        result, reason = guided_item(msg, self._status(), self.commander)
        self.outbox.add(mavlink.MAVLink_mission_ack_message(
            sender.sysid, sender.compid, result, msg.mission_type), sender.peer)
        if reason:
            self.outbox.refusal(reason, SEVERITY_WARNING, peer=sender.peer, now_us=now_us)
        self._force_state_check()

    def _on_heartbeat(self, msg, sender, now_us):
        """A ground station's heartbeat feeds the GCS-link failsafe (any sysid: MAVSDK is 245,
        QGC and MAVProxy 255); other vehicles' and companions' heartbeats do not count."""
        if msg.type == mavlink.MAV_TYPE_GCS:
            self.commander.gcs_heartbeat()

    def _on_ping(self, msg, sender, now_us):
        if msg.target_system == 0 and msg.target_component == 0:    # a request, not an answer
            self.outbox.add(mavlink.MAVLink_ping_message(
                msg.time_usec, msg.seq, sender.sysid, sender.compid), sender.peer)

    def _on_timesync(self, msg, sender, now_us):
        if msg.tc1 == 0:                                           # a request
            self.outbox.add(mavlink.MAVLink_timesync_message(now_us * 1000, msg.ts1), sender.peer)

    def _on_setup_signing(self, msg, sender, now_us):
        if self._setup_signing is not None and self._for_us(msg):
            self._setup_signing(bytes(bytearray(msg.secret_key)), msg.initial_timestamp)
