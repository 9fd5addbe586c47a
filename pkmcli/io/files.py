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


def refuse_overwrite(out: str | Path, robot_file: str | Path, inputs=(), option: str = "-o") -> None:
    """Refuse (exit 2) an output that is one of the run's inputs: the robot
    file, a file it extends, or ``inputs`` (a pose or measurements file)."""
    from pkmcli.io.robot_file import source_files

    target = Path(out).resolve()
    for p in [*source_files(robot_file), *inputs]:
        if Path(p).resolve() == target:
            raise InputError(Problem(option, f"{out} is an input of this run ({p}): write the output elsewhere"))
