"""The one background reader of a pymavlink connection for the black-box tests.

A test that drives `mavquad run` with another client (MAVSDK, MAVProxy) or through a
scenario keeps a pymavlink link open beside it to record what the vehicle really did.
`Observer` owns that thread: it reads the connection, drops what is not from the vehicle,
and hands each message to `on_message(m)` (override it to record), under `self.cond`,
which is notified after each message so a test can wait on it.  It can also announce
itself with a GCS heartbeat every `heartbeat_period_s` of wall time (None: the subclass
paces its own sends).  An exception in the thread ends it and is kept in `reader_error`.
"""
from __future__ import annotations

import threading
import time

from pymavlink import mavutil

mavlink = mavutil.mavlink


def udp_client(port: int, source_system: int = 200, source_component: int = 190):
    """A pymavlink `udpout` client of the vehicle's udpin link on loopback `port`."""
    return mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=source_system,
                                      source_component=source_component, dialect="all")


class Observer:
    """Reads `conn` (or a udp_client of `port`) in a daemon thread; see the module doc.

    Subclasses set their records up before calling `super().__init__`, which starts the
    thread unless `start=False` (then call `start()`)."""

    def __init__(self, port: int | None = None, *, conn=None, source_system: int = 200,
                 heartbeat_period_s: float | None = 1.0, recv_timeout_s: float = 0.2,
                 vehicle_component: int | None = None, start: bool = True):
        self.c = conn if conn is not None else udp_client(port, source_system)
        self.heartbeat_period_s = heartbeat_period_s
        self.recv_timeout_s = recv_timeout_s
        self.vehicle_component = vehicle_component      # None: any component of system 1
        self.cond = threading.Condition()
        self.reader_error: BaseException | None = None
        self._send_lock = threading.Lock()
        self._stop = False
        self._t = threading.Thread(target=self._run, daemon=True)
        if start:
            self.start()

    def start(self) -> None:
        self._t.start()

    # --- sending (the reading thread and the test may both send) ---------------------------
    def send(self, fn_name: str, *args) -> None:
        """c.mav.<fn_name>(*args) under a lock."""
        with self._send_lock:
            getattr(self.c.mav, fn_name)(*args)

    def heartbeat(self) -> None:
        """A GCS heartbeat (MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID)."""
        self.send("heartbeat_send", mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    # --- receiving ----------------------------------------------------------------------------
    def from_vehicle(self, m) -> bool:
        return m.get_srcSystem() == 1 and (self.vehicle_component is None
                                          or m.get_srcComponent() == self.vehicle_component)

    def on_message(self, m) -> None:
        """One message from the vehicle, with `self.cond` held; override to record."""

    def _run(self) -> None:
        next_hb = 0.0
        try:
            while not self._stop:
                if self.heartbeat_period_s is not None and time.monotonic() >= next_hb:
                    self.heartbeat()
                    next_hb = time.monotonic() + self.heartbeat_period_s
                m = self.c.recv_match(blocking=True, timeout=self.recv_timeout_s)
                if m is None or not self.from_vehicle(m):
                    continue
                with self.cond:
                    self.on_message(m)
                    self.cond.notify_all()
        except BaseException as e:                 # for the test to surface
            self.reader_error = e

    # --- ending -----------------------------------------------------------------------------
    def stop(self) -> None:
        """End the thread; the connection stays open (for a direct exchange after)."""
        self._stop = True
        if self._t.is_alive():
            self._t.join(2)

    def close(self) -> None:
        self.stop()
        self.c.close()
