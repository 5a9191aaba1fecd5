"""The `mavquad run` loop: one vehicle, its flight controller's MAVLink side and its links,
paced on the vehicle clock.

The loop sees the flight controller (the Autopilot) through `Endpoint`, a Protocol that
declares all it calls -- handle, poll, count_comm_error, peer_gone -- so nothing is probed.
Each iteration waits in select() on every link's sockets for at most the time left until
the next physics tick (so a command is answered within a fraction of a tick at 1x, with no
busy wait), hands what arrived to the endpoint, and when a tick is due advances the vehicle
one tick and sends what the endpoint's poll() returns. When the loop runs behind (a burst,
or a --speed faster than the machine), ticks run back to back and the sockets are still
polled, without blocking, every `POLL_BEHIND_S` of wall time; a lag beyond `MAX_LAG_S` of
wall time is given up (the clock is re-anchored and the slip counted) rather than burst
through, so the vehicle never sprints to catch up with a stall.

Input has a budget (input_budget.py): each physics tick earns INPUT_SHARE of its wall
period for reading and handling messages, at most INPUT_BURST_TICKS ticks' worth saved up;
a wake handles at most MAX_RECORDS_PER_WAKE reads and MAX_WAKE_NS of wall time, and
stops when the budget is spent.  What
a read decoded but the budget did not reach waits in a queue (handled first at the next
wake, before any socket is read); what was not read stays in the kernel's socket buffer,
and what the kernel drops when that is full is counted (UDP on Linux: SO_RXQ_OVFL) in
SYS_STATUS errors_comm.  So a flood, however fast, takes at most INPUT_SHARE of the
machine from the vehicle: at 1x its clock and its heartbeat keep time (tools/flood.py).

Peers handed to the endpoint are `(link_index, key)`; a message the endpoint returns with a
peer goes to that peer only, with None to every peer of every link. SETUP_SIGNING is handled
here, at link level: the key is the vehicle's, for every link (transports/signing.py).
"""
from __future__ import annotations

import select
import sys
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

from mavquad.host.clock import RealTimeClock, prepare_realtime
from mavquad.host.input_budget import MAX_RECORDS_PER_WAKE, MAX_WAKE_NS, budget_ns
from mavquad.transports.base import Link

MAX_LAG_S = 0.25          # wall seconds behind schedule before the clock is re-anchored
POLL_BEHIND_S = 0.0005    # while behind, poll sockets at least this often [wall s]
POLL_PERIOD_US = 4000     # the endpoint's poll() between receptions: 250 Hz of vehicle time
# The streams' output is flushed before the loop waits, or at least this often while it runs
# behind (faster than real time): a packing link (the ardupilot profile's UDP, udp.py) then
# sends one datagram per peer per millisecond of wall time instead of one per poll, and at
# 40x a sendto on this VM's loopback costs more than the messages in it.  Answers to
# received messages are flushed at once.
FLUSH_BEHIND_NS = 1_000_000
                          # (streams are <= 50 Hz; a received message is answered at once)
MIN_WAIT_NS = 30_000      # a tick due sooner than this runs now: a select() sleep costs more
                          # than it saves (at 40x a tick is 25 us); measured +25 % held speed
MSG_ID_SETUP_SIGNING = 256
_LATENESS_BIN_US = 10
_LATENESS_BINS = 20_000   # 10 us bins up to 200 ms


class Endpoint(Protocol):
    """The flight controller's link side (firmware_sim.autopilot.Autopilot; tests use
    fakes). Peers are `(link_index, key)`; times are vehicle time [us]."""

    def handle(self, msg, peer, now_us: int) -> None:
        """One decoded message from `peer`."""

    def poll(self, now_us: int) -> list:
        """[(message, peer or None = every peer of every link)] to send now."""

    def count_comm_error(self, n: int = 1, peer=None) -> None:
        """A link dropped `n` packets (bad CRC, garbage) from `peer`."""

    def peer_gone(self, peer) -> None:
        """A link dropped a client (e.g. its TCP connection closed)."""


class Stepper(Protocol):
    """The vehicle as the loop sees it: `step()` advances one physics tick."""
    t_us: int
    def step(self) -> None: ...


