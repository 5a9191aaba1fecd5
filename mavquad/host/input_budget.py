"""How much wall time the run loop may give to input (reading sockets, handling messages,
sending the answers) before it steps the vehicle again.

Each physics tick earns INPUT_SHARE of the tick's wall period (at --speed 1 and 1 kHz
physics: 0.75 ms per 1 ms tick); what is not used is saved up to INPUT_BURST_TICKS ticks'
worth (a burst -- a mission upload, ten clients connecting -- is handled at once), and what
a wake overspends (a datagram holding many messages) is paid back by the next ticks before
any socket is read again.  One wake takes at most MAX_RECORDS_PER_WAKE reads and
MAX_WAKE_NS of wall time, so the ticks that follow it are little late.  However fast input
arrives, it takes at most INPUT_SHARE of the loop's time on average (ticks, paced at real
time, earn the budget) and the vehicle at least the rest: at 1x a tick costs about 20 us,
and the vehicle keeps time.  The tokens are counted lazily (from the tick count at
each wake), so the tick path costs nothing extra.
"""
from __future__ import annotations

INPUT_SHARE = 0.75           # of each tick's wall period input may use while input waits: a
                             # tick costs 20 us at 1x, so the vehicle keeps time; at 0.5, 10
                             # clients x 200 commands/s (30 % of a core) fell behind whenever
                             # other processes took half the machine (median ACK 0.45 s)
INPUT_BURST_TICKS = 20       # unused budget kept at most this many ticks' worth
MIN_BURST_NS = 2_000_000     # ... and at least 2 ms (at high --speed a tick is microseconds)
MAX_RECORDS_PER_WAKE = 64    # reads (datagrams, stream chunks) handled per wake at most
MAX_WAKE_NS = 1_000_000      # ... and at most 1 ms of wall time, whatever is saved up: the
                             # ticks after a wake are at most about this late (measured under
                             # a flood without it: p99 lateness 10-20 ms at 1x)


def budget_ns(tick_wall_ns: float, share: float = INPUT_SHARE,
              burst_ticks: int = INPUT_BURST_TICKS) -> tuple[float, float]:
    """(earned per tick, most saved up) [ns of wall time] for a tick of `tick_wall_ns`.

    The run loop keeps the tokens itself, in local variables (runtime.RunLoop.run): at 1x it
    wakes every tick, and three method calls a wake measured +7.7 % function calls per
    vehicle second (sys.setprofile count, 39,232 -> 42,241)."""
    earn_ns = share * tick_wall_ns
    return earn_ns, max(earn_ns * burst_ticks, float(MIN_BURST_NS))
