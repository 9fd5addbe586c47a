"""The door to matplotlib (the ``[plot]`` extra): :func:`require_matplotlib`
imports it, or says how to install it; :func:`library_messages` collects
what it says while drawing, as sentences for people.

This module imports no matplotlib at its top: the CLI checks with it that
pictures can be drawn before it imports the drawing modules
(:mod:`pkmcli.plot.maps`, :mod:`pkmcli.plot.structure`), which import
matplotlib at their top and are imported only by ``pkm plot`` and ``pkm
draw``, so the rest of pkm starts fast without it.
"""

from __future__ import annotations

import logging
import os
import re
import warnings
from contextlib import contextmanager
from typing import Iterator, Sequence

from pkmcli.errors import InputError, Problem

#: Picture formats, by suffix; the first is the default.
FORMATS = (".png", ".svg", ".pdf")


def require_matplotlib() -> None:
    """Import matplotlib: ImportError with the install hint if it is
    missing, InputError if the environment's ``MPLBACKEND`` is not a
    backend (matplotlib validates it on import; pkm itself draws on the Agg
    canvas whatever it names)."""
    try:
        import matplotlib  # noqa: F401, PLC0415  (the heavy edge: only pictures need it)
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
