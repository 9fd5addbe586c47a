"""One point's stiffness at one pose as ``pkm solve`` reports it: the
solve, how near the pose is to a singularity, and the warning that says
so when it is near."""

from __future__ import annotations

from dataclasses import dataclass

from pkmcli.robot import Robot, RobotResult, singularity_warning


@dataclass(frozen=True)
class SolveReport:
    """The ``result``, the pose's ``kinematic_condition`` (NaN: could not
    be evaluated; 1 without actuated joints) and the ``warning`` it calls
    for, or None."""

    result: RobotResult
    kinematic_condition: float
    warning: str | None


def solve(robot: Robot, point: str | None = None, wrench=None, q=None, tcp=None) -> SolveReport:
    """:meth:`Robot.solve` (``q``, ``tcp`` in SI) with the pose's kinematic
    condition."""
    result = robot.solve(point=point, wrench=wrench, q=q, tcp=tcp)
    kc = robot.kinematic_condition(result.pose)
    return SolveReport(result, kc, singularity_warning(kc))
