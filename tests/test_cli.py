"""The command line: JSON contract, human output, and bad input (exit 2, one line)."""

import json
import math
import subprocess
import sys

import pytest

from bipedmj.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_fixed_points_json_contract(capsys):
    code, out, _ = run(capsys, "fixed-points", "slip", "--v0", "5", "--phi0", "22", "--json")
    assert code == 0
    doc = json.loads(out)
    assert set(doc) >= {"model", "engine", "v0", "phi0_deg", "params", "fixed_points"}
    assert doc["engine"] == "reference" and doc["params"]["stiffness"] == 20000.0
    fps = doc["fixed_points"]
    assert [f["delta_deg"] for f in fps] == sorted(f["delta_deg"] for f in fps)
    stable = [f for f in fps if f["stable"]]
    assert len(stable) == 1 and abs(stable[0]["multipliers"][0]) < 1
    assert stable[0]["v"] == pytest.approx(5.0, rel=1e-8)


def test_simulate_json_contract(capsys):
    code, out, _ = run(capsys, "simulate", "segmented", "--v0", "5", "--phi0", "22", "--json",
                       "--set", "knee_rest_angle_deg=170")
    assert code == 0
    doc = json.loads(out)
    assert doc["outcome"] == "PERIODIC" and doc["engine"] == "reference"
    assert doc["strides"] == len(doc["touchdowns"]) - 1
    assert doc["touchdowns"][0] == {"t": 0.0, "v": 5.0, "delta_deg": 0.0}
    assert doc["steady"]["v"] == pytest.approx(5.0, rel=1e-8)
    # the steady state is the last touchdown
    assert doc["steady"]["delta_deg"] == doc["touchdowns"][-1]["delta_deg"]


def test_simulate_failure_is_an_outcome(capsys):
    code, out, _ = run(capsys, "simulate", "slip", "--v0", "1", "--phi0", "35", "--json")
    assert code == 0 and json.loads(out)["outcome"] == "BACKDROPPED"
    assert json.loads(out)["steady"] is None


def test_human_output_is_a_table(capsys):
    code, out, _ = run(capsys, "fixed-points", "slip", "--v0", "5", "--phi0", "22")
    assert code == 0 and "delta (deg)" in out and "True" in out
    code, out, _ = run(capsys, "params", "segmented")
    assert code == 0 and "knee_rest_angle_deg" in out and "N m/rad" in out


@pytest.mark.parametrize("argv, fragment", [
    (["simulate", "walker", "--v0", "5", "--phi0", "22"], "walker"),
    (["simulate", "slip", "--v0", "-5", "--phi0", "22"], "v0"),
    (["simulate", "slip", "--v0", "5", "--phi0", "95"], "phi0"),
    (["simulate", "slip", "--v0", "five", "--phi0", "22"], "five"),
    (["simulate", "slip", "--v0", "5", "--phi0", "22", "--set", "stifness=1"], "stifness"),
    (["simulate", "slip", "--v0", "5", "--phi0", "22", "--set", "stiffness=-3"], "stiffness"),
    (["simulate", "slip", "--v0", "5", "--phi0", "22", "--set", "stiffness"], "NAME=VALUE"),
    (["simulate", "slip", "--v0", "5", "--phi0", "22", "--time", "0"], "time"),
    (["fixed-points", "segmented", "--v0", "5", "--phi0", "22", "--set", "knee_rest_angle_deg=190"],
     "knee_rest_angle"),
    (["fixed-points", "muscle", "--v0", "5", "--phi0", "22", "--set", "stim0=nan"], "stim0"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err


def test_console_entry_point_exit_status():
    # the installed script and python -m agree, and bad input exits 2 without a traceback
    p = subprocess.run([sys.executable, "-m", "bipedmj", "simulate", "slip", "--v0", "0",
                        "--phi0", "22"], capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr and "v0" in p.stderr
    p = subprocess.run([sys.executable, "-m", "bipedmj", "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and "fixed-points" in p.stdout


def test_degrees_on_the_command_line(capsys):
    code, out, _ = run(capsys, "simulate", "slip", "--v0", "5", "--phi0", "22", "--delta0", "6",
                       "--strides", "1", "--json")
    doc = json.loads(out)
    assert doc["touchdowns"][0]["delta_deg"] == pytest.approx(6.0)
    assert math.isfinite(doc["touchdowns"][1]["delta_deg"])
