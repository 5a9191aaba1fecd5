"""The `mavquad` command (click). Sub-commands import their heavy modules lazily so that
`mavquad run` reaches its first heartbeat quickly."""
from __future__ import annotations

import math

import click

from firmware_sim.control.gains import PRESETS


def _floats(text: str, counts: tuple[int, ...], what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise click.BadParameter(f"{what} must be comma-separated numbers, got {text!r}") from None
    if len(values) not in counts:
        raise click.BadParameter(f"{what} needs {' or '.join(map(str, counts))} numbers, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise click.BadParameter(f"{what} must be finite")
    return values


def _speed(text: str) -> float | None:
    if text == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        raise click.BadParameter(f"speed must be a positive number or 'max', got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise click.BadParameter("speed must be a positive number or 'max'")
    return value


@click.group()
@click.version_option(package_name="mavquad")
def main() -> None:
    """mavquad: a MAVLink quadrotor flight-controller emulator (the PID cascade of
    'Research on PID Control of Quadrotor Drones Based on MATLAB')."""


@main.command()
@click.option("--to", "to_text", required=True, metavar="N,E,D[,YAW_DEG]",
              help="setpoint, local NED metres (down negative above ground), optional yaw in degrees; "
                   "a raw step at t = 0 (no trajectory shaping, unlike `run`): a far one flies at "
                   "the tilt limit and overshoots")
@click.option("--from", "from_text", default="0,0,-10", show_default=True, metavar="N,E,D",
              help="start position, at rest in hover (NED metres)")
@click.option("--duration", type=click.FloatRange(min=0.01, max=3600.0), required=True,
              help="vehicle seconds to fly")
@click.option("--gains", type=click.Choice(list(PRESETS)), default="tuned", show_default=True)
@click.option("--model", type=click.Choice(["full", "simplified"]), default="full", show_default=True,
              help="full = eq. 36, simplified = eq. 39")
@click.option("--speed", "speed_text", default="max", show_default=True, metavar="X|max",
              help="pace at X times real time, or as fast as possible")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--sensors", type=click.Choice(["ideal", "realistic"]), default="ideal", show_default=True,
              help="ideal: the cascade flies on the true state (the paper's experiment); realistic: "
                   "on the estimator's solution from noisy sensors, seeded by --seed (the estimator "
                   "settles 3 s at the start point before the step)")
@click.option("--log", "log_path", type=click.Path(dir_okay=False, writable=True), default=None,
              help="write the 100 Hz flight log here (CSV)")
@click.option("--wind", "wind_text", default="0,0,0", show_default=True, metavar="N,E,D",
              help="constant wind [m/s, NED]; acts through --drag")
@click.option("--drag", "drag_text", default="0,0,0", show_default=True, metavar="KX,KY,KZ",
              help="drag K_D of eq. 13 [N s/m] (0 = the paper's simplified case)")
@click.option("--turbulence", type=click.FloatRange(min=0.0, max=20.0), default=0.0, show_default=True,
              help="turbulence standard deviation [m/s], seeded by --seed")
@click.option("--fault", "fault_specs", multiple=True, metavar="motorN@Ts[:F] | UNIT@Ts:TYPE",
              help="repeatable: motor N (1 front, 2 right, 3 back, 4 left) at T s gets thrust "
                   "factor F (0 dead, default; 0.5 half), e.g. motor2@3s:0.5; or sensor UNIT (gps, "
                   "baro, mag, gyro, accel) at T s fails as TYPE (off, stuck, garbage, wrong, slow, "
                   "delayed, intermittent; ok: healthy again), e.g. gps@5s:off, with --sensors "
                   "realistic only.  T is vehicle seconds from the step, the log's t = 0 (with "
                   "--sensors realistic the 3 s settling comes before it); a later "
                   "spec on the same motor or sensor replaces an earlier one from its time")
def sim(to_text, from_text, duration, gains, model, speed_text, seed, sensors, log_path, wind_text,
        drag_text, turbulence, fault_specs):
    """Fly a setpoint step headless and print per-axis step-response figures.

    The step is the paper's experiment: the setpoint jumps at t = 0 and the cascade's raw
    response is measured (no trajectory shaping; `mavquad run` shapes its setpoints).  A
    step of a few metres stays linear; a far one (--to 100,0,-10) saturates the tilt and
    overshoots by tens of percent."""
    to = _floats(to_text, (3, 4), "--to")
    start = _floats(from_text, (3,), "--from")
    speed = _speed(speed_text)
    if to[2] > 0 or start[2] > 0:
        raise click.BadParameter("down must be <= 0: the ground is at down = 0")
    wind = _floats(wind_text, (3,), "--wind")
    drag = _floats(drag_text, (3,), "--drag")
    from mavquad.sim.fault_plan import SensorFaultEvent, parse_fault
    try:
        faults = [parse_fault(f) for f in fault_specs]
    except ValueError as e:
        raise click.BadParameter(str(e), param_hint="'--fault'") from None
    on_sensors = [spec for spec, e in zip(fault_specs, faults) if isinstance(e, SensorFaultEvent)]
    if on_sensors and sensors != "realistic":
        raise click.BadParameter(f"fault {on_sensors[0]!r}: a sensor fault needs --sensors realistic "
                                 "(ideal sensors have nothing to fail)", param_hint="'--fault'")
    if min(drag) < 0:
        raise click.BadParameter("--drag must be >= 0")
    if log_path:                          # refused before the flight, not after it
        import os
        folder = os.path.dirname(os.path.abspath(log_path))
        if not os.path.isdir(folder):
            raise click.BadParameter(f"{folder}: no such directory", param_hint="--log")
    from dataclasses import replace

    from firmware_sim import frames
    from firmware_sim.airframe import TABLE_3_1

    from mavquad.sim.plant import PlantConfig
    from mavquad.experiments.step import format_summary, run_step
    yaw = math.radians(to[3]) if len(to) == 4 else 0.0
    airframe = replace(TABLE_3_1, kd_x_n_s_m=drag[0], kd_y_n_s_m=drag[1], kd_z_n_s_m=drag[2])
    config = PlantConfig(model=model, wind_xyz_m_s=frames.paper_from_ned(*wind),
                         turbulence_sigma_m_s=turbulence)
    result = run_step(tuple(to[:3]), yaw, from_ned=tuple(start), duration_s=duration, gains=gains,
                      model=model, speed=speed, seed=seed, airframe=airframe, plant_config=config,
                      faults=faults, sensors=sensors)
    if log_path:
        import io

        from mavquad.io.atomic import atomic_write
        text = io.StringIO()
        result.log.write_csv(text)
        atomic_write(log_path, text.getvalue())     # a Ctrl-C mid-write leaves no torn CSV
    click.echo(f"gains {gains}, model {model}, sensors {sensors}, {duration:g} s from {start} to {to}")
    click.echo(format_summary(result))
    if sensors == "realistic":
        click.echo("realistic sensors: steps from the commanded start; the settling band "
                   "(2 cm, 0.5 deg) is below the hover noise, so 'never' is expected "
                   "(tools/bench_sensors.py measures settling in the band the noise allows)")


def _register_optional_commands() -> None:
    """Commands that live in their own modules (added as they exist)."""
    import importlib
    for module, name in (("mavquad.cli.run", "run"), ("mavquad.cli.paper", "paper"),
                         ("mavquad.cli.paper", "plot"), ("mavquad.cli.paper", "tune"),
                         ("mavquad.cli.mission", "mission"), ("mavquad.cli.params", "params"),
                         ("mavquad.cli.montecarlo", "montecarlo")):
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            if exc.name != module:
                raise
            continue
        main.add_command(getattr(mod, name))


_register_optional_commands()

if __name__ == "__main__":
    main()
