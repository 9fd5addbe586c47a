"""What ``pkm plot`` draws from map result files: the files read and
checked, the columns chosen, the curves along a path or the panels over a
grid, and the title. No matplotlib: :mod:`pkmcli.plot.maps` draws the
:class:`PathFigure` or :class:`GridFigure` made here.

Raises :class:`~pkmcli.errors.InputError` for a picture that would be
wrong or empty (files mixing paths and grids, a slice not on the grid, a
column without values), saying what to choose instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from pkmcli.errors import InputError, Problem
from pkmcli.io.display import column_unit, coord, coord_number
from pkmcli.io.results import MapData
from pkmcli.plot.captions import coord_text, file_labels, minus

#: The columns along a path by default: the deflection of Deblaise et al.'s Fig. 9.
_DISPLACEMENT = ["disp_x", "disp_y", "disp_z"]


@dataclass(frozen=True)
class Curve:
    """One result file along a path: ``s`` positions along it (SI), and the
    columns to plot (SI), NaN where a pose is not ok."""

    label: str
    s: np.ndarray
    values: Mapping[str, np.ndarray]


@dataclass(frozen=True)
class MapPanel:
    """One heat map: ``values`` (len(ys), len(xs)) in SI, NaN where no pose
    is ok; ``xs``, ``ys`` the grid coordinates (SI)."""

    label: str
    xs: np.ndarray
    ys: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class PathFigure:
    """Columns against the position along a path, one curve per file."""

    curves: Sequence[Curve]
    columns: Sequence[str]
    xlabel: str
    x_unit: tuple[str, float]
    title: str


@dataclass(frozen=True)
class GridFigure:
    """A heat map of ``column`` over ``xname``–``yname``, one panel per file."""

    panels: Sequence[MapPanel]
    column: str
    xname: str
    yname: str
    title: str


def map_figure(files: Sequence[str], column: str | None, at: dict[str, float],
               title: str | None) -> PathFigure | GridFigure:
    """The figure of map result ``files``: ``column`` (None: the default),
    a grid's slice held ``at`` the given coordinates, ``title`` (None: one
    saying what is drawn)."""
    maps = [MapData.read(f) for f in files]
    for m in maps:
        m.require_ok()
    if column == "status":  # a column of the file, but not one of numbers: not "unknown"
        raise InputError(Problem("--column", "status is text (ok, or why a pose failed), not a number to plot; "
                                             "the title counts the poses not ok"))
    if column is not None:
        for m in maps:
            m.column(column)  # an unknown column: InputError with a did-you-mean
    kinds = [m.kind() for m in maps]
    if len(set(kinds)) > 1:
        which = ", ".join(f"{m.name} ({k})" for m, k in zip(maps, kinds))
        raise InputError(Problem("RESULT", f"the files mix paths and grids: {which}; plot them apart"))
    labels = file_labels(files)
    if kinds[0] == "path":
        if at:
            raise InputError(Problem("--at", f"--at selects a slice of a grid; {maps[0].name} is a path"))
        return _path_figure(maps, labels, column, title)
    return _grid_figure(maps, labels, column, at, title)


def _default_column(maps) -> str:
    for c in ("disp_z", "kt_min"):
        if all(m.has(c) for m in maps):
            return c
    known = [k for k in maps[0].names if k != "status" and k not in maps[0].coords]
    raise InputError(Problem("--column", f"{maps[0].name} has neither disp_z nor kt_min: choose a column "
                                         "with --column (columns: " + ", ".join(known) + ")"))


def _require_values(m, column: str, values: np.ndarray, where: str = "") -> None:
    """Refuse a picture that would show nothing of ``column`` from ``m``
    (``values``: what would be drawn, NaN where nothing), saying where the
    values are: another slice of the grid, or other columns."""
    if np.isfinite(values).any():
        return
    if np.isfinite(m.columns[column][m.ok]).any():  # only not in this slice
        hint = "; it has values in other slices of the grid (--at)"
    else:
        full = [c for c in m.names if c != "status" and c not in m.coords and np.isfinite(m.columns[c][m.ok]).any()]
        hint = f"; columns with values (--column): {', '.join(full)}" if full else ""
    raise InputError(Problem(m.name, f"no ok rows with a value of {column}{where}: nothing to draw{hint}"))


def _check_at(m, at: dict[str, float], held: dict[str, float]) -> None:
    """Refuse an ``--at`` value the grid of ``m`` does not have: outside
    its range, or further than half a step from the grid value ``held``
    (the nearest), rather than quietly plot another slice."""
    for c, v in at.items():
        d = m.distinct(c)
        tol = max(1e-9, 1e-6 * (d[-1] - d[0]))  # round-off, as MapData.distinct counts it
        step = float(np.min(np.diff(d))) if len(d) > 1 else 0.0
        if not d[0] - tol <= v <= d[-1] + tol:
            has = (f"only {c} = {coord(c, d[0])}" if len(d) == 1
                   else f"{c} from {coord(c, d[0])} to {coord(c, d[-1])}")
            raise InputError(Problem("--at", f"{c} = {coord(c, v)} is outside the grid of {m.name}, "
                                             f"which has {has}"))
        if abs(held[c] - v) > 0.5 * step + tol:
            raise InputError(Problem("--at", f"{c} = {coord(c, v)} is not on the grid of {m.name}: the "
                                             f"nearest value, {coord(c, held[c])}, is further than half "
                                             f"its smallest step ({coord(c, step)})"))


def _not_ok_note(maps) -> str:
    bad = sum(int((~m.ok).sum()) for m in maps)
    total = sum(m.n for m in maps)
    return f" — {bad} of {total} poses not ok" if bad else ""


def _path_figure(maps, labels, column, title) -> PathFigure:
    if column is not None:
        columns = [column]
    elif all(m.has(c) for m in maps for c in _DISPLACEMENT):
        columns = list(_DISPLACEMENT)
    else:
        columns = [_default_column(maps)]
    curves, axis = [], None
    for m, label in zip(maps, labels):
        s, axis_m = m.abscissa(axis)
        axis = axis or axis_m
        values = {c: np.where(m.ok & np.isfinite(m.column(c)), m.column(c), np.nan) for c in columns}
        for c in columns:
            _require_values(m, c, values[c])
        curves.append(Curve(label, s, values))
    assert axis is not None  # there is a file: click requires one
    if title is None:
        title = _path_title(maps, columns)
    return PathFigure(curves, columns, axis.label, column_unit(axis.unit_of), title)


def _path_title(maps, columns) -> str:
    m = maps[0]
    coords = m.coords  # every task coordinate, with its own unit
    P = m.points(coords)
    what = "displacement" if columns == _DISPLACEMENT else columns[0]
    if all(c in ("x", "y", "z") for c in coords):
        ends = [", ".join(minus(coord_number(c, v)) for c, v in zip(coords, P[i])) for i in (0, -1)]
        where = f"from ({', '.join(coords)}) = ({ends[0]}) mm to ({ends[1]}) mm"
    else:
        where = f"from {coord_text(coords, P[0])} to {coord_text(coords, P[-1])}"
    return f"{what} along the path {where}" + _not_ok_note(maps)


def _grid_figure(maps, labels, column, fixed, title) -> GridFigure:
    column = column or _default_column(maps)
    grids = [m.grid(column, fixed) for m in maps]
    for m, g in zip(maps, grids):
        _check_at(m, fixed, g.fixed)
    g0 = grids[0]
    for m, g in zip(maps[1:], grids[1:]):
        if (g.xname, g.yname) != (g0.xname, g0.yname):
            raise InputError(Problem("RESULT", f"{m.name} maps {g.xname}–{g.yname}, {maps[0].name} "
                                               f"{g0.xname}–{g0.yname}: plot them apart"))
    for m, g in zip(maps, grids):
        _require_values(m, column, g.values, f" at {coord_text(g.fixed, g.fixed.values())}" if g.fixed else "")
    panels = []
    for label, g in zip(labels, grids):
        sub = label if len(maps) > 1 else ""
        if g.fixed and len(maps) > 1 and any(g.fixed != h.fixed for h in grids):
            sub += f"  ({coord_text(g.fixed, g.fixed.values())})"
        panels.append(MapPanel(sub, g.xs, g.ys, g.values))
    if title is None:
        where = f" at {coord_text(g0.fixed, g0.fixed.values())}" if g0.fixed else ""
        name = f"{Path(maps[0].name).name}: " if len(maps) == 1 else ""
        bad = sum(g.rows - g.ok_rows for g in grids)
        note = f" — {bad} of {sum(g.rows for g in grids)} poses not ok" if bad else ""
        title = f"{name}{column} over {g0.xname}–{g0.yname}{where}{note}"
    return GridFigure(panels, column, g0.xname, g0.yname, title)
