"""Mass positions for a wanted offset of the masses' centre, over the masses' whole reach.

The report's steering law (eqs. 5.4-5.5, :func:`rollbot_gym.control.laws.steering_law`) puts the
masses' centre at an offset ``d`` with ``q_i = q_init + 3 p_i . d`` and keeps the centre at the shell
centre's height. Rolling only asks for the *horizontal* offset: the masses' breathing ``c`` (all four
out or in together, which moves no centre since ``sum p_i = 0``) and the centre's height ``z`` are free::

    q_i = c + 3 p_i . (d + z up),

and a grade asks for more horizontal offset than the steering law reaches inside the masses'
setpoint range. :func:`allocate` picks the two free numbers so that every ``q_i`` stays in its range
``[low_i, high_i]``, as close to the steering law as it can (least squares in ``q``), or first as close
as it can to ranges where the masses cost nothing to hold (where springs carry them), and shortens ``d``
along its direction only where no choice reaches it (:func:`reach_scale`): the horizontal offsets the
masses reach form a zonogon, the sum of the four spokes' horizontal segments.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rollbot_gym.model.analytic import SPOKE_AXES

ITERATIONS = 6  # alternating projections of allocate(preferred=...): each halves the gap or better here


def reach_scale(offset: np.ndarray, up: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The largest ``s <= 1`` with ``s offset`` within the masses' reach, ``(...,)``.

    ``offset``: horizontal, ``(..., 3)``, and ``up`` the world's vertical, both in {C}; ``low``, ``high``:
    each spoke's range ``(..., 4)`` (m). The reach is the zonogon ``sum_i [low_i, high_i] h_i / 4`` with
    ``h_i`` spoke ``i``'s horizontal part; its edges are normal to the ``h_i`` turned a quarter about
    ``up``, where the support function is ``sum_i (high_i or low_i) (h_i . v) / 4``.
    """
    offset, up, low, high, lead = _flat(offset, up, low, high)
    out = np.empty(len(offset))
    for k in range(len(offset)):
        out[k] = _scale(offset[k], up[k], low[k], high[k], SPOKE_AXES)
    return out.reshape(lead)


