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


def test_fixed_points_say_what_they_searched(capsys):
    # the coverage in JSON is the search's own record (181 directions on the energy level,
    # 1-D), and a search where every stride fails says so rather than printing no result
    code, out, _ = run(capsys, "fixed-points", "slip", "--v0", "5", "--phi0", "22", "--json")
    cov = json.loads(out)["coverage"]
    assert code == 0 and cov["n_delta"] == 181 and cov["n_v"] == 1 and not cov["all_failed"]
    assert cov["strides"] >= 181 and cov["delta_step_deg"] == pytest.approx(89.5 / 180)
    code, out, _ = run(capsys, "fixed-points", "slip", "--v0", "1e308", "--phi0", "22")
    assert code == 0 and "no fixed point found" in out and "every stride failed" in out
    code, out, _ = run(capsys, "fixed-points", "damped", "--v0", "5", "--phi0", "20", "-q",
                       "--set", "damping=0", "--set", "hip_torque=0", "--json")
    doc = json.loads(out)
    # without damping or torque the leg is a SLIP: a fixed point at every speed, one family
    assert doc["fixed_points"] == [] and len(doc["families"]) == 1
    assert min(abs(complex(*z) - 1) for z in doc["families"][0]["multipliers"]) < 1e-6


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


# ---------------------------------------------------------------------------------------
# bad input as a new user types it: exit 2, one line naming what was typed, nothing written


