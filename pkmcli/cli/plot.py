"""``pkm plot`` (map result files along a path or over a grid) and ``pkm
draw`` (a structure's node graph in 3D, with its deformed shape).

The command bodies raise :class:`~pkmcli.errors.InputError` (exit 2) and
:class:`~pkmcli.errors.AnalysisError` (exit 1) for user errors; the caller
maps them to messages and exit codes. matplotlib is imported only when a
picture is drawn.
"""

from __future__ import annotations

import math
import re
import textwrap
from contextlib import contextmanager
from pathlib import Path

import click
import numpy as np

from pkmcli.cli.options import floats as _floats
from pkmcli.cli.options import guard as _guard
from pkmcli.cli.options import pose_options, set_option
from pkmcli.errors import AnalysisError, InputError, Problem


@contextmanager
def _drawing():
    """matplotlib imported, or a pkm error (missing: exit 1; a bad
    MPLBACKEND: exit 2); what it says meanwhile printed as pkm warnings
    once the picture is written, never as raw library output."""
    from pkmcli.plot.figures import library_messages, require_matplotlib

    with library_messages() as said:
        try:
            require_matplotlib()
        except ImportError as exc:
            raise AnalysisError(str(exc)) from None
        yield
    for text in said:
        click.echo(f"warning: {text}", err=True)


def _check_output(out: str) -> None:
    from pkmcli.plot.figures import FORMATS

    p = Path(out)
    if p.suffix.lower() not in FORMATS:
        raise InputError(Problem("-o", f"{out}: expected a .png file (or {', '.join(FORMATS[1:])}), "
                                       f"got {p.suffix or 'no suffix'!r}"))
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(Problem("-o", f"{out}: no such folder {str(parent)!r}"))
    if p.is_dir():
        raise InputError(Problem("-o", f"{out}: is a folder"))


_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "rad": 1.0, "deg": math.pi / 180, "°": math.pi / 180}


def _parse_at(items: tuple[str, ...]) -> dict[str, float]:
    """``COORD=VALUE`` (SI: m, rad; or with a unit: ``z=-1100mm``, ``rz=5deg``)."""
    out: dict[str, float] = {}
    for item in items:
        m = re.fullmatch(r"\s*([A-Za-z_][\w.]*)\s*=\s*([^a-zA-Z°]+?)\s*(mm|cm|m|rad|deg|°)?\s*", item)
        try:
            if not m:
                raise ValueError
            value = float(m.group(2))
        except ValueError:
            raise InputError(Problem("--at", f"expected COORD=VALUE (e.g. z=-1.1, in m; or z=-1100mm), "
                                             f"got {item!r}")) from None
        if not math.isfinite(value):
            raise InputError(Problem("--at", f"{item!r}: the value must be a finite number"))
        name, unit = m.group(1), m.group(3)
        if unit:
            if (name in ("x", "y", "z")) != (unit in ("m", "mm", "cm")):
                raise InputError(Problem("--at", f"{item!r}: {unit} is not a unit of {name}"))
            value *= _UNITS[unit]
        if name in out:
            raise InputError(Problem("--at", f"{name} is given twice"))
        out[name] = value
    return out


def _labels(files: tuple[str, ...]) -> list[str]:
    """Legend labels: file names without suffix, whole paths if they clash."""
    stems = [Path(f).stem for f in files]
    if len(set(stems)) == len(stems):
        return stems
    names = [Path(f).name for f in files]
    return names if len(set(names)) == len(names) else list(files)


def _vector(v) -> str:
    """Numbers to 4 digits, those below 1e-9 of the largest shown as 0."""
    v = np.asarray(v, dtype=float)
    top = float(np.abs(v).max()) if v.size else 0.0
    return ", ".join("0" if abs(x) <= 1e-9 * top else f"{x:.4g}" if abs(x) < 1e4 else f"{x:.0f}" for x in v)


def _minus(text: str) -> str:
    """Typographic minus signs, as on matplotlib's axes."""
    return text.replace("-", "\u2212")


def _coord_text(names, values) -> str:
    from pkmcli.io.results import _fmt_coord

    nb = "\u00a0"  # no line break inside "z = −1100 mm"
    return ", ".join(f"{c}{nb}={nb}{_minus(_fmt_coord(c, v)).replace(' ', nb)}" for c, v in zip(names, values))


@click.command("plot")
@click.argument("results", nargs=-1, required=True, metavar="RESULT...")
@click.option("-o", "--output", "out", required=True, help="Picture to write (.png; 1600×1000 px).")
@click.option("--column", default=None,
              help="Column to plot: a grid's heat map (default disp_z, else kt_min), or one panel along a "
                   "path (default: disp_x, disp_y, disp_z).")
@click.option("--at", "at", multiple=True, metavar="COORD=VALUE",
              help="Grid maps: hold a coordinate at its nearest grid value, within half a step (m, rad; "
                   "or 1100mm, 5deg). Default: the middle value of the coordinates not plotted.")
