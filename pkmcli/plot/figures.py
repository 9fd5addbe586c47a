"""Pictures: result maps along a path or over a grid, and a structure's node
graph in 3D with its deformed shape.

Pure drawing functions: they take data (SI arrays, a node graph) and an
output path, and write one figure of :data:`SIZE_PX` pixels atomically.
matplotlib (the ``[plot]`` extra) is imported inside the functions, never at
module level, so the rest of pkm starts fast without it; only the
non-interactive Agg canvas is used (no pyplot, no global figure state).
"""

from __future__ import annotations

import logging
import math
import os
import re
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Mapping, Sequence

import numpy as np

from pkmcli.errors import InputError, Problem
from pkmcli.io.atomic import atomic_file

FIGSIZE = (16.0, 10.0)  # inches
DPI = 100
SIZE_PX = (1600, 1000)
FORMATS = (".png", ".svg", ".pdf")

_STYLE = {
    "font.size": 13,
    "axes.titlesize": 15,
    "axes.labelsize": 13,
    "legend.fontsize": 12,
    "xtick.labelsize": 12,
    "ytick.labelsize": 12,
    "axes.grid": False,
    "savefig.facecolor": "white",
    # titles, legends and notes carry the user's text (file and robot names,
    # --title): drawn as typed, never parsed as mathtext or sent to LaTeX,
    # where a '$' or a user's matplotlibrc could make the drawing fail
    "text.parse_math": False,
    "text.usetex": False,
}

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")