@pytest.mark.parametrize("argv, fragment", [
    (["reproduce", "--quick", "--out", "/dev/null/x"], "/dev/null/x"),
    (["figure", "fig5", "--data", "DIR/e.txt", "--out", "DIR/f.png"], "e.txt"),
    (["figure", "fig5", "--data", "DIR/missing.nc", "--out", "DIR/f.png"], "missing.nc"),
    (["fixed-points", "segmented", "--v0", "5", "--phi0", "22", "--set",
      "knee_rest_angle_deg=190"], "--set knee_rest_angle_deg=190"),
    (["simulate", "slip", "--v0", "5", "--phi0", "22", "--set", "stiffness=abc"],
     "--set stiffness=abc"),
    (["fixed-points", "muscle", "--v0", "5", "--phi0", "22", "--v-range", "3"], "--v-range"),
    (["fixed-points", "slip", "--v0", "5", "--phi0", "22", "--v-range", "1:2"], "muscle"),
    (["sweep", "slip", "--v0", "1:2:3", "--phi0", "0:1:2", "--out", "/dev/null/x.nc"],
     "/dev/null"),
])
def test_new_user_mistakes_are_one_line_exit_2(tmp_path, capsys, argv, fragment):
    (tmp_path / "e.txt").write_text("not a sweep\n")
    argv = [a.replace("DIR", str(tmp_path)) for a in argv]
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err = run(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert fragment in lines[0] and lines[0].startswith("bipedmj: error:")
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_fig5_refuses_an_ambiguous_folder(tmp_path, capsys):
    """A folder with two sweeps of one model: the figure says which, instead of picking one."""
    from bipedmj import SweepSpec, params_for, run_sweep

    for name, phi in (("a.nc", (22.0,)), ("b.nc", (24.0,))):
        run_sweep(SweepSpec(params=params_for("slip"), v0=(5.0,), phi0_deg=phi, time=1.0),
                  str(tmp_path / name), workers=1, progress=False)
    code, out, err = run(capsys, "figure", "fig5", "--data", str(tmp_path), "--out",
                         str(tmp_path / "f.png"))
    assert code == 2 and "two slip sweeps" in err and "a.nc" in err and "b.nc" in err
    assert not (tmp_path / "f.png").exists()


def test_reproduce_keeps_an_existing_report(tmp_path, capsys):
    report = tmp_path / "REPRODUCTION.md"
    report.write_text("an earlier run\n")
    code, out, err = run(capsys, "reproduce", "--quick", "--out", str(tmp_path))
    assert code == 2 and "--force" in err and str(report) in err
    assert report.read_text() == "an earlier run\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["REPRODUCTION.md"]


def test_reproduce_writes_outside_the_committed_results_by_default():
    from bipedmj.cli.main import build_parser

    args = build_parser().parse_args(["reproduce", "--quick"])
    assert args.out == "reproduction" and "renders" not in args.out


def test_simulate_json_has_the_inputs_and_parameters(capsys):
    code, out, _ = run(capsys, "simulate", "slip", "--v0", "5", "--phi0", "22", "--delta0", "3",
                       "--strides", "2", "--set", "stiffness=21000", "--json")
    doc = json.loads(out)
    assert code == 0
    assert (doc["v0"], doc["phi0_deg"], doc["delta0_deg"], doc["max_strides"]) == (5.0, 22.0, 3.0, 2)
    assert doc["params"]["stiffness"] == 21000.0 and doc["params"]["leg_length"] == 1.0
    assert doc["outcome"] == "RUNNING" and doc["reason"] == "STRIDE_COUNT"


def test_help_names_the_muscle_search_range(capsys):
    with pytest.raises(SystemExit):
        main(["fixed-points", "--help"])
    out = capsys.readouterr().out
    assert "--v-range" in out and "0.3*v0" in out


def test_version_and_help_are_fast():
    """--version and --help import no scientific stack: no numba, scipy, xarray, mujoco."""
    code = ("import sys, runpy; sys.argv = ['bipedmj', '--version']\n"
            "try:\n    runpy.run_module('bipedmj', run_name='__main__')\n"
            "except SystemExit:\n    pass\n"
            "heavy = [m for m in ('numba', 'scipy', 'xarray', 'mujoco', 'matplotlib', 'dask')"
            " if m in sys.modules]\nprint(heavy)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.stdout.strip().splitlines()[-1] == "[]", p.stdout + p.stderr


def test_quiet_and_verbose(tmp_path, capsys):
    """-q: nothing on stderr (no progress bar); -v: the diagnostics (here: a resumed sweep);
    results on stdout either way."""
    out = tmp_path / "s.nc"
    args = ["sweep", "slip", "--v0", "5:6:2", "--phi0", "20:24:3", "--time", "2", "--workers",
            "1", "--out", str(out)]
    code, stdout, err = run(capsys, "-q", *args)
    assert code == 0 and stdout.strip() == str(out) and err == ""
    code, stdout, err = run(capsys, "-v", *args, "--force", "--chunk-size", "1")
    assert code == 0 and stdout.strip() == str(out) and "%" in err  # the progress bar


# ---------------------------------------------------------------------------------------
# a closed pipe, and -q/-v wherever they stand


def _pipe_closed_early(argv):
    """Run bipedmj with stdout into a pipe of one page (4 KiB), read one line, close the
    pipe. The outputs used are longer than the pipe holds, so the child is still writing
    when the reader goes away, whatever the timing."""
    import fcntl
    import os

    if not hasattr(fcntl, "F_SETPIPE_SZ"):
        pytest.skip("needs Linux's F_SETPIPE_SZ")
    r, w = os.pipe()
    fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, 4096)
    assert fcntl.fcntl(w, fcntl.F_GETPIPE_SZ) == 4096
    p = subprocess.Popen([sys.executable, "-m", "bipedmj", *argv], stdout=w,
                         stderr=subprocess.PIPE)
    os.close(w)
    with os.fdopen(r, "rb", buffering=0) as f:
        first = f.readline()
    err = p.stderr.read().decode()
    p.stderr.close()
    return first, p.wait(timeout=120), err


@pytest.mark.parametrize("argv", [
    ["params", "muscle", "--json"],
    ["simulate", "slip", "--v0", "5", "--phi0", "21.2", "--json"],
])
def test_a_closed_pipe_ends_quietly_with_status_141(capsys, argv):
    # the output really is longer than the pipe and the line read (~8 and 12 kB), so the
    # child meets the closed pipe
    code, out, _ = run(capsys, *argv)
    assert code == 0 and len(out) > 4096 + 100
    first, status, err = _pipe_closed_early(argv)
    assert first == b"{\n"
    assert status == 141 and err == ""  # 128 + SIGPIPE; no traceback, no "Exception ignored"


def test_another_broken_pipe_is_a_bug_with_its_traceback(tmp_path):
    # a BrokenPipeError that is not stdout's (here raised by the command, stdout a file)
    code = ("import importlib, sys\nM = importlib.import_module('bipedmj.cli.main')\n"
            "def boom(args):\n    raise BrokenPipeError('a worker pipe')\n"
            "M.COMMANDS['params'].run = boom\nsys.exit(M.main(['params', 'slip']))\n")
    with open(tmp_path / "out.txt", "w") as fh:
        p = subprocess.run([sys.executable, "-c", code], stdout=fh, stderr=subprocess.PIPE,
                           text=True, timeout=120)
    assert p.returncode == 1 and "Traceback" in p.stderr and "a worker pipe" in p.stderr


def test_every_command_takes_q_and_v_after_it():
    from bipedmj.cli.main import COMMANDS, build_parser

    ap = build_parser()
    (sub,) = [a for a in ap._actions if a.dest == "command"]
    assert set(sub.choices) == set(COMMANDS)
    for name, p in sub.choices.items():
        for flag in ("-q", "--quiet", "-v", "--verbose"):
            assert flag in p._option_string_actions, (name, flag)


@pytest.mark.parametrize("before, after, level", [
    ([], [], "WARNING"), (["-v"], [], "INFO"), ([], ["-v"], "INFO"), ([], ["-vv"], "DEBUG"),
    (["-v"], ["-v"], "DEBUG"), (["-q"], [], "ERROR"), ([], ["-q"], "ERROR"),
    (["-q"], ["-q"], "ERROR"),
])
def test_q_and_v_before_or_after_the_command_set_the_log_level(capsys, before, after, level):
    import logging

    code, out, err = run(capsys, *before, "simulate", "slip", "--v0", "5", "--phi0", "22",
                         "--strides", "1", *after)
    assert code == 0 and "RUNNING" in out
    assert logging.getLevelName(logging.getLogger("bipedmj").level) == level


@pytest.mark.parametrize("before, after", [
    (["-q"], ["-v"]), (["-v"], ["-q"]), ([], ["-q", "-v"]), ([], ["-v", "-q"]),
])
def test_q_and_v_exclude_each_other_wherever_they_stand(capsys, before, after):
    code, out, err = run(capsys, *before, "simulate", "slip", "--v0", "5", "--phi0", "22",
                         "--strides", "1", *after)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert "-q/--quiet" in lines[0] and "-v/--verbose" in lines[0]


def test_quiet_after_the_sweep_command(tmp_path, capsys):
    """The issue's case: ``bipedmj sweep ... -q`` prints no progress bar."""
    out = tmp_path / "s.nc"
    code, stdout, err = run(capsys, "sweep", "slip", "--v0", "5:6:2", "--phi0", "20:24:2",
                            "--time", "1", "--workers", "1", "--out", str(out), "-q")
    assert code == 0 and stdout.strip() == str(out) and err == ""


def test_a_second_reproduction_into_one_folder_is_refused_while_the_first_runs(tmp_path,
                                                                            capsys):
    """The report's lock (held here as a running reproduction holds it) refuses a second
    run at once, before any study: nothing is computed or written."""
    from bipedmj.sweep.lock import output_lock

    with output_lock(str(tmp_path / "REPRODUCTION.md")):
        code, _, err = run(capsys, "reproduce", "--quick", "--out", str(tmp_path))
    assert code == 2 and "being written by another run" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data"]
    assert not list((tmp_path / "data").iterdir())