@click.option("--title", default=None, help="Title of the picture.")
@_guard
def plot(results, out, column, at, title) -> None:
    """Plot map result files (.csv, .jsonl, .parquet): the displacement
    along x, y, z against the position along a path (one line per file), or
    a heat map of one column over a grid."""
    from pkmcli.io.results import MapData

    _check_output(out)
    fixed = _parse_at(at)
    maps = [MapData.read(f) for f in results]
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
    labels = _labels(results)
    if kinds[0] == "path":
        if fixed:
            raise InputError(Problem("--at", f"--at selects a slice of a grid; {maps[0].name} is a path"))
        _plot_path(maps, labels, column, title, out)
    else:
        _plot_grid(maps, labels, column, fixed, title, out)
    click.echo(f"wrote {out}")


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
    from pkmcli.io.results import _fmt_coord

    for c, v in at.items():
        d = m.distinct(c)
        tol = max(1e-9, 1e-6 * (d[-1] - d[0]))  # round-off, as MapData.distinct counts it
        step = float(np.min(np.diff(d))) if len(d) > 1 else 0.0
        if not d[0] - tol <= v <= d[-1] + tol:
            has = (f"only {c} = {_fmt_coord(c, d[0])}" if len(d) == 1
                   else f"{c} from {_fmt_coord(c, d[0])} to {_fmt_coord(c, d[-1])}")
            raise InputError(Problem("--at", f"{c} = {_fmt_coord(c, v)} is outside the grid of {m.name}, "
                                             f"which has {has}"))
        if abs(held[c] - v) > 0.5 * step + tol:
            raise InputError(Problem("--at", f"{c} = {_fmt_coord(c, v)} is not on the grid of {m.name}: the "
                                             f"nearest value, {_fmt_coord(c, held[c])}, is further than half "
                                             f"its smallest step ({_fmt_coord(c, step)})"))


def _not_ok_note(maps) -> str:
    bad = sum(int((~m.ok).sum()) for m in maps)
    total = sum(m.n for m in maps)
    return f" — {bad} of {total} poses not ok" if bad else ""


def _plot_path(maps, labels, column, title, out) -> None:
    from pkmcli.plot import figures as plots

    if column is not None:
        columns = [column]
    elif all(m.has(c) for m in maps for c in ("disp_x", "disp_y", "disp_z")):
        columns = ["disp_x", "disp_y", "disp_z"]
    else:
        columns = [_default_column(maps)]
    curves, axis = [], None
    for m, label in zip(maps, labels):
        s, axis_m = m.abscissa(axis)
        axis = axis or axis_m
        values = {c: np.where(m.ok & np.isfinite(m.column(c)), m.column(c), np.nan) for c in columns}
        for c in columns:
            _require_values(m, c, values[c])
        curves.append(plots.Curve(label, s, values))
    if title is None:
        m = maps[0]
        coords = m.coords  # every task coordinate, with its own unit
        P = m.points(coords)
        what = "displacement" if columns == ["disp_x", "disp_y", "disp_z"] else columns[0]
        if all(c in ("x", "y", "z") for c in coords):
            ends = [", ".join(_minus(f"{round(1e3 * v, 6) + 0.0:.4g}") for v in P[i]) for i in (0, -1)]
            where = f"from ({', '.join(coords)}) = ({ends[0]}) mm to ({ends[1]}) mm"
        else:
            where = f"from {_coord_text(coords, P[0])} to {_coord_text(coords, P[-1])}"
        title = f"{what} along the path {where}" + _not_ok_note(maps)
    x_unit = plots.column_unit(axis.unit_of)
    with _drawing():
        plots.plot_path(out, curves, columns, axis.label, x_unit, title)


def _plot_grid(maps, labels, column, fixed, title, out) -> None:
    from pkmcli.plot import figures as plots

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
        _require_values(m, column, g.values, f" at {_coord_text(g.fixed, g.fixed.values())}" if g.fixed else "")
    panels = []
    for label, g in zip(labels, grids):
        sub = label if len(maps) > 1 else ""
        if g.fixed and len(maps) > 1 and any(g.fixed != h.fixed for h in grids):
            sub += f"  ({_coord_text(g.fixed, g.fixed.values())})"
        panels.append(plots.MapPanel(sub, g.xs, g.ys, g.values))
    if title is None:
        where = f" at {_coord_text(g0.fixed, g0.fixed.values())}" if g0.fixed else ""
        name = f"{Path(maps[0].name).name}: " if len(maps) == 1 else ""
        bad = sum(g.rows - g.ok_rows for g in grids)
        note = f" — {bad} of {sum(g.rows for g in grids)} poses not ok" if bad else ""
        title = f"{name}{column} over {g0.xname}–{g0.yname}{where}{note}"
    with _drawing():
        plots.plot_map(out, panels, column, g0.xname, g0.yname, title)


