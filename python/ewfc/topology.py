"""Rigidity of a formation's graph at its biases, and the warning for flexible ones.

The control law only fixes the distances on the graph's edges. They determine the shape
(up to translation, rotation and reflection) when the rigidity matrix at the biases has
rank 2N - 3; with fewer independent edges the formation can settle in a deformed shape
that satisfies every edge. Topologies built from the biases that always pass:
``Formation(biases, "rigid")`` (2N - 3 edges, Henneberg steps) and, often, a large
enough ``"knn:K"``.
"""

from __future__ import annotations

import warnings

from ewfc._core import Formation, InputError, rigidity_rank


class RigidityWarning(UserWarning):
    """A formation's graph does not fix its shape: rigidity rank below 2N - 3."""


def check_rigidity(formation: Formation, *, stacklevel: int = 2) -> bool:
    """True when ``formation``'s graph is infinitesimally rigid at its biases; otherwise
    warns with :class:`RigidityWarning` (saying the rank found and 2N - 3) and returns
    False. ``stacklevel`` is passed to :func:`warnings.warn` (2: the caller's line)."""
    if not isinstance(formation, Formation):
        raise InputError(f"formation: must be an ewfc.Formation, got {type(formation).__name__}")
    rank, needed = rigidity_rank(formation), 2 * formation.n - 3
    if rank >= needed:
        return True
    warnings.warn(
        f"the formation's graph is not rigid: its rigidity matrix has rank {rank} < 2N - 3 = {needed} "
        f"(N = {formation.n}, M = {formation.m} edges), so the edge distances do not fix the shape; "
        "use the 'complete' or 'rigid' topology, or a larger 'knn:K'",
        RigidityWarning,
        stacklevel=stacklevel,
    )
    return False


__all__ = ["RigidityWarning", "check_rigidity", "rigidity_rank"]
