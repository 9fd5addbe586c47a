"""Whether the posed TCP coordinates (the task and the held ones) determine
a mechanism's pose: checked by rank in the file's configuration, before any
pose is tried.

The closure equations leave ``m`` motions free (the mobility, without the
idle motions that move neither an actuated joint nor the TCP). Each posed
coordinate fixes one of them if its TCP row is independent of the closures
and of the coordinates before it. A posed coordinate that fixes none is
already set by the mechanism (``dependent``: a Delta's orientation); free
motions left over need more coordinates, listed or held (``missing``: the
free coordinates that would fix them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkmcli.model.mechanism import Mechanism, mobility, rank

#: The names of the six TCP coordinates, in index order.
NAMES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class Determinacy:
    """``dependent``: posed coordinates the mechanism already sets;
    ``missing``: how many free motions the posed ones leave; ``candidates``:
    the free coordinates that would fix them (list or hold that many)."""

    dependent: tuple[int, ...]
    missing: int
    candidates: tuple[int, ...]

    @property
    def exact(self) -> bool:
        return not self.dependent and self.missing == 0

    def describe(self) -> str:
        """What is wrong, for a located message; empty when ``exact``."""
        out = []
        if self.dependent:
            names = ", ".join(NAMES[c] for c in self.dependent)
            out.append(f"the mechanism already sets {names}: take {'it' if len(self.dependent) == 1 else 'them'} "
                       "out of task and hold")
        if self.missing:
            names = ", ".join(NAMES[c] for c in self.candidates)
            out.append(f"the task and held coordinates leave {self.missing} motion"
                       f"{'s' if self.missing > 1 else ''} of the TCP free: list or hold "
                       f"{self.missing} more of {names}")
        return "; ".join(out)


def determinacy(mech: Mechanism, posed: tuple[int, ...]) -> Determinacy:
    """How the TCP coordinates ``posed`` (indices into x, y, z, rx, ry, rz)
    determine ``mech``'s pose, in the file's configuration."""
    pose = mech.reference()
    _, J, what = mech.closure(pose)
    lengths = np.array([k for _, k in what], dtype=bool)
    rows = mech.scale(J, lengths)
    T = mech.scale(mech.tcp_pose(pose)[1], np.array([True] * 3 + [False] * 3))
    mob = mobility(mech, pose)
    free = mob.controlled  # motions the actuators govern: what the TCP must fix
    base = rank(rows)[0]
    dependent = []
    for c in posed:
        grown = np.vstack([rows, T[c:c + 1]])
        if rank(grown)[0] > base:
            rows, base = grown, base + 1
        else:
            dependent.append(c)
    fixed = len(posed) - len(dependent)
    missing = max(free - fixed, 0)
    candidates = []
    if missing:
        for c in (c for c in range(6) if c not in posed):
            if rank(np.vstack([rows, T[c:c + 1]]))[0] > base:
                candidates.append(c)
    return Determinacy(tuple(dependent), missing, tuple(candidates))
