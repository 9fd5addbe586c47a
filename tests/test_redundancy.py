"""Over-constrained rigid connections: redundant exact relations are
dropped, the deflections stay unique, and the counts of relation rows per
joint type are those of the paper (fixed 6, revolute 5, prismatic 5,
cylindrical 4, universal 4, spherical 3)."""

import copy

import numpy as np
import pytest

from pkmcli.fem.assembly import assemble
from pkmcli.fem.solve import independent_rows
from pkmcli.model.compile import compile_graph

from helpers import cantilever_doc, robot_from_dict

E, G, A, Iy, Iz, J = 210e9, 80e9, 3e-4, 4e-8, 9e-8, 5e-8


def test_doubled_clamp_gives_the_same_cantilever():
    one = cantilever_doc((1, 1, 0), 1.0, (0, 0, 1), E, G, A, Iy, Iz, J)
    two = copy.deepcopy(one)
    two["joints"]["again"] = {"type": "fixed", "between": ["ground.o", "beam.root"]}
    a, b = robot_from_dict(one).solve(), robot_from_dict(two).solve()
    np.testing.assert_allclose(b.compliance, a.compliance, rtol=1e-12, atol=1e-20)


def test_rigid_plate_fixed_at_two_points_carries_a_cantilever():
    """A rigid plate bolted to the ground at two points (6 redundant rows)
    with a cantilever on it: the tip sees the plain cantilever, L³/3EI."""
    L = 0.9
    doc = {
        "materials": {"m": {"E": E, "G": G}},
        "sections": {"s": {"A": A, "Iy": Iy, "Iz": Iz, "J": J}},
        "bodies": {
            "ground": {"type": "ground", "points": {"a": [0, 0, 0], "b": [0.5, 0, 0]}},
            "plate": {"type": "rigid", "points": {"a": [0, 0, 0], "b": [0.5, 0, 0], "c": [0.2, 0.3, 0]}},
            "beam": {"type": "flexible", "points": {"c": [0.2, 0.3, 0], "t": [0.2, 0.3, L]},
                     "beams": [{"between": ["c", "t"], "section": "s", "material": "m", "z_axis": [1, 0, 0]}]},
        },
        "joints": {
            "bolt1": {"type": "fixed", "between": ["ground.a", "plate.a"]},
            "bolt2": {"type": "fixed", "between": ["ground.b", "plate.b"]},
            "weld": {"type": "fixed", "between": ["plate.c", "beam.c"]},
        },
        "tcp": "beam.t",
    }
    robot = robot_from_dict(doc)
    C = robot.solve().compliance
    # local x = world z, local z = world x (Iy), local y = world -y... (Iz)
    assert C[0, 0] == pytest.approx(L**3 / (3 * E * Iy), rel=1e-10)
    assert C[1, 1] == pytest.approx(L**3 / (3 * E * Iz), rel=1e-10)
    assert C[2, 2] == pytest.approx(L / (E * A), rel=1e-10)
    system = assemble(compile_graph(robot.structure))
    rot = (system.free_dofs % 6) >= 3
    kept = independent_rows(system.A, np.where(rot, 1.0, 1.0), system.row_nodes, system.row_relation)
    assert system.A.shape[0] - kept.size == 6  # one bolt's worth is redundant


@pytest.mark.parametrize(
    "kind, rows",
    [("fixed", 6), ("revolute", 5), ("prismatic", 5), ("cylindrical", 4), ("universal", 4), ("spherical", 3)],
)
def test_relation_rows_per_joint_type(kind, rows):
    joint = {"type": kind, "between": ["a.p", "b.p"]}
    if kind == "universal":
        joint.update(axis=[0, 0, 1], axis2=[1, 0, 0])
    elif kind != "fixed":
        joint["axis"] = [0, 0, 1]
    beam = {"section": "s", "material": "m", "z_axis": [0, 0, 1]}
    doc = {
        "materials": {"m": {"E": E, "G": G}},
        "sections": {"s": {"A": A, "Iy": Iy, "Iz": Iz, "J": J}},
        "bodies": {
            "a": {"type": "flexible", "points": {"o": [0, 0, 0], "p": [1, 0, 0]}, "beams": [{"between": ["o", "p"], **beam}]},
            "b": {"type": "flexible", "points": {"p": [1, 0, 0], "q": [2, 0, 0]}, "beams": [{"between": ["p", "q"], **beam}]},
        },
        "joints": {"j": joint},
    }
    graph = compile_graph(robot_from_dict(doc).structure)
    assert sum(r.rows.shape[0] for r in graph.relations) == rows
