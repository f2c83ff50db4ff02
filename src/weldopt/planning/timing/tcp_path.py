"""The TCP along a sampled trajectory: its speed, its distance to the seam, its steady weld.

Used by :func:`weldopt.planning.checks.verify.verify_trajectory`, from the sampled positions alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from weldopt.core.reductions import cross_rows, row_norms

__all__ = [
    "tcp_speed",
    "segment_distances",
    "steady_mask",
    "plateaus",
    "STEADY_ACCEL",
    "STEADY_MIN_RUN",
    "STEADY_BAND",
    "WRONG_PLATEAU_MIN_TIME",
]

STEADY_ACCEL = 0.01
"""The steady part of the weld, when no windows are given: weld samples on a plateau (TCP
tangential acceleration below this fraction of the travel speed per second [1/s], runs of at
least :data:`STEADY_MIN_RUN` samples) within :data:`STEADY_BAND` of the travel speed. A
jerk-limited ramp ends with its acceleration going to zero at the path jerk ``J``, so ramp samples
that pass lag the speed by at most ``(STEADY_ACCEL speed)^2 / (2 J)`` (``5e-5 speed / J``
relative). A seam too short to reach the speed has no steady part; a weld that holds another
constant speed is a violation."""

STEADY_MIN_RUN = 5
"""Shortest run of samples counted as a constant-speed plateau."""

STEADY_BAND = 0.01
"""Plateaus within this fraction of the travel speed are the steady weld; a flat plateau
(spread below this fraction of its level) outside it, lasting :data:`WRONG_PLATEAU_MIN_TIME` or
more, means the weld holds a wrong speed (a violation)."""

WRONG_PLATEAU_MIN_TIME = 0.5
"""Shortest constant-speed stretch at a speed other than the travel speed reported as a
violation [s] (shorter flat humps occur at the top of the ramps of a piece too short to reach
the travel speed, when its ramps are very soft)."""


def segment_distances(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of points ``(K, 3)`` to the polyline ``(N, 3)``: ``(K,)`` [m].

    Each point is measured to the (at most four) segments that end at its two nearest vertices
    (a k-d tree finds them, :func:`~weldopt.planning.timing.nearest.nearest_two`). The result is never less than the distance to the whole polyline,
    and equal to it where the closest point of the polyline lies on one of those segments: for
    a seam's samples, a TCP point near the seam (``tests/test_verify.py`` compares it with all
    segments). A far-off point may read farther than it is, never nearer.
    """
    # a repeated vertex (a recorded path that pauses) adds no segment but would take a place
    # among the nearest vertices
    poly = poly[np.r_[True, np.any(poly[1:] != poly[:-1], axis=1)]]
    if len(poly) == 1:
        return row_norms(points - poly[0])
    from weldopt.planning.timing.nearest import nearest_two

    idx = nearest_two(poly, points)  # (K, 2): the k-d tree's pairs
    # the segments i - 1 -> i and i -> i + 1 at each of the nearest vertices i
    i0 = np.clip(np.concatenate([idx - 1, idx], axis=1), 0, len(poly) - 2)
    ab = np.diff(poly, axis=0)
    # np.take gathers as indexing does, faster; the products are done in place (same values)
    a, b = np.take(poly[:-1], i0, axis=0), np.take(ab, i0, axis=0)  # (K, 4, 3)
    ap = np.subtract(points[:, None, :], a, out=a)
    u = np.einsum("kmi,kmi->km", ap, b)
    u /= np.take(np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), i0)
    np.clip(u, 0.0, 1.0, out=u)
    b *= u[..., None]
    d = np.subtract(ap, b, out=ap)
    d2 = np.einsum("kmi,kmi->km", d, d)  # (K, 4) squared distances, >= +0
    # the nearest of the four, column by column (numpy's min over rows of 4 is ~7x slower)
    return np.sqrt(np.minimum(np.minimum(d2[:, 0], d2[:, 1]), np.minimum(d2[:, 2], d2[:, 3])))


def tcp_speed(p: np.ndarray, dt: float) -> np.ndarray:
    """TCP speed from sampled positions ``(K, 3)`` [m]: ``(K,)`` [m/s], 0 at both ends.

    The arc length between ``p[k-1]`` and ``p[k+1]`` is taken on the circle through the three
    samples (the chord where they are collinear), so constant-speed motion on a circle is
    measured exactly; divided by ``2 dt``.
    """
    v = np.zeros(len(p))
    if len(p) < 3:
        return v
    ab, ac = p[1:-1] - p[:-2], p[2:] - p[:-2]
    a = row_norms(ab)
    b = row_norms(p[2:] - p[1:-1])
    c = row_norms(ac)
    area2 = row_norms(cross_rows(ab, ac))  # twice the area
    arc = c.copy()
    curved = area2 > 1e-12 * np.maximum(c, 1e-300) ** 2
    if np.any(curved):
        R = a[curved] * b[curved] * c[curved] / (2.0 * area2[curved])
        arc[curved] = 2.0 * R * np.arcsin(np.minimum(1.0, c[curved] / (2.0 * R)))
    v[1:-1] = arc / (2.0 * dt)
    return v


def steady_mask(
    weld: np.ndarray,
    v: np.ndarray,
    speed: float,
    t: np.ndarray,
    steady: Sequence[tuple[float, float]] | None,
    dt: float,
) -> np.ndarray:
    """``(K,)`` the steady weld samples: within the ``steady`` windows, else the plateaus."""
    if steady is not None:
        m = np.zeros(len(t), dtype=bool)
        for t0, t1 in steady:
            m |= (t - dt >= t0 - 1e-9 * dt) & (t + dt <= t1 + 1e-9 * dt)
        return m & weld
    return plateaus(weld, v, speed, dt)[0]


def _runs(m: np.ndarray, min_len: int) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate([[0], m.astype(np.int8), [0]])))
    return [
        (int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= min_len
    ]


def plateaus(
    weld: np.ndarray, v: np.ndarray, speed: float, dt: float
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Steady samples near ``speed``, and flat plateaus at another one (``[(start, stop)]``)."""
    acc = np.full(len(v), np.inf)
    acc[2:-2] = np.abs(v[3:-1] - v[1:-3]) / (2.0 * dt)
    flat = weld & (v > 1e-3 * speed) & (acc <= STEADY_ACCEL * speed)
    band = np.abs(v - speed) <= STEADY_BAND * speed
    steady = np.zeros_like(flat)
    for a, b in _runs(flat & band, STEADY_MIN_RUN):
        steady[a:b] = True
    wrong = []
    for a, b in _runs(flat & ~band, max(STEADY_MIN_RUN, math.ceil(WRONG_PLATEAU_MIN_TIME / dt))):
        level = float(np.median(v[a:b]))
        if np.ptp(v[a:b]) <= STEADY_BAND * level:
            wrong.append((a, b))
    return steady, wrong
