"""The same command prints the same numbers in every run: the exact solve's
condition estimate (SciPy's ``onenormest``, which draws random start
vectors from NumPy's global generator) is seeded, and leaves the caller's
generator as it found it."""

import subprocess
import sys

import numpy as np

import pkmcli

from helpers import ROBOTS, ROOT


def _solve_json(name: str) -> str:
    out = subprocess.run([sys.executable, "-m", "pkmcli", "solve", str(ROBOTS / name), "--format", "json"],
                         capture_output=True, text=True, cwd=ROOT, check=True)
    return out.stdout


def test_two_runs_of_pkm_solve_print_the_same_json():
    # planar-3rrr's Lagrange system is large enough (over 8 unknowns) for the
    # estimate; unseeded, its condition varied between 7.6e2 and 1.8e3
    assert _solve_json("planar-3rrr.yaml") == _solve_json("planar-3rrr.yaml")


def test_a_solve_leaves_numpys_global_generator_as_it_was():
    robot = pkmcli.load(ROBOTS / "planar-3rrr.yaml")
    np.random.seed(1234)
    expected = np.random.random(3)
    np.random.seed(1234)
    robot.solve(exact=True)
    np.testing.assert_array_equal(np.random.random(3), expected)
