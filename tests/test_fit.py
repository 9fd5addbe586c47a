"""``pkm fit``: the paper's identification experiment (Deblaise et al.,
ICRA 2006, Section V), synthetic: readings generated from
robots/delta-joint-stiffness.yaml (K_r = 5e7 N/m, K_rr = 2e4 N·m/rad,
K_a = 2e7 N/m: its ``parameters``) at the 11 points of y = −x,
z = −1.478 m under −200 N along z, with 1 µm Gaussian noise; validation on
the 11 points of y = x, z = −1.326 m (both from −0.4 m to 0.4 m)."""

import csv
import json

import numpy as np
import pytest
import yaml

from helpers import ROBOTS, run

TRUE = {"K_r": 5.0e7, "K_rr": 2.0e4, "K_a": 2.0e7}  # robots/delta-joint-stiffness.yaml
A = 0.4 / np.sqrt(2)
FILE = ROBOTS / "delta-joint-stiffness.yaml"
SEED = 20060515


def _line(tmp, name, a, b):
    out = tmp / f"{name}.csv"
    r = run("map", FILE, "--wrench", "0,0,-200,0,0,0", "--count", "11", "--line",
            ",".join(map(str, a)), ",".join(map(str, b)), "-o", out)
    assert r.exit_code == 0, r.stderr
    return list(csv.DictReader(open(out)))


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fit")
    ident = _line(tmp, "identification", (-A, A, -1.478), (A, -A, -1.478))
    valid = _line(tmp, "validation", (-A, -A, -1.326), (A, A, -1.326))
    rng = np.random.default_rng(SEED)
    meas = tmp / "measurements.csv"
    with open(meas, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "z", "fz", "disp_x", "disp_y", "disp_z", "std_disp_x", "std_disp_y", "std_disp_z"])
        for row in ident:
            noisy = [float(row[c]) + rng.normal(0.0, 1e-6) for c in ("disp_x", "disp_y", "disp_z")]
            w.writerow([row["x"], row["y"], row["z"], -200, *noisy, 1e-6, 1e-6, 1e-6])
    return tmp, meas, valid


def _fit(meas, params, *extra):
    r = run("fit", FILE, "--measurements", meas, "--params", params,
            "--set", f"K_r={10 * TRUE['K_r']}", "--set", f"K_rr={10 * TRUE['K_rr']}", "--format", "json", *extra)
    return r, (json.loads(r.stdout) if r.stdout.strip() else None)


def test_the_papers_experiment_recovers_the_joint_stiffnesses(experiment):
    tmp, meas, valid = experiment
    fitted = tmp / "fitted.yaml"
    r, out = _fit(meas, "K_r,K_rr", "-o", fitted)
    assert r.exit_code == 0, r.stderr
    est = {p["path"].split(".")[-1]: p for p in out["parameters"]}
    # the bounds: K_rr within 3 %, K_r within 10 %, from 10× off
    assert est["K_rr"]["estimate"] == pytest.approx(TRUE["K_rr"], rel=0.03)
    assert est["K_r"]["estimate"] == pytest.approx(TRUE["K_r"], rel=0.10)
    assert all(p["identifiable"] and p["log_scale"] for p in out["parameters"])
    # the truth lies within a few standard errors
    for k in ("K_r", "K_rr"):
        assert abs(est[k]["estimate"] - TRUE[k]) < 4 * est[k]["std_error"]
    # residuals: the noise after, far more before (10× stiffer joints)
    assert 0.5e-6 < out["rms_after"]["translation"] < 1.5e-6
    assert out["rms_before"]["translation"] > 20e-6
    assert out["dof"] == 33 - 2 and out["success"]
    # the fitted file extends the original and sets only the fitted values
    doc = yaml.safe_load(fitted.read_text())
    assert set(doc) == {"extends", "parameters"} and set(doc["parameters"]) == {"K_r", "K_rr"}
    # validation on the other line: the fitted model predicts within 3 µm RMS
    r = run("map", fitted, "--wrench", "0,0,-200,0,0,0", "--count", "11", "--line",
            f"{-A},{-A},-1.326", f"{A},{A},-1.326", "-o", tmp / "predicted.csv")
    assert r.exit_code == 0, r.stderr
    rows = list(csv.DictReader(open(tmp / "predicted.csv")))
    d = np.array([[float(p[c]) - float(t[c]) for c in ("disp_x", "disp_y", "disp_z")] for p, t in zip(rows, valid)])
    assert np.sqrt(np.mean(d**2)) < 3e-6


