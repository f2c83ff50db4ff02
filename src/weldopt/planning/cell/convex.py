"""A closed mesh that bounds its own convex hull is that hull: one convex shape, not a tree.

coal's distance between a robot part and a mesh's tree (``BVHModelOBBRSS``) costs time in
proportion to the triangles near the part: a dense fixture next to the path costs a
millisecond a pair (0.9-7 ms for a capsule against a 196,608-triangle box, nearer to farther),
where GJK on a convex shape's support function costs microseconds for a hull of few vertices
(2-5 µs for the same box's hull; coal walks the hull's vertex neighbours, 21-140 µs for a
40,962-vertex sphere's). Many
real parts are convex (blocks, plates, pins, clamp pads), and exported finely tessellated.

So when a closed mesh's exact geometry is first needed
(:class:`~weldopt.planning.cell.mesh_cull.MeshCull`), :func:`convex_hull` tries to show that
the solid it closes *is* its convex hull ``H`` (qhull's, through scipy), to :data:`CONVEX_TOL_M`:

1. every edge is convex: the third corner of each of its two triangles lies on or under the
   other's plane (the faces oriented by the sign of the mesh's volume), a pass in numpy that
   refuses most non-convex meshes before qhull runs;
2. every triangle lies in the plane of some facet of ``H`` (its corners within the tolerance
   of it): the surface ``S`` lies on the boundary ``∂H``;
3. ``|volume(S)| = volume(H)``, to what lying within the tolerance of ``∂H`` allows (twice
   the tolerance times ``H``'s area): ``S`` covers ``∂H`` once (a closed surface lying on
   ``∂H`` encloses ``degree × volume(H)``; degree 1 leaves no facet uncovered), so the points
   the ray parity test finds inside are exactly ``H``'s. That needs ``H`` thicker than the
   tolerance: the points of ``H`` farther than it from ``∂H`` (where ``S``'s winding number
   is its degree) must hold more volume than the test's slack, so ``H``'s volume must exceed
   :data:`THIN_FACTOR` times the tolerance times its area (a mean thickness ``3 V / A`` of
   15 µm); a thinner ``H`` keeps the tree (a closed sheet thinner than the tolerance lies
   within it of any hull, an L-shaped one's covering the L's inner corner).

A hull of more than :data:`HULL_MAX_VERTICES` vertices is not used (coal's GJK walks them; a
capsule through its segment against the tree is then cheaper): the hull of a sample of the
vertices decides first, before the whole qhull.

Where all three hold, the mesh body's geometry object gets ``H`` as a ``coal.Convex``. ``H``
holds every vertex, hence the whole solid, so its distance to a part outside is a lower bound
of the surface's, and by 2 at most :data:`CONVEX_TOL_M` below it: the collision proof's
``d - δ >= margin`` is kept. A part overlapping ``H`` gets coal's (EPA) penetration, negative,
as a part inside a solid must. Anything else (a degenerate triangle, flat or non-finite
vertices, a failing test) keeps the tree: the test decides only which exact method computes
the distance, never whether a collision is found. Hand-written: neither coal nor trimesh says
whether a mesh equals its hull (trimesh's ``is_convex`` checks the edges only, step 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "CONVEX_TOL_M",
    "HULL_MAX_NEIGHBOURS",
    "HULL_MAX_VERTICES",
    "THIN_FACTOR",
    "convex_hull",
    "convex_shape",
    "hull_mesh",
    "qhull",
    "well_formed",
]

CONVEX_TOL_M = 1e-6
"""How far [m] a triangle may lie from the hull's facet plane (float32 STL coordinates are
rounded by about 1e-7 m at 2 m): the hull's distances are at most this below the mesh's."""

HULL_MAX_VERTICES = 4096
"""The most vertices of a hull used for a mesh; a denser convex mesh keeps its tree.

