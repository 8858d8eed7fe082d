"""``bipedmj continue``: its JSON is the library's branch in the CLI's units, strict, and
written atomically; bad input exits 2 with one line."""

import contextlib
import io
import json
import math

import pytest

from bipedmj.analysis.continuation import continue_fixed_points
from bipedmj.analysis.fixed_points import search
from bipedmj.cli import main
from bipedmj.legs.segmented import SegmentedParams
from bipedmj.legs.slip import SlipParams
from bipedmj.maps import make_map

V = 5.0
PHI0_DEG = 22.0


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _main_stdout(*argv) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(list(argv)) == 0
    return buf.getvalue()


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def _start(params, phi0):
    fps = search(params, V, phi0).points
    return next(fp for fp in fps if fp.stable)


@pytest.fixture(scope="module")
def phi0_doc():
    return _strict(_main_stdout("continue", "slip", "--from", "5,22", "--param", "phi0",
                                "--json"))


@pytest.fixture(scope="module")
def library_branch():
    """What the command should have run: the stable fixed point at (5 m/s, 22 deg), phi0 in
    the default range 22 -+ 15 deg."""
    phi0 = math.radians(PHI0_DEG)
    fp = _start(SlipParams(), phi0)
    return continue_fixed_points(SlipParams(), V, start=(phi0, fp.delta),
                                 lo=math.radians(7.0), hi=math.radians(37.0))


def test_phi0_branch_is_the_librarys_in_degrees(phi0_doc, library_branch):
    doc = phi0_doc
    assert doc["model"] == "slip" and doc["engine"] == "reference" and doc["param"] == "phi0"
    assert doc["params"] == SlipParams().cli_dict()
    assert len(doc["branch"]) == len(library_branch.points)
    for row, p in zip(doc["branch"], library_branch.points):
        assert set(row) == {"phi0", "v", "delta_deg", "multipliers", "stable"}
        assert row == {"phi0": math.degrees(p.param), "v": p.v, "delta_deg": p.delta_deg,
                       "multipliers": [p.multiplier], "stable": p.stable}
    assert len(doc["bifurcations"]) == len(library_branch.bifurcations)
    for row, b in zip(doc["bifurcations"], library_branch.bifurcations):
        row = {k: x for k, x in row.items() if k != "class"}  # a flip's class: below
        assert row == {"type": b.type, "param_value": b.param_deg, "v": b.v,
                       "delta_deg": math.degrees(b.delta), "multipliers": [b.multiplier],
                       "residual": b.residual}


def test_band_ends_are_a_flip_and_a_fold(phi0_doc):
    kinds = {b["type"]: b for b in phi0_doc["bifurcations"]}
    assert sorted(kinds) == ["flip", "fold"] and len(phi0_doc["bifurcations"]) == 2
    assert kinds["flip"]["param_value"] == pytest.approx(20.9231, abs=1e-4)
    assert kinds["fold"]["param_value"] == pytest.approx(23.1865, abs=1e-4)
    assert kinds["flip"]["multipliers"][0] == pytest.approx(-1.0, abs=1e-6)
    assert kinds["fold"]["multipliers"][0] == pytest.approx(1.0, abs=1e-6)
    # the flip's class (analysis.flips; tested there), checked just below it in degrees
    c = kinds["flip"]["class"]
    assert c["kind"] == "subcritical" and c["confirmed"] and c["normal_form_c"] < 0
    assert 20.0 < c["checked_at"] < kinds["flip"]["param_value"]
    assert "class" not in kinds["fold"]
    # the default range, in degrees
    assert all(7.0 <= row["phi0"] <= 37.0 for row in phi0_doc["branch"])


def test_stable_iff_multiplier_inside_the_unit_circle(phi0_doc):
    rows = phi0_doc["branch"]
    assert any(r["stable"] for r in rows) and not all(r["stable"] for r in rows)
    for r in rows:
        assert r["stable"] == (abs(r["multipliers"][0]) < 1.0)


def test_out_writes_the_same_json_atomically(tmp_path, capsys):
    out = tmp_path / "branch.json"
    argv = ["continue", "slip", "--from", "5,22", "--param", "phi0", "--range", "20.5:24"]
    code, text, _ = run(capsys, *argv, "--json", "--out", str(out))
    assert code == 0
    assert _strict(out.read_text()) == _strict(text)
    assert [p.name for p in tmp_path.iterdir()] == ["branch.json"]  # no temporary left
    # an existing file is refused, nothing computed or written; --force replaces it
    out.write_text("keep")
    code, text, err = run(capsys, *argv, "--out", str(out))
    assert code == 2 and text == "" and len(err.strip().splitlines()) == 1 and "--force" in err
    assert out.read_text() == "keep"
    code, text, _ = run(capsys, *argv, "--out", str(out), "--force")
    assert code == 0 and "flip" in text and "fold" in text
    assert _strict(out.read_text())["param"] == "phi0"


def test_text_output(capsys):
    code, out, _ = run(capsys, "continue", "slip", "--from", "5,22", "--param", "phi0",
                       "--range", "20.5:24")
    assert code == 0
    lines = out.splitlines()
    assert sum(ln.startswith(("flip", "fold")) for ln in lines) == 2
    assert any(ln.startswith("branch:") for ln in lines)
    stable = [ln for ln in lines if ln.startswith("stable:")]
    assert len(stable) == 1 and "phi0" in stable[0]


