"""A mesh body's distances only where they matter: its bounding box first.

coal's distance between a robot part and a mesh costs time in proportion to the mesh's
triangles (coal 3.0.3 here: about 30-90 ns per triangle per pair and configuration, for a
primitive or a mesh against a BVH), so a large mesh makes every configuration slow even far
from it. Each mesh body therefore gets a *proxy*: the box bounding its vertices in its own frame
(same joint, same placement). :meth:`weldopt.planning.cell.collision.CollisionModel.distances`
computes the proxies' distances (a box: microseconds) instead of the mesh pairs', and the mesh
pair's own distance only where its proxy is nearer than :data:`MESH_CULL_M` beyond the margin.
Elsewhere the pair's distance is the proxy's, a lower bound (every point of the mesh is in its
box) of at least
:data:`MESH_CULL_M` beyond the margin: the proof between samples (``d - δ >= margin``) holds
with a lower bound, and no margin is violated that far. The distance gradients (the seam NLP's
clearance rows) do the same, with a zero gradient for a culled pair (never linearised: the NLP
takes pairs within 0.02 m of the margin); the witness points (the viewer's closest approach)
use the mesh itself.

**A mesh's tree is built when first needed.** coal's tree of a mesh (``BVHModelOBBRSS``) costs
about 3 µs a triangle to build (4 s for 1.3 M triangles), and a mesh whose box no robot part
ever comes near is never asked for its own distance. So the model is built with a 12-triangle
placeholder (its bounding box's faces) in the mesh's geometry object, and the tree is built the
first time some pair of the mesh is to be computed exactly (its proxy nearer than the cull
distance, or the witness points, or the exact geometry data asked for): the tree is put in the
geometry object and both geometry data are made anew from the model (Pinocchio's distance
functors are made with the data; every result proxy is then fetched again), and the query that
asked is computed again from its start (:class:`TreeNeeded`). Where a mesh pair is computed,
it is computed on the tree, so every figure is the eager tree's; a placeholder's result is
never read. A closed mesh shown to be its own convex hull gets that hull instead of a tree
(:mod:`~weldopt.planning.cell.convex`: GJK in microseconds for a hull of a few thousand
vertices, however dense the mesh; its distances at most 1 µm below the surface's).

**With its tree, a mesh's proxy becomes its convex hull** (a tighter lower bound than its box,
at about a box's cost), and a near pair whose hull witness lies where the mesh covers the
hull's boundary takes the hull's figure, which is then the mesh's
(:mod:`~weldopt.planning.cell.cover`); only the others go to the tree.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from weldopt.planning.cell.convex import convex_hull, convex_shape
from weldopt.planning.cell.cover import Cover, core_gap, mesh_cover
from weldopt.planning.cell.swept import (
    SweptCore,
    SweptResult,
    swept_core,
    swept_distance,
    swept_gap,
)

__all__ = [
    "MESH_CULL_M",
    "MeshCull",
    "TreeNeeded",
    "add_proxies",
    "cull_data",
    "mesh_tree",
    "no_meshes",
]

MESH_CULL_M = 0.03
"""Below this proxy distance [m] beyond the margin a mesh pair's own distance is computed; above,
the proxy's. What reads a distance exactly reads it nearer than this: the seam NLP linearises
pairs within ``ACTIVATION_M`` (0.02 m) of the margin, OMPL's checks ask for the margin plus the
detour inflation (0.01 m), and the proof between samples needs ``d - δ >= margin`` with ``δ`` the
motion bound between two samples (millimetres: a lower bound 0.03 m beyond the margin passes it,
or the refined proof bisects). 0.1 m until session 11: three times as many exact mesh queries."""

_R = TypeVar("_R")

CELL_DIVISIONS = 16
"""The cells of a mesh's finer bound (:meth:`MeshCull.cells_bound`): its box's longest side in so
many."""

_BOX_FACES = np.array([int(c) for c in "013032467475045051237276026064157173"]).reshape(12, 3)
"""A box's 12 triangles, outward, its corners numbered by their bits (x: 4, y: 2, z: 1)."""


def no_meshes(
    lbs: list[float], limit: float, decide: bool = False, witness: bool = False
) -> dict[int, float | SweptResult]:
    """:meth:`MeshCull.update` for a model without meshes: no pairs computed."""
    return {}


