"""The `pkm` command line: thin click commands over the Python API.

pkm's dense matrices are small: one BLAS thread is several times faster
than a pool of them fighting over the cores (on a busy 2-core machine a
small SVD took 0.35 s with two OpenBLAS threads and 2 ms with one). The
limit must be in the environment before NumPy and SciPy load their BLAS
(a runtime limit reaches only the libraries already loaded), so it is set
here, where the command line's imports begin; a value the user set stays.
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
