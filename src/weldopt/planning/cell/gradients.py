"""The gradients of a collision model's distances in the joints (the seam NLP's clearance rows).

See :meth:`weldopt.planning.cell.collision.CollisionModel.distance_gradients` for the formula
and the contract; this is its computation, one configuration at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from weldopt.planning.cell.mesh_cull import MeshCull, no_meshes
from weldopt.planning.cell.swept import SweptResult

__all__ = ["pair_gradients"]


def pair_gradients(
    model: Any,
    data: Any,
    gm: Any,
    gd: Any,
    cull: MeshCull | None,
    n_pairs: int,
    q: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``(d (K, P), G (K, P, dof))``: a collision model's distances and gradients at ``q``.

    Args:
        model: The Pinocchio model the parts hang on.
        data: Its data.
        gm: The geometry model (its first ``n_pairs`` collision pairs the model's).
        gd: Its geometry data, used without meshes (``cull`` ``None``).
        cull: The mesh pairs' proxies and data, or ``None``.
        n_pairs: ``P``.
        q: ``(K, dof)`` configurations.

    Raises:
        TreeNeeded: A mesh's tree is needed first (the caller builds it and calls again:
            ``MeshCull.until_built``).
    """
    import pinocchio as pin

    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    objects = gm.geometryObjects
    own = list(gm.collisionPairs)[:n_pairs]  # not the mesh proxies after them
    j1 = np.array([int(objects[cp.first].parentJoint) for cp in own], dtype=int)
    j2 = np.array([int(objects[cp.second].parentJoint) for cp in own], dtype=int)
    P, nj = len(j1), model.njoints
    d = np.empty((len(q), P))
    G = np.zeros((len(q), P, model.nv))
    J = np.zeros((nj, 6, model.nv))  # joint 0 (the universe: bodies, the base) stays zero
    origin = np.zeros((nj, 3))
    w1, w2, normal = np.empty((P, 3)), np.empty((P, 3)), np.empty((P, 3))
    if cull is not None and cull.settled:  # every mesh its hull: every pair exact
        gd, cull = cull.full, None
    elif cull is not None:  # culled mesh pairs: their box's distance, a zero gradient
        gd = cull.data
    every = list(gd.distanceResults)  # live proxies, as in distances()
    results = every[:P]
    mesh_pairs, limit = ([], 0.0) if cull is None else (cull.pairs.tolist(), cull.distance)
    update: Callable[[list[float], float, bool, bool], dict[int, float | SweptResult]] = no_meshes
    if cull is not None:
        update = cull.update
    for k in range(len(q)):
        pin.computeDistances(model, data, gm, gd, q[k])
        lbs = [] if cull is None else [r.min_distance for r in every[P:]]
        swept = update(lbs, limit, False, True) if lbs and min(lbs) < limit else {}
        far = {p: lb for p, lb in zip(mesh_pairs, lbs, strict=True) if lb >= limit}
        through = {mesh_pairs[j]: s for j, s in swept.items() if isinstance(s, SweptResult)}
        pin.computeJointJacobians(model, data, q[k])
        for j in range(1, nj):
            J[j] = pin.getJointJacobian(model, data, j, frame)
            origin[j] = data.oMi[j].translation
        for p, r in enumerate(results):
            if p in far:
                d[k, p], w1[p], w2[p], normal[p] = far[p], 0.0, 0.0, 0.0
                continue
            if p in through:
                s = through[p]
                d[k, p], w1[p], w2[p], normal[p] = s.min_distance, s.point1, s.point2, s.normal
                continue
            d[k, p] = r.min_distance
            w1[p] = r.getNearestPoint1()
            w2[p] = r.getNearestPoint2()
            normal[p] = r.normal
        gap = w2 - w1
        norm = np.linalg.norm(gap, axis=1)
        apart = (norm > 1e-9) & (d[k] > 0.0)
        n = np.where(apart[:, None], gap / np.where(apart, norm, 1.0)[:, None], normal)
        for joints, w, sign in ((j1, w1, -1.0), (j2, w2, 1.0)):
            Jv, Jw = J[joints, :3], J[joints, 3:]  # (P, 3, nv)
            lever_x_n = np.cross(w - origin[joints], n)
            G[k] += sign * (np.einsum("pi,piv->pv", n, Jv) + np.einsum("pi,piv->pv", lever_x_n, Jw))
    return d, G
