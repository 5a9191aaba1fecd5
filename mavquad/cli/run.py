"""`mavquad run`: one vehicle, landed at home, served over MAVLink in real time until
Ctrl-C or SIGTERM.

Start-up order keeps the first HEARTBEAT well inside 1.5 s and errors clear: the options
are checked and the links opened first (a bad URL, a port in use or a missing serial
device is a one-line error before anything heavy is imported), then the vehicle is built
and the loop starts with a heartbeat at vehicle time 0.
"""
from __future__ import annotations

import json
import math
import signal
import sys

import click

DEFAULT_LINKS = ("udpout:127.0.0.1:14550", "udpout:127.0.0.1:14540")
# PX4 SITL's default home (Zurich, Irchel park): lat, lon [deg], altitude AMSL [m].
DEFAULT_HOME = (47.397742, 8.545594, 488.0)
RESERVED_SYSIDS = (0, 245, 255)      # broadcast, MAVSDK, QGC/MAVProxy
# run's sensors without --sensors or a SIM_SENSORS in --params (host/session.py RUN_SENSORS,
# repeated here so that a bad option is answered before the vehicle's modules are imported)
RUN_SENSORS = "realistic"


def _parse_home(text: str) -> tuple[float, float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise click.BadParameter(f"expected LAT,LON,ALT_M, got {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise click.BadParameter(f"expected three finite numbers LAT,LON,ALT_M, got {text!r}")
    lat, lon, alt = values
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0 and -500.0 <= alt <= 10000.0):
        raise click.BadParameter(f"home {text!r} out of range (lat -90..90, lon -180..180, "
                                 "alt -500..10000 m)")
    return lat, lon, alt


def _sysid(ctx, param, value: int) -> int:
    if value in RESERVED_SYSIDS:
        raise click.BadParameter(f"{value} is reserved (0 broadcast, 245 MAVSDK, 255 QGC and MAVProxy)")
    return value


def _open_links(urls, sysid: int, limits=None):
    from mavquad.transports import DEFAULT_LIMITS, LinkError, LinkURLError, open_link, parse_link_url
    limits = limits or DEFAULT_LIMITS
    specs = []
    for url in urls:
        try:
            specs.append(parse_link_url(url))
        except LinkURLError as e:
            raise click.BadParameter(str(e), param_hint="'--link'") from None
    links = []
    try:
        for i, spec in enumerate(specs):
            links.append(open_link(spec, sysid, link_id=i, limits=limits))
    except (LinkError, OSError) as e:
        for link in links:
            link.close()
        raise click.ClickException(str(e)) from None
    return links


def _console_to_stderr(quiet: bool) -> None:
    """The vehicle's events (host/console.py, logger "mavquad.vehicle") on stderr, as
    "mavquad: [  12.34 s] ..."; --quiet keeps only errors."""
    import logging
    log = logging.getLogger("mavquad.vehicle")
    if not any(getattr(h, "mavquad_console", False) for h in log.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("mavquad: %(message)s"))
        handler.mavquad_console = True
        log.addHandler(handler)
    log.setLevel(logging.ERROR if quiet else logging.INFO)
    log.propagate = False


@click.command()
@click.option("--link", "links", multiple=True, metavar="URL",
              help="MAVLink connection, repeatable: udpout:HOST:PORT, udpin:HOST:PORT, "
                   "tcpin:HOST:PORT, /dev/ttyUSB0,57600 or serial:/dev/ttyUSB0:57600 "
                   f"[default: {' and '.join(DEFAULT_LINKS)}]")
@click.option("--speed", type=click.FloatRange(min=0.01, max=1000.0), default=1.0, metavar="FACTOR",
              show_default=True, help="pace at FACTOR times real time (vehicle time everywhere)")
@click.option("--sysid", type=click.IntRange(1, 254), default=1, show_default=True,
              callback=_sysid, help="MAVLink system id of the vehicle")
@click.option("--profile", type=click.Choice(["ardupilot", "px4"]), default="ardupilot",
              show_default=True, help="how modes and names are encoded on the wire")
@click.option("--home", "home_text", default=",".join(map(str, DEFAULT_HOME)),
              show_default=True, metavar="LAT,LON,ALT_M",
              help="home position (AMSL altitude); default: a --mission .plan's plannedHomePosition, "
                   "else PX4 SITL's Zurich home")
@click.option("--params", "params_path", type=click.Path(dir_okay=False), default=None,
              help="parameter file, MAVProxy .parm or QGC .params (told by content): loaded at "
                   "start, saved on change in its own format; its directory must exist")
@click.option("--mission", "mission_path", type=click.Path(dir_okay=False, exists=True), default=None,
              help="mission to load at start: QGC WPL 110 text, or a QGC .plan file (its mission, "
                   "geofence and rally points, as if uploaded)")
@click.option("--signing-key", "signing_path", type=click.Path(dir_okay=False), default=None,
              metavar="FILE",
              help="MAVLink 2 signing state: a 'key HEX' line (64 hex digits) to start signed, and the "
                   "timestamp the vehicle saves; SETUP_SIGNING writes it [default: the --params "
                   "FILE.signing, else kept in memory only] (docs/SIGNING.md)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="seed of the plant's and the sensors' noise")
@click.option("--sensors", type=click.Choice(["ideal", "realistic"]), default=None,
              help="realistic: noisy IMU, GPS, baro and compass and the firmware's estimator, as SITL "
                   "(arming waits about 1.2 s for it; hover holds about 0.14 m RMS); ideal: the "
                   "controllers fly on the true state, to the centimetre (the paper's experiment). "
                   "Sets SIM_SENSORS, over a SIM_SENSORS in --params [default: the --params file's "
                   "SIM_SENSORS, else realistic]")
@click.option("--log", "log_dir", type=click.Path(file_okay=False), default=None,
              help="write a .tlog of every message sent and received into this directory")
@click.option("--count", type=int, default=1, show_default=True, metavar="N",
              help="fly N vehicles in this process (sysids from --instance + 1, each on its own "
                   "ports: docs/RUN.md, Fleets)")
@click.option("--instance", type=int, default=None, metavar="I",
              help="the first vehicle's SITL instance number: sysid I + 1 and instance I's ports "
                   "(udp 14550 and 14540 + I; ardupilot also tcp 5760 + 10 I)")
@click.option("--spacing", "spacing_m", type=float, default=5.0, show_default=True, metavar="M",
              help="a fleet's homes: M metres apart, due east of --home (or on a grid)")
@click.option("--layout", type=click.Choice(["line", "grid"]), default="line", show_default=True,
              help="a fleet's homes on a line due east or on a grid (north rows, east columns)")
@click.option("--port-step", type=click.IntRange(0, 1000), default=10, show_default=True,
              metavar="K", help="with --count and --link: vehicle k's ports are the link's + k K")
@click.option("--quiet", is_flag=True,
              help="print only the start-up banner and errors, not the vehicle's events")
@click.option("--tcp-max-clients", type=click.IntRange(1, 1000), default=16, show_default=True,
              help="TCP clients served per tcpin link; one more is closed at once (logged)")
@click.option("--tcp-idle-timeout", type=click.FloatRange(min=0.0), default=60.0, show_default=True,
              metavar="S", help="close a TCP client that sends no valid MAVLink message for S wall "
                                "seconds (0: never)")
@click.option("--udp-max-peers", type=click.IntRange(1, 1000), default=16, show_default=True,
              help="peers served (sent telemetry) per udpin link; a new one replaces the peer "
                   "silent longest if it has been silent 5 s, else it is refused (logged)")
@click.option("--stats", "stats_out", is_flag=True, hidden=True,
              help="print the loop's measurements as one JSON line on stderr at exit")
def run(links, speed, sysid, profile, home_text, params_path, mission_path, signing_path, seed, sensors,
        log_dir, count, instance, spacing_m, layout, port_step, quiet, tcp_max_clients,
        tcp_idle_timeout, udp_max_peers, stats_out):
    """Serve one vehicle over MAVLink until Ctrl-C.

    The vehicle starts landed and disarmed at home and speaks MAVLink 2 as sysid/compid
    N/1. With no --link it sends to 127.0.0.1:14550 (QGroundControl) and 127.0.0.1:14540
    (MAVSDK), as PX4 SITL does. It flies on realistic sensors and the estimator, as SITL
    does (arm once the estimator has settled, about 1.2 s after start); --sensors ideal
    flies on the true state. On exit it saves the parameters (--params) and closes the
    log and the sockets.

    \b
    Examples:
      mavquad run --link udpin:127.0.0.1:14560          # pymavlink/MAVProxy udpout clients
      mavquad run --link tcpin:127.0.0.1:5760 --params vehicle.parm --log logs
      mavquad run --link /dev/ttyUSB0,57600 --profile px4
      mavquad run --sensors ideal                       # on the true state, to the cm
    """
    # no --home: Session takes a .plan's plannedHomePosition, else DEFAULT_HOME
    given = click.get_current_context().get_parameter_source("home_text") != click.core.ParameterSource.DEFAULT
    home = _parse_home(home_text) if given else None
    _console_to_stderr(quiet)
    from mavquad.transports.limits import LinkLimits
    limits = LinkLimits(tcp_max_clients=tcp_max_clients, tcp_idle_timeout_s=tcp_idle_timeout,
                        udp_max_peers=udp_max_peers)
    if count != 1 or instance is not None:
        if signing_path is not None:
            raise click.BadParameter("is for one vehicle; a fleet keeps each vehicle's key beside "
                                     "its --params (FILE.signing)", param_hint="'--signing-key'")
        _run_fleet(links, speed, sysid, profile, home, params_path, mission_path, seed, log_dir,
                   count, instance, spacing_m, layout, port_step, stats_out, sensors, limits)
        return
    opened = _open_links(links or DEFAULT_LINKS, sysid, limits)

    def build():
        from mavquad.host.session import Session
        return Session(opened, speed=speed, sysid=sysid, profile=profile, home=home,
                       params_path=params_path, seed=seed, log_dir=log_dir,
                       mission_path=mission_path, signing_path=signing_path, sensors=sensors,
                       sensors_default=RUN_SENSORS)
    _serve(build, opened, stats_out)


def _serve(build, opened_links, stats_out: bool) -> None:
    """Build the session (`build()`; a SessionError is one line), print its banner, serve
    until SIGINT/SIGTERM, then close it (or, if it was never built, the opened links)."""
    stop = {"flag": False}

    def _stop(signum, frame):
        stop["flag"] = True

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    session = None
    try:
        from mavquad.host.session import SessionError
        try:
            session = build()
        except SessionError as e:
            raise click.ClickException(str(e)) from None
        for line in session.banner():
            click.echo(f"mavquad: {line}", err=True)
        sys.stderr.flush()
        stats = session.run(lambda: stop["flag"])
    finally:
        if session is not None:
            session.close()
        else:
            for link in opened_links:
                link.close()
        for s, h in old.items():
            signal.signal(s, h)
    if stats_out:
        click.echo(json.dumps(stats.summary()), err=True)


def _run_fleet(links, speed, sysid, profile, home, params_path, mission_path, seed, log_dir,
               count, instance, spacing_m, layout, port_step, stats_out, sensors=None,
               limits=None):
    """--count / --instance: lay the fleet out (one line per problem), open every vehicle's
    links, serve them in one loop (one vehicle: the plain Session with instance I's
    conventions)."""
    from mavquad.host.instances import FleetError, layout_fleet
    ctx = click.get_current_context()
    sysid_given = ctx.get_parameter_source("sysid") != click.core.ParameterSource.DEFAULT
    if home is None:
        from mavquad.host.session import DEFAULT_HOME as _HOME, planned_home
        home = (planned_home(mission_path) if mission_path else None) or _HOME
    if log_dir is not None and count > 1:
        from mavquad.io.tlog import log_directory
        try:
            log_directory(log_dir)
        except (OSError, ValueError) as e:
            raise click.ClickException(f"--log {e}") from None
    try:
        members = layout_fleet(count=count, profile=profile, home=home, links=list(links) or None,
                               instance=instance or 0, sysid=sysid if sysid_given else None,
                               spacing_m=spacing_m, layout=layout, port_step=port_step,
                               params_path=params_path, log_dir=log_dir)
    except FleetError as e:
        raise click.ClickException(str(e)) from None
    from mavquad.transports import LinkError, open_link
    opened: list[list] = []
    n = 0
    try:
        for m in members:
            mine = []
            opened.append(mine)
            for spec in m.links:
                mine.append(open_link(spec, m.sysid, link_id=n, limits=limits))
                n += 1
    except (LinkError, OSError) as e:
        for mine in opened:
            for link in mine:
                link.close()
        raise click.ClickException(f"vehicle sysid {m.sysid}: {e}") from None

    def build():
        from mavquad.host.fleet import FleetSession
        from mavquad.host.session import Session
        if len(members) == 1:
            m = members[0]
            return Session(opened[0], speed=speed, sysid=m.sysid, profile=profile,
                           home=m.home, params_path=m.params_path, seed=seed,
                           log_dir=m.log_dir, mission_path=mission_path, sensors=sensors,
                           sensors_default=RUN_SENSORS)
        return FleetSession(members, opened, profile=profile, speed=speed, seed=seed,
                            sensors=sensors, sensors_default=RUN_SENSORS, mission_path=mission_path)
    _serve(build, [link for mine in opened for link in mine], stats_out)


if __name__ == "__main__":
    run()