@click.command("draw")
@click.argument("file", type=click.Path(dir_okay=False))
@pose_options
@click.option("--wrench", callback=_floats(6, "FX,FY,FZ,MX,MY,MZ"),
              help="Wrench at the point, N and N·m, world axes: draws the deformed shape.")
@click.option("--scale", type=click.FloatRange(min=0.0, min_open=True), default=None,
              help="Deformation scale factor (default: the largest deflection is 5% of the structure's size).")
@click.option("--point", default=None, help="Point of the wrench, highlighted: tcp, an outputs name, or BODY.POINT.")
@click.option("-o", "--output", "out", required=True, help="Picture to write (.png; 1600×1000 px).")
@click.option("--title", default=None, help="Title of the picture.")
@set_option
@_guard
def draw(file, q, tcp, wrench, scale, point, out, title, overrides) -> None:
    """Draw a structure's node graph in 3D at a pose: beams (width by
    section area), joints, rigid bodies, ground nodes and the point; with a
    wrench (or the file's loads) its deformed shape, magnified."""
    from pkmcli.plot import figures as plots
    from pkmcli.robot import load

    _check_output(out)
    robot = load(file, overrides)
    q_si = None if q is None else robot.values_to_si(q)
    tcp_si = None if tcp is None else robot.task_to_si(tcp)
    key = robot.point(point)
    node = robot.topology.point_node[key]
    pose = robot.pose(q=q_si, tcp=tcp_si)
    graph = robot.graph(pose, key)
    loaded = wrench is not None or bool(np.any(graph.loads))
    if scale is not None and not loaded:
        raise InputError(Problem("--scale", "there is no deformed shape to scale: give --wrench "
                                            "(the file has no loads)"))

    result = None
    D = None
    if loaded:
        result = robot.solve(point=point, wrench=wrench, q=q_si, tcp=tcp_si)
        if result.node_displacements is not None:
            index = {n: i for i, n in enumerate(result.node_names)}
            D = np.zeros((graph.n_nodes, 6))
            for i, n in enumerate(graph.names):
                D[i] = result.node_displacements[index[n]]
    auto = scale is None
    if D is not None and auto:
        scale = plots.default_scale(graph.positions, D[:, :3], graph=graph, displacements=D)
    label = point or ("tcp" if key == robot.structure.tcp else f"{key[0]}.{key[1]}")

    notes = []
    name = f"{key[0]}.{key[1]}"
    P = graph.positions[node]
    def note(key: str, text: str) -> None:
        lines = textwrap.wrap(text, 31, break_on_hyphens=False, break_long_words=True) or [""]
        notes.append(_minus(f"{key:<11}{lines[0]}"))
        notes.extend(_minus(" " * 11 + line) for line in lines[1:])

    note("point", label + (f" ({name})" if label != name else ""))
    note("position", ", ".join(f"{1e3 * v + 0.0:.1f}" for v in P) + " mm")
    pose_text = ""
    if pose is not None:
        rev = [robot.is_revolute(j) for j in robot.actuated]
        qs = [_minus(f"{math.degrees(v) + 0.0:.4g}°" if r else f"{1e3 * v + 0.0:.4g} mm") for v, r in zip(pose.q, rev)]
        pose_text = "q = (" + ", ".join(qs) + ")"
        note("q", ", ".join(qs))
    if loaded:
        if wrench is not None:
            note("force", ", ".join(f"{v:g}" for v in wrench[:3]) + " N")
            note("moment", ", ".join(f"{v:g}" for v in wrench[3:]) + " N·m")
        else:
            note("load", "the file's loads")
        if result is not None and result.displacement is not None:
            d = result.displacement
            notes.append("")
            notes.append(f"deflection at {label}")
            note("  u v w", _vector(1e6 * d[:3]) + " µm")
            note("  θx θy θz", _vector(1e6 * d[3:]) + " µrad")
        if D is not None:
            t = np.linalg.norm(D[:, :3], axis=1)
            k = int(np.argmax(t))
            notes.append("largest node deflection")
            note("", f"{1e6 * t[k]:.4g} µm at {graph.names[k]}")
        if scale is not None:
            notes.append("")
            note("scale", f"×{plots._fmt_scale(scale)}" + (" (auto: 5% of the size)" if auto else ""))
        else:
            notes.append("no deflection to draw")

    if title is None:
        title = f"{robot.name or Path(file).name}" + (f" at {pose_text}" if pose_text else "")
        if D is not None and scale is not None:
            load_text = "the file's loads" if wrench is None else (
                "F = (" + ", ".join(f"{v:g}" for v in wrench[:3]) + ") N"
                + ("" if not any(wrench[3:]) else ", M = (" + ", ".join(f"{v:g}" for v in wrench[3:]) + ") N·m")
                + f" at {label}")
            title += _minus(f"\ndeformed shape ×{plots._fmt_scale(scale)} under {load_text}")
    view = plots.StructureView(node, label, robot.actuated, tuple(notes))
    with _drawing():
        plots.plot_structure(out, graph, view, D, scale, title)
    click.echo(f"wrote {out}")
