"""Command-line overrides of values in a robot file: ``--set PATH=VALUE``.

``PATH`` is a dotted path into the file as read (after ``extends``), e.g.
``materials.steel.E``, ``templates.chain.links.arm.section.d`` or
``parameters.K_rr``; list items are addressed by their 0-based index
(``beams.0`` or ``beams[0]``). A
path whose first name is not a key of the file but one of its
``parameters`` means that parameter, so ``--set K_rr=3e4`` changes every
value written with ``K_rr``. ``VALUE`` is a number, or an expression in the
file's parameters, exactly as it could be written in the file (in the
file's units).

Only values that are already in the file can be overridden, and only by a
value (not a mapping or a list): a misspelled path is an error with a
did-you-mean hint, never a new key silently ignored. YAML anchors are
respected: overriding one place changes that place only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from pkmcli.errors import InputError, Location, Problem, did_you_mean
from pkmcli.io.yaml_source import SourceMap, dotted, parse_yaml


@dataclass(frozen=True)
class Override:
    """One ``--set PATH=VALUE``: ``path`` into the file, the ``value``
    (float or expression text) and the ``text`` as typed."""

    path: tuple[str | int, ...]
    value: float | str
    text: str

    @property
    def location(self) -> Location:
        """Where the value came from, for located messages."""
        return Location(f"--set {self.text}", 1, self.text.find("=") + 2 if "=" in self.text else 1)


def parse_path(text: str, where: Location) -> tuple[str | int, ...]:
    """``a.b[0].c`` or ``a.b.0.c`` → ``("a", "b", 0, "c")``."""
    parts = re.sub(r"\[([0-9]+)\]", r".\1", text.strip()).split(".")
    if not text.strip() or any(not p for p in parts):
        raise InputError(Problem("--set", f"empty name in the path {text.strip()!r}", where))
    return tuple(int(p) if re.fullmatch(r"[0-9]+", p) else p for p in parts)


def parse_override(text: str) -> Override:
    """``PATH=VALUE`` → :class:`Override`; InputError if malformed."""
    name, sep, value = text.partition("=")
    where = Location(f"--set {text}", 1, 1)
    if not sep or not name.strip() or not value.strip():
        raise InputError(Problem("--set", f"expected PATH=VALUE, e.g. materials.steel.E=2.1e11, got {text!r}", where))
    path = parse_path(name, where)
    short = value.strip() if len(value.strip()) <= 60 else value.strip()[:57] + "..."
    try:
        parsed = parse_yaml(value.strip(), f"--set {name.strip()}=…")[0]
        if isinstance(parsed, int) and not isinstance(parsed, bool):
            parsed = float(parsed)
    except (ValueError, OverflowError):  # e.g. an integer of thousands of digits
        raise InputError(Problem("--set", f"{short!r} is not a number that fits a double", where)) from None
    if isinstance(parsed, bool) or not isinstance(parsed, (float, str)):
        raise InputError(Problem("--set", f"{short!r} is not a number, an expression or a name", where))
    return Override(path, parsed, text)


def resolve_path(data: Any, path: tuple[str | int, ...], where: Location) -> tuple[str | int, ...]:
    """The full path of an existing value of ``data``: a bare parameter
    name means ``parameters.NAME``; keys written with digits are found.
    InputError (located at ``where``) if the path leads nowhere."""
    if not isinstance(data, dict):
        raise InputError(Problem(dotted(path), "the file is not a mapping of keys", where))
    params = data.get("parameters")
    if path[0] not in data and isinstance(params, dict) and path[0] in params:
        path = ("parameters",) + path
    if path[0] not in data:
        names = [str(k) for k in data] + [str(k) for k in (params if isinstance(params, dict) else {})]
        raise InputError(Problem(dotted(path[:1]), f"no such key or parameter {path[0]!r}"
                                 + did_you_mean(str(path[0]), names), where))
    node: Any = data
    done: tuple = ()
    for key in path:
        if isinstance(node, dict):
            if key not in node and str(key) in node:
                key = str(key)
            if key not in node:
                raise InputError(Problem(dotted(done + (key,)), f"no such key {key!r}"
                                         + did_you_mean(str(key), [str(k) for k in node]), where))
        elif isinstance(node, list):
            if not isinstance(key, int) or not 0 <= key < len(node):
                raise InputError(Problem(dotted(done + (key,)), f"expected an item number 0 to {len(node) - 1}", where))
        else:
            raise InputError(Problem(dotted(done), "is a single value; the path goes no deeper", where))
        node = node[key]
        done += (key,)
    return done


def value_at(data: Any, path: tuple[str | int, ...]) -> Any:
    """The value at an existing ``path`` (see :func:`resolve_path`)."""
    for key in path:
        data = data[key]
    return data


def _replaced(node: Any, path: tuple[str | int, ...], value: Any) -> Any:
    """A copy of ``node`` with the existing ``path`` set to ``value``; only
    the containers along the path are copied (shared anchors stay shared
    elsewhere)."""
    if not path:
        return value
    out: Any = dict(node) if isinstance(node, dict) else list(node)
    out[path[0]] = _replaced(node[path[0]], path[1:], value)
    return out


def apply_overrides(data: Any, source: SourceMap, overrides: tuple[Override, ...]) -> Any:
    """``data`` with every override applied (later ones win); the source
    map points the overridden values at the command line."""
    if not overrides or not isinstance(data, dict):
        return data  # a file that is not a mapping: its validation says so
    for ov in overrides:
        path = resolve_path(data, ov.path, ov.location)
        old = value_at(data, path)
        if isinstance(old, (dict, list)):
            raise InputError(Problem(dotted(path), "is a group of values, not one value: name one of its "
                                     + ("keys" if isinstance(old, dict) else "items"), ov.location))
        data = _replaced(data, path, ov.value)
        source.values[path] = ov.location
    return data