def test_leg_parameter_branch_is_made_of_fixed_points():
    doc = _strict(_main_stdout("continue", "slip", "--from", "5,22", "--param", "stiffness",
                               "--json"))
    assert doc["param"] == "stiffness"
    rows = doc["branch"]
    assert len(rows) > 10
    assert all(10000.0 <= r["stiffness"] <= 30000.0 for r in rows)  # default: -+50 %
    assert any(r["stiffness"] == 20000.0 for r in rows)  # the start
    phi0 = math.radians(PHI0_DEG)
    for r in rows[:: max(1, len(rows) // 8)]:
        rmap = make_map(SlipParams(stiffness=r["stiffness"]), phi0, v_scale=V, rtol=1e-12)
        code, v1, d1 = rmap(V, math.radians(r["delta_deg"]))
        assert code == 0 and abs(d1 - math.radians(r["delta_deg"])) < 1e-10
        assert r["stable"] == (abs(r["multipliers"][0]) < 1.0)
    assert {b["type"] for b in doc["bifurcations"]} <= {"fold", "flip", "branch-point"}


def test_degree_parameter_in_degrees():
    doc = _strict(_main_stdout("continue", "segmented", "--from", "5,22", "--param",
                               "knee_rest_angle_deg", "--range", "168:172", "--json"))
    rows = doc["branch"]
    assert rows and all(168.0 <= r["knee_rest_angle_deg"] <= 172.0 for r in rows)
    r = rows[len(rows) // 2]
    params = SegmentedParams(knee_rest_angle=math.radians(r["knee_rest_angle_deg"]))
    rmap = make_map(params, math.radians(PHI0_DEG), v_scale=V, rtol=1e-12)
    code, _, d1 = rmap(V, math.radians(r["delta_deg"]))
    assert code == 0 and abs(math.degrees(d1) - r["delta_deg"]) < 1e-8


@pytest.mark.parametrize("extra, fragment", [
    (["muscle", "--from", "5,22", "--param", "stim0"], "2-D"),
    (["slip", "--from", "5,22", "--param", "knee"], "knee"),
    (["slip", "--from", "5,22", "--param", "phi0", "--range", "20:x"], "20:x"),
    (["slip", "--from", "5,22", "--param", "phi0", "--range", "24:20"], "24:20"),
    (["slip", "--from", "5,22", "--param", "phi0", "--range", "20"], "LO:HI"),
    (["slip", "--from", "5,22", "--param", "phi0", "--range", "30:40"], "outside"),
    (["slip", "--from", "5,22", "--param", "stiffness", "--range", "1:2"], "outside"),
    (["slip", "--from", "5", "--param", "phi0"], "V0,PHI0"),
    (["slip", "--from", "5,nan", "--param", "phi0"], "5,nan"),
    (["slip", "--from", "5,95", "--param", "phi0"], "phi0"),
    (["slip", "--from", "5,45", "--param", "phi0"], "no fixed point"),
    (["slip", "--from", "5,22", "--param", "phi0", "--set", "stiffness=-1"], "stiffness"),
])
def test_refusals_are_one_line_exit_2(capsys, extra, fragment):
    code, out, err = run(capsys, "continue", *extra)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err


def test_continue_muscle_in_phi0_json(capsys):
    """The muscle's 2-D map continued in phi0 from its stable orbit at 7.5 deg: the JSON
    layout of the 1-D legs', with both multipliers per point; a flip below and a fold above
    the start bound the stable points."""
    code, out, err = run(capsys, "continue", "muscle", "--from", "6.045,7.5", "--param", "phi0",
                         "--range", "5:14", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["param"] == "phi0" and doc["engine"] == "reference"
    kinds = {b["type"]: b["param_value"] for b in doc["bifurcations"]}
    assert kinds["flip"] < 7.5 < kinds["fold"]
    flip = next(b for b in doc["bifurcations"] if b["type"] == "flip")
    assert flip["class"]["kind"] == "subcritical" and flip["class"]["confirmed"]
    stable = [p["phi0"] for p in doc["branch"] if p["stable"]]
    assert kinds["flip"] <= min(stable) and max(stable) <= kinds["fold"]
    assert all(len(p["multipliers"]) == 2 for p in doc["branch"])


@pytest.mark.parametrize("model, start, rng", [("slip", "5,22", "20.5:24"),
                                               ("muscle", "6.045,7.5", "5:14")])
def test_text_summary_quotes_the_located_ends(capsys, model, start, rng):
    # the stable stretch's ends and the fastest stable orbit are the located flip and fold
    # (the JSON's bifurcations, printed to 6 digits), not the branch points sampled next to
    # them (before: "stable 6.43313-13.0218 deg, fastest 6.275849 m/s" for the muscle)
    argv = ("continue", model, "--from", start, "--param", "phi0", "--range", rng)
    code, out, _ = run(capsys, *argv, "--json")
    bifs = {b["type"]: b for b in json.loads(out)["bifurcations"]}
    code, out, _ = run(capsys, *argv)
    (line,) = [ln for ln in out.splitlines() if ln.startswith("stable:")]
    assert (f"{bifs['flip']['param_value']:.6g} (located flip) to "
            f"{bifs['fold']['param_value']:.6g} (located fold)") in line
    if model == "muscle":  # the fastest stable orbit of the band is its flip's
        (fast,) = [ln for ln in out.splitlines() if ln.startswith("fastest stable orbit")]
        assert f"{bifs['flip']['v']:.6f} m/s" in fast and "located flip" in fast
