"""Which telemetry goes out when: default rates (no request needed, MAVLINK.md "Default
streams"), SET_MESSAGE_INTERVAL overrides and REQUEST_DATA_STREAM groups.

Rates are the vehicle's, not per client: the interface hands the transport a message for
"every peer", and a ground station that listens before it speaks (udpout) must get the
streams without asking.  So the last request from any client wins, as on a single-link
ArduPilot.  All times are vehicle time [us].
"""
from __future__ import annotations

from typing import NamedTuple

from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.params import ParamStore

MIN_INTERVAL_US = 5_000          # 200 Hz: faster than any client needs, slower than a tick
MAX_INTERVAL_US = 60_000_000     # one a minute


BOTH = ("ardupilot", "px4")


class StreamDef(NamedTuple):
    name: str             # message name
    msg_id: int
    param: str            # rate parameter [Hz] (0 = off) giving the default
    default_hz: float
    group: int | None     # MAV_DATA_STREAM_* for REQUEST_DATA_STREAM (None: not in a group)
    profiles: tuple = BOTH  # the profiles whose autopilot streams it without being asked
    on_request: tuple = ()  # and those whose autopilot sends it only when asked; other
                            # profiles' autopilots never send it (sent_by)


_DS = mavlink
STREAMS: tuple[StreamDef, ...] = (
    StreamDef("HEARTBEAT", mavlink.MAVLINK_MSG_ID_HEARTBEAT, "SR_HEARTBEAT", 1.0, None),
    StreamDef("SYS_STATUS", mavlink.MAVLINK_MSG_ID_SYS_STATUS, "SR_SYS_STATUS", 2.0,
              _DS.MAV_DATA_STREAM_EXTENDED_STATUS),
    StreamDef("GPS_RAW_INT", mavlink.MAVLINK_MSG_ID_GPS_RAW_INT, "SR_GPS_RAW", 2.0,
              _DS.MAV_DATA_STREAM_EXTENDED_STATUS),
    StreamDef("MISSION_CURRENT", mavlink.MAVLINK_MSG_ID_MISSION_CURRENT, "SR_MISSION_CUR", 1.0,
              _DS.MAV_DATA_STREAM_EXTENDED_STATUS),
    StreamDef("ATTITUDE", mavlink.MAVLINK_MSG_ID_ATTITUDE, "SR_ATTITUDE", 10.0,
              _DS.MAV_DATA_STREAM_EXTRA1),
    StreamDef("ATTITUDE_QUATERNION", mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, "SR_ATT_QUAT", 4.0,
              _DS.MAV_DATA_STREAM_EXTRA1),
    StreamDef("LOCAL_POSITION_NED", mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, "SR_LOCAL_POS", 5.0,
              _DS.MAV_DATA_STREAM_POSITION),
    StreamDef("GLOBAL_POSITION_INT", mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, "SR_GLOBAL_POS", 5.0,
              _DS.MAV_DATA_STREAM_POSITION),
    StreamDef("VFR_HUD", mavlink.MAVLINK_MSG_ID_VFR_HUD, "SR_VFR_HUD", 4.0, _DS.MAV_DATA_STREAM_EXTRA2),
    StreamDef("EXTENDED_SYS_STATE", mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, "SR_EXT_SYS_STATE", 1.0,
              _DS.MAV_DATA_STREAM_EXTRA3),
    StreamDef("BATTERY_STATUS", mavlink.MAVLINK_MSG_ID_BATTERY_STATUS, "SR_BATTERY", 1.0,
              _DS.MAV_DATA_STREAM_EXTRA3),
    # PX4 streams HOME_POSITION (0.5 Hz); ArduPilot sends it when home is set and when asked
    # (GCS_Common.cpp MSG_HOME is in no stream group), so DroneKit sees no home until it
    # downloads the mission
    StreamDef("HOME_POSITION", mavlink.MAVLINK_MSG_ID_HOME_POSITION, "SR_HOME_POS", 0.5, None, ("px4",),
              ("ardupilot",)),
    StreamDef("SERVO_OUTPUT_RAW", mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, "SR_SERVO_OUT", 2.0,
              _DS.MAV_DATA_STREAM_RC_CHANNELS),
    StreamDef("ATTITUDE_TARGET", mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET, "SR_ATT_TARGET", 2.0,
              _DS.MAV_DATA_STREAM_RAW_CONTROLLER),
    StreamDef("POSITION_TARGET_LOCAL_NED", mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
              "SR_POS_TARGET", 2.0, _DS.MAV_DATA_STREAM_RAW_CONTROLLER),
    StreamDef("HIGHRES_IMU", mavlink.MAVLINK_MSG_ID_HIGHRES_IMU, "SR_HIGHRES_IMU", 2.0,
              _DS.MAV_DATA_STREAM_RAW_SENSORS),
    # ArduPilot's RAW_SENSORS group (GCS_Common.cpp STREAM_RAW_SENSORS: RAW_IMU,
    # SCALED_PRESSURE); PX4 sends SCALED_IMU / SCALED_PRESSURE when asked
    StreamDef("RAW_IMU", mavlink.MAVLINK_MSG_ID_RAW_IMU, "SR_RAW_IMU", 2.0,
              _DS.MAV_DATA_STREAM_RAW_SENSORS, ("ardupilot",)),
    StreamDef("SCALED_PRESSURE", mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE, "SR_SCALED_PRESS", 2.0,
              _DS.MAV_DATA_STREAM_RAW_SENSORS, ("ardupilot",), ("px4",)),
    StreamDef("SCALED_IMU", mavlink.MAVLINK_MSG_ID_SCALED_IMU, "SR_SCALED_IMU", 2.0, None, (), BOTH),
    StreamDef("CURRENT_MODE", mavlink.MAVLINK_MSG_ID_CURRENT_MODE, "SR_CURRENT_MODE", 0.5, None),
    # the estimator's health, each sent by its own profile only: ArduPilot streams
    # EKF_STATUS_REPORT in EXTRA3, PX4 ESTIMATOR_STATUS in its default set
    StreamDef("EKF_STATUS_REPORT", mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT, "SR_EKF_STATUS", 1.0,
              _DS.MAV_DATA_STREAM_EXTRA3, ("ardupilot",)),
    StreamDef("ESTIMATOR_STATUS", mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS, "SR_EST_STATUS", 0.5, None, ("px4",)),
    # the receiver's channels (ArduPilot's STREAM_RC_CHANNELS): the RC_CHANNELS_OVERRIDE
    # and MANUAL_CONTROL inputs as PWM (setpoints.py)
    StreamDef("RC_CHANNELS", mavlink.MAVLINK_MSG_ID_RC_CHANNELS, "SR_RC_CHAN", 2.0,
              _DS.MAV_DATA_STREAM_RC_CHANNELS),
    # sent only while the fence is enabled (the builder has nothing to say otherwise)
    StreamDef("FENCE_STATUS", mavlink.MAVLINK_MSG_ID_FENCE_STATUS, "SR_FENCE_STATUS", 1.0,
              _DS.MAV_DATA_STREAM_EXTENDED_STATUS),
)
STREAM_BY_ID = {s.msg_id: s for s in STREAMS}


