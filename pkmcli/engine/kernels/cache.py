"""Whether numba's cache on disk holds the machine code of compiled
functions, so that a caller can say before a first run that it will
compile them (once per installation)."""

from __future__ import annotations

import os
import pickle
from typing import Iterable

import numba
from numba.core.caching import CompileResultCacheImpl


def on_disk(functions: Iterable) -> bool:
    """Whether numba's cache holds machine code of each of the compiled
    ``functions`` (``@njit(cache=True)`` dispatchers) for their source as it
    is now. True where the cache's layout is not the one known here: say
    nothing rather than guess."""
    try:
        return all(_indexed(f) for f in functions)
    except Exception:  # another numba's cache layout
        return True


def _indexed(dispatcher) -> bool:
    """Whether the dispatcher's cache index lists versions of it: the
    index numba itself reads before compiling (a pickled numba version,
    then the source file's stamp and the versions), empty when stale."""
    impl = CompileResultCacheImpl(dispatcher.py_func)
    locator = impl.locator
    path = os.path.join(locator.get_cache_path(), impl.filename_base + ".nbi")
    try:
        with open(path, "rb") as f:
            version = pickle.load(f)
            data = f.read()
    except FileNotFoundError:
        return False
    if version != numba.__version__:
        return False
    stamp, overloads = pickle.loads(data)
    return bool(stamp == locator.get_source_stamp() and overloads)
