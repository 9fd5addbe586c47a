"""A structure's node graph in 3D, with its deformed shape: beams, rigid
bodies, joints by kind, ground nodes and the highlighted point, a legend
and the caption's notes beside it.

Imports matplotlib at its top: imported only once
:func:`pkmcli.plot.backend.require_matplotlib` has found it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, MaxNLocator
from mpl_toolkits.mplot3d import proj3d  # importing mplot3d registers the 3d projection
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from pkmcli.fem.graph import RelationKind
from pkmcli.io.display import MM
from pkmcli.plot.captions import fmt_scale
from pkmcli.plot.deformation import beam_shape
from pkmcli.plot.figure import new_figure, save_figure, style, wrap
from pkmcli.plot.structure_view import StructureFigure, StructureView

_DEFORMED = "#d62728"
#: Markers of the joints, by kind.
_JOINT_STYLES: dict[str, dict[str, Any]] = {
    "actuated": dict(marker="s", s=70, facecolor="#ff9f1c", edgecolor="k", label="actuated joint"),
    "elastic": dict(marker="o", s=55, facecolor="#8fd18f", edgecolor="k", label="elastic joint"),
    "exact": dict(marker="o", s=45, facecolor="white", edgecolor="k", label="joint"),
}


@dataclass(frozen=True)
class _Deformed:
    """The nodes' displacements ``D`` (n, 6), drawn ``scale`` times: the
    displaced positions ``Q`` (n, 3)."""

    D: np.ndarray
    scale: float
    Q: np.ndarray


@dataclass
class _Scene:
    """The node positions ``P``, the deformed shape when it is drawn, and
    what was drawn, for the legend."""

    P: np.ndarray
    deformed: _Deformed | None
    base_color: str
    segs: list = field(default_factory=list)
    dsegs: list = field(default_factory=list)
    rigid: list = field(default_factory=list)
    kinds: dict = field(default_factory=dict)
    ground: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))


def draw(out: str | Path, figure: StructureFigure) -> None:
    """Write ``figure`` (made by :func:`pkmcli.plot.structure_view.structure_figure`) to ``out``."""
    plot_structure(out, figure.graph, figure.view, figure.displacements, figure.scale, figure.title)


def plot_structure(out: str | Path, graph, view: StructureView, displacements: np.ndarray | None = None,
                   scale: float | None = None, title: str = "") -> None:
    """The node graph in 3D: beams as lines whose width grows with the
    section's area, joints as markers, rigid bodies as thin lines from each
    body's first node to its other nodes, ground nodes as triangles, the
    point highlighted; with ``displacements`` (n, 6) the deformed shape
    overlaid at ``scale`` (positions + scale × translations). Equal aspect
    ratio."""
    P = np.asarray(graph.positions, dtype=float)
    n = len(P)
    D = None if displacements is None else np.asarray(displacements, dtype=float).reshape(n, 6)
    shape = None
    if D is not None and scale is not None and scale > 0:
        shape = _Deformed(D, scale, P + scale * D[:, :3])
    scene = _Scene(P, shape, "#1f5f9f" if shape is None else "#b4b4b4")

    with style():
        fig = new_figure()
        ax: Any = fig.add_axes((0.0, 0.0, 0.72, 0.89), projection="3d")
        ax.set_proj_type("ortho")
        ax.computed_zorder = False  # markers over lines, in the order drawn
        _draw_beams(ax, graph, scene)
        _draw_rigid_bodies(ax, graph, scene)
        _draw_joints(ax, graph, view, scene)
        _draw_ground_and_point(ax, graph, view, scene)
        pts = P if shape is None else np.vstack([P, shape.Q] + [s for s in scene.dsegs])
        _mm_axes(ax, _equal_axes(ax, pts))
        _label_point(ax, P[view.point_node], view.point_label)
        _legend_and_notes(fig, view, scene)
        if title:
            fig.suptitle(wrap(title), fontsize=16, y=0.965)
        save_figure(fig, out)


def _draw_beams(ax, graph, scene: _Scene) -> None:
    """Beams, width ∝ √A (∝ the section's size), 1–7 pt; deformed, bent
    by their nodes' displacements."""
    P, shape = scene.P, scene.deformed
    areas = np.array([b.A for b in graph.beams]) if graph.beams else np.array([1.0])
    amax = float(areas.max()) or 1.0
    widths = 1.0 + 6.0 * np.sqrt(areas / amax)
    lws = []
    for b, w in zip(graph.beams, widths):
        i, j = b.nodes
        scene.segs.append(beam_shape(b, P[i], P[j], None, None, samples=2))
        lws.append(w)
        if shape is not None:
            scene.dsegs.append(beam_shape(b, P[i], P[j], shape.D[i], shape.D[j], shape.scale))
    if scene.segs:
        ax.add_collection3d(Line3DCollection(scene.segs, linewidths=lws, colors=scene.base_color,
                                             capstyle="round", zorder=1))
    if scene.dsegs:
        ax.add_collection3d(Line3DCollection(scene.dsegs, linewidths=np.maximum(0.8, 0.6 * np.array(lws)),
                                             colors=_DEFORMED, alpha=0.95, capstyle="round", zorder=3))


def _draw_rigid_bodies(ax, graph, scene: _Scene) -> None:
    """From each rigid body's first node to its other nodes."""
    P, Q = scene.P, None if scene.deformed is None else scene.deformed.Q
    pairs = _rigid_bodies(graph)
    scene.rigid = [[P[a], P[b]] for a, b in pairs]
    if scene.rigid:
        ax.add_collection3d(Line3DCollection(scene.rigid, linewidths=1.2, colors="0.15", zorder=2))
        if Q is not None:
            ax.add_collection3d(Line3DCollection([[Q[a], Q[b]] for a, b in pairs], linewidths=1.0,
                                                 colors=_DEFORMED, linestyles="--", zorder=3))


def _draw_joints(ax, graph, view: StructureView, scene: _Scene) -> None:
    """One marker per joint, by kind (and a smaller one where it moved)."""
    scene.kinds = _joints(graph, set(view.actuated))
    for kind, nodes in scene.kinds.items():
        if not nodes:
            continue
        st = _JOINT_STYLES[kind]
        X = scene.P[nodes]
        ax.scatter(X[:, 0], X[:, 1], X[:, 2], marker=st["marker"], s=st["s"], c=st["facecolor"],
                   edgecolors=st["edgecolor"], linewidths=1.0, depthshade=False,
                   zorder=7 if kind == "actuated" else 5)
        if scene.deformed is not None:
            Y = scene.deformed.Q[nodes]
            ax.scatter(Y[:, 0], Y[:, 1], Y[:, 2], marker=st["marker"], s=st["s"] * 0.6, c="white",
                       edgecolors=_DEFORMED, linewidths=1.2, depthshade=False, zorder=4)


def _draw_ground_and_point(ax, graph, view: StructureView, scene: _Scene) -> None:
    """Ground nodes, under the actuated joints that often sit on them; the
    point as a star (and where it moved)."""
    P, Q = scene.P, None if scene.deformed is None else scene.deformed.Q
    scene.ground = g = np.flatnonzero(np.asarray(graph.fixed, dtype=bool))
    if len(g):
        ax.scatter(P[g, 0], P[g, 1], P[g, 2], marker="^", s=300, c="#555555", edgecolors="k",
                   depthshade=False, zorder=6)
    k = view.point_node
    ax.scatter([P[k, 0]], [P[k, 1]], [P[k, 2]], marker="*", s=420, c="#ffd23f", edgecolors="k",
               linewidths=1.2, depthshade=False, zorder=10)
    if Q is not None:
        ax.scatter([Q[k, 0]], [Q[k, 1]], [Q[k, 2]], marker="*", s=300, c=_DEFORMED, edgecolors="k",
                   linewidths=0.8, depthshade=False, zorder=10)


def _mm_axes(ax, normal: int | None) -> None:
    """Ticks in mm, about 7 along the longest axis; none along the axis a
    flat drawing is seen along (``normal``)."""
    mm = FuncFormatter(lambda v, _: f"{MM.of(v) + 0.0:.0f}".replace("-", "\u2212"))
    spans = np.array([np.diff(ax.get_xlim())[0], np.diff(ax.get_ylim())[0], np.diff(ax.get_zlim())[0]])
    for axis, name, span in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz", spans):
        axis.set_major_formatter(mm)
        axis.set_major_locator(MaxNLocator(nbins=max(2, int(round(7 * span / spans.max()))), steps=[1, 2, 2.5, 5, 10]))
        if normal is not None and "xyz"[normal] == name:  # seen along it: no ticks
            axis.set_ticks([])
            axis.set_label_text("")
        else:
            axis.set_label_text(f"{name} ({MM.symbol})")
            axis.labelpad = 14


def _label_point(ax, p: np.ndarray, label: str) -> None:
    """The point's name beside its star, in screen space."""
    x2, y2, _ = proj3d.proj_transform(p[0], p[1], p[2], ax.get_proj())
    ax.annotate(label, xy=(x2, y2), xytext=(-12, 10), textcoords="offset points",
                ha="right", va="bottom", fontsize=13, fontweight="bold", zorder=11,
                bbox=dict(boxstyle="round,pad=0.2", facecolor="white", edgecolor="none", alpha=0.8))


def _legend_and_notes(fig, view: StructureView, scene: _Scene) -> None:
    """The legend of what was drawn, and the notes under it."""
    legend = []
    if scene.segs:
        legend.append(Line2D([], [], color=scene.base_color, linewidth=5, label="beam (width ∝ √area)"))
    if scene.rigid:
        legend.append(Line2D([], [], color="0.2", linewidth=1.0, label="rigid body"))
    for kind in ("actuated", "exact", "elastic"):
        if scene.kinds.get(kind):
            st = _JOINT_STYLES[kind]
            legend.append(Line2D([], [], linestyle="none", marker=st["marker"], markersize=9,
                                 markerfacecolor=st["facecolor"], markeredgecolor="k", label=st["label"]))
    if len(scene.ground):
        legend.append(Line2D([], [], linestyle="none", marker="^", markersize=11,
                             markerfacecolor="#444444", markeredgecolor="k", label="ground node"))
    legend.append(Line2D([], [], linestyle="none", marker="*", markersize=17, markerfacecolor="#ffd23f",
                         markeredgecolor="k", label=f"point: {view.point_label}"))
    if scene.deformed is not None:
        legend.insert(1 if scene.segs else 0, Line2D([], [], color=_DEFORMED, linewidth=3,
                                                      label=f"deformed, ×{fmt_scale(scene.deformed.scale)}"))
    leg = fig.legend(handles=legend, loc="upper left", bbox_to_anchor=(0.72, 0.86), frameon=False,
                     fontsize=13, handlelength=2.6, borderaxespad=0.0)
    if view.notes:
        box = leg.get_window_extent(fig.canvas.get_renderer()).transformed(fig.transFigure.inverted())
        fig.text(0.725, box.y0 - 0.05, "\n".join(view.notes), va="top", ha="left", fontsize=12,
                 family="DejaVu Sans Mono", linespacing=1.45)


def _rigid_bodies(graph) -> list[tuple[int, int]]:
    """(first node, other node) of each rigid body with a relation."""
    bodies = {r.label for r in graph.relations if r.kind is RelationKind.RIGID}
    first: dict[str, int] = {}
    pairs = []
    for i, b in enumerate(graph.bodies):
        if b not in bodies:
            continue
        if b not in first:
            first[b] = i
        else:
            pairs.append((first[b], i))
    return pairs


def _joints(graph, actuated: set[str]) -> dict[str, list[int]]:
    """One node per joint (its first), by kind: actuated, elastic (a
    spring), exact."""
    nodes: dict[str, int] = {}
    for r in graph.relations:
        if r.kind is RelationKind.JOINT:
            nodes.setdefault(r.label, r.nodes[0])
    elastic = set()
    for s in graph.springs:
        nodes.setdefault(s.label, s.nodes[0])
        elastic.add(s.label)
    out: dict[str, list[int]] = {"actuated": [], "elastic": [], "exact": []}
    for label, node in nodes.items():
        kind = "actuated" if label in actuated else "elastic" if label in elastic else "exact"
        out[kind].append(node)
    return out


def _equal_axes(ax, pts: np.ndarray) -> int | None:
    """Equal scale on the three axes, the box shaped like the points (a
    flat drawing gets a thin box, seen along its normal: that axis is
    returned, else None)."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = hi - lo
    size = float(span.max()) or 1.0
    span = np.maximum(span, 0.12 * size)
    mid = 0.5 * (lo + hi)
    pad = 0.04 * size
    lim = np.column_stack([mid - span / 2 - pad, mid + span / 2 + pad])
    ax.set_xlim(*lim[0])
    ax.set_ylim(*lim[1])
    ax.set_zlim(*lim[2])
    flat = np.ptp(pts, axis=0) < 1e-3 * size
    if flat[2]:
        ax.view_init(elev=90, azim=-90)
        normal = 2
    elif flat[1]:
        ax.view_init(elev=0, azim=-90)
        normal = 1
    elif flat[0]:
        ax.view_init(elev=0, azim=0)
        normal = 0
    else:
        ax.view_init(elev=20, azim=-60)
        normal = None
    ax.set_box_aspect(tuple(lim[:, 1] - lim[:, 0]), zoom=1.0 if normal is None else 1.2)
    return normal

