"""A figure on matplotlib's Agg canvas (no pyplot, no global figure state):
its size, pkm's style, long titles wrapped, and the atomic write.

Imports matplotlib at its top: imported only once
:func:`pkmcli.plot.backend.require_matplotlib` has found it.
"""

from __future__ import annotations

import textwrap
from contextlib import contextmanager
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from pkmcli.io.atomic import atomic_file

FIGSIZE = (16.0, 10.0)  # inches
DPI = 100
SIZE_PX = (1600, 1000)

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


def new_figure() -> Figure:
    """An empty figure of :data:`SIZE_PX` pixels on the Agg canvas."""
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


@contextmanager
def style():
    """pkm's font sizes and text handling, for the figure drawn inside."""
    with matplotlib.rc_context(_STYLE):
        yield


def save_figure(fig, path: str | Path) -> None:
    """Write ``fig`` to ``path`` (format from its suffix) atomically. The
    size stays exactly :data:`SIZE_PX` (no tight bounding box)."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".") or "png"
    with atomic_file(path, "wb") as f:
        fig.savefig(f, format=fmt, dpi=DPI)


def wrap(title: str, width: int = 120) -> str:
    """Long title lines broken between words."""
    return "\n".join(textwrap.fill(line, width, break_on_hyphens=False) if line else ""
                     for line in (title or "").split("\n"))
