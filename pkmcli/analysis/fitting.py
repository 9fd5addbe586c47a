"""Identification of robot-file parameters from measured deflections
(``pkm fit``): the workflow of Deblaise et al. (Section V) -- measure the
TCP's displacement under a known load at several poses, fit the joint
stiffnesses, validate on other poses.

Measurements are rows of a CSV file:

* the pose: columns named after all task coordinates or all actuated
  joints (SI: m, rad), as for ``pkm map --poses``; none for a structure
  (no actuated joint: every reading is at the file's one configuration,
  and the rows differ by their load only);
* the load: ``fx, fy, fz, mx, my, mz`` (N, N·m, world axes, at the point;
  missing columns are 0), or ``--wrench`` for every row;
* the point (optional ``point`` column: ``tcp``, an ``outputs`` name or
  ``BODY.POINT``; default the TCP) and an optional offset from it
  ``offset_x, offset_y, offset_z`` (m, world axes; e.g. the centre of a
  dial-gauge sphere), whose displacement is ``u + θ × offset``;
* the measured displacement components, any subset of ``disp_x, disp_y,
  disp_z`` (m) and ``rot_x, rot_y, rot_z`` (rad), an empty cell meaning
  not measured; optional standard deviations ``std_disp_x``, … .

A bad cell is reported at its line and column (``FILE:LINE:COL:``), every
one of them at once.

The fit is a bounded nonlinear least-squares problem
(:func:`scipy.optimize.least_squares`, trust region reflective) on the
residuals divided by their standard deviations, with the Jacobian of
:func:`pkmcli.analysis.sensitivity.case_derivatives` (analytic for
stiffness parameters). Positive parameters are fitted in log scale, so that
a stiffness 10× off is as near as one 10× too small. Standard errors come
from the Jacobian at the solution, ``cov = s² (JᵀJ)⁻¹`` (``s² = 1`` when
every reading has its standard deviation, else the residual variance), and
a parameter is poorly identifiable when its relative standard error
exceeds :data:`IDENTIFIABLE` or it lies along a direction of a vanishing
singular value of the scaled Jacobian.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from pkmcli.analysis.compiled import PoseKind
from pkmcli.analysis.sensitivity import Case, Method, case_derivatives, displacement, resolve_parameters, with_values
from pkmcli.errors import AnalysisError, InputError, Location, Problem
from pkmcli.io.overrides import Override
from pkmcli.io.yaml_source import dotted
from pkmcli.schema.robot import TaskCoordinate

MEASURED = ("disp_x", "disp_y", "disp_z", "rot_x", "rot_y", "rot_z")
WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
OFFSET = ("offset_x", "offset_y", "offset_z")
#: Every column a measurements file can have besides the pose.
READING_COLUMNS = frozenset(MEASURED + WRENCH + OFFSET + tuple(f"std_{c}" for c in MEASURED) + ("point",))
#: Relative standard error above which a fitted parameter is reported as
#: poorly identifiable.
IDENTIFIABLE = 0.1
#: Singular values of the scaled Jacobian below this fraction of the
#: largest are null directions: the data do not see them.
NULL_SINGULAR = 1e-6
#: Standard deviation assumed where none is given: 1 µm, 1 µrad (their
#: common scale is then estimated from the residuals).
DEFAULT_STD = 1e-6


@dataclass(frozen=True)
class Measurements:
    """``cases`` (one per row); ``offset`` (N, 3); ``measured`` (N, 6) with
    NaN where not measured; ``std`` (N, 6); ``std_given``: every measured
    reading had its standard deviation; ``cells`` (N × 6): where each
    reading stands in the file (the row's start for one not measured)."""

    cases: tuple[Case, ...]
    offset: np.ndarray
    measured: np.ndarray
    std: np.ndarray
    std_given: bool
    cells: tuple[tuple[Location, ...], ...]

    @property
    def mask(self) -> np.ndarray:
        return np.isfinite(self.measured)


@dataclass(frozen=True)
class Row:
    """One non-blank row of a CSV file: its 1-based ``line``, the 1-based
    column at which each cell starts, and the cells."""

    line: int
    starts: tuple[int, ...]
    cells: tuple[str, ...]

    def cell(self, k: int | None) -> str:
        """Cell ``k`` stripped; "" for a missing cell or column."""
        return self.cells[k].strip() if k is not None and k < len(self.cells) else ""


@dataclass(frozen=True)
class Table:
    """A CSV file as read: its ``header`` row and its other non-blank rows."""

    path: str
    header: Row
    rows: tuple[Row, ...]

    def index(self, name: str) -> int | None:
        """The column called ``name`` (its last one if repeated, as the
        pose reader takes it), or None."""
        return max((k for k, h in enumerate(self.header.cells) if h.strip() == name), default=None)

    def at(self, row: Row, k: int | None = None) -> Location:
        """Where cell ``k`` of ``row`` starts (the row's start for None)."""
        col = row.starts[k] if k is not None and k < len(row.starts) else 1
        return Location(self.path, row.line, col)


def _starts(text: str) -> tuple[int, ...]:
    """The 1-based columns at which the comma-separated cells of ``text``
    start; a comma inside double quotes separates nothing."""
    starts, quoted = [1], False
    for i, ch in enumerate(text):
        if ch == '"':
            quoted = not quoted
        elif ch == "," and not quoted:
            starts.append(i + 2)
    return tuple(starts)


def read_table(path: str | Path) -> Table:
    """The CSV at ``path`` with the line and column of every cell (blank
    lines counted, as an editor counts them); InputError when it cannot be
    read or has no row below its header."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            lines = f.read().splitlines(keepends=True)
        reader, records, done = csv.reader(lines), [], 0
        for cells in reader:  # a record starts on the line after the previous one's last
            records.append((done + 1, cells))
            done = reader.line_num
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(Problem("--measurements", f"cannot read {path}: {exc}")) from None
    rows = [Row(first, _starts(lines[first - 1]), tuple(cells)) for first, cells in records if cells]
    if len(rows) < 2:
        raise InputError(Problem("", "no rows below the header", Location(str(path), rows[0].line if rows else 1, 1)))
    return Table(str(path), rows[0], tuple(rows[1:]))
def _numbers(table: Table, name: str, problems: list[Problem], required: str = "") -> np.ndarray:
    """Column ``name`` as numbers (N,), NaN where empty or absent. Each bad
    cell appends a located Problem to ``problems``: not a number, not
    finite, or empty when ``required`` (which then says why a value is
    needed)."""
    k = table.index(name)
    out = np.full(len(table.rows), np.nan)
    if k is None:
        return out
    for r, row in enumerate(table.rows):
        text = row.cell(k)
        if not text:
            if required:
                problems.append(Problem(name, f"is empty: {required}", table.at(row, k)))
            continue
        try:
            v = float(text)
        except ValueError:
            problems.append(Problem(name, f"{text!r} is not a number", table.at(row, k)))
            continue
        if not math.isfinite(v):
            problems.append(Problem(name, f"{text!r}: must be finite", table.at(row, k)))
            continue
        out[r] = v
    return out


def _poses(robot, table: Table, problems: list[Problem]) -> list[tuple[np.ndarray | None, np.ndarray | None]]:
    """The pose ``(q, tcp)`` (SI) of every row: the columns of the actuated
    joints or of the task coordinates, read as ``pkm map --poses`` reads
    them; ``(None, None)`` for a structure (no actuated joint), whose
    readings are all at the file's one configuration, so that a pose
    column there is a located Problem."""
    if not robot.actuated:
        for name in [c.value for c in TaskCoordinate] + list(robot.structure.joints):
            k = table.index(name)
            if k is not None and name not in READING_COLUMNS:
                problems.append(Problem(name, "a pose column, but this structure has no actuated joints: its "
                                              "readings are all at the file's configuration; remove the column",
                                        table.at(table.header, k)))
        return [(None, None)] * len(table.rows)
    from pkmcli.analysis.maps import from_csv

    try:
        poses = from_csv(robot, table.path, "--measurements")
    except InputError as exc:  # a bad cell: say where it is
        cells: list[Problem] = []
        for name in dict.fromkeys(robot.task_names + robot.actuated):
            _numbers(table, name, cells, "a pose needs all its coordinates")
        raise InputError(cells or list(exc.problems)) from None
    if poses.kind is PoseKind.TASK and len(poses.names) != len(robot.task_names):
        problems.append(Problem("", f"give every task coordinate ({', '.join(robot.task_names)}), or every "
                                    f"actuated joint ({', '.join(robot.actuated)})", table.at(table.header)))
    joints = poses.kind is PoseKind.JOINTS
    return [(v, None) if joints else (None, v) for v in poses.values]


def _wrenches(table: Table, wrench: Sequence[float] | None, problems: list[Problem]) -> np.ndarray:
    """The load of every row (N, 6), N and N·m: its ``fx`` … ``mz`` cells
    (an empty cell or a missing column is 0), or ``wrench`` for every row
    of a file without load columns."""
    given = [c for c in WRENCH if table.index(c) is not None]
    if given and wrench is not None:
        raise InputError(Problem("--wrench", f"the measurements have load columns ({', '.join(given)}): "
                                             "give the load in the file or with --wrench, not both"))
    if not given:
        if wrench is None:
            problems.append(Problem("", f"no load: give columns {', '.join(WRENCH)} or --wrench",
                                    table.at(table.header)))
            return np.zeros((len(table.rows), 6))
        return np.tile(np.asarray(wrench, dtype=float), (len(table.rows), 1))
    return np.nan_to_num(np.column_stack([_numbers(table, c, problems) for c in WRENCH]), nan=0.0)


def _readings(table: Table, problems: list[Problem]) -> tuple[np.ndarray, np.ndarray]:
    """The measured displacements (N, 6), m and rad, NaN where not
    measured, and their standard deviations (N, 6), NaN where not given."""
    if not any(table.index(c) is not None for c in MEASURED):
        problems.append(Problem("", f"no measured column ({', '.join(MEASURED)})", table.at(table.header)))
    measured = np.column_stack([_numbers(table, c, problems) for c in MEASURED])
    std = np.column_stack([_numbers(table, f"std_{c}", problems) for c in MEASURED])
    std = np.where(np.isfinite(measured), std, np.nan)  # that of a reading not taken is not used
    for r, k in zip(*np.nonzero(std <= 0)):
        name = f"std_{MEASURED[k]}"
        problems.append(Problem(name, "must be positive", table.at(table.rows[r], table.index(name))))
    if not problems and not np.isfinite(measured).any():
        problems.append(Problem("", "no measured value: every reading cell is empty", table.at(table.rows[0])))
    return measured, std


def _points(robot, table: Table, problems: list[Problem]) -> list[str | None]:
    """The point of every row (None: the TCP): its ``point`` cell."""
    k = table.index("point")
    out = []
    for row in table.rows:
        name = row.cell(k) or None
        try:
            robot.point(name)
        except InputError as exc:
            why = ("the file declares no tcp: name the point" if name is None
                   else "; ".join(p.message for p in exc.problems))
            problems.append(Problem("point", why, table.at(row, k)))
        out.append(name)
    return out


def read_measurements(robot, path: str | Path, wrench: Sequence[float] | None = None) -> Measurements:
    """Read a measurements CSV (see the module's docstring) for ``robot``;
    ``wrench`` (6,) N, N·m: the load of every row of a file without load
    columns. InputError with every problem of the file, located."""
    table = read_table(path)
    problems: list[Problem] = []
    poses = _poses(robot, table, problems)
    loads = _wrenches(table, wrench, problems)
    offset = np.nan_to_num(np.column_stack([_numbers(table, c, problems) for c in OFFSET]), nan=0.0)
    measured, std = _readings(table, problems)
    points = _points(robot, table, problems)
    if problems:
        raise InputError(problems)
    cases = tuple(Case(q=q, tcp=tcp, point=pt, wrench=w) for (q, tcp), pt, w in zip(poses, points, loads))
    cells = tuple(tuple(table.at(row, table.index(c)) for c in MEASURED) for row in table.rows)
    given = bool(np.isfinite(std[np.isfinite(measured)]).all())
    return Measurements(cases, offset, measured, np.where(np.isfinite(std), std, DEFAULT_STD), given, cells)


def _at_offset(u: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The displacement (6,) of a point ``offset`` (3,) away: u + θ × r."""
    return np.concatenate([u[:3] + np.cross(u[3:], offset), u[3:]])


@dataclass(frozen=True)
class FittedParameter:
    path: str
    start: float
    estimate: float
    std_error: float
    relative_std_error: float
    log_scale: bool
    identifiable: bool
    at_bound: bool


@dataclass(frozen=True)
class FitResult:
    """The fit: ``parameters``; ``correlation`` (n, n); RMS of the raw
    residuals (translations m, rotations rad) before and after;
    ``singular_values`` of the scaled Jacobian (largest 1); the weighted
    ``chi2`` and degrees of freedom; the fitted ``overrides`` (to write the
    fitted robot)."""

    parameters: tuple[FittedParameter, ...]
    correlation: np.ndarray
    rms_before: dict[str, float]
    rms_after: dict[str, float]
    singular_values: np.ndarray
    chi2: float
    dof: int
    measurements: int
    success: bool
    message: str
    evaluations: int
    overrides: tuple[Override, ...]


def _rms(res: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    out = {}
    for name, cols in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
        r = res[:, cols][mask[:, cols]]
        if r.size:
            out[name] = float(np.sqrt(np.mean(r**2)))
    return out


def fit(
    file: str | Path,
    measurements: Measurements,
    params: Sequence[str],
    overrides: Sequence[Override] = (),
    bounds: dict[str, tuple[float, float]] | None = None,
) -> FitResult:
    """Fit ``params`` (dotted paths or parameter names, starting from their
    values in ``file`` with ``overrides``) to ``measurements``; ``bounds``
    by parameter name as given, in file units."""
    from scipy.optimize import least_squares

    from pkmcli.analysis.robot import load

    overrides = tuple(overrides)
    paths, start = resolve_parameters(file, overrides, params, "--params")
    names = list(params)
    m = measurements
    mask = m.mask
    cases = m.cases
    if int(mask.sum()) < len(paths):
        raise InputError(Problem("--measurements", f"{int(mask.sum())} readings cannot determine {len(paths)} parameters"))
    lo = np.full(len(paths), -np.inf)
    hi = np.full(len(paths), np.inf)
    for name, (a, b) in (bounds or {}).items():
        if name not in names:
            raise InputError(Problem("--bounds", f"{name!r} is not one of --params ({', '.join(names)})"))
        j = names.index(name)
        if math.isnan(a) or math.isnan(b) or not (a < b):
            raise InputError(Problem("--bounds", f"{name}: the lower bound must be a number below the upper one"))
        if not (a <= start[j] <= b):
            raise InputError(Problem("--bounds", f"{name}: its start {start[j]:g} is outside {a:g}:{b:g}"))
        lo[j], hi[j] = a, b
    start = np.asarray(start)
    log = (start > 0) & ~(np.isfinite(lo) & (lo < 0))  # positive and not bounded below 0: log scale
    to_x = lambda p: np.where(log, np.log(np.where(log, p, 1.0)), p)  # noqa: E731
    with np.errstate(divide="ignore"):
        x_lo = np.where(log, np.log(np.maximum(lo, 0.0)), lo)
        x_hi = np.where(log, np.log(hi), hi)

    def to_p(x):
        with np.errstate(over="ignore"):
            return np.where(log, np.exp(np.where(log, x, 0.0)), x)

    # the poses, kept when every fitted parameter is a stiffness one (the
    # kinematics do not depend on them: the methods of the derivatives)
    first = case_derivatives(file, overrides, paths, start, cases[:1])[0]
    fixed_kinematics = all(mt is Method.ANALYTIC for mt in first.methods)
    poses = [case.solve(load(file, overrides)).pose for case in cases] if fixed_kinematics else None

    def predict(p) -> np.ndarray:
        """Displacements (N, 6) of the measured points at parameters ``p``;
        AnalysisError where the model cannot be solved there."""
        if not np.isfinite(p).all():
            raise AnalysisError("the parameters left the finite numbers")
        try:
            robot = load(file, with_values(overrides, paths, p))
        except InputError as exc:  # e.g. a negative stiffness out of a linear-scale step
            raise AnalysisError(f"the parameters left their valid range: {exc.problems[0].message}") from None
        out = np.empty((len(cases), 6))
        for i, case in enumerate(cases):
            try:
                res = case.solve(robot, None if poses is None else poses[i])
            except AnalysisError as exc:
                raise AnalysisError(f"measurement row {i + 2}: {exc}") from None
            out[i] = _at_offset(displacement(res), m.offset[i])
        return out

    penalty = None

    def residuals(x) -> np.ndarray:
        try:
            return ((predict(to_p(x)) - m.measured) / m.std)[mask]
        except AnalysisError:
            # a trial step the model cannot be solved at (a joint so soft the
            # structure is a mechanism, a pose out of reach): rejected by a
            # residual larger than at the start
            return penalty

    def jacobian(x) -> np.ndarray:
        p = to_p(x)
        ders = case_derivatives(file, overrides, paths, p, cases, poses)
        J = np.empty((len(cases), 6, len(paths)))
        for i, d in enumerate(ders):
            for j, du in enumerate(d.d_displacement):
                J[i, :, j] = _at_offset(du, m.offset[i])
        J *= np.where(log, p, 1.0)[None, None, :]  # d/d(log p) = p d/dp
        J /= m.std[:, :, None]
        return J[mask]

    raw_before = predict(start) - m.measured  # at the start the model must solve: else the error says why
    r0 = (raw_before / m.std)[mask]
    penalty = np.full(r0.size, 1e3 * max(float(np.abs(r0).max()), 1.0))
    sol = least_squares(residuals, to_x(start), jac=jacobian, bounds=(x_lo, x_hi), method="trf",
                        x_scale="jac", xtol=1e-8, ftol=1e-10, gtol=1e-10, max_nfev=100)
    p_hat = to_p(sol.x)
    try:
        raw_after = predict(p_hat) - m.measured
    except AnalysisError as exc:
        raise AnalysisError(f"the fit diverged: {exc}") from None
    J = jacobian(sol.x)
    r = sol.fun
    n_obs, n_par = r.size, len(paths)
    dof = n_obs - n_par
    chi2 = float(r @ r)
    s2 = 1.0 if m.std_given else (chi2 / dof if dof > 0 else math.nan)
    # the Jacobian in relative units (columns: d/d(log p) or p·d/dp)
    col = np.where(log, 1.0, np.abs(p_hat))
    Js = J * col[None, :]
    U, sv, Vt = np.linalg.svd(Js, full_matrices=False)
    top = sv[0] if sv.size and sv[0] > 0 else 1.0
    null = sv < NULL_SINGULAR * top
    inv_sv2 = np.where(null, 0.0, 1.0 / np.where(null, 1.0, sv) ** 2)
    cov_rel = s2 * (Vt.T * inv_sv2) @ Vt  # covariance of the relative coordinates
    rel_se = np.sqrt(np.maximum(np.diagonal(cov_rel), 0.0))
    rel_se = np.where((np.abs(Vt[null]) > 0.5).any(axis=0), np.inf, rel_se)
    d = np.where(rel_se > 0, rel_se, 1.0)
    corr = cov_rel / d[:, None] / d[None, :]
    np.fill_diagonal(corr, 1.0)
    fitted = []
    for j, path in enumerate(paths):
        # the scaled columns are d/d(log p) = p·d/dp: relative coordinates
        rse = float(rel_se[j])
        se = rse * abs(p_hat[j])
        at_bound = bool(np.isclose(sol.x[j], x_lo[j]) or np.isclose(sol.x[j], x_hi[j]))
        fitted.append(FittedParameter(dotted(path), float(start[j]), float(p_hat[j]), float(se), float(rse),
                                      bool(log[j]), bool(rse <= IDENTIFIABLE), at_bound))
    return FitResult(
        parameters=tuple(fitted), correlation=corr, rms_before=_rms(raw_before, mask),
        rms_after=_rms(raw_after, mask), singular_values=sv / top, chi2=chi2, dof=dof, measurements=n_obs,
        success=bool(sol.success), message=str(sol.message), evaluations=int(sol.nfev),
        overrides=with_values(overrides, paths, p_hat),
    )


def fitted_document(file: str | Path, out: str | Path, result: FitResult, measurements_file: str) -> str:
    """YAML text of the fitted robot: a file that ``extends`` the original
    and sets only the overridden and fitted values (the whole resolved
    document instead when one of them is inside a list)."""
    import yaml

    from pkmcli.io.overrides import apply_overrides, resolve_path
    from pkmcli.io.robot_file import read_document

    lines = [f"# fitted by pkm fit to {measurements_file}:"]
    for p in result.parameters:
        lines.append(f"#   {p.path} = {p.estimate:.8g} ± {p.std_error:.3g} (start {p.start:.6g})"
                     + ("" if p.identifiable else "  POORLY IDENTIFIABLE"))
    rms = lambda d: ", ".join(f"{k} {v:.4g}" for k, v in d.items())  # noqa: E731
    lines.append(f"#   RMS residual (m, rad): before {rms(result.rms_before)}; after {rms(result.rms_after)}")
    ovs = result.overrides
    base, source = read_document(file)
    if any(isinstance(k, int) for ov in ovs for k in ov.path):
        doc = apply_overrides(base, source, ovs)
    else:
        doc: dict = {"extends": os.path.relpath(Path(file).resolve(), Path(out).resolve().parent)}
        for ov in ovs:
            path = resolve_path(base, ov.path, ov.location)
            node = doc
            for k in path[:-1]:
                node = node.setdefault(k, {})
            node[path[-1]] = ov.value
    return "\n".join(lines) + "\n" + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)
