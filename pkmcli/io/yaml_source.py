"""Safe YAML reading that remembers where every value came from.

* Only ``yaml.SafeLoader`` machinery is used; any tag outside YAML's core
  schema (``!!python/object`` and the like) is an error.
* Plain exponent numbers such as ``210e9`` are read as floats (PyYAML's
  YAML 1.1 resolver would read them as strings).
* Duplicate mapping keys are errors (PyYAML silently keeps the last).
* Alias expansion and file size are bounded, so a "billion laughs" file is
  refused instead of exhausting memory.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from pkmcli.errors import InputError, Location, Problem
from pkmcli.io.files import read_capped

MAX_FILE_BYTES = 8 * 1024 * 1024
MAX_VALUES = 1_000_000

_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+][0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class _Loader(yaml.SafeLoader):
    """SafeLoader whose float resolver also accepts ``210e9``."""


_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))

_MAP = "tag:yaml.org,2002:map"
_SEQ = "tag:yaml.org,2002:seq"
_SCALARS = {
    "tag:yaml.org,2002:" + t for t in ("str", "int", "float", "bool", "null")
}

Path_ = tuple[Any, ...]


@dataclass
class SourceMap:
    """Positions of the values and keys of one YAML document."""

    file: str
    values: dict[Path_, Location] = field(default_factory=dict)
    keys: dict[Path_, Location] = field(default_factory=dict)

    def value(self, path: Path_) -> Location | None:
        """Location of the value at ``path``, or of its nearest parent."""
        path = tuple(path)
        while path and path not in self.values:
            path = path[:-1]
        return self.values.get(path)

    def key(self, path: Path_) -> Location | None:
        """Location of the key at the end of ``path`` (else of the value)."""
        return self.keys.get(tuple(path)) or self.value(path)


def _tag(tag: str) -> str:
    return tag.replace("tag:yaml.org,2002:", "!!")


def _loc(file: str, mark: Any) -> Location:
    return Location(file, mark.line + 1, mark.column + 1)


def dotted(path: Path_) -> str:
    """``('bodies', 'arm', 'beams', 0)`` → ``bodies.arm.beams[0]``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


class _Builder:
    def __init__(self, file: str, loader: _Loader):
        self.file = file
        self.loader = loader
        self.map = SourceMap(file)
        self.count = 0

    def fail(self, node: Any, path: Path_, message: str) -> None:
        raise InputError(Problem(dotted(path), message, _loc(self.file, node.start_mark)))

    def build(self, node: Any, path: Path_, record: bool = True) -> Any:
        self.count += 1
        if self.count > MAX_VALUES:
            self.fail(node, path, f"more than {MAX_VALUES} values (alias expansion bomb?)")
        if record:
            self.map.values.setdefault(path, _loc(self.file, node.start_mark))
        if isinstance(node, yaml.MappingNode):
            if node.tag != _MAP:
                self.fail(node, path, f"unsupported tag {_tag(node.tag)}")
            self.loader.flatten_mapping(node)  # merge keys (<<)
            out: dict[Any, Any] = {}
            for knode, vnode in node.value:
                key = self.build(knode, path, record=False)
                if not isinstance(key, (str, int, float, bool)) or key is None:
                    self.fail(knode, path, "mapping keys must be plain scalars")
                if key in out:
                    self.fail(knode, path + (key,), f"duplicate key {key!r}")
                self.map.keys[path + (key,)] = _loc(self.file, knode.start_mark)
                out[key] = self.build(vnode, path + (key,))
            return out
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _SEQ:
                self.fail(node, path, f"unsupported tag {_tag(node.tag)}")
            return [self.build(v, path + (i,)) for i, v in enumerate(node.value)]
        if node.tag not in _SCALARS:
            self.fail(node, path, f"unsupported tag {_tag(node.tag)}")
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.YAMLError as exc:  # e.g. a malformed number
            self.fail(node, path, str(exc).splitlines()[0])
        except (ValueError, OverflowError):  # e.g. an integer of thousands of digits
            self.fail(node, path, "a number beyond floating point")


def read_yaml(path: str | Path) -> tuple[Any, SourceMap]:
    """Read one YAML document; return its data and where each value was.

    Raises :class:`InputError` with a located problem on any YAML error.
    """
    name = str(path)
    raw = read_capped(path, MAX_FILE_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(Problem("", f"not UTF-8 text (byte {exc.start})", Location(name, 1, 1))) from None
    return parse_yaml(text, name)


def parse_yaml(text: str, name: str) -> tuple[Any, SourceMap]:
    """Parse YAML ``text`` (named ``name`` in messages)."""
    try:
        loader = _Loader(text)  # its reader refuses control characters here
    except yaml.YAMLError as exc:
        raise InputError(Problem("", str(exc).splitlines()[0], Location(name, 1, 1))) from None
    try:
        node = loader.get_single_node()
        builder = _Builder(name, loader)
        if node is None:
            return None, builder.map
        return builder.build(node, ()), builder.map
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = _loc(name, mark) if mark else Location(name, 1, 1)
        msg = " ".join(x for x in (exc.context, exc.problem) if x) or str(exc)
        raise InputError(Problem("", msg, where)) from None
    except yaml.YAMLError as exc:
        raise InputError(Problem("", str(exc).splitlines()[0], Location(name, 1, 1))) from None
    except RecursionError:
        raise InputError(Problem("", "nesting too deep", Location(name, 1, 1))) from None
    finally:
        loader.dispose()
