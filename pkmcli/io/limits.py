"""How deep the inputs of pkm may nest, and where a text position is.

Every reader of nested input (robot YAML, URDF XML, baseline JSON, map
JSON lines) counts the nesting before or while composing it and refuses,
located, a value nested deeper than :data:`MAX_NESTING` levels: the parsers
and builders behind them recurse once per level, and a file nested 100,000
deep would otherwise end in a ``RecursionError`` far from its cause. No
real robot file nests deeper than about 10 (a baseline's 6×6 stiffness of a
case is 6 levels deep).
"""

from __future__ import annotations

import re

from pkmcli.errors import InputError, Location, Problem

#: Deepest nesting of any input: lists, mappings (JSON objects) and XML
#: elements each count one level; the document's outermost value is level 1.
MAX_NESTING = 64
#: The message of a value nested deeper, after its location.
TOO_DEEP = f"nesting deeper than {MAX_NESTING} levels"

# an editor's line breaks: YAML 1.2 §5.4 and XML 1.0 §2.11 (the characters
# U+0085, U+2028, U+2029 are not breaks to either)
_LINE_BREAK = re.compile(r"\r\n?|\n")
# a JSON string (even unterminated: the parser reports it), or a bracket
_JSON_TOKEN = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"?|[\[\]{}]', re.S)


def location(file: str, text: str, pos: int, first_line: int = 1) -> Location:
    """The line and column (1-based, in characters, as an editor counts
    them) of offset ``pos`` of ``text``, whose first line is ``first_line``."""
    breaks = list(_LINE_BREAK.finditer(text, 0, pos))
    start = breaks[-1].end() if breaks else 0
    return Location(file, first_line + len(breaks), pos - start + 1)


def too_deep(where: Location) -> InputError:
    """The error of a value nested deeper than :data:`MAX_NESTING`."""
    return InputError(Problem("", TOO_DEEP, where))


def check_json_nesting(text: str, file: str, first_line: int = 1) -> None:
    """Refuse JSON ``text`` nested deeper than :data:`MAX_NESTING`, located
    at the bracket that opens the first level too many; the JSON parser,
    which recurses per level, is only called after this."""
    if text.count("[") + text.count("{") <= MAX_NESTING:
        return  # too few brackets to nest that deep: the usual case, no scan
    depth = 0
    for m in _JSON_TOKEN.finditer(text):
        c = text[m.start()]
        if c in "[{":
            depth += 1
            if depth > MAX_NESTING:
                raise too_deep(location(file, text, m.start(), first_line))
        elif c in "]}":
            depth -= 1