def mesh_tree(vertices: np.ndarray, faces: np.ndarray) -> Any:
    """The coal tree (``BVHModelOBBRSS``) of a mesh (``vertices (V, 3)``, ``faces (F, 3)``)."""
    import coal

    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(faces), len(vertices))
    bvh.addVertices(np.asarray(vertices, dtype=float))
    bvh.addTriangles(np.asarray(faces, dtype=np.int64))
    bvh.endModel()
    return bvh


def placeholder(vertices: np.ndarray) -> Any:
    """The faces of the box bounding ``vertices`` as a 12-triangle tree (a mesh before its own)."""
    lo, hi = np.min(vertices, axis=0), np.max(vertices, axis=0)
    bits = (np.arange(8)[:, None] >> np.array([2, 1, 0])) & 1
    return mesh_tree(np.where(bits == 1, hi, lo), _BOX_FACES)


class TreeNeeded(Exception):
    """A mesh pair is to be computed exactly, but its mesh has no tree yet (raised by ``update``).

    Attributes:
        pair: The mesh pair (its index in :attr:`MeshCull.pairs`).
    """

    def __init__(self, pair: int) -> None:
        super().__init__(f"mesh pair {pair} needs its tree")
        self.pair = pair


class MeshCull:
    """The mesh pairs, their proxies' pairs, the geometry data, and the meshes' trees built so far.

    Shared by the copies of a collision model (``dataclasses.replace``): building a tree makes
    both data anew here, where every copy reads them.

    Attributes:
        pairs: ``(M,)`` the mesh pairs' indices (rows of the model's pairs).
        proxies: ``(M,)`` the index of each one's proxy pair in the geometry model.
        distance: The cull distance [m].
        gm: The geometry model.
        data: Pinocchio ``GeometryData`` with the mesh pairs inactive (the proxies active).
        full: ``GeometryData`` with the model's pairs active (the proxies inactive).
        data_results: The Python proxies of :attr:`data`'s results (the model's pairs, then
            the proxies'), made once: they read each call's live results.
        full_results: :attr:`full`'s.
        plain: The model's pairs without a mesh side (indices, ascending).
        read: Those of :attr:`data_results` a query reads: :attr:`plain`'s, then the proxies'.
        trees_built: The names of the geometry objects whose exact geometry has been built, in
            order: a tree, or for a closed mesh that is its own convex hull, that hull.
        hulls: Those of them given their convex hull (:mod:`~weldopt.planning.cell.convex`).
    """

    def __init__(
        self,
        gm: Any,
        n_pairs: int,
        meshed: tuple[int, ...],
        gjk_tolerance: float,
        margin: float,
        pending: dict[int, tuple[np.ndarray, np.ndarray]],
        solids: dict[int, Any] | None = None,
    ) -> None:
        self.pairs = np.array(meshed, dtype=int)
        self.plain = sorted(set(range(n_pairs)) - set(meshed))  # the model's pairs without a mesh
        self.proxies = n_pairs + np.arange(len(meshed), dtype=int)
        self.distance = MESH_CULL_M + float(margin)
        self.gm = gm
        self.n_pairs = n_pairs
        self.gjk_tolerance = gjk_tolerance
        self.trees_built: list[str] = []
        self.hulls: list[str] = []  # of those, the closed convex meshes: their hull, no tree
        self._pending = dict(pending)  # geometry object -> (vertices, faces): no tree yet
        self._meshes = frozenset(pending)  # every mesh's geometry object
        self._hull_objects: set[int] = set()
        self.solids = dict(solids or {})  # geometry object -> its MeshSolid (a closed mesh)
        self._cell_boxes: dict[int, tuple[np.ndarray, np.ndarray, list[tuple[Any, Any]]]] = {}
        self._sides = [
            (int(gm.collisionPairs[p].first), int(gm.collisionPairs[p].second))
            for p in self.pairs.tolist()
        ]
        self._trees: dict[int, Any] = {}  # geometry object -> its mesh's tree, once built
        # mesh pair -> (the part's core, the part, the mesh, whether the part is first): a
        # capsule or sphere against one mesh, computed through its core (swept.py)
        self._cores: dict[int, tuple[SweptCore, int, int, bool]] = {}
        # a mesh's proxy object (its box, then its hull: cover.py), and its cover once built
        self._proxy_objects: dict[int, int] = {}
        for j, (a, b) in enumerate(self._sides):
            cp = gm.collisionPairs[int(self.proxies[j])]
            for side, proxy in ((a, int(cp.first)), (b, int(cp.second))):
                if side in self._meshes:
                    self._proxy_objects[side] = proxy
        self._covers: dict[int, Cover] = {}  # in the world where the mesh is fixed
        self._moving = {g for g in self._meshes if int(gm.geometryObjects[g].parentJoint) != 0}
        for j, (a, b) in enumerate(self._sides):
            if (a in self._meshes) != (b in self._meshes):
                part, mesh = (b, a) if a in self._meshes else (a, b)
                core = swept_core(gm.geometryObjects[part].geometry)
                if core is not None:
                    self._cores[j] = (core, part, mesh, part == a)
        self._renew()

    def _renew(self) -> None:
        """Both geometry data made from the model as it is now, and ``update`` with them."""
        import pinocchio as pin

        gm, n = self.gm, self.n_pairs
        full, data = pin.GeometryData(gm), pin.GeometryData(gm)
        for gd in (full, data):
            for request in gd.distanceRequests:
                request.gjk_tolerance = self.gjk_tolerance
        for k in range(n, len(gm.collisionPairs)):  # the proxies: only in the cull's data
            full.activeCollisionPairs[k] = False
        for p in self.pairs.tolist():
            data.activeCollisionPairs[p] = False
        self.full, self.data = full, data
        # their results' Python proxies, made once (they read each call's live results)
        self.full_results = list(full.distanceResults)
        self.data_results = list(data.distanceResults)
        self.read = [self.data_results[i] for i in [*self.plain, *self.proxies.tolist()]]
        self.update = self._update()

    def build(self, objects: list[int]) -> None:
        """Build the trees of those of ``objects`` (geometry object indices) that have none.

        A mesh leaves the pending ones once its geometry is in its object, and the data are
        made anew even when a build is interrupted (Ctrl-C in a hull's seconds): a model kept
        after it builds the rest at its next query.
        """
        todo = [g for g in dict.fromkeys(objects) if g in self._pending]
        if not todo:
            return
        try:
            for g in todo:
                vertices, faces = self._pending[g]
                obj = self.gm.geometryObjects[g]
                hull = convex_hull(vertices, faces) if g in self.solids else None
                if hull is None:
                    obj.geometry = self._trees[g] = mesh_tree(vertices, faces)
                    cover = mesh_cover(vertices, faces)  # None: no hull of use
                    if cover is not None:
                        self._cover(g, cover)
                else:
                    obj.geometry = convex_shape(*hull)
                del self._pending[g]
                self.trees_built.append(str(obj.name))
                if hull is not None:
                    self.hulls.append(str(obj.name))
                    self._hull_objects.add(g)
        finally:
            self._renew()

    def _cover(self, g: int, cover: Cover) -> None:
        """Make mesh ``g``'s hull its proxy, its ``cover`` saying where the hull's distance is exact."""
        obj = self.gm.geometryObjects[g]
        proxy = self.gm.geometryObjects[self._proxy_objects[g]]
        proxy.geometry = cover.shape
        proxy.placement = obj.placement
        if g not in self._moving:  # its frame's placement never changes: the cover in the world
            M = obj.placement
            cover = cover.placed(np.asarray(M.rotation), np.asarray(M.translation))
        self._covers[g] = cover

    @property
    def settled(self) -> bool:
        """Whether every mesh has its hull (of at most ``convex.HULL_MAX_VERTICES`` vertices).

        Each pair then costs about what a primitive's does, and a model's queries compute
        every pair exactly on :attr:`full` (no proxy, no containment test: a part overlapping
        a hull gets coal's penetration depth).
        """
        return bool(self._meshes) and self._hull_objects == self._meshes

    def build_for(self, pairs: list[int]) -> None:
        """Build the trees the model's ``pairs`` (indices) need."""
        gm = self.gm
        self.build(
            [
                int(g)
                for p in pairs
                for g in (gm.collisionPairs[p].first, gm.collisionPairs[p].second)
            ]
        )

    def build_near(self, need: TreeNeeded) -> None:
        """Build the trees of the mesh pair that raised ``need``."""
        self.build(list(self._sides[need.pair]))

    def until_built(self, compute: Callable[[], _R]) -> _R:
        """``compute()``, started again after each :class:`TreeNeeded` it raises.

        Each restart follows the build of the tree that was asked for, so there is at most one
        per mesh, and the query's results are computed on the trees.
        """
        while True:
            try:
                return compute()
            except TreeNeeded as need:
                self.build_near(need)

    def exact_data(self) -> Any:
        """:attr:`full` with every mesh's tree built (every pair computed on the meshes)."""
        self.build(list(self._pending))
        return self.full

    def _update(
        self,
    ) -> Callable[[list[float], float, bool, bool], dict[int, float | SweptResult]]:
        """``update(lbs, limit, decide, witness)``, to call after each ``computeDistances`` on :attr:`data`.

        ``lbs`` are the proxies' distances just computed (``data.distanceResults`` after the
        model's pairs). It computes each mesh pair's own distance where its proxy is nearer
        than ``limit`` (:attr:`distance`, or less) and returns those computed as their hull
        proxy's (:mod:`~weldopt.planning.cell.cover`: where its nearest points are on the
        meshes) or through a part's core (:mod:`~weldopt.planning.cell.swept`: a capsule or
        sphere against a mesh's tree), by their index among the mesh pairs: each pair's
        figure, the others' computed by coal into ``data.distanceResults`` too (a part's core
        crossing the mesh: minus the radius, :func:`~weldopt.planning.cell.swept.swept_gap`);
        with ``witness`` (the gradients), a :class:`SweptResult` for those two kinds (a
        crossing core's with coal's points and normal on the part's shape), the others in
        ``data.distanceResults`` alone. It raises :class:`TreeNeeded` instead when such a pair's
        mesh has no tree yet. With ``decide`` (only whether the distances reach ``limit``
        matters), a mesh without its tree is first bounded by its cells (:meth:`cells_bound`):
        where they are all ``limit`` away, that bound replaces the proxy's in ``lbs`` (at
        least ``limit``).
        """
        import coal
        import pinocchio as pin

        every = self.data_results
        proxies = self.read[len(self.plain) :]  # the mesh pairs' proxies' results
        pairs, data, gm = self.pairs.tolist(), self.data, self.gm
        ready = [a not in self._pending and b not in self._pending for a, b in self._sides]
        bound = self.cells_bound
        cores = {j: c for j, c in self._cores.items() if c[2] in self._trees}
        trees = dict(self._trees)
        # mesh pair -> its mesh sides' covers (side 0 or 1, cover, moving), every mesh side's built
        covers: dict[int, list[tuple[int, Cover, bool]]] = {}
        for j, sides in enumerate(self._sides):
            meshes = [(k, g) for k, g in enumerate(sides) if g in self._meshes]
            if all(g in self._covers for _, g in meshes):
                covers[j] = [(k, self._covers[g], g in self._moving) for k, g in meshes]
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        request.gjk_tolerance = self.gjk_tolerance
        oMg = data.oMg

        def update(
            lbs: list[float], limit: float, decide: bool = False, witness: bool = False
        ) -> dict[int, float | SweptResult]:
            own: dict[int, float | SweptResult] = {}
            for j, (p, lb, ok) in enumerate(zip(pairs, lbs, ready, strict=True)):
                if lb < limit:
                    if not ok:
                        finer = bound(j, lb, limit) if decide else None
                        if finer is None:
                            raise TreeNeeded(j)
                        lbs[j] = finer
                        continue
                    sides = covers.get(j)
                    if sides is not None and lb > 1e-9:  # the hull's points on the mesh?
                        s = _on_cover(proxies[j], sides, self._sides[j], oMg, witness)
                        if s is not None:
                            own[j] = s
                            continue
                    c = cores.get(j)
                    if c is not None:
                        core, part, mesh, first = c
                        if not witness:  # the figure alone (a crossing core: -radius)
                            x = None
                            if sides is not None and len(sides) == 1:  # overlapping its hull
                                cover, moving = sides[0][1], sides[0][2]
                                Mp, Mm = oMg[part], oMg[mesh]
                                x = core_gap(core, Mp, cover, Mm, moving, request, result)
                            if x is None:
                                x = swept_gap(
                                    core, oMg[part], trees[mesh], oMg[mesh], request, result
                                )
                            own[j] = x
                            continue
                        s = swept_distance(
                            core, oMg[part], trees[mesh], oMg[mesh], request, result, first
                        )
                        if s is None:  # the core crosses: minus the radius, coal's direction
                            pin.computeDistance(gm, data, p)
                            r = every[p]
                            n = np.asarray(r.normal, dtype=float)
                            a, b = r.getNearestPoint1(), r.getNearestPoint2()
                            s = SweptResult(-core.radius, a, b, n)
                        own[j] = s
                        continue
                    pin.computeDistance(gm, data, p)
                    if not witness:
                        own[j] = every[p].min_distance
            return own

        return update

    def cells_bound(self, j: int, lb: float, limit: float) -> float | None:
        """A lower bound >= ``limit`` of mesh pair ``j``'s distance from its mesh's cells, or ``None``.

        The mesh's triangles binned by their centroids on a grid of :data:`CELL_DIVISIONS`
        along its box's longest side, each bin's triangles bounded by their own box (the boxes
        together hold every triangle): the pair's distance is at least the nearest of these
        boxes' (coal's distance from the robot part to each box near enough to matter, the
        others bounded by the part's bounding sphere). ``None`` where some box is nearer than
        ``limit``, where the other side is a mesh too, or where the part's centre is inside a
        closed mesh (a collision however far its surface: the tree decides). Read at the
        placements of the last ``computeDistances`` on :attr:`data`.
        """
        import coal

        a, b = self._sides[j]
        if (a in self._pending) == (b in self._pending):  # two meshes (or none pending)
            return None
        g, part = (a, b) if a in self._pending else (b, a)
        Mg, Mp = self.data.oMg[g], self.data.oMg[part]
        rel = Mg.actInv(Mp)  # the part in the mesh's frame
        solid = self.solids.get(g)
        if solid is not None and lb <= 0.0 and solid.contains(rel.translation[None, :])[0]:
            return None
        centre, half, boxes = self._cells(g)
        geom = self.gm.geometryObjects[part].geometry
        geom.computeLocalAABB()
        c = rel.act(np.asarray(geom.aabb_center, dtype=float))
        gap = np.linalg.norm(np.maximum(np.abs(centre - c) - half, 0.0), axis=1)
        rough = gap - float(geom.aabb_radius)  # the part's bounding sphere to each box
        best = float(rough.min())
        near = np.flatnonzero(rough < limit)
        if len(near):
            request, result = coal.DistanceRequest(), coal.DistanceResult()
            request.gjk_tolerance = self.gjk_tolerance
            tf = coal.Transform3s(rel.rotation, rel.translation)
            rest = np.delete(rough, near)
            best = float(rest.min()) if len(rest) else np.inf
            for k in near.tolist():
                result.clear()
                d = coal.distance(geom, tf, boxes[k][0], boxes[k][1], request, result)
                if d < limit:
                    return None
                best = min(best, d)
        return best if best >= limit else None

    def _cells(self, g: int) -> tuple[np.ndarray, np.ndarray, list[tuple[Any, Any]]]:
        """Mesh ``g``'s cell boxes: ``(centres (C, 3), half sides (C, 3), [(coal box, pose)])``."""
        if g not in self._cell_boxes:
            import coal

            vertices, faces = self._pending[g]
            tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]  # (F, 3, 3)
            lo_t, hi_t = tri.min(axis=1), tri.max(axis=1)
            lo, hi = lo_t.min(axis=0), hi_t.max(axis=0)
            side = max(float((hi - lo).max()) / CELL_DIVISIONS, 1e-9)
            cell = np.floor((tri.mean(axis=1) - lo) / side).astype(np.int64)
            cell = np.clip(cell, 0, CELL_DIVISIONS)
            n1 = CELL_DIVISIONS + 1
            key = (cell[:, 0] * n1 + cell[:, 1]) * n1 + cell[:, 2]
            order = np.argsort(key, kind="stable")
            starts = np.flatnonzero(np.r_[True, key[order][1:] != key[order][:-1]])
            box_lo = np.minimum.reduceat(lo_t[order], starts)
            box_hi = np.maximum.reduceat(hi_t[order], starts)
            centre, half = (box_lo + box_hi) / 2.0, (box_hi - box_lo) / 2.0
            boxes = [
                (coal.Box(*np.maximum(2.0 * h, 1e-9)), coal.Transform3s(np.eye(3), c))
                for c, h in zip(centre, half, strict=True)
            ]
            self._cell_boxes[g] = (centre, half, boxes)
        return self._cell_boxes[g]