def allocate(
    offset: np.ndarray,
    up: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    q_init: float,
    preferred: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(q, scale)``: mass positions ``(..., 4)`` (m) that put the masses' centre's horizontal part at
    ``scale * offset`` (``scale`` from :func:`reach_scale`), each within ``[low_i, high_i]``, nearest
    (in ``q``) to the steering law's ``q_init + 3 p_i . offset``.

    ``preferred``: ranges ``(low, high)`` ``(..., 4)`` within those where a mass costs nothing to hold
    (where its spring carries its load): the positions are then the ones nearest to those ranges, and
    of those the nearest to the steering law, found by alternating projections (:data:`ITERATIONS`)
    between the positions that give the offset and the preferred ranges. ``offset`` horizontal, ``up``
    unit, in {C}. Compiled, robot by robot (:func:`_allocate`).
    """
    offset, up, low, high, lead = _flat(offset, up, low, high)
    if preferred is None:
        preferred_low, preferred_high, iterations = low, high, 0
    else:
        preferred_low = np.ascontiguousarray(np.broadcast_to(preferred[0], lead + (4,)).reshape(-1, 4), dtype=float)
        preferred_high = np.ascontiguousarray(np.broadcast_to(preferred[1], lead + (4,)).reshape(-1, 4), dtype=float)
        iterations = ITERATIONS
    q, scale = _allocate(offset, up, low, high, float(q_init), preferred_low, preferred_high, iterations, SPOKE_AXES)
    return q.reshape(lead + (4,)), scale.reshape(lead)


def _flat(offset, up, low, high):
    """The arguments as contiguous ``(n, 3)``, ``(n, 3)``, ``(n, 4)``, ``(n, 4)`` arrays, and their lead shape."""
    lead = np.broadcast_shapes(np.shape(offset)[:-1], np.shape(up)[:-1], np.shape(low)[:-1], np.shape(high)[:-1])

    def flat(x, size):
        return np.ascontiguousarray(np.broadcast_to(x, lead + (size,)).reshape(-1, size), dtype=float)

    return flat(offset, 3), flat(up, 3), flat(low, 4), flat(high, 4), lead


@numba.njit(cache=True)
def _scale(offset, up, low, high, axes):
    """:func:`reach_scale` of one robot."""
    best = 1.0
    for sign in (1.0, -1.0):
        for edge in range(4):
            # The edge's outward normal: up x h_edge, with h the spoke's horizontal part.
            along_up = axes[edge, 0] * up[0] + axes[edge, 1] * up[1] + axes[edge, 2] * up[2]
            hx, hy, hz = (
                axes[edge, 0] - along_up * up[0],
                axes[edge, 1] - along_up * up[1],
                axes[edge, 2] - along_up * up[2],
            )
            nx, ny, nz = up[1] * hz - up[2] * hy, up[2] * hx - up[0] * hz, up[0] * hy - up[1] * hx
            length = math.sqrt(nx * nx + ny * ny + nz * nz)
            if length <= 1e-9:  # a spoke along the vertical has no horizontal segment, so no edge
                continue
            nx, ny, nz = sign * nx / length, sign * ny / length, sign * nz / length
            support = 0.0
            for i in range(4):
                a = axes[i, 0] * up[0] + axes[i, 1] * up[1] + axes[i, 2] * up[2]
                along = (axes[i, 0] - a * up[0]) * nx + (axes[i, 1] - a * up[1]) * ny + (axes[i, 2] - a * up[2]) * nz
                support += (high[i] if along > 0.0 else low[i]) * along
            towards = nx * offset[0] + ny * offset[1] + nz * offset[2]
            if towards > 1e-12:
                best = min(best, 0.25 * support / towards)
    return max(0.0, best)


@numba.njit(cache=True)
def _nearest(reference, a, b, low, high):
    """The positions ``q_i = c + a_i + z b_i`` within ``[low_i, high_i]`` nearest to ``reference`` (4,):
    the two-variable quadratic programme in ``(c, z)``, solved by its candidates (the unconstrained
    optimum, its projections onto each of the eight range limits, and their pairwise intersections;
    the feasible candidate of least cost is the optimum). The cost ``|q - reference|^2`` in ``(c, z)``
    is the metric ``diag(4, 12)`` (``sum p_i = 0``, ``sum (p_i . up)^2 = 4/3``)."""
    # Limits as rows g . (c, z) <= r: c + z b_i <= high_i - a_i and -(c + z b_i) <= a_i - low_i.
    g = np.empty((8, 2))
    r = np.empty(8)
    for i in range(4):
        g[i, 0], g[i, 1], r[i] = 1.0, b[i], high[i] - a[i]
        g[4 + i, 0], g[4 + i, 1], r[4 + i] = -1.0, -b[i], a[i] - low[i]
    c0, z0 = 0.0, 0.0
    for i in range(4):
        c0 += (reference[i] - a[i]) / 4.0
        z0 += b[i] * (reference[i] - a[i]) / 12.0
    best_cost, best_c, best_z = np.inf, c0, z0
    candidates = np.empty((1 + 8 + 28, 2))
    candidates[0, 0], candidates[0, 1] = c0, z0
    for j in range(8):  # the free optimum projected onto limit j's line, in the metric
        excess = g[j, 0] * c0 + g[j, 1] * z0 - r[j]
        norm = g[j, 0] * g[j, 0] / 4.0 + g[j, 1] * g[j, 1] / 12.0
        candidates[1 + j, 0] = c0 - excess / norm * g[j, 0] / 4.0
        candidates[1 + j, 1] = z0 - excess / norm * g[j, 1] / 12.0
    count = 9
    for j in range(8):
        for k in range(j + 1, 8):
            det = g[j, 0] * g[k, 1] - g[j, 1] * g[k, 0]
            if abs(det) > 1e-12:  # parallel limits meet nowhere
                candidates[count, 0] = (r[j] * g[k, 1] - r[k] * g[j, 1]) / det
                candidates[count, 1] = (g[j, 0] * r[k] - g[k, 0] * r[j]) / det
                count += 1
    for m in range(count):
        c, z = candidates[m, 0], candidates[m, 1]
        feasible = True
        for j in range(8):
            if g[j, 0] * c + g[j, 1] * z > r[j] + 1e-9:
                feasible = False
                break
        if feasible:
            cost = 4.0 * (c - c0) ** 2 + 12.0 * (z - z0) ** 2
            if cost < best_cost:
                best_cost, best_c, best_z = cost, c, z
    q = np.empty(4)
    for i in range(4):
        q[i] = best_c + a[i] + best_z * b[i]
    return q


@numba.njit(cache=True)
def _allocate(offset, up, low, high, q_init, preferred_low, preferred_high, iterations, axes):
    """:func:`allocate` robot by robot: the scale, the steering law's positions nearest within the
    ranges, then ``iterations`` alternating projections toward the preferred ranges."""
    n = len(offset)
    out, scales = np.empty((n, 4)), np.empty(n)
    a, b, reference = np.empty(4), np.empty(4), np.empty(4)
    for k in range(n):
        scale = _scale(offset[k], up[k], low[k], high[k], axes)
        scales[k] = scale
        for i in range(4):
            a[i] = 3.0 * scale * (axes[i, 0] * offset[k, 0] + axes[i, 1] * offset[k, 1] + axes[i, 2] * offset[k, 2])
            b[i] = 3.0 * (axes[i, 0] * up[k, 0] + axes[i, 1] * up[k, 1] + axes[i, 2] * up[k, 2])
            reference[i] = q_init + a[i]
        q = _nearest(reference, a, b, low[k], high[k])
        for _ in range(iterations):
            inside = True
            for i in range(4):
                reference[i] = min(max(q[i], preferred_low[k, i]), preferred_high[k, i])
                inside &= reference[i] == q[i]
            if inside:  # already where the springs carry every mass
                break
            q = _nearest(reference, a, b, low[k], high[k])
        for i in range(4):
            out[k, i] = min(max(q[i], low[k, i]), high[k, i])
    return out, scales
