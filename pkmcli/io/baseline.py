"""The baseline file of ``pkm check`` (JSON): a robot's results at a few
fixed cases (:mod:`pkmcli.studies.regression` computes and compares them).

The format is the pydantic model :class:`BaselineFile`; reading it is
strict (an entry of the wrong JSON type, a list of the wrong shape, a
number that is not finite, a missing key is refused, named by its path,
``cases[2].results.stiffness``), and its entries are read into the plain
data of :class:`Baseline`, SI::

    {"format": "pkm-check-baseline", "format_version": 1, "pkmcli": "0.1.0",
     "units": "...",
     "robot": {"file": "delta.yaml", "name": "...", "actuated": [...], "task": [...]},
     "cases": [{"name": "file/w1", "pose": {"q": [...]} or null, "point": "tcp" or null,
                "wrench": [6 numbers],
                "results": {"position": [3], "displacement": [6], "stiffness": [6 × 6]}}]}

Keys that are not in the format are ignored.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, PlainValidator, ValidationError
from pydantic_core import PydanticCustomError

from pkmcli.errors import InputError
from pkmcli.limits import check_json_nesting

FORMAT = "pkm-check-baseline"
FORMAT_VERSION = 1
UNITS = "SI (m, rad, N, N·m); DOF order x, y, z, θx, θy, θz; world axes"


# -- the data ---------------------------------------------------------------------


@dataclass(frozen=True)
class CaseResult:
    """What is compared, SI: position (3,), displacement (6,), stiffness (6, 6)."""

    position: np.ndarray
    displacement: np.ndarray
    stiffness: np.ndarray

    def quantity(self, name: str) -> np.ndarray:
        return getattr(self, name)


@dataclass(frozen=True)
class Case:
    """One stored case: ``q`` (SI) or None, the output point, the wrench,
    and its results (None until computed)."""

    name: str
    q: tuple[float, ...] | None
    point: str | None
    wrench: tuple[float, ...]
    results: CaseResult | None = None


@dataclass(frozen=True)
class Baseline:
    """A baseline file's content."""

    robot_file: str
    robot_name: str
    actuated: tuple[str, ...]
    task: tuple[str, ...]
    cases: tuple[Case, ...]
    pkmcli_version: str = ""
    units: str = UNITS


# -- the format -------------------------------------------------------------------

_TYPE_NAMES = {dict: "an object", list: "a list", str: "a string", int: "an integer", type(None): "null"}


def _type_name(types: tuple[type, ...]) -> str:
    return " or ".join(_TYPE_NAMES.get(t, t.__name__) for t in types)


def _of(*types: type) -> BeforeValidator:
    """An entry of one of these JSON types (no conversion: ``"1"`` is not a
    number, an object is not a list)."""

    def check(v: Any) -> Any:
        if not isinstance(v, types):
            raise PydanticCustomError("json_type", "expected {expected}, got {got}",
                                      {"expected": _type_name(types), "got": type(v).__name__})
        return v

    return BeforeValidator(check)


def _finite_list(v: Any, shape: tuple[int, ...]) -> list | None:
    """``v`` as nested lists of floats if it is a list of finite numbers of
    ``shape``, else None."""

    def ok(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)

    try:
        a = np.array(v, dtype=object)
        if a.shape != shape or not all(ok(x) for x in a.ravel()):
            return None
    except (ValueError, TypeError):
        return None
    return a.astype(float).tolist()


def _numbers(*shape: int) -> PlainValidator:
    """A JSON list of finite numbers of ``shape``, as nested lists of floats."""

    def check(v: Any) -> Any:
        if not isinstance(v, list):
            raise PydanticCustomError("json_type", "expected {expected}, got {got}",
                                      {"expected": "a list", "got": type(v).__name__})
        out = _finite_list(v, shape)
        if out is None:
            raise PydanticCustomError("shape", "expected {dims} finite numbers", {"dims": "×".join(map(str, shape))})
        return out

    return PlainValidator(check)


_List = Annotated[list[Any], _of(list)]


class _Format(BaseModel):
    model_config = ConfigDict(extra="ignore")


class RobotEntry(_Format):
    """``robot``: which robot file the baseline is of."""

    file: Annotated[str, _of(str)]
    name: Annotated[Any, BeforeValidator(str)] = ""
    actuated: _List
    task: _List


class PoseEntry(_Format):
    """``cases[i].pose``: the actuated values (SI)."""

    q: _List  # as many as the robot's actuated joints: checked with them


class ResultsEntry(_Format):
    """``cases[i].results``, SI."""

    position: Annotated[list[float], _numbers(3)]
    displacement: Annotated[list[float], _numbers(6)]
    stiffness: Annotated[list[list[float]], _numbers(6, 6)]


class CaseEntry(_Format):
    """``cases[i]``: one case and its results."""

    name: Annotated[str, _of(str)]
    pose: Annotated[PoseEntry | None, _of(dict, type(None))]
    point: Annotated[str | None, _of(str, type(None))]
    wrench: Annotated[list[float], _numbers(6)]
    results: Annotated[ResultsEntry | None, _of(dict)]  # None only while a case is being made