def test_a_parameter_the_data_barely_see_is_reported_as_such(experiment):
    tmp, meas, valid = experiment
    # the premise: +5 % on K_a moves the readings by about 0.05 µm RMS
    ident = list(csv.DictReader(open(meas)))
    from pkmcli.analysis.robot import load
    from pkmcli.io.overrides import parse_override

    base, more = load(FILE), load(FILE, (parse_override(f"K_a={1.05 * TRUE['K_a']}"),))
    moved = []
    for row in ident:
        tcp = [float(row[c]) for c in ("x", "y", "z")]
        w = [0, 0, -200, 0, 0, 0]
        moved.append(more.solve(tcp=tcp, wrench=w).displacement[:3] - base.solve(tcp=tcp, wrench=w).displacement[:3])
    rms = np.sqrt(np.mean(np.square(moved)))
    assert 0.01e-6 < rms < 0.2e-6
    r, out = _fit(meas, "K_r,K_rr,K_a")
    assert r.exit_code == 0, r.stderr
    est = {p["path"].split(".")[-1]: p for p in out["parameters"]}
    assert not est["K_a"]["identifiable"]
    assert est["K_a"]["relative_std_error"] > 0.1 and est["K_a"]["std_error"] > 0
    assert est["K_r"]["identifiable"] and est["K_rr"]["identifiable"]
    assert "poorly identifiable" in r.stderr and "K_a" in r.stderr
    t = run("fit", FILE, "--measurements", meas, "--params", "K_r,K_rr,K_a")
    assert "poorly identifiable" in t.stdout


@pytest.mark.parametrize("args, message", [
    (("--params", "K_x"), "no such key or parameter 'K_x'"),
    (("--params", "K_r", "--bounds", "K_rr=1:2"), "is not one of --params"),
    (("--params", "K_r", "--bounds", "K_r=1:2"), "outside"),
    (("--params", "K_r,parameters.K_r"), "named already"),
    (("--params", ","), "no parameter named"),
])
def test_bad_fits_are_usage_errors(experiment, args, message):
    tmp, meas, valid = experiment
    r = run("fit", FILE, "--measurements", meas, *args)
    assert r.exit_code == 2 and message in r.stderr and "Traceback" not in r.output


def test_measurements_without_readings_are_usage_errors(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("x,y,z,fz\n0,0,-1,-200\n")
    r = run("fit", FILE, "--measurements", p, "--params", "K_r")
    assert r.exit_code == 2 and "no measured column" in r.stderr


def test_rotations_too_and_a_wild_first_step(experiment, tmp_path):
    # the trust region's first trial step makes K_r tiny (the structure a
    # mechanism): the step is rejected, not the fit
    tmp, meas, valid = experiment
    rows = list(csv.DictReader(open(tmp / "identification.csv")))
    rng = np.random.default_rng(SEED + 1)
    m = tmp_path / "rot.csv"
    cols = ("disp_x", "disp_y", "disp_z", "rot_x", "rot_y", "rot_z")
    with open(m, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "z", "fz", *cols])
        for row in rows:
            w.writerow([row["x"], row["y"], row["z"], -200, *[float(row[c]) + rng.normal(0, 1e-6) for c in cols]])
    r, out = _fit(m, "K_r,K_rr")
    assert r.exit_code == 0, r.stderr
    est = {p["path"].split(".")[-1]: p["estimate"] for p in out["parameters"]}
    assert est["K_rr"] == pytest.approx(TRUE["K_rr"], rel=0.03) and est["K_r"] == pytest.approx(TRUE["K_r"], rel=0.10)


def test_the_fitted_file_never_replaces_what_it_is_read_from(experiment, tmp_path):
    import shutil

    tmp, meas, valid = experiment
    for name in ("delta.yaml", "delta-joint-stiffness.yaml"):
        shutil.copy(ROBOTS / name, tmp_path / name)
    before = {n: (tmp_path / n).read_text() for n in ("delta.yaml", "delta-joint-stiffness.yaml")}
    for target in ("delta-joint-stiffness.yaml", "delta.yaml"):  # itself, and the file it extends
        r = run("fit", tmp_path / "delta-joint-stiffness.yaml", "--measurements", meas, "--params", "K_r",
                "-o", tmp_path / target)
        assert r.exit_code == 2 and "read from" in r.stderr
    assert {n: (tmp_path / n).read_text() for n in before} == before


def test_too_few_readings_for_the_parameters(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("x,y,z,fz,disp_z\n0,0,-1,-200,-1e-4\n")
    r = run("fit", FILE, "--measurements", p, "--params", "K_r,K_rr")
    assert r.exit_code == 2 and "cannot determine 2 parameters" in r.stderr
