"""Reading input files: never more than a cap, whatever the file claims."""

from __future__ import annotations

from pathlib import Path

from pkmcli.errors import InputError, Location, Problem


def read_capped(path: str | Path, limit: int) -> bytes:
    """The bytes of ``path``, at most ``limit`` of them: InputError (exit 2)
    for an unreadable file or a larger one (``/dev/zero`` included: the
    size a file reports is not trusted)."""
    name = str(path)
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise InputError(Problem("", f"cannot read {name}: {exc.strerror or exc}")) from None
    if len(data) > limit:
        raise InputError(Problem("", f"file is larger than {limit} bytes", Location(name, 1, 1)))
    return data