def sent_by(msg_id: int, profile: str) -> bool:
    """Whether the profile's autopilot sends this message at all (streamed or when asked);
    a message that is no stream here is not this table's to refuse."""
    s = STREAM_BY_ID.get(msg_id)
    return s is None or profile in s.profiles + s.on_request


def interval_from_hz(rate_hz: float) -> int:
    """Interval [us] of a rate [Hz]; 0 = off."""
    if not rate_hz > 0:
        return 0
    return max(MIN_INTERVAL_US, min(MAX_INTERVAL_US, int(round(1e6 / rate_hz))))


class StreamScheduler:
    """Next due time of every stream; `due(now)` says which to send."""

    def __init__(self, params: ParamStore, profile: str = "ardupilot"):
        self._params = params
        self._profile = profile
        self._override_us: dict[int, int] = {}    # msg id -> interval set by a client (0 = off)
        self._interval_us: dict[int, int] = {}
        self._next_us: dict[int, int] = {}
        self._started = False
        # the streams' first sends are delayed this much: a fleet in one process spreads its
        # vehicles' phases (as separately started autopilots have), so their 1 Hz messages do
        # not all fall on one tick (mavquad.host.fleet)
        self.phase_us = 0
        for s in STREAMS:
            self._interval_us[s.msg_id] = self._default_us(s)
        params.subscribe(self._on_param)
        self._by_param = {s.param: s for s in STREAMS}
        self.next_wake_us = 0

    def _default_us(self, s: StreamDef) -> int:
        if self._profile not in s.profiles:
            return 0                     # this autopilot sends it only when asked
        rate = self._params[s.param] if s.param in self._params else s.default_hz
        return interval_from_hz(rate)

    def _on_param(self, name: str, value: float) -> None:
        s = self._by_param.get(name)
        if s is not None and s.msg_id not in self._override_us and self._profile in s.profiles:
            self._set_interval(s.msg_id, interval_from_hz(value))

    def _set_interval(self, msg_id: int, interval_us: int) -> None:
        self._interval_us[msg_id] = interval_us
        if self._started:
            self._next_us[msg_id] = 0 if interval_us else -1   # first one at the next poll
            self.next_wake_us = 0

    # --- requests ------------------------------------------------------------------
    def interval_us(self, msg_id: int) -> int | None:
        """Current interval [us] (0 = off), None for a message that is not a stream."""
        return self._interval_us.get(msg_id)

    def set_message_interval(self, msg_id: int, interval_us: float) -> str | None:
        """SET_MESSAGE_INTERVAL: -1 off, 0 default, > 0 interval. None or the refusal reason."""
        s = STREAM_BY_ID.get(msg_id)
        if s is None:
            return f"message {msg_id} is not streamed"
        if interval_us != interval_us:                 # NaN
            return "interval must be a number"
        if interval_us == 0:
            self._override_us.pop(msg_id, None)
            self._set_interval(msg_id, self._default_us(s))
            return None
        if interval_us < 0:
            if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
                return "the heartbeat cannot be switched off"
            value = 0
        else:
            value = max(MIN_INTERVAL_US, min(MAX_INTERVAL_US, int(interval_us)))
        self._override_us[msg_id] = value
        self._set_interval(msg_id, value)
        return None

    def request_data_stream(self, stream_id: int, rate_hz: int, start: bool) -> None:
        """REQUEST_DATA_STREAM (MAVProxy): set every message of the group (0: all groups)."""
        for s in STREAMS:
            if s.group is None or (stream_id != mavlink.MAV_DATA_STREAM_ALL and s.group != stream_id):
                continue
            value = interval_from_hz(rate_hz) if start else 0
            self._override_us[s.msg_id] = value
            self._set_interval(s.msg_id, value)

    def reset(self) -> None:
        """Back to the parameter rates (a reboot)."""
        self._override_us.clear()
        for s in STREAMS:
            self._set_interval(s.msg_id, self._default_us(s))

    # --- scheduling ------------------------------------------------------------------
    def due(self, now_us: int) -> list[int]:
        """Ids of the streams due at `now_us`, in table order; advances their schedule."""
        if not self._started:
            # stagger the first sends by a millisecond each so they do not all share a tick
            self._started = True
            for i, s in enumerate(STREAMS):
                self._next_us[s.msg_id] = (now_us + self.phase_us + i * 1000
                                           if self._interval_us[s.msg_id] else -1)
        out = []
        wake = None
        for s in STREAMS:
            nxt = self._next_us[s.msg_id]
            if nxt < 0:
                continue
            if nxt <= now_us:
                out.append(s.msg_id)
                interval = self._interval_us[s.msg_id]
                nxt = nxt + interval if nxt > 0 else now_us + interval
                if nxt <= now_us:           # a late poll: skip what was missed, no burst
                    nxt = now_us + interval
                self._next_us[s.msg_id] = nxt
            if wake is None or nxt < wake:
                wake = nxt
        self.next_wake_us = wake if wake is not None else 2 ** 62
        return out
