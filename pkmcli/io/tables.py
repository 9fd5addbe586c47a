"""Row tables: CSV and JSON lines formatted as the rows are computed (by
the workers of a map, see :mod:`pkmcli.io.map_output`), and a small
writer of whole tables (:class:`TableWriter`)."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from types import ModuleType
from typing import Iterable, Mapping

import numpy as np

from pkmcli.errors import InputError, Problem
from pkmcli.io.arrow import pyarrow
from pkmcli.io.atomic import atomic_file, write_text

FORMATS = {".csv": "csv", ".jsonl": "jsonl", ".parquet": "parquet"}


def table_format(path: str | Path) -> str:
    fmt = FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise InputError(Problem("-o", f"{path}: the output must end in .csv, .jsonl or .parquet"))
    if fmt == "parquet":
        try:
            pyarrow()
        except ImportError:
            raise InputError(Problem("-o", "Parquet output needs pyarrow: pip install '.[parquet]'")) from None
    return fmt


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def _cells(values: Iterable) -> list[str]:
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


def format_rows(fmt: str, columns: list[str], table: Mapping[str, list | np.ndarray]) -> str:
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
    arrays: list[np.ndarray] = []
    texts: list[list[str]] = []
    layout: list[int] = []
    for c in cols:
        if _doubles(c):
            layout.append(len(arrays))
            arrays.append(c)
        else:
            layout.append(-1 - len(texts))
            cells = _cells(_values(c))
            texts.append(cells if _plain(cells) else [_quoted(cell) for cell in cells])
    return _csv_kernel().csv_rows(np.stack(arrays, axis=1), layout, texts)


def _csv_kernel() -> ModuleType:
    """The compiled CSV writer, imported on first use: it imports numba,
    which commands that write no table (``pkm solve``) never load."""
    from pkmcli.io import csv_kernel  # noqa: PLC0415 -- numba: only where a table is written

    return csv_kernel


def warm_up(fmt: str) -> None:
    """Load (the first time after installation: compile) the machine code of
    the writer of ``fmt`` tables in this process; forked workers inherit it."""
    if fmt == "csv":
        format_rows(fmt, ["x", "status"], {"x": np.zeros(1), "status": ["ok"]})


class TableWriter:
    """Rows over ``columns`` for ``path``, written when complete, atomically
    (a command's table of results, e.g. ``pkm compensate --poses``; maps
    have their own resumable output, :mod:`pkmcli.io.map_output`)."""

    def __init__(self, path: str | Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
        self.fmt = table_format(self.path)
        self._rows: list[dict] = []

    def write(self, table: dict[str, list]) -> None:
        """Add rows given as columns (name → values, None for empty)."""
        n = len(next(iter(table.values()), []))
        self._rows += [{c: _clean(table[c][i]) if c in table else None for c in self.columns} for i in range(n)]

    def close(self, complete: bool) -> None:
        """Write the file if ``complete``; else leave nothing."""
        if not complete:
            return
        if self.fmt != "parquet":
            table = {c: [r[c] for r in self._rows] for c in self.columns}
            head = csv_header(self.columns) if self.fmt == "csv" else ""
            write_text(self.path, head + format_rows(self.fmt, self.columns, table))
            return
        pa, pq = pyarrow()
        table = pa.Table.from_pylist(self._rows) if self._rows else pa.table({c: [] for c in self.columns})
        with atomic_file(self.path, "wb") as f:
            pq.write_table(table, f)


def csv_header(columns: list[str]) -> str:
    """The header line of a CSV table of ``columns``."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(columns)
    return buf.getvalue()
