"""Generators of formations to design: regular polygons (with or without a centre
robot), grids, lines and V shapes.

Each returns the biases as an (N, 2) float array in metres, robot ``i`` on row ``i``,
ready for ``ewfc.Formation(biases, topology, delta)``. Shapes are centred on their
centroid (only distances matter to the control law, and the centroid is what a
``reference`` places). Lengths are in metres and angles in radians, as everywhere in
ewfc. Bad arguments raise :class:`ewfc.InputError` naming the argument, as
``shapes.<function>.<argument>``.

Whether a shape suits a graph is the graph's business: every robot pair of a line is
collinear, so no graph is infinitesimally rigid at it (``ewfc.rigidity_rank`` says by
how much); polygons with a centre, grids of at least 2 x 2 and V shapes span the plane.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import NDArray

from ewfc._core import InputError


def _error(function: str, argument: str, reason: str) -> InputError:
    """An :class:`InputError` with ``field``/``reason`` set like the core's."""
    field = f"shapes.{function}.{argument}"
    err = InputError(f"{field}: {reason}")
    err.field, err.reason = field, reason
    return err


def _count(function: str, argument: str, value: object, minimum: int) -> int:
    """``value`` as an int >= ``minimum`` (bools and non-integral numbers refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise _error(function, argument, f"must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise _error(function, argument, f"must be an integer >= {minimum}, got {value}")
    return int(value)


def _length(function: str, argument: str, value: object) -> float:
    """``value`` as a finite float > 0 (metres)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise _error(function, argument, f"must be a finite length > 0 (m), got {value!r}")
    return float(value)


def _centred(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """``points`` moved so that their centroid is the origin."""
    return points - points.mean(axis=0)


def polygon(n_sides: int, radius: float, centre: bool = True) -> NDArray[np.float64]:
    """A regular polygon of ``n_sides`` vertices on a circle of ``radius`` (m).

    With ``centre`` (the default), robot 0 sits at the centre and robots 1..n_sides on
    the vertices, counter-clockwise from the +x axis (N = n_sides + 1); without it the
    robots 0..n_sides-1 form a ring (N = n_sides). Adjacent vertices are
    ``2 radius sin(pi / n_sides)`` apart; a hexagon's side equals its radius.
    """
    n = _count("polygon", "n_sides", n_sides, 3)
    r = _length("polygon", "radius", radius)
    if not isinstance(centre, bool):
        raise _error("polygon", "centre", f"must be True or False, got {centre!r}")
    angles = 2.0 * np.pi * np.arange(n) / n
    vertices = r * np.column_stack([np.cos(angles), np.sin(angles)])
    if centre:
        return np.vstack([np.zeros((1, 2)), vertices])
    return vertices


def grid(rows: int, cols: int, spacing: float) -> NDArray[np.float64]:
    """A ``rows`` x ``cols`` grid with ``spacing`` (m) between neighbours, numbered row
    by row: robot ``r * cols + c`` is in row ``r`` (along +y) and column ``c`` (along
    +x). N = rows * cols >= 2."""
    n_rows = _count("grid", "rows", rows, 1)
    n_cols = _count("grid", "cols", cols, 1)
    if n_rows * n_cols < 2:
        raise _error("grid", "rows", "a formation needs at least 2 robots, got a 1 x 1 grid")
    step = _length("grid", "spacing", spacing)
    r, c = np.divmod(np.arange(n_rows * n_cols), n_cols)
    return _centred(step * np.column_stack([c, r]).astype(float))


def line(n: int, spacing: float) -> NDArray[np.float64]:
    """``n`` >= 2 robots in a row along +x, ``spacing`` (m) apart, robot ``i`` the
    ``i``-th from the -x end. Collinear: no graph is rigid at it (see the module)."""
    count = _count("line", "n", n, 2)
    step = _length("line", "spacing", spacing)
    return _centred(np.column_stack([step * np.arange(count, dtype=float), np.zeros(count)]))


def v_shape(n: int, spacing: float, angle: float) -> NDArray[np.float64]:
    """A V of ``n`` >= 3 robots opening towards -x with the apex in front (+x), as in a
    flight of geese.

    Robot 0 is the apex; robots 1, 3, 5, ... go down the left arm (+y side) and 2, 4,
    6, ... down the right arm, ``spacing`` (m) apart along each arm, so robots ``2j - 1``
    and ``2j`` are ``j`` spacings behind the apex. ``angle`` is the opening between the
    arms, in radians, strictly between 0 and pi. An even ``n`` makes the left arm one
    robot longer.
    """
    count = _count("v_shape", "n", n, 3)
    step = _length("v_shape", "spacing", spacing)
    if isinstance(angle, bool) or not isinstance(angle, numbers.Real) or not 0.0 < angle < math.pi:
        raise _error("v_shape", "angle", f"must be an opening in radians strictly between 0 and pi, got {angle!r}")
    k = np.arange(1, count)
    along = step * ((k + 1) // 2)
    side = np.where(k % 2 == 1, 1.0, -1.0)
    half = 0.5 * float(angle)
    arms = np.column_stack([-along * math.cos(half), side * along * math.sin(half)])
    return _centred(np.vstack([np.zeros((1, 2)), arms]))


__all__ = ["grid", "line", "polygon", "v_shape"]
