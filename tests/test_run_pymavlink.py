"""Black-box: `mavquad run` in a child process, driven by pymavlink over every transport.

Each test starts its own vehicle on loopback ports chosen by the kernel (port 0, read back
from the banner) or bound by the test first, so tests can run in parallel. Timeouts are
generous wall-clock bounds, never figures under test.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
from pymavlink import mavutil

from mavquad.host.run_process import RunProcess, free_udp_port
from support.pymavlink_client import (WAIT_S, command, connect_udp, guided_takeoff, recv,
                                      wait_vehicle_heartbeat)

pytestmark = pytest.mark.blackbox
mavlink = mavutil.mavlink


@pytest.fixture
def vehicle():
    started = []

    def start(*args, links=("udpin:127.0.0.1:0",)):
        argv = [a for url in links for a in ("--link", url)] + list(args)
        rp = RunProcess(*argv)
        started.append(rp)
        assert rp.alive(), rp.stderr
        return rp

    yield start
    for rp in started:
        rp.stop()


def test_heartbeat_identity_and_clean_shutdown(vehicle):
    rp = vehicle("--sysid", "7")
    c = connect_udp(rp.port(0))
    hb = wait_vehicle_heartbeat(c)
    assert hb is not None, rp.stderr
    assert (hb.get_srcSystem(), hb.get_srcComponent()) == (7, 1)
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert c.WIRE_PROTOCOL_VERSION == "2.0" or hb.get_msgbuf()[0] == 0xFD
    port = rp.port(0)
    assert rp.stop(signal.SIGTERM) == 0, rp.stderr
    assert "Traceback" not in rp.stderr
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port))          # the socket was closed: the port is free again
    s.close()


def test_px4_profile_heartbeat(vehicle):
    rp = vehicle("--profile", "px4")
    c = connect_udp(rp.port(0))
    hb = wait_vehicle_heartbeat(c)
    assert hb is not None and hb.autopilot == mavlink.MAV_AUTOPILOT_PX4


def test_udpout_default_style_station(vehicle):
    """The vehicle speaks first to a listening station (QGC / MAVSDK style)."""
    port = free_udp_port()
    station = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                         dialect="all")
    rp = vehicle(links=(f"udpout:127.0.0.1:{port}",))
    hb = recv(station, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1)
    assert hb is not None, rp.stderr
    station.target_system = 1
    ack = command(station, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    av = recv(station, "AUTOPILOT_VERSION")
    assert av is not None and av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2


def test_garbage_is_dropped_counted_and_harmless(vehicle):
    rp = vehicle()
    port = rp.port(0)
    c = connect_udp(port)
    assert wait_vehicle_heartbeat(c) is not None
    base = recv(c, "SYS_STATUS")
    assert base is not None
    junk = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    good = bytes(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
                 .pack(mavlink.MAVLink(None, 255, 190)))
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0x55
    unknown = bytearray(good)
    unknown[7:10] = b"\xee\xee\x00"
    bursts = [os.urandom(64), b"\xfd", good[:-4], bytes(bad_crc), bytes(unknown),
              b"\xfe\xff" + os.urandom(300), b""]
    for data in bursts:
        junk.sendto(data, ("127.0.0.1", port))
    expected = base.errors_comm + 5
    st = recv(c, "SYS_STATUS", cond=lambda m: m.errors_comm >= expected)
    assert st is not None, "errors_comm did not count the bad datagrams"
    # the junk sender (which sent no valid message) does not receive telemetry
    junk.settimeout(1.0)
    with pytest.raises(socket.timeout):
        junk.recvfrom(4096)
    # the bad-CRC arm command was not executed; the vehicle still answers
    hb = recv(c, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1)
    assert hb is not None and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert command(c, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION) is not None
    assert rp.alive()


def test_mavlink1_input_is_accepted(vehicle):
    rp = vehicle()
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{rp.port(0)}", source_system=255,
                                   dialect="ardupilotmega")
    c.mav.heartbeat_send(6, 8, 0, 0, 0, force_mavlink1=True)
    deadline = time.monotonic() + WAIT_S
    ping = None
    while ping is None and time.monotonic() < deadline:
        c.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0,
                                force_mavlink1=True)
        ping = recv(c, "COMMAND_ACK", 1.0)
    assert ping is not None


def test_several_clients_one_vehicle_acks_to_the_requester(vehicle):
    port = free_udp_port()
    station = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=245,
                                         dialect="all")
    rp = vehicle(links=("udpin:127.0.0.1:0", f"udpout:127.0.0.1:{port}", "tcpin:127.0.0.1:0"))
    a = connect_udp(rp.port(0), 255)
    b = connect_udp(rp.port(0), 254)
    t = mavutil.mavlink_connection(f"tcp:127.0.0.1:{rp.port(2)}", source_system=253, dialect="all")
    for c in (a, b, t):
        assert wait_vehicle_heartbeat(c) is not None
    assert recv(station, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1) is not None
    for c in (a, b, t, station):
        c.target_system = 1
    ack = command(a, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack is not None and ack.target_system == 255
    for other in (b, t, station):
        assert recv(other, "COMMAND_ACK", 1.0) is None
    ack = command(t, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack is not None and ack.target_system == 253
    # a client that goes away costs nothing: the others keep their telemetry
    t.close()
    a.close()
    time.sleep(0.5)
    for c in (b, station):
        assert recv(c, "ATTITUDE") is not None
    assert rp.alive()


def test_tcp_link_params(vehicle):
    rp = vehicle(links=("tcpin:127.0.0.1:0",))
    c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{rp.port(0)}", source_system=255, dialect="all")
    assert wait_vehicle_heartbeat(c) is not None
    c.mav.param_request_read_send(1, 1, b"WP_SPD", -1)
    pv = recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == "WP_SPD")
    # ArduCopter's default WPNAV_SPEED, 1000 cm/s (libraries/AC_WPNav/AC_WPNav.cpp)
    assert pv is not None and pv.param_value == pytest.approx(10.0)
    c.mav.param_set_send(1, 1, b"WP_SPD", 7.5, mavlink.MAV_PARAM_TYPE_REAL32)
    pv = recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == "WP_SPD")
    assert pv is not None and pv.param_value == pytest.approx(7.5)


class PtyBridge:
    """Two pseudo-terminals joined back to back (socat pty,pty): the vehicle opens one
    slave, the client the other, each through its usual serial code."""

    def __init__(self):
        self.m1, self.s1 = os.openpty()
        self.m2, self.s2 = os.openpty()
        for fd in (self.s1, self.s2):
            import tty
            tty.setraw(fd)
        self.names = (os.ttyname(self.s1), os.ttyname(self.s2))
        self._stop = False
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self):
        import select
        while not self._stop:
            r, _, _ = select.select([self.m1, self.m2], [], [], 0.1)
            for fd in r:
                try:
                    data = os.read(fd, 4096)
                except OSError:
                    continue
                os.write(self.m2 if fd == self.m1 else self.m1, data)

    def close(self):
        self._stop = True
        self._t.join(1)
        for fd in (self.m1, self.s1, self.m2, self.s2):
            try:
                os.close(fd)
            except OSError:
                pass


def test_serial_link_through_a_pty_pair(vehicle):
    bridge = PtyBridge()
    try:
        rp = vehicle(links=(f"{bridge.names[0]},115200",))
        c = mavutil.mavlink_connection(bridge.names[1], baud=115200, source_system=255,
                                       dialect="all")
        hb = recv(c, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1)
        assert hb is not None, rp.stderr
        c.target_system = 1
        ack = command(c, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
        assert recv(c, "HOME_POSITION") is not None
        c.close()
    finally:
        bridge.close()


def test_tlog_readable_by_mavlogdump(vehicle, tmp_path):
    rp = vehicle("--log", str(tmp_path / "logs"))
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    c.target_system = 1
    assert command(c, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    assert rp.stop() == 0
    logs = list((tmp_path / "logs").glob("*.tlog"))
    assert len(logs) == 1
    out = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types",
                          "HEARTBEAT,COMMAND_LONG,COMMAND_ACK", str(logs[0])],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "COMMAND_LONG" in out.stdout and "COMMAND_ACK" in out.stdout
    assert "HEARTBEAT" in out.stdout
    # the log's timestamps are vehicle time: they step exactly as the messages' own clock
    mlog = mavutil.mavlink_connection(str(logs[0]), dialect="all")
    pairs = []
    while (m := mlog.recv_match(type="ATTITUDE")) is not None:
        pairs.append((m._timestamp, m.time_boot_ms / 1000.0))
    assert len(pairs) >= 5
    for stamp, boot in pairs:
        assert stamp - pairs[0][0] == pytest.approx(boot - pairs[0][1], abs=0.002)


def test_tlog_timestamps_follow_vehicle_time_at_speed(vehicle, tmp_path):
    rp = vehicle("--log", str(tmp_path), "--speed", "8")
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    last = recv(c, "ATTITUDE", cond=lambda m: m.time_boot_ms > 4000)
    assert last is not None
    assert rp.stop() == 0
    mlog = mavutil.mavlink_connection(str(next(tmp_path.glob("*.tlog"))), dialect="all")
    pairs = []
    while (m := mlog.recv_match(type="ATTITUDE")) is not None:
        pairs.append((m._timestamp, m.time_boot_ms / 1000.0))
    span_log = pairs[-1][0] - pairs[0][0]
    span_boot = pairs[-1][1] - pairs[0][1]
    assert span_boot > 3.0 and span_log == pytest.approx(span_boot, abs=0.002)


def test_params_file_saved_and_reloaded(vehicle, tmp_path):
    path = tmp_path / "vehicle.parm"
    rp = vehicle("--params", str(path))
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    c.mav.param_set_send(1, 1, b"WP_SPD", 6.25, mavlink.MAV_PARAM_TYPE_REAL32)
    assert recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == "WP_SPD"
                and abs(m.param_value - 6.25) < 1e-6) is not None
    assert rp.stop(signal.SIGTERM) == 0
    from pymavlink import mavparm
    d = mavparm.MAVParmDict()
    d.load(str(path))
    assert d["WP_SPD"] == 6.25
    rp2 = vehicle("--params", str(path))
    c2 = connect_udp(rp2.port(0))
    assert wait_vehicle_heartbeat(c2) is not None
    c2.mav.param_request_read_send(1, 1, b"WP_SPD", -1)
    pv = recv(c2, "PARAM_VALUE", cond=lambda m: m.param_id == "WP_SPD")
    assert pv is not None and pv.param_value == pytest.approx(6.25)


def test_guided_takeoff_reaches_altitude(vehicle):
    rp = vehicle("--speed", "4")
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    c.target_system = 1
    ack = guided_takeoff(c, 5.0)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    up = recv(c, "GLOBAL_POSITION_INT", 30, lambda m: m.relative_alt > 4700)
    assert up is not None, "did not climb to 5 m"
    hb = recv(c, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == 4
    lp = recv(c, "LOCAL_POSITION_NED")
    assert lp is not None and lp.z == pytest.approx(-5.0, abs=0.5)


def test_signing_setup_then_unsigned_input_is_refused(vehicle):
    rp = vehicle()
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    key = bytes(range(1, 33))
    from mavquad.transports.channel import signing_timestamp_now
    ts = signing_timestamp_now()
    c.mav.setup_signing_send(1, 1, list(key), ts)
    time.sleep(0.3)
    # unsigned commands are now ignored (no ACK) ...
    c.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                            mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
    assert recv(c, "COMMAND_ACK", 1.5) is None
    # ... and signed ones are answered, signed
    c.setup_signing(key, sign_outgoing=True)
    c.target_system = 1
    ack = command(c, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack is not None and ack.get_signed()


def test_home_option_places_the_vehicle(vehicle):
    rp = vehicle("--home", "-35.363261,149.165230,584")
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    gp = recv(c, "GLOBAL_POSITION_INT")
    assert gp is not None
    # GLOBAL_POSITION_INT is the estimate on run's default realistic sensors: within 0.5 m
    # (the estimator's error is 0.13 m RMS; 1e-7 deg of latitude is 1.1 cm, of longitude
    # here 0.9 cm); HOME_POSITION is --home itself, to the centimetre
    assert gp.lat == pytest.approx(-353632610, abs=45) and gp.lon == pytest.approx(1491652300, abs=55)
    assert gp.alt == pytest.approx(584000, abs=500) and abs(gp.relative_alt) < 500
    c.target_system = 1
    assert command(c, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    home = recv(c, "HOME_POSITION")
    assert home is not None and home.latitude == pytest.approx(-353632610, abs=2)
    assert home.longitude == pytest.approx(1491652300, abs=2) and home.altitude == pytest.approx(584000, abs=10)


def test_preflight_storage_saves_the_params_file(vehicle, tmp_path):
    path = tmp_path / "p.parm"
    rp = vehicle("--params", str(path))
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    c.target_system = 1
    c.mav.param_set_send(1, 1, b"WP_SPD", 3.5, mavlink.MAV_PARAM_TYPE_REAL32)
    assert recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == "WP_SPD")
    ack = command(c, mavlink.MAV_CMD_PREFLIGHT_STORAGE, 1)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    from pymavlink import mavparm
    d = mavparm.MAVParmDict()
    d.load(str(path))
    assert d["WP_SPD"] == 3.5          # on disk at once, before any shutdown


def test_preflight_storage_without_a_file_is_refused_with_a_reason(vehicle):
    rp = vehicle()
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    c.target_system = 1
    ack = command(c, mavlink.MAV_CMD_PREFLIGHT_STORAGE, 1)
    assert ack is not None and ack.result != mavlink.MAV_RESULT_ACCEPTED
    assert recv(c, "STATUSTEXT", cond=lambda m: "parameter" in m.text) is not None


def test_reboot_on_the_ground_keeps_serving(vehicle):
    rp = vehicle("--speed", "4")
    c = connect_udp(rp.port(0))
    assert wait_vehicle_heartbeat(c) is not None
    c.target_system = 1
    ack = command(c, mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert recv(c, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1) is not None
    gp = recv(c, "GLOBAL_POSITION_INT")
    assert gp is not None and abs(gp.relative_alt) < 200 and rp.alive()
