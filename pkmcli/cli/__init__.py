"""The `pkm` command line: thin click commands over the Python API.

pkm's dense matrices are small: one BLAS thread beats a pool of them
contending for the cores, whose start and synchronisation cost more than
such a matrix's arithmetic. The limit must be in the environment before
NumPy and SciPy load their BLAS (a runtime limit reaches only the
libraries already loaded), so it is set here, where the command line's
imports begin; a value the user set stays.
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
