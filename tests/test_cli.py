"""The console script: --help everywhere, honest 'not landed' exits, one-line errors."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from turnout_twin.cli import build_parser

CLI = [str(Path(sys.executable).with_name("turnout-twin"))]
SUBCOMMANDS = ["demo", "replay", "run", "simulate-passage", "estimate-stiffness", "forecast", "recalibrate",
               "make-campaign", "bag-info", "validate-config"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=120)


def test_console_script_help_lists_every_subcommand():
    res = run("--help")
    assert res.returncode == 0
    for name in SUBCOMMANDS:
        assert name in res.stdout


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_subcommand_has_help(name, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args([name, "--help"])
    assert exc.value.code == 0
    assert "usage: turnout-twin " + name in capsys.readouterr().out


def test_simulate_passage_json_contract():
    res = run("simulate-passage", "--turnout", "plain_60e1", "--vehicle", "manchester_coach", "--speed-kmh", "100",
              "--dip-mm", "1.5", "--dip-length-m", "0.6", "--json")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    for key in ("speed_kmh", "peak_contact_force_kn", "peak_contact_force_lp250_kn", "static_wheel_load_kn", "bearers",
                "max_rail_displacement_mm", "wall_time_s"):
        assert key in doc
    assert doc["speed_kmh"] == 100.0 and len(doc["bearers"]) == 100
    assert set(doc["bearers"][0]) >= {"id", "x_m", "max_force_kn", "max_displacement_mm", "max_ballast_pressure_kpa"}
    # a 1.5 mm dip at 100 km/h lifts the peak well above the static wheel load, and filtering lowers it
    assert doc["peak_contact_force_kn"] > 1.5 * doc["static_wheel_load_kn"]
    assert doc["peak_contact_force_lp250_kn"] <= doc["peak_contact_force_kn"]


def test_simulate_passage_errors_are_one_line():
    res = run("simulate-passage", "--turnout", "plain_60e1", "--vehicle", "no_such_coach", "--speed-kmh", "100", "--json")
    assert res.returncode == 1 and res.stdout == "" and "no_such_coach" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    res = run("simulate-passage", "--turnout", "plain_60e1", "--vehicle", "manchester_coach", "--speed-kmh", "100",
              "--dip-mm", "1.5", "--json")
    assert res.returncode == 1 and "--dip-length-m" in res.stderr


def test_forecast_json_contract():
    res = run("forecast", "--turnout", "at_60e1_500_1in12", "--traffic", "er20_vienna", "--to-mgt", "2", "--samples", "1",
              "--json")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    for key in ("mgt", "bearers", "crossing_geometry_change_mm", "peak_contact_force_kn", "steps", "wall_time_s"):
        assert key in doc
    assert doc["mgt"][0] == 0.0 and doc["mgt"][-1] == pytest.approx(2.0)
    assert len(doc["crossing_geometry_change_mm"]) == len(doc["mgt"]) == len(doc["peak_contact_force_kn"])
    assert all(len(b["settlement_mm"]) == len(doc["mgt"]) for b in doc["bearers"])
    assert doc["crossing_geometry_change_mm"][-1] > doc["crossing_geometry_change_mm"][0]


def test_replay_of_a_missing_bag_is_one_line_error(tmp_path):
    res = run("replay", str(tmp_path / "nope"), "--out", str(tmp_path / "out"))
    assert res.returncode == 1
    assert res.stderr.strip().count("\n") == 0 and "no such bag" in res.stderr
    assert not (tmp_path / "out" / "logs").exists()  # no graph was started for nothing


def test_bag_info_json_and_one_line_error(tmp_path):
    import numpy as np

    from turnout_twin.bags import BagWriter, sensor_block

    bag = tmp_path / "b"
    with BagWriter(bag) as w:
        w.write("geophone/raw", sensor_block(stamp_ns=5, turnout_id="t", sensor_kind="geophone", channel_ids=["B001-cess"],
                                             sample_rate_hz=500, data=np.zeros((1, 10))), 5)
    res = run("bag-info", str(bag), "--json")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["topics"]["/turnout/geophone/raw"]["count"] == 1
    res = run("bag-info", str(tmp_path / "missing"), "--json")
    assert res.returncode == 1 and res.stdout == ""
    assert len(res.stderr.strip().splitlines()) == 1 and "missing" in res.stderr


def test_validate_config_good_and_bad(tmp_path):
    res = run("validate-config", "turnout", "plain_60e1", "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == {"kind": "turnout", "name": "plain_60e1", "valid": True, "bearers": 100,
                                      "channels": 200, "crossing_nose_x_m": None}
    from turnout_twin.config import config_path
    bad = tmp_path / "bad.yaml"
    bad.write_text(config_path("turnouts", "plain_60e1").read_text().replace("stiffness_kn_per_mm: 60", "stiffness_kn_per_mm: -60", 1))
    res = run("validate-config", "turnout", str(bad), "--json")
    assert res.returncode == 1 and res.stdout == ""
    line = res.stderr.strip()
    assert len(line.splitlines()) == 1 and "bad.yaml" in line and "stiffness_kn_per_mm" in line
