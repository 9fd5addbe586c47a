"""Row tables written as they are computed: CSV, JSON lines, Parquet.

Rows are appended and flushed to disk one chunk at a time, so a killed run
keeps every completed row; :func:`completed_rows` finds where to resume
(dropping a half-written last line). Parquet files cannot grow row by row:
their rows go to a JSON-lines journal beside them (``OUT.partial.jsonl``)
that becomes the Parquet file, atomically, when the run completes.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from pkmcli.errors import InputError, Problem
from pkmcli.io.limits import check_json_nesting

FORMATS = {".csv": "csv", ".jsonl": "jsonl", ".parquet": "parquet"}


def table_format(path: str | Path) -> str:
    fmt = FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise InputError(Problem("-o", f"{path}: the output must end in .csv, .jsonl or .parquet"))
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise InputError(Problem("-o", "Parquet output needs pyarrow: pip install '.[parquet]'")) from None
    return fmt


def journal(path: Path) -> Path:
    return path.with_name(path.name + ".partial.jsonl")


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def _cells(values: list) -> list[str]:
    """:func:`_cell` of a column (one pass: the map's hot loop)."""
    return [("" if v - v != 0.0 else repr(v)) if type(v) is float else ("" if v is None else str(v)) for v in values]


#: Characters that make the csv module quote a cell.
_SPECIAL = ',"\r\n'


def _plain(cells: list[str]) -> bool:
    """No cell of the column needs CSV quoting (a delimiter, a quote or a
    line break in it)."""
    text = "".join(cells)
    return not any(ch in text for ch in _SPECIAL)


def _clean(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _truncate_partial(path: Path) -> list[str]:
    """Complete lines of ``path``; a half-written last line is cut off."""
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if end < len(data):
        with open(path, "r+b") as f:
            f.truncate(end)
    return data[:end].decode("utf-8").splitlines()


def completed_rows(path: str | Path, columns: list[str]) -> int:
    """How many rows of a run with ``columns`` are already in ``path``."""
    path = Path(path)
    fmt = table_format(path)
    target = journal(path) if fmt == "parquet" else path
    if fmt == "parquet" and path.exists() and not target.exists():
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        if table.column_names != columns:
            raise InputError(Problem("--resume", f"{path} has other columns than this run"))
        return table.num_rows
    if not target.exists():
        return 0
    lines = _truncate_partial(target)
    if fmt == "csv":
        if not lines:
            return 0
        if next(csv.reader([lines[0]])) != columns:
            raise InputError(Problem("--resume", f"{path} has other columns than this run"))
        return len(lines) - 1
    for line in lines[:1]:
        check_json_nesting(line, str(target))
        try:
            header = json.loads(line)
        except ValueError:
            header = None
        if not isinstance(header, dict) or list(header) != columns:
            raise InputError(Problem("--resume", f"{path} has other columns than this run"))
    return len(lines)


def format_rows(fmt: str, columns: list[str], table: dict[str, list | np.ndarray]) -> str:
    """Rows given as columns as the lines of a ``fmt`` table (``csv``, or
    JSON lines for ``jsonl`` and the ``parquet`` journal), so that workers
    can format what they computed. A column is a list of values (None or
    NaN for empty) or an array; a map's rows, with float64 arrays, are
    written by the compiled writer (:mod:`pkmcli.io.csv_kernel`), whose
    text is ``repr``'s and the csv module's to the byte."""
    n = len(next(iter(table.values()), []))
    cols = [table[c] if c in table else [None] * n for c in columns]
    if fmt == "csv" and len(cols) > 1 and any(_doubles(c) for c in cols):
        return _compiled_csv(cols)
    cols = [_values(c) for c in cols]
    if fmt == "csv":
        cells = [_cells(c) for c in cols]
        if len(cells) > 1 and all(_plain(c) for c in cells):  # nothing to quote: the csv module's output, faster
            return "".join(",".join(row) + "\n" for row in zip(*cells))
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows(zip(*cells))
        return buf.getvalue()
    return "".join(json.dumps(dict(zip(columns, map(_clean, row)))) + "\n" for row in zip(*cols))


def _doubles(column) -> bool:
    return isinstance(column, np.ndarray) and column.dtype == np.float64


def _values(column) -> list:
    """A column as a list of Python values."""
    return column.tolist() if isinstance(column, np.ndarray) else column


def _quoted(cell: str) -> str:
    """A cell of a row of several as the csv module writes it."""
    if not any(ch in cell for ch in _SPECIAL):
        return cell
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([cell, ""])
    return buf.getvalue()[:-2]


def _compiled_csv(cols: list) -> str:
    """CSV rows of several columns, float64 arrays among them."""
    from pkmcli.io.csv_kernel import csv_rows

    arrays, texts, layout = [], [], []
    for c in cols:
        if _doubles(c):
            layout.append(len(arrays))
            arrays.append(c)
        else:
            layout.append(-1 - len(texts))
            cells = _cells(_values(c))
            texts.append(cells if _plain(cells) else [_quoted(cell) for cell in cells])
    return csv_rows(np.stack(arrays, axis=1), layout, texts)


def warm_up(fmt: str) -> None:
    """Load (the first time after installation: compile) the machine code of
    the writer of ``fmt`` tables in this process; forked workers inherit it."""
    if fmt == "csv":
        format_rows(fmt, ["x", "status"], {"x": np.zeros(1), "status": ["ok"]})


class TableWriter:
    """Append rows over ``columns`` to ``path``."""

    def __init__(self, path: str | Path, columns: list[str], append: bool):
        self.path = Path(path)
        self.columns = columns
        self.fmt = table_format(self.path)
        target = journal(self.path) if self.fmt == "parquet" else self.path
        fresh = not (append and target.exists() and target.stat().st_size > 0)
        if self.fmt == "parquet" and append and self.path.exists() and not target.exists():
            self._from_parquet(target)
            fresh = False
        self.file = open(target, "w" if fresh else "a", encoding="utf-8", newline="")
        if fresh and self.fmt == "csv":
            self.file.write(self._csv_line(columns))
            self._sync()

    def _from_parquet(self, target: Path) -> None:
        """Resume a completed Parquet file: back to a journal."""
        import pyarrow.parquet as pq

        with open(target, "w", encoding="utf-8") as f:
            for row in pq.read_table(self.path).to_pylist():
                f.write(json.dumps(row) + "\n")

    def _csv_line(self, cells) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(cells)
        return buf.getvalue()

    def _sync(self) -> None:
        self.file.flush()
        os.fsync(self.file.fileno())

    def write(self, table: dict[str, list]) -> None:
        """Append rows given as columns (name → values, None for empty)."""
        self.write_text(format_rows(self.fmt, self.columns, table))

    def write_text(self, text: str) -> None:
        """Append rows already formatted by :func:`format_rows`."""
        self.file.write(text)
        self._sync()

    def close(self, complete: bool) -> None:
        self.file.close()
        if self.fmt == "parquet" and complete:
            import pyarrow as pa
            import pyarrow.parquet as pq

            target = journal(self.path)
            with open(target, encoding="utf-8") as f:
                rows = [json.loads(line) for line in f if line.strip()]
            table = pa.Table.from_pylist(rows) if rows else pa.table({c: [] for c in self.columns})
            tmp = self.path.with_name("." + self.path.name + ".tmp")
            pq.write_table(table, tmp)
            os.replace(tmp, self.path)
            target.unlink()


def keep_rows(path: str | Path, columns: list[str], keep: int) -> None:
    """Cut the table at ``path`` down to its first ``keep`` rows."""
    path = Path(path)
    fmt = table_format(path)
    target = journal(path) if fmt == "parquet" else path
    if not target.exists():
        return
    lines = _truncate_partial(target)
    head = 1 if fmt == "csv" else 0
    text = "".join(line + "\n" for line in lines[: head + keep])
    target.write_text(text, encoding="utf-8")
