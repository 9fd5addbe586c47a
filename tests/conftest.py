"""Test session setup: one BLAS thread, as the `pkm` command line uses
(pkmcli.cli.main.single_threaded_blas): the matrices are small and a
thread pool only slows them down on a shared machine."""

import pkmcli.cli  # noqa: F401, I001  (first: one BLAS thread in the environment, before NumPy loads its BLAS)
from threadpoolctl import threadpool_limits

_LIMIT = threadpool_limits(1, user_api="blas")