class BaselineFile(_Format):
    """The baseline file (see the module's docstring), keys in the order
    they are written."""

    format: Any = FORMAT  # both checked first: they say whether the file is a baseline at all
    format_version: Any = FORMAT_VERSION
    pkmcli: Annotated[Any, BeforeValidator(str)] = ""
    units: Annotated[Any, BeforeValidator(str)] = UNITS
    robot: Annotated[RobotEntry, _of(dict)]
    cases: Annotated[list[Annotated[CaseEntry, _of(dict)]], _of(list)]


# -- reading ----------------------------------------------------------------------


class _Bad(Exception):
    """What is wrong with a baseline file, for its one message."""


def _path(loc: tuple) -> str:
    """``cases[2].results.stiffness`` of a pydantic location."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _first_problem(exc: ValidationError) -> str:
    """The first problem of the file (in the order of its entries), named
    by its path; the top-level keys as ``baseline.KEY``."""
    err = exc.errors()[0]
    loc = tuple(err["loc"])
    if err["type"] == "missing":
        return f"{_path(loc[:-1]) or 'baseline'}: missing key {loc[-1]!r}"
    where = _path(loc) if len(loc) > 1 else f"baseline.{loc[0]}"
    return f"{where}: {err['msg']}"


def _checked(doc: Any) -> BaselineFile:
    """The file's document validated; _Bad naming the first problem."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise _Bad(f"not a pkm check baseline (no \"format\": \"{FORMAT}\")")
    ver = doc.get("format_version")
    if ver != FORMAT_VERSION:
        raise _Bad(f"format_version {ver!r} is not supported (expected {FORMAT_VERSION})")
    try:
        model = BaselineFile.model_validate(doc)
    except ValidationError as exc:
        raise _Bad(_first_problem(exc)) from None
    if not all(isinstance(a, str) for a in model.robot.actuated + model.robot.task):
        raise _Bad("robot.actuated and robot.task must be lists of names")
    if not model.cases:
        raise _Bad("cases: the baseline has no cases")
    names: set[str] = set()
    n_actuated = len(model.robot.actuated)
    for i, c in enumerate(model.cases):
        w = f"cases[{i}]"
        if c.name in names:
            raise _Bad(f"{w}.name: duplicate case name {c.name!r}")
        names.add(c.name)
        if c.pose is not None:
            if _finite_list(c.pose.q, (n_actuated,)) is None:
                raise _Bad(f"{w}.pose.q: expected {n_actuated} finite numbers")
        elif n_actuated:
            raise _Bad(f"{w}.pose: null, but the robot has actuated joints")
    return model


def _baseline(model: BaselineFile) -> Baseline:
    """The plain data of a validated file."""
    cases = []
    for c in model.cases:
        assert c.results is not None  # required when read
        results = CaseResult(np.array(c.results.position, dtype=float), np.array(c.results.displacement, dtype=float),
                             np.array(c.results.stiffness, dtype=float))
        cases.append(Case(c.name, None if c.pose is None else tuple(float(v) for v in c.pose.q), c.point,
                          tuple(float(v) for v in c.wrench), results))
    return Baseline(robot_file=model.robot.file, robot_name=model.robot.name, actuated=tuple(model.robot.actuated),
                    task=tuple(model.robot.task), cases=tuple(cases), pkmcli_version=model.pkmcli, units=model.units)


def from_json(text: str, name: str = "baseline") -> Baseline:
    """Parse a baseline file; InputError (exit 2) naming what is wrong."""
    check_json_nesting(text, name)
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise InputError(f"{name}: not a valid JSON file ({exc}); regenerate it with --update") from None
    try:
        return _baseline(_checked(doc))
    except _Bad as exc:
        raise InputError(f"{name}: corrupt baseline: {exc}; regenerate it with --update") from None


def read_baseline(path: Path) -> Baseline:
    """The baseline file at ``path``; InputError (exit 2) saying why not."""
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a baseline file")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such baseline file; create it with "
                         f"pkm check FILE --baseline {path} --update") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: corrupt baseline: not UTF-8 text; regenerate it with --update") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the baseline: {exc.strerror or exc}") from None
    return from_json(text, str(path))


# -- writing ----------------------------------------------------------------------


def _floats(a: Any) -> Any:
    return np.asarray(a, dtype=float).tolist()


def to_json(b: Baseline) -> str:
    """The baseline file's text (floats round-trip exactly)."""
    model = BaselineFile.model_construct(
        format=FORMAT, format_version=FORMAT_VERSION, pkmcli=b.pkmcli_version, units=b.units,
        robot=RobotEntry.model_construct(file=b.robot_file, name=b.robot_name, actuated=list(b.actuated),
                                         task=list(b.task)),
        cases=[CaseEntry.model_construct(
            name=c.name, pose=None if c.q is None else PoseEntry.model_construct(q=list(c.q)), point=c.point,
            wrench=list(c.wrench),
            results=None if c.results is None else ResultsEntry.model_construct(
                position=_floats(c.results.position), displacement=_floats(c.results.displacement),
                stiffness=_floats(c.results.stiffness)))
            for c in b.cases])
    text = json.dumps(model.model_dump(), indent=1, ensure_ascii=False)
    # lists of numbers on one line each (a matrix: one row a line)
    text = _NUMBER_LIST.sub(lambda m: "[" + ", ".join(v.strip() for v in m.group(1).split(",")) + "]", text)
    return text + "\n"


_NUMBER_LIST = re.compile(r"\[\s*((?:-?[0-9][0-9.eE+-]*\s*,\s*)*-?[0-9][0-9.eE+-]*)\s*\]")