def _on_cover(
    r: Any,
    sides: list[tuple[int, Cover, bool]],
    objects: tuple[int, int],
    oMg: Any,
    witness: bool,
) -> float | SweptResult | None:
    """A mesh pair's distance as its hull proxy's ``r``, where the proxy's nearest points are on the meshes.

    The figure alone, or with ``witness`` its nearest points and normal; ``None`` where a
    nearest point is not on its mesh (or not surely): the pair is computed on the tree.
    """
    p1 = p2 = None
    for k, cover, moving in sides:
        if k == 0:
            p = p1 = r.getNearestPoint1()
        else:
            p = p2 = r.getNearestPoint2()
        if moving:  # the point in the mesh's frame
            p = oMg[objects[k]].actInv(p)
        if not cover.covers(p):
            return None
    if not witness:
        return float(r.min_distance)
    p1 = r.getNearestPoint1() if p1 is None else p1
    p2 = r.getNearestPoint2() if p2 is None else p2
    gap = p2 - p1
    norm = math.sqrt(float(gap @ gap))
    if not norm > 1e-12:
        return None
    return SweptResult(float(r.min_distance), p1, p2, gap / norm)


def add_proxies(gm: Any, n_pairs: int, first: int, bodies: list[Any]) -> tuple[int, ...]:
    """Add each mesh's bounding box as a geometry object and a proxy of every pair it is in.

    Args:
        gm: The Pinocchio ``GeometryModel`` (its first ``n_pairs`` collision pairs are the
            model's pairs); extended in place.
        n_pairs: The model's pairs.
        first: The geometry object index of the first body (``bodies[j]`` is ``first + j``).
        bodies: The bodies (a :class:`~weldopt.planning.cell.bodies.Body` or a positioner's
            axis shape); those with ``vertices`` and ``faces`` are meshes.

    Returns:
        The indices of the pairs with a mesh side (each one's proxy pair is at
        ``n_pairs + k`` for the ``k``-th of them).
    """
    import coal
    import pinocchio as pin

    mesh_objects = {
        first + j: b.vertices
        for j, b in enumerate(bodies)
        if getattr(b, "faces", None) is not None and getattr(b, "vertices", None) is not None
    }
    proxy: dict[int, int] = {}
    for g, vertices in mesh_objects.items():
        obj = gm.geometryObjects[g]
        lo, hi = np.min(vertices, axis=0), np.max(vertices, axis=0)
        offset = pin.SE3(np.eye(3), (lo + hi) / 2.0)
        box = coal.Box(*np.maximum(hi - lo, 1e-9).astype(float))
        proxy[g] = gm.addGeometryObject(
            pin.GeometryObject(f"{obj.name} (box)", obj.parentJoint, obj.placement * offset, box)
        )
    meshed = []
    for p in range(n_pairs):
        cp = gm.collisionPairs[p]
        a, b = int(cp.first), int(cp.second)
        if a in proxy or b in proxy:
            meshed.append(p)
    for p in meshed:
        cp = gm.collisionPairs[p]
        a, b = int(cp.first), int(cp.second)
        gm.addCollisionPair(pin.CollisionPair(proxy.get(a, a), proxy.get(b, b)))
    return tuple(meshed)


def cull_data(
    gm: Any,
    n_pairs: int,
    meshed: tuple[int, ...],
    gjk_tolerance: float,
    margin: float,
    pending: dict[int, tuple[np.ndarray, np.ndarray]] | None = None,
    solids: dict[int, Any] | None = None,
) -> MeshCull:
    """The geometry data computing the proxies instead of the mesh pairs, and the meshes' trees.

    The cull distance is :data:`MESH_CULL_M` beyond the ``margin`` [m] (the seam NLP linearises
    pairs within 0.02 m of the margin: a culled pair is never among them). ``pending``: the
    geometry objects holding a :func:`placeholder`, with their meshes (built when needed);
    ``solids``: the closed meshes' :class:`~weldopt.planning.cell.solid.MeshSolid` by object.
    """
    return MeshCull(gm, n_pairs, meshed, gjk_tolerance, margin, pending or {}, solids)
