"""Safe YAML reading that remembers where every value came from.

* Only ``yaml.SafeLoader`` machinery is used; any tag outside YAML's core
  schema (``!!python/object`` and the like) is an error.
* Plain exponent numbers such as ``210e9`` are read as floats (PyYAML's
  YAML 1.1 resolver would read them as strings).
* Duplicate mapping keys are errors (PyYAML silently keeps the last).
* Alias expansion and file size are bounded, so a "billion laughs" file is
  refused instead of exhausting memory; so is nesting
  (:data:`pkmcli.io.limits.MAX_NESTING` levels, aliases and merge keys
  counted as the node they name), so a deep file is refused, located,
  instead of exhausting the stack.
* NEL, LS and PS (U+0085, U+2028, U+2029) are characters, as in YAML 1.2,
  not line breaks as in YAML 1.1: a comment goes on past them, and lines
  are those of a text editor.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from pkmcli.errors import InputError, Location, Problem
from pkmcli.io.files import read_capped
from pkmcli.io.limits import MAX_NESTING, TOO_DEEP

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
    """SafeLoader whose float resolver also accepts ``210e9``, and whose
    composer refuses nodes nested deeper than :data:`MAX_NESTING`, aliases
    included, before it (and the builder after it) recurses that deep."""

    def compose_document(self):
        self._open = 0  # collections being composed around the next node
        self._levels_of: dict[yaml.Node, float] = {}  # composed collections' levels
        return super().compose_document()

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            # an alias nests its anchor's node here: a few short lines of
            # aliases of aliases nest as deep as they like
            node = super().compose_node(parent, index)
            if self._open + self._levels(node) > MAX_NESTING:
                raise yaml.composer.ComposerError(None, None, TOO_DEEP, event.start_mark)
            return node
        if not isinstance(event, yaml.CollectionStartEvent):
            return super().compose_node(parent, index)
        self._open += 1
        if self._open > MAX_NESTING:
            raise yaml.composer.ComposerError(None, None, TOO_DEEP, event.start_mark)
        node = super().compose_node(parent, index)
        self._open -= 1
        children = node.value if isinstance(node, yaml.SequenceNode) else [n for kv in node.value for n in kv]
        self._levels_of[node] = 1 + max(map(self._levels, children), default=0)
        return node

    def _levels(self, node: yaml.Node) -> float:
        """How many levels ``node`` nests; infinite for a collection still
        being composed (an alias inside its own anchor nests forever)."""
        if isinstance(node, yaml.ScalarNode):
            return 0
        return self._levels_of.get(node, math.inf)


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

# PyYAML reads YAML 1.1, to which NEL, LS and PS are line breaks: its reader
# counts a line at each, its scanner ends a comment there. To YAML 1.2 (§5.4:
# "non-break characters") and to text editors they are none: a comment goes
# on past them, in a value they are characters, and lines are counted at LF
# and CR only. So they reach PyYAML as stand-ins, printable characters of the
# private use area that the text does not hold, put back in values and
# messages: a file reads as YAML 1.2 and is located at an editor's lines.
_UNICODE_BREAKS = "\x85\u2028\u2029"


def _stand_ins(text: str) -> dict[int, str]:
    """``str.translate`` table from each of :data:`_UNICODE_BREAKS` that
    ``text`` holds to its stand-in (empty, the usual case, for none)."""
    held = [b for b in _UNICODE_BREAKS if b in text]
    free = (chr(c) for c in range(0xE000, 0xF900) if chr(c) not in text)
    return {ord(b): next(free) for b in held}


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
    def __init__(self, file: str, loader: _Loader, restore: dict[int, str]):
        self.file = file
        self.loader = loader
        self.restore = restore  # stand-in → the Unicode line break it hides
        self.map = SourceMap(file)
        self.count = 0

    def fail(self, node: Any, path: Path_, message: str) -> None:
        raise InputError(Problem(dotted(path), message.translate(self.restore), _loc(self.file, node.start_mark)))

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
            value = self.loader.construct_object(node, deep=True)
        except yaml.YAMLError as exc:  # e.g. a malformed number
            self.fail(node, path, str(exc).splitlines()[0])
        except (ValueError, OverflowError):  # e.g. an integer of thousands of digits
            self.fail(node, path, "a number beyond floating point")
        return value.translate(self.restore) if self.restore and isinstance(value, str) else value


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
    hide = _stand_ins(text)
    restore = {ord(s): chr(b) for b, s in hide.items()}
    try:
        loader = _Loader(text.translate(hide) if hide else text)  # its reader refuses control characters here
    except yaml.YAMLError as exc:
        raise InputError(Problem("", str(exc).splitlines()[0].translate(restore), Location(name, 1, 1))) from None
    try:
        node = loader.get_single_node()
        builder = _Builder(name, loader, restore)
        if node is None:
            return None, builder.map
        return builder.build(node, ()), builder.map
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = _loc(name, mark) if mark else Location(name, 1, 1)
        msg = " ".join(x for x in (exc.context, exc.problem) if x) or str(exc)
        raise InputError(Problem("", msg.translate(restore), where)) from None
    except yaml.YAMLError as exc:
        raise InputError(Problem("", str(exc).splitlines()[0].translate(restore), Location(name, 1, 1))) from None
    finally:
        loader.dispose()
