"""The one door to pyarrow (an optional, heavy dependency: Parquet maps
and tables). Importing it costs light commands their start-up, so every
module that writes or reads Parquet asks :func:`pyarrow` when it needs it."""

from __future__ import annotations

from types import ModuleType


def pyarrow() -> tuple[ModuleType, ModuleType]:
    """``(pyarrow, pyarrow.parquet)``, imported on first use; ImportError
    when pyarrow is not installed (the callers say how to install it)."""
    import pyarrow as pa  # noqa: PLC0415 -- heavy and optional: only where Parquet is written or read
    import pyarrow.parquet as pq  # noqa: PLC0415 -- as above

    return pa, pq
