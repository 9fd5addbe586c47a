"""The point's stiffness of a :class:`~pkmcli.fem.reduced.ReducedModel`
for a batch of geometries: by the compiled kernel
(:mod:`pkmcli.engine.kernels.condensation`) where it applies, else by the
NumPy block elimination (:meth:`ReducedModel.stiffness
<pkmcli.fem.reduced.ReducedModel.stiffness>`, the reference; both agree to
round-off and certify the same geometries).

The reduced model knows nothing of the kernel: its tables are built here on
first use, from the model's public attributes, and kept beside it. numba is
imported through :func:`pkmcli.engine.kernels.load` only, the first time a
kernel is asked for (never on the path of ``pkm solve``).
"""

from __future__ import annotations

import weakref
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from pkmcli.engine import kernels
from pkmcli.fem.reduced import Geometry, ReducedModel

if TYPE_CHECKING:
    from pkmcli.engine.kernels.condensation import Tables

#: Each model's kernel tables, None where the kernel does not apply (or
#: numba is missing); gone with the model.
_TABLES: weakref.WeakKeyDictionary[ReducedModel, Tables | None] = weakref.WeakKeyDictionary()


def _condensation_kernel() -> tuple[ModuleType, ModuleType] | None:
    """The compiled condensation and its table builder, or None where numba
    is not installed (through the kernels' one gateway, :func:`kernels.load
    <pkmcli.engine.kernels.load>`)."""
    try:
        ks = kernels.load()
    except ImportError:  # numba not installed on this platform
        return None
    return ks.condensation, ks.condensation_tables


def kernel_tables(model: ReducedModel) -> Tables | None:
    """The arrays of the compiled condensation of ``model``, built on first
    use; None where it does not apply, or where numba is missing (then the
    NumPy reference answers)."""
    if model not in _TABLES:
        kernel = _condensation_kernel()
        supported = kernel is not None and kernel[1].supports(model)
        _TABLES[model] = kernel[1].tables(model) if kernel is not None and supported else None
    return _TABLES[model]


def condensed_stiffness(model: ReducedModel, geo: Geometry, compiled: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The point's 6×6 stiffness (P, 6, 6) [N/m, N, N·m/rad], world axes,
    and which geometries (P,) were condensed with certainty. ``compiled``:
    by the compiled kernel where it applies (the NumPy block elimination is
    the reference; both agree to round-off)."""
    tables = kernel_tables(model) if compiled else None
    if tables is None:
        return model.stiffness(geo)
    kernel = _condensation_kernel()
    assert kernel is not None  # the tables were built by it
    return kernel[0].stiffness(tables, geo.positions, geo.beam_frames, geo.relation_frames, geo.spring_frames)
