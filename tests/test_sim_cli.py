"""`mavquad sim`: the headless command."""
import math

from click.testing import CliRunner

from mavquad.cli import main
from mavquad.io.flight_log import COLUMNS, read_csv

REQUIRED = ("t_s, north_m, east_m, down_m, vn_m_s, ve_m_s, vd_m_s, roll_rad, pitch_rad, yaw_rad, "
            "p_rad_s, q_rad_s, r_rad_s, w1_rad_s, w2_rad_s, w3_rad_s, w4_rad_s, sp_north_m, "
            "sp_east_m, sp_down_m, sp_yaw_rad").split(", ")


def test_sim_prints_summary_and_writes_log(tmp_path):
    log = tmp_path / "step.csv"
    r = CliRunner().invoke(main, ["sim", "--to", "2,0,-10,90", "--duration", "4", "--log", str(log)])
    assert r.exit_code == 0, r.output
    for dof in ("north", "east", "down", "roll", "pitch", "yaw"):
        assert dof in r.output
    cols = read_csv(str(log))
    assert all(c in cols for c in REQUIRED) and set(COLUMNS) == set(cols)
    assert len(cols["t_s"]) == 400 and math.isclose(cols["t_s"][1] - cols["t_s"][0], 0.01)
    # MAVLink conventions: north is north, yaw 90 deg is east, positive
    assert abs(cols["north_m"][-1] - 2.0) < 0.02
    assert abs(cols["yaw_rad"][-1] - math.pi / 2) < math.radians(1)
    assert cols["sp_north_m"][0] == 2.0 and cols["sp_yaw_rad"][0] == math.pi / 2


def test_sim_flies_east_and_the_log_says_east(tmp_path):
    log = tmp_path / "east.csv"
    r = CliRunner().invoke(main, ["sim", "--to", "0,3,-10", "--duration", "3", "--log", str(log)])
    assert r.exit_code == 0
    cols = read_csv(str(log))
    assert cols["east_m"][-1] > 2.9
    assert max(cols["roll_rad"]) > 0.1     # rolled right (positive roll) to go east


def test_bad_arguments_get_a_clear_error():
    runner = CliRunner()
    for args in (["--to", "1,2"], ["--to", "1,2,x"], ["--to", "1,2,nan"], ["--to", "0,0,5"],
                 ["--to", "1,1,-10", "--speed", "-2"], ["--to", "1,1,-10", "--gains", "fast"]):
        r = runner.invoke(main, ["sim", "--duration", "1", *args])
        assert r.exit_code == 2, (args, r.output)
        assert "Error" in r.output and "Traceback" not in r.output
    r = runner.invoke(main, ["sim", "--to", "1,1,-10", "--duration", "0"])
    assert r.exit_code == 2


def test_paper_gain_set_from_the_cli():
    r = CliRunner().invoke(main, ["sim", "--to", "1,1,-11,30", "--duration", "2", "--gains", "paper-3.3",
                                  "--model", "simplified"])
    assert r.exit_code == 0 and "paper-3.3" in r.output


def test_wind_through_drag_and_seeded_turbulence(tmp_path):
    runner = CliRunner()
    base = ["sim", "--to", "0,0,-10", "--duration", "3", "--drag", "0.3,0.3,0.3"]
    r = runner.invoke(main, base + ["--wind", "0,8,0", "--log", str(tmp_path / "w.csv")])
    assert r.exit_code == 0, r.output
    cols = read_csv(str(tmp_path / "w.csv"))
    assert max(cols["east_m"]) > 0.005             # the gust pushed it east before the loop caught it
    logs = []
    for seed in ("1", "1", "2"):
        path = tmp_path / f"t{len(logs)}.csv"
        r = runner.invoke(main, base + ["--turbulence", "2", "--seed", seed, "--log", str(path)])
        assert r.exit_code == 0
        logs.append(path.read_text())
    assert logs[0] == logs[1] != logs[2]


def test_log_into_a_missing_directory_is_refused_before_the_flight(tmp_path):
    from click.testing import CliRunner
    from mavquad.cli import main
    r = CliRunner().invoke(main, ["sim", "--to", "1,0,-10", "--duration", "0.5",
                                  "--log", str(tmp_path / "no" / "such" / "x.csv")])
    assert r.exit_code == 2 and "no such directory" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "no").exists()
