"""A planar four-bar with a locked input and flexible links
(robots/four-bar.yaml) against an independent model built here by hand:
a 2D frame analysis (3 DOF per node: u, v, θ) in which each revolute joint
is modelled by giving each link its own rotation DOF at the joint while
the translations are shared -- no Lagrange multipliers, no 3D code."""

import numpy as np
import pytest

import pkmcli

from helpers import ROBOTS

E = 70000e6  # Pa (70000 N/mm²)
WIDTH, HEIGHT = 0.030, 0.015  # m; width lies in the plane
A = WIDTH * HEIGHT
I_PLANE = HEIGHT * WIDTH**3 / 12  # bending in the plane of the linkage

P = {  # m
    "A": (0.0, 0.0), "B": (0.2, 0.6), "M": (0.55, 0.65), "C": (0.9, 0.7), "D": (1.0, 0.0),
}


def frame2d_element(p, q):
    """Standard 6×6 plane-frame element in global axes (u1 v1 θ1 u2 v2 θ2)."""
    (x1, y1), (x2, y2) = p, q
    L = np.hypot(x2 - x1, y2 - y1)
    c, s = (x2 - x1) / L, (y2 - y1) / L
    a, b = E * A / L, E * I_PLANE / L**3
    k = np.array([
        [a, 0, 0, -a, 0, 0],
        [0, 12 * b, 6 * b * L, 0, -12 * b, 6 * b * L],
        [0, 6 * b * L, 4 * b * L**2, 0, -6 * b * L, 2 * b * L**2],
        [-a, 0, 0, a, 0, 0],
        [0, -12 * b, -6 * b * L, 0, 12 * b, -6 * b * L],
        [0, 6 * b * L, 2 * b * L**2, 0, -6 * b * L, 4 * b * L**2],
    ])
    r = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    T = np.kron(np.eye(2), r)
    return T.T @ k @ T


def hand_model_compliance():
    """3×3 in-plane compliance (u, v, θz) of the coupler middle M."""
    # translation DOFs per location, rotation DOFs per link end at hinges
    dofs = {}

    def new():
        dofs[len(dofs)] = None
        return len(dofs) - 1

    t = {name: (new(), new()) for name in "BMC"}  # A, D translations are held
    rot = {"crank.B": new(), "coupler.B": new(), "coupler.M": new(), "coupler.C": new(),
           "rocker.C": new(), "rocker.D": new()}
    n = len(dofs)
    K = np.zeros((n, n))

    def end(loc, link):
        tr = t.get(loc, (None, None))
        return [tr[0], tr[1], rot.get(f"{link}.{loc}")]

    def add(link, p, q, n_el):
        # subdivide like the robot file does (same discretisation)
        pts = [np.array(P[p]) + (np.array(P[q]) - np.array(P[p])) * i / n_el for i in range(n_el + 1)]
        ids = [end(p, link)] + [[new(), new(), new()] for _ in range(n_el - 1)] + [end(q, link)]
        nonlocal K
        if len(dofs) > K.shape[0]:
            K2 = np.zeros((len(dofs), len(dofs)))
            K2[: K.shape[0], : K.shape[0]] = K
            K = K2
        for i in range(n_el):
            k = frame2d_element(pts[i], pts[i + 1])
            idx = ids[i] + ids[i + 1]
            for a_, ga in enumerate(idx):
                for b_, gb in enumerate(idx):
                    if ga is not None and gb is not None:
                        K[ga, gb] += k[a_, b_]

    add("crank", "A", "B", 4)  # crank rotation at A is held (locked input)
    add("coupler", "B", "M", 2)
    add("coupler", "M", "C", 2)
    add("rocker", "C", "D", 4)
    sel = [t["M"][0], t["M"][1], rot["coupler.M"]]
    C = np.linalg.inv(K)
    return C[np.ix_(sel, sel)]


def test_four_bar_matches_hand_built_plane_frame():
    robot = pkmcli.load(ROBOTS / "four-bar.yaml")
    res = robot.solve()
    ours = res.compliance[np.ix_([0, 1, 5], [0, 1, 5])]
    ref = hand_model_compliance()
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    # planar structure: in-plane and out-of-plane responses do not couple
    assert np.abs(res.compliance[np.ix_([0, 1, 5], [2, 3, 4])]).max() <= 1e-12 * np.abs(ref).max()


def test_four_bar_joint_reactions_balance_the_load():
    """Global equilibrium: the two ground joints carry the applied wrench."""
    robot = pkmcli.load(ROBOTS / "four-bar.yaml")
    w = np.array([100.0, -40.0, 0, 0, 0, 5.0])
    res = robot.solve(wrench=w)
    reac = {r.joint: r for r in res.reactions}
    m = np.array(P["M"] + (0.0,))
    # forces on the ground from the links: minus the reactions the ground exerts
    total_f = -reac["input"].force + reac["D"].force  # ground is body 1 of input, body 2 of D
    assert total_f == pytest.approx(w[:3], abs=1e-9 * 100)
    d = np.array(P["D"] + (0.0,))
    total_m_about_origin = (-reac["input"].moment + reac["D"].moment + np.cross(d, reac["D"].force))
    expected = w[3:] + np.cross(m, w[:3])
    assert total_m_about_origin == pytest.approx(expected, abs=1e-9 * 100)
