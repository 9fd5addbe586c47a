"""pkmcli: elastostatic stiffness of parallel kinematic machines.

The method of Deblaise, Hernot and Maurine (ICRA 2006): 6-DOF nodes,
Euler–Bernoulli beams, exact joint and rigid-body relations by Lagrange
multipliers, joint springs, and condensation to the 6×6 Cartesian stiffness.

>>> import pkmcli
>>> robot = pkmcli.load("robots/delta.yaml")                          # doctest: +SKIP
>>> robot.solve(q=[0.26, 0.79, 1.31], wrench=[0, 0, -200, 0, 0, 0]).displacement  # doctest: +SKIP

The API is imported on first use, so that ``import pkmcli`` (and every
``pkm`` command) loads scipy and the schema only when it needs them.
"""

import importlib

from pkmcli.errors import AnalysisError, InputError, MechanismError, PkmError

__all__ = [
    "load", "Robot", "StaticResult", "JointReaction",
    "PkmError", "InputError", "AnalysisError", "MechanismError",
]
__version__ = "0.1.0"

_LAZY = {
    "load": "pkmcli.robot",
    "Robot": "pkmcli.robot",
    "StaticResult": "pkmcli.engine.exact",
    "JointReaction": "pkmcli.engine.exact",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'pkmcli' has no attribute {name!r}")
