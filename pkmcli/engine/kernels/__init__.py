"""Compiled (numba) kernels of the batched engine: the pose solver's
Newton rounds (:mod:`.kinematics`), the node geometry of a pose
(:mod:`.geometry`) and the condensation (:mod:`.condensation`).

Import these modules only where numba may be imported (never on the path
of ``pkm solve``)."""
