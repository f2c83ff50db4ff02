"""A collision model's distances with meshes: the proxies first, a near mesh pair's own after.

:meth:`~weldopt.planning.cell.collision.CollisionModel.distances` and its ``min_distance`` for a
model with mesh bodies not all their hulls (:mod:`~weldopt.planning.cell.mesh_cull`): coal's
distances of the pairs without a mesh and of the mesh pairs' proxies (a box, or a hull) at each
configuration, then :meth:`MeshCull.update` for the mesh pairs whose proxy is near, and the
parts inside closed meshes (:class:`~weldopt.planning.cell.solid.Insides`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from weldopt.planning.cell.mesh_cull import MeshCull
from weldopt.planning.cell.solid import Insides, SolidPairs

__all__ = ["culled_distances", "nearest"]


def culled_distances(
    model: Any,
    data: Any,
    gm: Any,
    cull: MeshCull,
    solids: tuple[SolidPairs, ...],
    n_pairs: int,
    q: np.ndarray,
    limit: float,
    decide: bool,
) -> np.ndarray:
    """``(K, P)`` the model's distances, a mesh pair its own only where its proxy is below ``limit``.

    Elsewhere a mesh pair's figure is its proxy's, a lower bound. ``decide``: a mesh without
    its tree may be bounded by its cells instead (``MeshCull.cells_bound``).

    Args:
        model: The Pinocchio model the parts hang on; ``data`` its data.
        data: See ``model``.
        gm: The geometry model.
        cull: The mesh pairs, their proxies and data.
        solids: The closed meshes' pairs (the parts inside them negated).
        n_pairs: ``P``.
        q: ``(K, dof)`` configurations.
        limit: [m].
        decide: See above.

    Raises:
        TreeNeeded: A mesh's tree is needed first (``MeshCull.until_built``).
    """
    import pinocchio as pin

    P = n_pairs
    gd, read, n = cull.data, cull.read, len(cull.plain)
    mesh_pairs = cull.pairs.tolist()
    insides = Insides(solids, mesh_pairs)  # parts inside closed meshes
    raw = np.empty((len(q), len(read)))  # the pairs without a mesh, then the proxies
    fixes: list[tuple[int, int, float]] = []  # (sample, mesh pair, its own distance)
    for k in range(len(q)):
        pin.computeDistances(model, data, gm, gd, q[k])
        vals = [r.min_distance for r in read]
        lbs = vals[n:]
        if min(lbs) < limit:
            own = cull.update(lbs, limit, decide, False)  # the mesh pairs near their proxy
            vals[n:] = lbs  # a finer bound of a mesh without its tree (decide)
            mine = [(k, j, x) for j, x in own.items() if isinstance(x, float)]
            fixes += mine
            if min(lbs) <= 0.0:  # a part overlapping a closed mesh's proxy: inside it?
                row = [0.0] * P
                for i, p in enumerate(cull.plain):
                    row[p] = vals[i]
                for p, lb in zip(mesh_pairs, lbs, strict=True):
                    row[p] = lb
                for _, j, x in mine:
                    row[mesh_pairs[j]] = x
                insides.collect(k, row, lbs, gd.oMg)
        raw[k] = vals
    out = np.empty((len(q), P))
    out[:, cull.plain] = raw[:, :n]
    out[:, mesh_pairs] = raw[:, n:]  # a mesh pair far from its proxy: the proxy's, below
    for k, j, x in fixes:
        out[k, mesh_pairs[j]] = x
    insides.apply(out)
    return out


def nearest(
    model: Any,
    data: Any,
    gm: Any,
    cull: MeshCull,
    q: np.ndarray,
    limit: float,
    slack: float,
    inside: Callable[[float], float],
) -> float:
    """``min_distance`` at the one configuration ``q`` ``(1, dof)``: see its contract.

    A mesh pair is computed only where its proxy is nearer than ``limit`` and than the other
    pairs' smallest distance (or 0) plus ``slack`` [m]: farther, it cannot be the smallest.
    ``inside(near)`` computes the rare configuration where a part overlaps a closed mesh's
    proxy (its figure may be negated: :func:`culled_distances` below ``near``).
    """
    import pinocchio as pin

    pin.computeDistances(model, data, gm, cull.data, q[0])
    vals = [r.min_distance for r in cull.read]
    n = len(cull.plain)
    lbs = vals[n:]
    best = min(vals[:n], default=math.inf)
    near = min(limit, max(best, 0.0) + slack)
    if min(lbs) >= near:
        return min(best, min(lbs))
    if min(lbs) <= 0.0:
        return inside(near)
    own = cull.update(lbs, near, True, False)  # the near pairs' figures (floats)
    for j, x in own.items():
        lbs[j] = x if isinstance(x, float) else x.min_distance
    return min(best, min(lbs))
