"""Compiled (numba) kernels of the batched engine: the pose solver's
equations and Newton rounds (:mod:`.kinematics`), the node geometry of a
pose (:mod:`.geometry`), the condensation (:mod:`.condensation`, its
tables built by :mod:`.condensation_tables`) and the
check of numba's cache (:mod:`.cache`).

Those modules import numba: the engine reaches them only through
:func:`load`, never on the path of ``pkm solve``.
"""

from __future__ import annotations

import functools
from types import ModuleType
from typing import NamedTuple


class Kernels(NamedTuple):
    """The kernel modules (see the package's docstring)."""

    kinematics: ModuleType
    geometry: ModuleType
    condensation: ModuleType
    condensation_tables: ModuleType
    cache: ModuleType


@functools.cache
def load() -> Kernels:
    """The kernel modules, imported (with numba) on the first call."""
    # numba takes a second to import: only the compiled robot pays it
    from pkmcli.engine.kernels import (  # noqa: PLC0415
        cache,
        condensation,
        condensation_tables,
        geometry,
        kinematics,
    )

    return Kernels(kinematics, geometry, condensation, condensation_tables, cache)
