"""A structure's deformed shape, as drawn: beams bent by their nodes'
displacements, and the magnification that makes the deflection visible.
Plain NumPy (no matplotlib): ``pkm draw`` sizes its caption with it before
anything is drawn."""

from __future__ import annotations

import math

import numpy as np


def default_scale(positions: np.ndarray, translations: np.ndarray, fraction: float = 0.05,
                  graph=None, displacements: np.ndarray | None = None) -> float | None:
    """The factor that makes the largest deflection ``fraction`` of the
    structure's size (the largest side of its bounding box), rounded to 1, 2
    or 5 × 10ⁿ; None when nothing moves. The largest deflection is the
    nodes' translations, and, given the ``graph`` and the nodes' 6
    ``displacements``, also along the beams between nodes."""
    size = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
    dmax = float(np.linalg.norm(translations, axis=1).max()) if len(translations) else 0.0
    if graph is not None and displacements is not None:
        P, D = np.asarray(graph.positions), np.asarray(displacements)
        for b in graph.beams:
            i, j = b.nodes
            d = beam_shape(b, P[i], P[j], D[i], D[j]) - beam_shape(b, P[i], P[j], None, None)
            dmax = max(dmax, float(np.linalg.norm(d, axis=1).max()))
    if not dmax > 0.0 or not size > 0.0:
        return None
    raw = fraction * size / dmax
    e = math.floor(math.log10(raw))
    m = raw / 10**e
    nice = min((1.0, 2.0, 5.0, 10.0), key=lambda c: abs(math.log(m / c)))
    return nice * 10**e


def beam_shape(beam, x0: np.ndarray, x1: np.ndarray, d0: np.ndarray | None, d1: np.ndarray | None,
               scale: float = 1.0, samples: int = 13) -> np.ndarray:
    """Points (samples, 3) along a beam element, deformed by the node
    displacements ``d0``, ``d1`` (6,) × ``scale`` with the element's own
    cubic Hermite shape functions (exact for end loads)."""
    xi = np.linspace(0.0, 1.0, samples)[:, None]
    line = x0 + xi * (x1 - x0)
    if d0 is None or d1 is None:
        return line
    R = np.asarray(beam.frame)  # rows: local x, y, z in world axes
    L = float(np.linalg.norm(x1 - x0)) or float(beam.length)
    u0, t0 = R @ d0[:3], R @ d0[3:]
    u1, t1 = R @ d1[:3], R @ d1[3:]
    s = xi[:, 0]
    N1, N2 = 1 - 3 * s**2 + 2 * s**3, L * (s - 2 * s**2 + s**3)
    N3, N4 = 3 * s**2 - 2 * s**3, L * (-(s**2) + s**3)
    ux = (1 - s) * u0[0] + s * u1[0]
    vy = N1 * u0[1] + N2 * t0[2] + N3 * u1[1] + N4 * t1[2]
    wz = N1 * u0[2] - N2 * t0[1] + N3 * u1[2] - N4 * t1[1]
    local = np.column_stack([ux, vy, wz])
    return line + scale * local @ R
