"""The solvers of a posed robot: the exact per-pose solve (:mod:`.exact`),
the batched engine over many poses (:mod:`.batched`) and its compiled
kernels (:mod:`.kernels`, numba)."""
