"""The console script: --help everywhere, honest 'not landed' exits, one-line errors."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from turnout_twin.cli import EXIT_NOT_LANDED, build_parser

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


def test_subcommand_that_has_not_landed_says_so_and_fails():
    res = run("demo")
    assert res.returncode == EXIT_NOT_LANDED
    assert "not available yet" in res.stderr and "issue 7" in res.stderr
    assert res.stdout == ""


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