coal's GJK walks a hull's vertex neighbours: 7-20 µs a pair up to about 10,000 vertices, but
30-140 µs at 40,962 and 0.5-1.6 ms at 655,362 (a capsule 5 cm to 1 m from an icosphere's),
while a capsule against the tree through its segment (:mod:`~weldopt.planning.cell.swept`)
costs about 0.05-0.2 ms; and qhull takes 8-11 s for those 655,362 points against the tree's
4.5 s. So the hull of a random :data:`HULL_SAMPLE` of the vertices is taken first (tens of
ms): more than this many vertices on it, and the mesh keeps its tree without the full qhull."""

HULL_MAX_NEIGHBOURS = 254
"""The most neighbours a hull vertex may have: coal 3.0.3's ``Convex`` keeps their count in a
byte and its ``buildConvexRepresentation`` raises ``Too many neighbors`` from 255 (a cylinder's
or a pipe's cap of 256 sides, which qhull triangulates as a fan from one vertex); such a mesh
keeps its tree."""

HULL_SAMPLE = 2 * HULL_MAX_VERTICES
"""The vertices whose hull decides whether the whole mesh's is worth computing."""

THIN_FACTOR = 5.0
"""A hull's volume must exceed this times :data:`CONVEX_TOL_M` times its area (step 3): with a
winding number of at most 1 in the tolerance's shell, a degree 0 or 2 then misses the hull's
volume by more than the slack (``2 tol A``)."""


def convex_hull(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The convex hull of a closed mesh when the solid it closes is that hull, else ``None``.

    Args:
        vertices: ``(V, 3)`` [m], in the body frame.
        faces: ``(F, 3)`` vertex indices of a closed mesh (every edge in two triangles).

    Returns:
        ``(points (H, 3) [m], triangles (T, 3))``: the hull's vertices (some of the mesh's)
        and its triangles, oriented outward; ``None`` where any test of the module fails.
    """
    mesh = well_formed(vertices, faces)
    if mesh is None or len(mesh[1]) < 4:
        return None
    v, f = mesh
    tri = v[f]  # (F, 3, 3)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # (F, 3), |n| = 2 area
    twice_area = np.linalg.norm(normal, axis=1)
    edge = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    if np.any(twice_area <= CONVEX_TOL_M * np.maximum(edge, CONVEX_TOL_M)):  # a sliver
        return None
    unit = normal / twice_area[:, None]
    volume = float(np.einsum("ij,ij->", tri[:, 0], normal)) / 6.0
    if volume == 0.0:
        return None
    outward = unit if volume > 0.0 else -unit  # the faces wound outward or inward
    if not _edges_convex(v, f, outward):
        return None
    hull = qhull(v)
    if hull is None:
        return None
    if not _on_facets(tri, outward, hull.equations):
        return None
    if float(hull.volume) <= THIN_FACTOR * CONVEX_TOL_M * float(hull.area):  # too thin
        return None
    if abs(abs(volume) - float(hull.volume)) > 2.0 * CONVEX_TOL_M * float(hull.area):
        return None
    return hull_mesh(v, hull)


def well_formed(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(vertices (V, 3) float, faces (F, 3) int64)``, or ``None`` where they make no mesh.

    ``None`` for the wrong shapes, no face, non-finite vertices, or indices out of range.
    """
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        return None
    if not np.isfinite(v).all() or f.dtype.kind not in "iu":
        return None
    f = f.astype(np.int64, copy=False)
    if int(f.min()) < 0 or int(f.max()) >= len(v):
        return None
    return v, f


def qhull(v: np.ndarray) -> Any | None:
    """Scipy's (qhull's) ``ConvexHull`` of the points ``v`` ``(V, 3)``, or ``None``.

    ``None`` where it has more than :data:`HULL_MAX_VERTICES` vertices (decided on the hull of
    a random :data:`HULL_SAMPLE` of them first, before the whole qhull of a dense round mesh),
    a vertex with more than :data:`HULL_MAX_NEIGHBOURS` neighbours, or cannot be made (flat,
    too few points).
    """
    from scipy.spatial import ConvexHull, QhullError

    try:
        if len(v) > HULL_SAMPLE:  # a dense round mesh: its hull as dense, qhull for seconds
            pick = np.random.default_rng(0).choice(len(v), HULL_SAMPLE, replace=False)
            if len(ConvexHull(v[pick]).vertices) > HULL_MAX_VERTICES:
                return None
        hull = ConvexHull(v)
    except (QhullError, ValueError):  # flat or too few points
        return None
    if len(hull.vertices) > HULL_MAX_VERTICES:
        return None
    edges = np.unique(np.sort(hull.simplices[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    return hull if np.bincount(edges.ravel()).max() <= HULL_MAX_NEIGHBOURS else None


def hull_mesh(v: np.ndarray, hull: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(points (H, 3), triangles (T, 3))``: qhull's ``hull`` of ``v``, its triangles outward."""
    points = v[hull.vertices]
    index = np.full(len(v), -1, dtype=np.int64)
    index[hull.vertices] = np.arange(len(hull.vertices))
    triangles = index[hull.simplices]
    a, b, c = (points[triangles[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0.0
    triangles[inward] = triangles[inward][:, [0, 2, 1]]
    return points, triangles


def _edges_convex(v: np.ndarray, f: np.ndarray, outward: np.ndarray) -> bool:
    """Whether at every edge each triangle's third corner is on or under the other's plane.

    Args:
        v: ``(V, 3)`` vertices.
        f: ``(F, 3)`` faces, every edge (by vertex index) in exactly two of them.
        outward: ``(F, 3)`` their unit normals, outward.
    """
    F = len(f)
    a = f.ravel()
    b = f[:, [1, 2, 0]].ravel()
    third = f[:, [2, 0, 1]].ravel()  # the corner off each edge (0, 1), (1, 2), (2, 0)
    face = np.repeat(np.arange(F), 3)
    key = np.minimum(a, b) * len(v) + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    k = key[order]
    if len(k) % 2 or not (np.all(k[0::2] == k[1::2]) and np.all(k[1:-1:2] != k[2::2])):
        return False  # edges not in pairs by index (closed only after the vertex merge)
    one, two = order[0::2], order[1::2]
    fa, fb = face[one], face[two]
    lift_b = np.einsum("ij,ij->i", outward[fa], v[third[two]] - v[a[one]])
    lift_a = np.einsum("ij,ij->i", outward[fb], v[third[one]] - v[a[two]])
    return bool(max(lift_a.max(), lift_b.max()) <= CONVEX_TOL_M)


def _on_facets(tri: np.ndarray, outward: np.ndarray, equations: np.ndarray) -> bool:
    """Whether every triangle's corners lie within the tolerance of one hull facet's plane.

    Args:
        tri: ``(F, 3, 3)`` the triangles' corners.
        outward: ``(F, 3)`` their outward unit normals (to pick the candidate facets).
        equations: ``(T, 4)`` the hull's facets, ``n · x + offset = 0``, ``n`` outward unit.
    """
    from scipy.spatial import cKDTree

    k = min(4, len(equations))
    _, near = cKDTree(equations[:, :3]).query(outward, k=k)
    near = np.asarray(near).reshape(len(tri), k)
    ok = np.zeros(len(tri), dtype=bool)
    for column in range(k):
        eq = equations[near[:, column]]  # (F, 4)
        off = np.einsum("fj,fcj->fc", eq[:, :3], tri) + eq[:, 3:4]  # (F, 3) corner heights
        ok |= np.abs(off).max(axis=1) <= CONVEX_TOL_M
    return bool(ok.all())


def convex_shape(points: np.ndarray, triangles: np.ndarray) -> Any:
    """The hull ``(points (H, 3), triangles (T, 3))`` as a ``coal.Convex`` (with vertex neighbours).

    Made through a ``BVHModelOBBRSS`` holding the hull (its tree never built) and its
    ``buildConvexRepresentation``: a copy, kept alive by the returned shape, its bounding box
    computed.
    """
    import coal

    model = coal.BVHModelOBBRSS()
    model.beginModel(len(triangles), len(points))
    model.addVertices(np.asarray(points, dtype=float))
    model.addTriangles(np.asarray(triangles, dtype=np.int64))
    model.buildConvexRepresentation(False)
    shape = model.convex
    shape.computeLocalAABB()  # not made by the conversion (coal's broad phases read it)
    return shape