def require_matplotlib() -> None:
    """Import matplotlib: ImportError with the install hint if it is
    missing, InputError if the environment's ``MPLBACKEND`` is not a
    backend (matplotlib validates it on import; pkm itself draws on the Agg
    canvas whatever it names)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise ImportError("pictures need matplotlib: pip install 'pkmcli[plot]' "
                          "(or pip install matplotlib)") from exc
    except ValueError as exc:
        backend = os.environ.get("MPLBACKEND")
        if backend is None or "backend" not in str(exc):
            raise
        raise InputError(Problem("MPLBACKEND", f"{backend!r} is not a matplotlib backend: unset MPLBACKEND "
                                               "(pkm needs none to write pictures) or name one, e.g. agg")) from None


@contextmanager
def library_messages() -> Iterator[list[str]]:
    """What matplotlib says while importing and drawing (Python warnings and
    its log records), collected instead of reaching stderr raw; on a normal
    exit the list yielded holds it as sentences for people, for the caller
    to print as ``warning: ...``. Missing glyphs become one sentence naming
    the characters drawn as boxes; deprecations are dropped (they concern
    pkm's code, not the picture)."""
    said: list[str] = []
    records = _Records()
    log = logging.getLogger("matplotlib")
    propagate = log.propagate
    log.addHandler(records)
    log.propagate = False  # else Python's last-resort handler prints them
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield said
    finally:
        log.removeHandler(records)
        log.propagate = propagate
    said.extend(_for_people([str(w.message) for w in caught if not _deprecation(w.category)],
                            [r.getMessage() for r in records.records]))


class _Records(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


def _deprecation(category: type[Warning]) -> bool:
    return issubclass(category, (DeprecationWarning, PendingDeprecationWarning, FutureWarning))


_GLYPH = re.compile(r"Glyph (\d+) \(.*\) missing from font\(s\) (.+?)\.?")


def _for_people(warned: Sequence[str], logged: Sequence[str]) -> list[str]:
    """One line per distinct message; the missing-glyph warnings (one per
    character) as one sentence per font."""
    glyphs: dict[str, dict[str, None]] = {}
    out: list[str] = []
    for text in warned:
        m = _GLYPH.fullmatch(text)
        if m:
            glyphs.setdefault(m.group(2), {})[chr(int(m.group(1)))] = None
        else:
            out.append(_first_line(text))
    for font, chars in glyphs.items():
        out.append(f"the font {font} has no glyph for {''.join(chars)!r} "
                   f"({', '.join(f'U+{ord(c):04X}' for c in chars)}): the picture shows boxes instead")
    out.extend(f"matplotlib: {_first_line(text)}" for text in logged)
    return [text for text in dict.fromkeys(out) if text]


def _first_line(text: str) -> str:
    lines = text.strip().splitlines()
    return lines[0].strip() if lines else ""


# -- units ---------------------------------------------------------------------

def column_unit(name: str) -> tuple[str, float]:
    """Display unit and the factor from SI for a map column (µm, µrad,
    N/µm, ...); ``("SI", 1)`` for a column pkm does not know."""
    m = re.fullmatch(r"K_(r?)[xyz]_(r?)[xyz]", name)  # an entry of the 6×6 stiffness (--matrix)
    if m:
        return {("", ""): "N/µm", ("", "r"): "N/µrad", ("r", ""): "N/µrad",
                ("r", "r"): "N·m/µrad"}[m.groups()], 1e-6
    n = name.lower()
    if n in ("x", "y", "z"):
        return "mm", 1e3
    if n in ("rx", "ry", "rz"):
        return "deg", 180.0 / math.pi
    if n.startswith("disp_"):
        return "µm", 1e6
    if n.startswith("rot_"):
        return "µrad", 1e6
    if n.startswith("kt_") or n in ("k_x", "k_y", "k_z"):
        return "N/µm", 1e-6
    if n.startswith("kr_") or n in ("k_rx", "k_ry", "k_rz"):
        return "N·m/µrad", 1e-6
    if n.startswith("ct_") or n in ("c_x", "c_y", "c_z"):
        return "µm/N", 1e6
    if n.startswith("cr_") or n in ("c_rx", "c_ry", "c_rz"):
        return "µrad/(N·m)", 1e6
    if n in ("condition", "stiffness_condition", "cond", "dexterity", "kappa"):
        return "", 1.0
    return "SI", 1.0


def column_label(name: str) -> str:
    """``"disp_z (µm)"``: an axis or colour-bar label with its unit."""
    unit, _ = column_unit(name)
    words = {
        "disp_x": "displacement along x", "disp_y": "displacement along y", "disp_z": "displacement along z",
        "rot_x": "rotation about x", "rot_y": "rotation about y", "rot_z": "rotation about z",
        "kt_min": "smallest translational stiffness", "kt_max": "largest translational stiffness",
        "kr_min": "smallest rotational stiffness", "kr_max": "largest rotational stiffness",
        "ct_min": "smallest translational compliance", "ct_max": "largest translational compliance",
        "cr_min": "smallest rotational compliance", "cr_max": "largest rotational compliance",
        "k_x": "stiffness along x", "k_y": "stiffness along y", "k_z": "stiffness along z",
    }
    text = f"{name}: {words[name]}" if name in words else name
    return f"{text} ({unit})" if unit else text


# -- output ----------------------------------------------------------------------

def _new_figure(layout: str | None = None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout=layout)
    FigureCanvasAgg(fig)
    return fig


@contextmanager
def _style():
    import matplotlib

    with matplotlib.rc_context(_STYLE):
        yield


def save_figure(fig, path: str | Path) -> None:
    """Write ``fig`` to ``path`` (format from its suffix) atomically. The
    size stays exactly :data:`SIZE_PX` (no tight bounding box)."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".") or "png"
    with atomic_file(path, "wb") as f:
        fig.savefig(f, format=fmt, dpi=DPI)


# -- a path ------------------------------------------------------------------------

@dataclass(frozen=True)
class Curve:
    """One result file along a path: ``s`` positions along it (SI), and the
    columns to plot (SI), NaN where a pose is not ok."""

    label: str
    s: np.ndarray
    values: Mapping[str, np.ndarray]


def plot_path(out: str | Path, curves: Sequence[Curve], columns: Sequence[str], xlabel: str,
              x_unit: tuple[str, float] = ("mm", 1e3), title: str = "") -> None:
    """One panel per column (the deflection along x, y, z of the layout of
    Deblaise et al., ICRA 2006, Fig. 9), one line with markers per curve,
    against the position along the path."""
    require_matplotlib()
    with _style():
        fig = _new_figure()
        n = len(columns)
        axes = fig.subplots(1, n, squeeze=False)[0]
        title = _wrap(title)
        extra = 0.032 * title.count("\n")
        fig.subplots_adjust(left=0.07 if n > 1 else 0.08, right=0.98, bottom=0.09,
                            top=(0.86 if len(curves) > 1 else 0.9) - extra, wspace=0.32)
        xu, xf = x_unit
        handles = []
        for k, (ax, col) in enumerate(zip(axes, columns)):
            unit, f = column_unit(col)
            for i, c in enumerate(curves):
                order = np.argsort(c.s, kind="stable")
                h, = ax.plot(c.s[order] * xf, c.values[col][order] * f, marker=_MARKERS[i % len(_MARKERS)],
                             markersize=6 if len(c.s) <= 60 else 3, linewidth=1.8, label=c.label,
                             color=f"C{i % 10}")
                if k == 0:
                    handles.append(h)
            ax.set_xlabel(f"{xlabel} ({xu})")
            ax.set_ylabel(f"{_panel_title(col)} ({unit})" if unit else _panel_title(col))
            ax.set_title(col, fontsize=13, family="monospace")
            ax.grid(True, color="0.85", linewidth=0.8)
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-4, 5), useOffset=False)
            ax.margins(x=0.04, y=0.08)
            lo, hi = ax.get_ylim()
            if lo < 0.0 < hi:
                ax.axhline(0.0, color="0.45", linewidth=0.9, zorder=0)
        if title:
            fig.suptitle(title, fontsize=16, y=0.975)
        if len(curves) > 1:
            fig.legend(handles=handles, loc="upper center", ncol=min(len(curves), 5),
                       bbox_to_anchor=(0.5, 0.935 - extra), frameon=False)
        elif curves:
            axes[0].legend(handles=handles, loc="best")
        save_figure(fig, out)


def _panel_title(col: str) -> str:
    words = column_label(col).rsplit(" (", 1)[0]
    return words.split(": ", 1)[-1] if ": " in words else words


# -- a grid ------------------------------------------------------------------------

@dataclass(frozen=True)
class MapPanel:
    """One heat map: ``values`` (len(ys), len(xs)) in SI, NaN where no pose
    is ok; ``xs``, ``ys`` the grid coordinates (SI)."""

    label: str
    xs: np.ndarray
    ys: np.ndarray
    values: np.ndarray


def plot_map(out: str | Path, panels: Sequence[MapPanel], column: str, xname: str, yname: str,
             title: str = "") -> None:
    """A heat map of ``column`` per panel (shared colour scale) with contour
    lines and one colour bar labelled with units; grey cells have no ok pose."""
    require_matplotlib()
    import matplotlib as mpl
    from matplotlib.patches import Patch

    with _style():
        fig = _new_figure()
        n = len(panels)
        unit, f = column_unit(column)
        xu, xf = column_unit(xname)
        yu, yf = column_unit(yname)
        data = [np.ma.masked_invalid(p.values * f) for p in panels]
        finite = np.concatenate([d.compressed() for d in data]) if data else np.array([])
        if finite.size == 0:
            vmin, vmax = 0.0, 1.0
        else:
            vmin, vmax = float(finite.min()), float(finite.max())
        if vmin < 0.0 < vmax:
            m = max(-vmin, vmax)
            norm = mpl.colors.Normalize(-m, m)
            cmap = mpl.colormaps["RdBu_r"]
        else:
            if vmin == vmax:
                vmin, vmax = vmin - 0.5 * (abs(vmin) or 1.0), vmax + 0.5 * (abs(vmax) or 1.0)
            norm = mpl.colors.Normalize(vmin, vmax)
            cmap = mpl.colormaps["viridis"]
        levels = _levels(norm.vmin, norm.vmax, finite)
        equal = xu == yu  # both lengths (or both angles): keep the geometry
        boxes, cbox = _map_layout(panels, xf, yf, equal)
        axes = [fig.add_axes(b) for b in boxes]
        mesh = None
        missing = False
        for ax, p, Z in zip(axes, panels, data):
            X, Y = p.xs * xf, p.ys * yf
            ax.set_facecolor("0.88")
            mesh = ax.pcolormesh(X, Y, Z, cmap=cmap, norm=norm, shading="nearest")
            if Z.count() >= 4 and len(X) >= 2 and len(Y) >= 2 and len(levels) >= 2:
                cs = ax.contour(X, Y, Z, levels=levels, colors="k", linewidths=0.9, alpha=0.8,
                                linestyles="solid")
                try:
                    ax.clabel(cs, inline=True, fontsize=10, fmt=_contour_fmt(levels))
                except (ValueError, IndexError):  # too small a map to place labels
                    pass
            gx, gy = np.meshgrid(X, Y)
            okm = ~np.ma.getmaskarray(Z)
            ax.plot(gx[okm], gy[okm], ".", color="k", markersize=2.5, alpha=0.5)
            ax.set_xlabel(f"{xname} ({xu})")
            ax.set_ylabel(f"{yname} ({yu})")
            if equal:
                ax.set_aspect("equal", adjustable="datalim")
            if n > 1 or p.label:
                ax.set_title(p.label, fontsize=13)
            missing = missing or not okm.all()
        cb = fig.colorbar(mesh, cax=fig.add_axes(cbox))
        if missing:
            fig.legend(handles=[Patch(facecolor="0.88", edgecolor="0.6", label="no ok pose")],
                       loc="upper left", bbox_to_anchor=(cbox[0] - 0.004, cbox[1] - 0.045),
                       frameon=False, fontsize=12, handlelength=1.4)
        cb.set_label(column_label(column))
        if len(levels) >= 2:
            cb.add_lines(levels=levels, colors=["k"] * len(levels), linewidths=[0.9] * len(levels))
        if title:
            fig.suptitle(_wrap(title), fontsize=16, y=0.975)
        save_figure(fig, out)


def _wrap(title: str, width: int = 120) -> str:
    """Long title lines broken between words."""
    import textwrap

    return "\n".join(textwrap.fill(line, width, break_on_hyphens=False) if line else ""
                     for line in (title or "").split("\n"))


def _map_layout(panels, xf: float, yf: float, equal: bool):
    """Axes boxes (figure fractions) for the panels and the colour bar:
    panels shaped like their data when ``equal`` (same scale on both axes),
    the group centred in the figure."""
    W, H = SIZE_PX
    left, right, top, bottom, gap, bar = 110, 200, 95, 85, 120, 26
    n = len(panels)
    wmax = (W - left - right - (n - 1) * gap) / n
    hmax = H - top - bottom
    ratios = []
    for p in panels:
        def extent(v, f):
            v = np.asarray(v, dtype=float) * f
            step = np.min(np.diff(v)) if len(v) > 1 else 1.0
            return float(v[-1] - v[0] + step)
        ratios.append(extent(p.ys, yf) / extent(p.xs, xf))
    r = max(ratios) if equal else min(hmax / wmax, 1.0) if wmax > hmax else hmax / wmax
    w = min(wmax, hmax / r)
    h = min(hmax, w * r)
    group = n * w + (n - 1) * gap + right
    x0 = left + max(0.0, (W - left - group) / 2 - 20)
    y0 = bottom + (hmax - h) / 2
    boxes = [((x0 + k * (w + gap)) / W, y0 / H, w / W, h / H) for k in range(n)]
    xb = x0 + n * w + (n - 1) * gap + 22
    cbox = (xb / W, (y0 + 0.05 * h) / H, bar / W, 0.9 * h / H)
    return boxes, cbox


def _levels(lo: float, hi: float, finite: np.ndarray) -> np.ndarray:
    if finite.size < 2 or not np.ptp(finite) > 0:
        return np.array([])
    from matplotlib.ticker import MaxNLocator

    lv = MaxNLocator(nbins=9).tick_values(float(finite.min()), float(finite.max()))
    return lv[(lv > finite.min()) & (lv < finite.max())]


def _contour_fmt(levels: np.ndarray):
    """Labels with the fewest decimals that still tell the levels exactly."""
    scale = float(np.max(np.abs(levels))) if len(levels) else 1.0
    digits = 0
    while digits < 8 and not np.allclose(np.round(levels, digits), levels, rtol=0, atol=1e-9 * (scale or 1.0)):
        digits += 1

    def fmt(v):
        return f"{v:.{digits}f}" if abs(v) < 1e5 else f"{v:.3g}"

    return fmt


# -- a structure ---------------------------------------------------------------------

@dataclass(frozen=True)
class StructureView:
    """What to say about a structure drawing: the highlighted point's node
    and name, actuated joint names, text lines for the side panel."""

    point_node: int
    point_label: str = "tcp"
    actuated: Sequence[str] = ()
    notes: Sequence[str] = field(default_factory=tuple)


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


def plot_structure(out: str | Path, graph, view: StructureView, displacements: np.ndarray | None = None,
                   scale: float | None = None, title: str = "") -> None:
    """The node graph in 3D: beams as lines whose width grows with the
    section's area, joints as markers, rigid bodies as thin lines from each
    body's first node to its other nodes, ground nodes as triangles, the
    point highlighted; with ``displacements`` (n, 6) the deformed shape
    overlaid at ``scale`` (positions + scale × translations). Equal aspect
    ratio."""
    require_matplotlib()
    from matplotlib.lines import Line2D
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    P = np.asarray(graph.positions, dtype=float)
    n = len(P)
    D = None if displacements is None else np.asarray(displacements, dtype=float).reshape(n, 6)
    deformed = D is not None and scale is not None and scale > 0
    Q = P + scale * D[:, :3] if deformed else None

    with _style():
        fig = _new_figure()
        ax = fig.add_axes((0.0, 0.0, 0.72, 0.89), projection="3d")
        ax.set_proj_type("ortho")
        ax.computed_zorder = False  # markers over lines, in the order drawn
        base_color = "#b4b4b4" if deformed else "#1f5f9f"
        def_color = "#d62728"

        # beams: width ∝ √A (∝ the section's size), 1–7 pt
        areas = np.array([b.A for b in graph.beams]) if graph.beams else np.array([1.0])
        amax = float(areas.max()) or 1.0
        widths = 1.0 + 6.0 * np.sqrt(areas / amax)
        segs, lws, dsegs = [], [], []
        for b, w in zip(graph.beams, widths):
            i, j = b.nodes
            segs.append(beam_shape(b, P[i], P[j], None, None, samples=2))
            lws.append(w)
            if deformed:
                dsegs.append(beam_shape(b, P[i], P[j], D[i], D[j], scale))
        if segs:
            ax.add_collection3d(Line3DCollection(segs, linewidths=lws, colors=base_color,
                                                 capstyle="round", zorder=1))
        if dsegs:
            ax.add_collection3d(Line3DCollection(dsegs, linewidths=np.maximum(0.8, 0.6 * np.array(lws)),
                                                 colors=def_color, alpha=0.95, capstyle="round", zorder=3))

        # rigid bodies: from the body's first node to its other nodes
        rigid = _rigid_bodies(graph)
        rsegs = [[P[a], P[b]] for a, b in rigid]
        if rsegs:
            ax.add_collection3d(Line3DCollection(rsegs, linewidths=1.2, colors="0.15", zorder=2))
            if deformed:
                ax.add_collection3d(Line3DCollection([[Q[a], Q[b]] for a, b in rigid], linewidths=1.0,
                                                     colors=def_color, linestyles="--", zorder=3))

        # joints
        kinds = _joints(graph, set(view.actuated))
        styles = {
            "actuated": dict(marker="s", s=70, facecolor="#ff9f1c", edgecolor="k", label="actuated joint"),
            "elastic": dict(marker="o", s=55, facecolor="#8fd18f", edgecolor="k", label="elastic joint"),
            "exact": dict(marker="o", s=45, facecolor="white", edgecolor="k", label="joint"),
        }
        for kind, nodes in kinds.items():
            if not nodes:
                continue
            st = styles[kind]
            X = P[nodes]
            ax.scatter(X[:, 0], X[:, 1], X[:, 2], marker=st["marker"], s=st["s"], c=st["facecolor"],
                       edgecolors=st["edgecolor"], linewidths=1.0, depthshade=False,
                       zorder=7 if kind == "actuated" else 5)
            if deformed:
                Y = Q[nodes]
                ax.scatter(Y[:, 0], Y[:, 1], Y[:, 2], marker=st["marker"], s=st["s"] * 0.6, c="white",
                           edgecolors=def_color, linewidths=1.2, depthshade=False, zorder=4)

        # ground nodes: under the actuated joints that often sit on them
        g = np.flatnonzero(np.asarray(graph.fixed, dtype=bool))
        if len(g):
            ax.scatter(P[g, 0], P[g, 1], P[g, 2], marker="^", s=300, c="#555555", edgecolors="k",
                       depthshade=False, zorder=6)

        # the point
        k = view.point_node
        ax.scatter([P[k, 0]], [P[k, 1]], [P[k, 2]], marker="*", s=420, c="#ffd23f", edgecolors="k",
                   linewidths=1.2, depthshade=False, zorder=10)

        if deformed:
            ax.scatter([Q[k, 0]], [Q[k, 1]], [Q[k, 2]], marker="*", s=300, c=def_color, edgecolors="k",
                       linewidths=0.8, depthshade=False, zorder=10)

        pts = P if not deformed else np.vstack([P, Q] + [s for s in dsegs])
        normal = _equal_axes(ax, pts)
        from matplotlib.ticker import FuncFormatter, MaxNLocator

        mm = FuncFormatter(lambda v, _: f"{1e3 * v + 0.0:.0f}".replace("-", "\u2212"))
        spans = np.array([np.diff(ax.get_xlim())[0], np.diff(ax.get_ylim())[0], np.diff(ax.get_zlim())[0]])
        for axis, name, span in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz", spans):
            axis.set_major_formatter(mm)
            axis.set_major_locator(MaxNLocator(nbins=max(2, int(round(7 * span / spans.max()))), steps=[1, 2, 2.5, 5, 10]))
            if normal is not None and "xyz"[normal] == name:  # seen along it: no ticks
                axis.set_ticks([])
                axis.set_label_text("")
            else:
                axis.set_label_text(f"{name} (mm)")
                axis.labelpad = 14
        # the point's name beside its star, in screen space
        from mpl_toolkits.mplot3d import proj3d

        x2, y2, _ = proj3d.proj_transform(P[k, 0], P[k, 1], P[k, 2], ax.get_proj())
        ax.annotate(view.point_label, xy=(x2, y2), xytext=(-12, 10), textcoords="offset points",
                    ha="right", va="bottom", fontsize=13, fontweight="bold", zorder=11,
                    bbox=dict(boxstyle="round,pad=0.2", facecolor="white", edgecolor="none", alpha=0.8))

        legend = []
        if segs:
            legend.append(Line2D([], [], color=base_color, linewidth=5, label="beam (width ∝ √area)"))
        if rsegs:
            legend.append(Line2D([], [], color="0.2", linewidth=1.0, label="rigid body"))
        for kind in ("actuated", "exact", "elastic"):
            if kinds.get(kind):
                st = styles[kind]
                legend.append(Line2D([], [], linestyle="none", marker=st["marker"], markersize=9,
                                     markerfacecolor=st["facecolor"], markeredgecolor="k", label=st["label"]))
        if len(g):
            legend.append(Line2D([], [], linestyle="none", marker="^", markersize=11,
                                 markerfacecolor="#444444", markeredgecolor="k", label="ground node"))
        legend.append(Line2D([], [], linestyle="none", marker="*", markersize=17, markerfacecolor="#ffd23f",
                             markeredgecolor="k", label=f"point: {view.point_label}"))
        if deformed:
            legend.insert(1 if segs else 0, Line2D([], [], color=def_color, linewidth=3,
                                                   label=f"deformed, ×{_fmt_scale(scale)}"))
        leg = fig.legend(handles=legend, loc="upper left", bbox_to_anchor=(0.72, 0.86), frameon=False,
                         fontsize=13, handlelength=2.6, borderaxespad=0.0)
        if view.notes:
            box = leg.get_window_extent(fig.canvas.get_renderer()).transformed(fig.transFigure.inverted())
            fig.text(0.725, box.y0 - 0.05, "\n".join(view.notes), va="top", ha="left", fontsize=12,
                     family="DejaVu Sans Mono", linespacing=1.45)
        if title:
            fig.suptitle(_wrap(title), fontsize=16, y=0.965)
        save_figure(fig, out)


def _fmt_scale(s: float) -> str:
    """``5``, ``2000``, ``0.5``, ``2e+08``: a scale factor for people."""
    if 1.0 <= s < 1e7 and float(s).is_integer():
        return f"{int(s)}"
    return f"{s:.3g}"


def _rigid_bodies(graph) -> list[tuple[int, int]]:
    """(first node, other node) of each rigid body with a relation."""
    from pkmcli.fem.graph import RelationKind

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
    from pkmcli.fem.graph import RelationKind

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
