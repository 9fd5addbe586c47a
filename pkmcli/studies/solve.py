"""One point's stiffness at one pose as ``pkm solve`` reports it: the
solve, how near the pose is to a singularity and the warning that says
so when it is near, the principal stiffnesses of the compliance and the
stiffness along a direction (:mod:`pkmcli.fem.principal`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkmcli.fem.principal import Principal, directional, principal, unit
from pkmcli.robot import Robot, RobotResult, singularity_warning


@dataclass(frozen=True)
class SolveReport:
    """The ``result``, the pose's ``kinematic_condition`` (NaN: could not
    be evaluated; 1 without actuated joints) and the ``warning`` it calls
    for, or None; the principal stiffnesses of the compliance's
    translational (``principal_t``, N/m) and rotational (``principal_r``,
    N·m/rad) blocks, None where the compliance is unbounded; with a
    ``direction`` (unit, world axes) the ``direction_stiffness`` (N/m)
    along it (None where the compliance is unbounded), else both None."""

    result: RobotResult
    kinematic_condition: float
    warning: str | None
    principal_t: Principal | None = None
    principal_r: Principal | None = None
    direction: np.ndarray | None = None
    direction_stiffness: float | None = None


def solve(robot: Robot, point: str | None = None, wrench=None, q=None, tcp=None, direction=None) -> SolveReport:
    """:meth:`Robot.solve` (``q``, ``tcp`` in SI) with the pose's kinematic
    condition, and the stiffness along ``direction`` (3,), any length, when
    given (ValueError if it is zero)."""
    d = None if direction is None else unit(direction)
    result = robot.solve(point=point, wrench=wrench, q=q, tcp=tcp)
    kc = robot.kinematic_condition(result.pose)
    C = result.static.compliance
    if C is None:
        return SolveReport(result, kc, singularity_warning(kc), direction=d)
    k_d = None if d is None else float(directional(C, d))
    return SolveReport(result, kc, singularity_warning(kc), principal(C, "t"), principal(C, "r"), d, k_d)