@dataclass
class RunStats:
    """What the loop measured [wall time unless a name says vehicle]."""
    ticks: int = 0
    slips: int = 0                       # times a lag over MAX_LAG_S was given up
    msgs_in: int = 0
    msgs_out: int = 0                    # packets written (one per peer)
    comm_errors: int = 0
    kernel_drops: int = 0                # datagrams the kernel dropped, buffer full (Linux UDP)
    handler_errors: int = 0              # exceptions raised by the endpoint (kept going)
    input_s: float = 0.0                 # wall time spent reading and handling input
    budget_waits: int = 0                # wakes that left input waiting: budget spent
    signing_refused: int = 0             # packets refused by signing (each counted once)
    wall_s: float = 0.0
    vehicle_s: float = 0.0
    late_max_us: float = 0.0
    late_sum_us: float = 0.0
    late_hist: list = field(default_factory=lambda: [0] * _LATENESS_BINS)   # 10 us bins

    def late_quantile_us(self, q: float) -> float:
        n = sum(self.late_hist)
        if n == 0:
            return 0.0
        want, acc = q * n, 0
        for i, c in enumerate(self.late_hist):
            acc += c
            if acc >= want:
                return (i + 1) * _LATENESS_BIN_US
        return _LATENESS_BINS * _LATENESS_BIN_US

    def summary(self) -> dict:
        n = max(self.ticks, 1)
        return {
            "ticks": self.ticks, "wall_s": round(self.wall_s, 3),
            "vehicle_s": round(self.vehicle_s, 3),
            "realtime_factor": round(self.vehicle_s / self.wall_s, 2) if self.wall_s else 0.0,
            "late_mean_us": round(self.late_sum_us / n, 1),
            "late_p50_us": self.late_quantile_us(0.5),
            "late_p99_us": self.late_quantile_us(0.99),
            "late_max_us": round(self.late_max_us, 1),
            "slips": self.slips, "msgs_in": self.msgs_in, "msgs_out": self.msgs_out,
            "comm_errors": self.comm_errors, "kernel_drops": self.kernel_drops,
            "handler_errors": self.handler_errors, "input_s": round(self.input_s, 3),
            "budget_waits": self.budget_waits, "signing_refused": self.signing_refused,
        }


