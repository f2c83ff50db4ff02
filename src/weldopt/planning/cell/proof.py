"""The proof between samples, refined where the first bound does not close (issue 23).

:func:`~weldopt.planning.cell.collision.check_motion` proves the interval between samples
``k`` and ``k+1`` clear for a pair when ``d - δ >= margin`` at both ends, ``δ`` the motion bound
over half the interval from each end. Where that fails although both sampled distances are
above the margin, the bound, not the geometry, may be what refuses: :func:`refine` bisects such
an interval with the trajectory's cubic Hermite interpolation from ``q`` and ``qd`` at its ends
(the interpolation :mod:`weldopt.simulation.simulate` resamples with), evaluates the midpoint's
distances, and bounds each half again with half the length, the Hermite velocities at its ends
and the larger of the acceleration limit and the cubic's own largest acceleration on the half
(its second derivative is linear: largest at an end), so the bound holds for the interpolant.
Only the pairs still open are carried down; a pair proven on an interval is proven on its
halves.

Bounded work: at most :data:`MAX_DEPTH` bisections of an interval (a half of length
``dt / 2**MAX_DEPTH``), and at most :data:`MAX_CONFIGURATIONS` interpolated configurations per
call. An interval is refused only when the finer check confirms it -- an interpolated
configuration closer than the margin -- or when a limit is reached with the bound still open
(the failure says which, the interval and the depth).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

__all__ = [
    "MAX_CONFIGURATIONS",
    "MAX_DEPTH",
    "Open",
    "Refined",
    "hermite_midpoint",
    "refine",
    "refusal",
]

MAX_DEPTH = 8
"""Bisections of one interval at most: the finest half is ``dt / 256`` long."""
MAX_CONFIGURATIONS = 20_000
"""Interpolated configurations evaluated per call at most (about 3 s of coal distances)."""


class CollisionModel(Protocol):
    """What the refinement uses of the collision model.

    :class:`weldopt.planning.cell.collision.CollisionModel`, named structurally: that module
    imports this one.
    """

    margin: float
    limits: Any
    """The stacked limits: ``acceleration`` ``(dof,)``."""

    def distances(self, q: np.ndarray) -> np.ndarray: ...
    def swept_bounds(self, qd: np.ndarray, dt: float) -> np.ndarray: ...
    def pair_bounds(self, dtheta: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Open:
    """Where the refined proof refuses.

    Attributes:
        confirmed: An interpolated configuration is closer than the margin (else a limit was
            reached with the bound still open).
        interval: ``k``: between samples ``k`` and ``k+1``.
        s0: Start of the sub-interval (or the configuration, when confirmed), a fraction of the interval.
        s1: End of the sub-interval (``s0`` when confirmed).
        depth: Bisections of the interval there.
        pair: The pair.
        distance_m: The distance there [m] (the smaller end's when not confirmed).
        bound_m: The motion bound there [m] (0 when confirmed).
        n_configurations: Interpolated configurations evaluated.
        work_limit: The limit reached was :data:`MAX_CONFIGURATIONS` (else :data:`MAX_DEPTH`).
    """

    confirmed: bool
    interval: int
    s0: float
    s1: float
    depth: int
    pair: int
    distance_m: float
    bound_m: float
    n_configurations: int
    work_limit: bool = False


@dataclass(frozen=True)
class Refined:
    """The refined proof: its smallest ``d - δ`` over what it proved, or where it refuses."""

    min_proven_m: float
    n_configurations: int
    depth: int
    open: Open | None = None


def hermite_midpoint(
    qa: np.ndarray, va: np.ndarray, qb: np.ndarray, vb: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity at the middle of the cubic Hermite interpolant on ``[0, h]``."""
    qm = 0.5 * (qa + qb) + (h / 8.0) * (va - vb)
    vm = 1.5 * (qb - qa) / h - 0.25 * (va + vb)
    return qm, vm


def _accel(
    qa: np.ndarray, va: np.ndarray, qb: np.ndarray, vb: np.ndarray, h: float, acc: np.ndarray
) -> np.ndarray:
    """The larger of ``acc`` and the cubic's largest ``|q''|`` on ``[0, h]`` (at an end)."""
    dq = qb - qa
    a0 = (6.0 * dq - h * (4.0 * va + 2.0 * vb)) / (h * h)
    a1 = (-6.0 * dq + h * (2.0 * va + 4.0 * vb)) / (h * h)
    return np.maximum(acc, np.maximum(np.abs(a0), np.abs(a1)))


def refine(
    model: CollisionModel, q: np.ndarray, qd: np.ndarray, dt: float, d: np.ndarray
) -> Refined:
    """Prove every interval between consecutive samples, bisecting where the bound does not close.

    Args:
        model: The collision model.
        q: ``(K, dof)`` configurations [rad] (consecutive samples of one motion; with a
            positioner the stacked ``x = (q, e)``).
        qd: ``(K, dof)`` their velocities [rad/s].
        dt: Sampling period [s].
        d: ``(K, P)`` distances at the samples (each already at least the margin).

    Returns:
        The smallest ``d - δ`` over the proof's pieces (``>= margin``), or where it refuses.
    """
    margin = model.margin
    acc = np.asarray(model.limits.acceleration, dtype=float)
    if len(q) < 2:  # no motion between samples
        return Refined(float(d.min()) if d.size else np.inf, 0, 0)
    proven = d - model.swept_bounds(qd, dt)
    ends = np.minimum(proven[:-1], proven[1:])  # (K-1, P): interval k, pair p
    still = ends < margin
    best = float(ends[~still].min()) if np.any(~still) else np.inf
    rows = np.flatnonzero(still.any(axis=1))
    # the open intervals: their ends, the pairs still open, where they sit in the interval
    k = rows
    qa, va, da = q[rows], qd[rows], d[rows]
    qb, vb, db = q[rows + 1], qd[rows + 1], d[rows + 1]
    U = still[rows]
    s0 = np.zeros(len(rows))
    h, n_conf, depth = float(dt), 0, 0
    while len(k):
        if depth == MAX_DEPTH or n_conf + len(k) > MAX_CONFIGURATIONS:
            return Refined(
                best,
                n_conf,
                depth,
                _limit(model, k, s0, h, dt, depth, n_conf, qa, va, qb, vb, da, db, U, acc),
            )
        qm, vm = hermite_midpoint(qa, va, qb, vb, h)
        dm = model.distances(qm)
        n_conf += len(k)
        depth += 1
        bad = U & (dm < margin)
        if np.any(bad):
            i, p = np.unravel_index(int(np.argmin(np.where(bad, dm, np.inf))), bad.shape)
            s = float(s0[i] + 0.5 * h / dt)
            return Refined(
                best,
                n_conf,
                depth,
                Open(True, int(k[i]), s, s, depth, int(p), float(dm[i, p]), 0.0, n_conf),
            )
        h2 = 0.5 * h
        children = []
        for (qx, vx, dx), (qy, vy, dy), sx in (
            ((qa, va, da), (qm, vm, dm), s0),
            ((qm, vm, dm), (qb, vb, db), s0 + 0.5 * h / dt),
        ):
            a = _accel(qx, vx, qy, vy, h2, acc)
            px = dx - model.pair_bounds(np.abs(vx) * (h2 / 2.0) + a * h2 * h2 / 8.0)
            py = dy - model.pair_bounds(np.abs(vy) * (h2 / 2.0) + a * h2 * h2 / 8.0)
            both = np.minimum(px, py)
            closed = U & (both >= margin)
            if np.any(closed):
                best = min(best, float(both[closed].min()))
            Uc = U & ~closed
            keep = Uc.any(axis=1)
            children.append(
                (
                    k[keep],
                    qx[keep],
                    vx[keep],
                    dx[keep],
                    qy[keep],
                    vy[keep],
                    dy[keep],
                    Uc[keep],
                    sx[keep],
                )
            )
        k, qa, va, da, qb, vb, db, U, s0 = (np.concatenate(c) for c in zip(*children, strict=True))
        h = h2
    return Refined(best, n_conf, depth)


def _limit(
    model: CollisionModel,
    k: np.ndarray,
    s0: np.ndarray,
    h: float,
    dt: float,
    depth: int,
    n_conf: int,
    qa: np.ndarray,
    va: np.ndarray,
    qb: np.ndarray,
    vb: np.ndarray,
    da: np.ndarray,
    db: np.ndarray,
    U: np.ndarray,
    acc: np.ndarray,
) -> Open:
    """The open piece whose bound misses the margin by most, when a limit stops the refinement."""
    a = _accel(qa, va, qb, vb, h, acc)
    ba = model.pair_bounds(np.abs(va) * (h / 2.0) + a * h * h / 8.0)
    bb = model.pair_bounds(np.abs(vb) * (h / 2.0) + a * h * h / 8.0)
    pa, pb = da - ba, db - bb
    worst = np.where(U, np.minimum(pa, pb), np.inf)
    i, p = np.unravel_index(int(np.argmin(worst)), worst.shape)
    at_a = pa[i, p] <= pb[i, p]
    dist = float(da[i, p] if at_a else db[i, p])
    bound = float(ba[i, p] if at_a else bb[i, p])
    return Open(
        False,
        int(k[i]),
        float(s0[i]),
        float(s0[i] + h / dt),
        depth,
        int(p),
        dist,
        bound,
        n_conf,
        work_limit=depth < MAX_DEPTH,
    )


def refusal(model: Any, o: Open, what: str, where: Any) -> str:
    """The refusal's message for where the proof stops (its sample is ``o.interval``).

    Args:
        model: The :class:`~weldopt.planning.cell.collision.CollisionModel`.
        o: Where :func:`refine` stopped.
        what: What the samples are (``"seam 'upper'"``).
        where: ``where(k) -> str``: where sample ``k`` is.
    """
    _, body = model.pair_name(o.pair)
    part = model.pair_subject(o.pair)
    span = f"between {where(o.interval)} and {where(o.interval + 1)}"
    m = f"(the margin is {model.margin * 1e3:.3g} mm)"
    if o.confirmed:
        kind = "collision" if o.distance_m <= 0.0 else "collision margin violated"
        return (
            f"{kind} in {what} {span}, {o.s0:.4g} of the way (the cubic Hermite interpolation "
            f"of the samples, bisection depth {o.depth}): {part} is "
            f"{o.distance_m * 1e3:.2f} mm from {body!r} {m}"
        )
    limit = (
        f"{MAX_CONFIGURATIONS} interpolated configurations per check"
        if o.work_limit
        else f"depth {MAX_DEPTH}"
    )
    return (
        f"collision not excluded in {what} {span}: from {o.s0:.4g} to {o.s1:.4g} of the way, "
        f"after bisecting the interval {o.depth} times (the limit: {limit}), {part} "
        f"is {o.distance_m * 1e3:.2f} mm from {body!r} but may still move {o.bound_m * 1e3:.2f} "
        f"mm {m}; use a smaller timing.dt"
    )