class RunLoop:
    """Serve `endpoint` over `links` while stepping `vehicle` every `tick_us` of vehicle time.

    `housekeeping()` (e.g. save changed parameters) runs about every 100 ms of wall time.
    `tlog.write(t_us, packet)` receives every packet received and one packing of every
    message sent.

    `clock` (default RealTimeClock(speed), then `speed` is its own) is the pacer; the loop
    reads wall time only from `clock.monotonic_ns` and waits only in `select_fn`, so a test
    can run it on fake time by passing both."""

    def __init__(self, vehicle: Stepper, endpoint: Endpoint, links: Sequence[Link], *,
                 tick_us: int, speed: float = 1.0, tlog=None,
                 housekeeping: Callable[[], None] | None = None, log=None,
                 watch: Callable[[list, int], None] | None = None,
                 clock: RealTimeClock | None = None, select_fn=select.select):
        self.vehicle = vehicle
        self.endpoint = endpoint
        self.links = list(links)
        for i, link in enumerate(self.links):
            if link.link_id != i:
                raise ValueError("open links with link_id = their index in the list")
        self.tick_us = int(tick_us)
        self.pacer = (clock if clock is not None
                      else RealTimeClock(speed, vehicle.t_us, period_us=int(tick_us)))
        self._select = select_fn
        self.tlog = tlog
        self.housekeeping = housekeeping
        self.watch = watch                   # sees each batch the vehicle sends (the console)
        self.stats = RunStats()
        self._log = log or (lambda text: print(f"mavquad: {text}", file=sys.stderr, flush=True))
        self._reported: set[str] = set()
        self.stop_requested = False
        # decoded messages a wake's budget did not reach: (link, peer, msg), oldest first
        self._pending: deque = deque()
        self._stopped_fd = None             # the fd whose reading the input budget cut short
        self._kernel_drops_seen = [0] * len(self.links)

    # --- inbound ------------------------------------------------------------------------
    def _fd_map(self) -> dict:
        m = {}
        for link in self.links:
            for fd in link.fds():
                m[fd] = link
        return m

    def _receive(self, ready, fd_map, end_ns: float | None = None,
                 max_records: int = MAX_RECORDS_PER_WAKE) -> bool:
        """Read the `ready` fds and hand what they hold to the endpoint.  With `end_ns`
        (wall time, the pacer's monotonic clock) stop when it has passed, and read at most
        `max_records` records: the messages decoded but not handled wait in `_pending`,
        handled first next time, and the fds not read keep their data.  Returns True when
        everything ready was handled (nothing left waiting for the budget)."""
        done = self._handle_pending(end_ns)
        if done:
            mono = self.pacer.monotonic_ns
            records = 0
            stopped = self._stopped_fd
            if stopped is not None and len(ready) > 1 and stopped in ready:
                # round robin: start after the socket whose reading the budget cut short
                # last time, or a flood on one would be read first at every wake and the
                # others (another client's socket) never
                k = ready.index(stopped) + 1
                ready = ready[k:] + ready[:k]
            self._stopped_fd = None
            for fd in ready:
                link = fd_map.get(fd)
                if link is None:
                    continue
                for rec in link.read(fd):
                    if rec.errors:
                        self.stats.comm_errors += rec.errors
                        self._call("count_comm_error", self.endpoint.count_comm_error, rec.errors,
                                   (link.link_id, rec.key))
                    if rec.msgs:
                        peer = (link.link_id, rec.key)
                        self._pending.extend((link, peer, m) for m in rec.msgs)
                        if not self._handle_pending(end_ns):
                            done = False
                            break
                    records += 1
                    if end_ns is not None and (records >= max_records or mono() >= end_ns):
                        done = False          # the rest stays in the kernel buffer
                        break
                if not done:
                    self._stopped_fd = fd
                    break
        self._collect_gone()
        return done

    def _handle_pending(self, end_ns: float | None) -> bool:
        """Handle the waiting messages, oldest first, until `end_ns`; True when none is left."""
        pending = self._pending
        if not pending:
            return True
        mono = self.pacer.monotonic_ns
        t_us = self.vehicle.t_us
        tlog = self.tlog
        while pending:
            link, peer, msg = pending.popleft()
            self.stats.msgs_in += 1
            if tlog is not None:
                tlog.write(t_us, msg.get_msgbuf())
            if msg.get_msgId() == MSG_ID_SETUP_SIGNING:
                self._setup_signing(link, msg)
            else:
                self._call("handle", self.endpoint.handle, msg, peer, t_us)
            if end_ns is not None and pending and mono() >= end_ns:
                return False
        return True

    def _count_kernel_drops(self) -> None:
        """Datagrams the kernel dropped since the last look (each link's running count)."""
        for i, link in enumerate(self.links):
            total = link.kernel_drops
            new = total - self._kernel_drops_seen[i]
            if new > 0:
                self._kernel_drops_seen[i] = total
                self.stats.kernel_drops += new
                # the link's, no peer's: (link_id, None), as a fleet routes by link
                self._call("count_comm_error", self.endpoint.count_comm_error, new,
                           (link.link_id, None))

    def _collect_gone(self) -> None:
        for link in self.links:
            if link.gone:
                gone, link.gone = link.gone, []
                for key in gone:
                    self._call("peer_gone", self.endpoint.peer_gone, (link.link_id, key))
            if link.notes:
                notes, link.notes = link.notes, []
                for text in notes:
                    self._log(text)

    def _setup_signing(self, link: Link, msg) -> None:
        """SETUP_SIGNING never reaches the endpoint: the link's parser applied it already,
        before the next packet, for every link (transports/channel.py, signing.py
        SigningGuard.setup: taken only from a link signed with the current key, or while
        signing is off; docs/SIGNING.md)."""

    # --- outbound -----------------------------------------------------------------------
    def _send(self, out) -> None:
        t_us = self.vehicle.t_us
        for msg, peer in out:
            logged = None
            try:
                if peer is None:
                    for link in self.links:
                        data = link.send(msg)
                        logged = logged or data
                else:
                    link_id, key = peer
                    logged = self.links[link_id].send(msg, key)
            except Exception as e:        # a message that cannot be packed: report, go on
                self._report("pack", e, msg)
                continue
            if logged is not None and self.tlog is not None:
                self.tlog.write(t_us, logged)

    # --- errors -------------------------------------------------------------------------
    def _call(self, what: str, fn, *args) -> None:
        try:
            fn(*args)
        except Exception as e:
            self.stats.handler_errors += 1
            self._report(what, e, args[0] if args else None)

    def _report(self, what: str, e: Exception, about) -> None:
        kind = f"{what}:{type(e).__name__}:{getattr(about, 'get_type', lambda: '')()}"
        if kind not in self._reported:                    # once per kind, not per packet
            self._reported.add(kind)
            name = about.get_type() if hasattr(about, "get_type") else ""
            self._log(f"error in {what} {name}: {type(e).__name__}: {e} (kept running)")

    # --- the loop -----------------------------------------------------------------------
    def _poll_endpoint(self) -> bool:
        """Send what the endpoint has now and show it to `watch`; whether anything went.
        The one path for the tick's poll, the answer to a received message and lockstep."""
        try:
            out = self.endpoint.poll(self.vehicle.t_us)
        except Exception as e:
            self.stats.handler_errors += 1
            self._report("poll", e, None)
            return False
        if not out:
            return False
        self._send(out)
        if self.watch is not None:
            try:
                self.watch(out, self.vehicle.t_us)
            except Exception as e:           # the console never stops the loop
                self._report("console", e, None)
        return True

    def run(self, should_stop: Callable[[], bool] = lambda: False) -> RunStats:
        """Serve until `should_stop()` or `stop_requested`; returns the measured stats.

        The hot path (one tick) is kept to a clock read, the vehicle step and the endpoint
        poll: at 40x the whole tick budget is 25 us."""
        pacer, vehicle, stats = self.pacer, self.vehicle, self.stats
        # Timer slack and gc.freeze (measured: a 5 ms gen-1 pause per few seconds at 1x
        # goes away).
        prepare_realtime()
        mono = pacer.monotonic_ns
        sel = self._select
        step = vehicle.step
        poll = self._poll_endpoint
        links = self.links
        hist = stats.late_hist
        last_bin = _LATENESS_BINS - 1
        bin_ns = _LATENESS_BIN_US * 1000
        max_lag_ns = int(MAX_LAG_S * 1e9)
        poll_behind_ns = int(POLL_BEHIND_S * 1e9)
        tick_us = self.tick_us
        fd_map = self._fd_map()
        fds = list(fd_map)
        fd_version = self._fd_signature()
        # the input budget (input_budget.py), kept here in locals: no call per wake
        earn_ns, cap_ns = budget_ns(pacer.deadline_ns(tick_us) - pacer.deadline_ns(0))
        tokens_ns, tokens_ticks = cap_ns, 0
        pending = self._pending
        wall0_ns = mono()
        t_start_us = vehicle.t_us
        next_house_ns = wall0_ns
        last_poll_ns = wall0_ns
        input_ns = 0
        self._poll_endpoint()                 # the first heartbeat goes out at once
        self._flush()
        next_tick_us = vehicle.t_us + tick_us
        next_poll_us = vehicle.t_us
        ticks = 0
        late_sum_ns = 0
        late_max_ns = 0
        unflushed = False                     # stream output not yet flushed
        last_flush_ns = wall0_ns
        while not (self.stop_requested or should_stop()):
            now_ns = mono()
            deadline_ns = pacer.deadline_ns(next_tick_us)
            early_ns = deadline_ns - now_ns
            if unflushed and (early_ns > MIN_WAIT_NS or now_ns - last_flush_ns >= FLUSH_BEHIND_NS):
                self._flush()                 # before waiting, or a millisecond on
                unflushed = False
                last_flush_ns = now_ns
            if early_ns > MIN_WAIT_NS or now_ns - last_poll_ns >= poll_behind_ns:
                timeout_s = early_ns * 1e-9 if early_ns > MIN_WAIT_NS else 0.0
                if ticks != tokens_ticks:          # earned since the last wake
                    tokens_ns += (ticks - tokens_ticks) * earn_ns
                    if tokens_ns > cap_ns:
                        tokens_ns = cap_ns
                    tokens_ticks = ticks
                left_ns = tokens_ns if tokens_ns < MAX_WAKE_NS else MAX_WAKE_NS
                ready = ()
                try:
                    if left_ns <= 0:
                        # input has had its share: wait for the tick without reading (the
                        # kernel buffers what arrives meanwhile)
                        if timeout_s:
                            sel((), (), (), timeout_s)
                    elif not pending:
                        ready = sel(fds, (), (), timeout_s)[0]
                except InterruptedError:       # a signal: go round, check should_stop
                    pass
                except (OSError, ValueError):  # an fd closed under us: rebuild the set
                    fd_map = self._fd_map()
                    fds = list(fd_map)
                last_poll_ns = mono()
                if ready or (pending and left_ns > 0):
                    if not self._receive(ready, fd_map, last_poll_ns + left_ns):
                        stats.budget_waits += 1
                    if self._fd_signature() != fd_version:     # TCP accept/close
                        fd_map = self._fd_map()
                        fds = list(fd_map)
                        fd_version = self._fd_signature()
                    self._poll_endpoint()      # answer now, not at the next tick
                    self._flush()
                    t_ns = mono()
                    tokens_ns -= t_ns - last_poll_ns
                    input_ns += t_ns - last_poll_ns
                    last_poll_ns = t_ns
                if last_poll_ns >= next_house_ns:
                    next_house_ns = last_poll_ns + 100_000_000
                    self._housekeeping()
                if early_ns > MIN_WAIT_NS:
                    continue
                now_ns = last_poll_ns
            # a tick is due
            late_ns = now_ns - deadline_ns
            if late_ns > max_lag_ns:
                stats.slips += 1
                pacer.reanchor(next_tick_us)
                late_ns = 0
            elif late_ns < 0:
                late_ns = 0
            late_ns = int(late_ns)
            late_sum_ns += late_ns
            if late_ns > late_max_ns:
                late_max_ns = late_ns
            b = late_ns // bin_ns
            hist[b if b < last_bin else last_bin] += 1
            step()
            ticks += 1
            next_tick_us += tick_us
            if vehicle.t_us < next_poll_us:
                continue
            next_poll_us = vehicle.t_us + POLL_PERIOD_US
            if poll():                         # every POLL_PERIOD_US, not every tick
                unflushed = True               # flushed at the top of the loop
        if unflushed:
            self._flush()
        stats.ticks += ticks
        stats.input_s += input_ns * 1e-9
        stats.late_sum_us += late_sum_ns / 1000.0
        stats.late_max_us = max(stats.late_max_us, late_max_ns / 1000.0)
        stats.msgs_out = sum(link.packets_out for link in links)
        self._count_signing()
        stats.wall_s = (mono() - wall0_ns) * 1e-9
        stats.vehicle_s = (vehicle.t_us - t_start_us) * 1e-6
        return stats

    def _count_signing(self) -> None:
        """RunStats.signing_refused from the links' guard (one per vehicle: counted once)."""
        self.stats.signing_refused = sum({id(link.signing): link.signing.refused_total
                                          for link in self.links}.values())

    def _flush(self) -> None:
        for link in self.links:
            link.flush()

    def _fd_signature(self) -> int:
        return sum(link.fd_version for link in self.links)

    def _housekeeping(self) -> None:
        for link in self.links:
            link.housekeeping()
        self._collect_gone()
        self._count_kernel_drops()
        if self.housekeeping is not None:
            try:
                self.housekeeping()
            except Exception as e:
                self.stats.handler_errors += 1
                self._report("housekeeping", e, None)

    def close(self) -> None:
        for link in self.links:
            try:
                link.flush()
                link.close()
            except OSError:
                pass
