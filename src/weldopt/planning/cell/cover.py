"""A mesh's convex hull as its exact distance wherever the hull's nearest point is on the mesh.

A mesh ``S`` (a closed solid or an open surface) lies in its convex hull ``H``, so a robot
part's distance to ``S`` is at least its distance to ``H``; and where the nearest point of
``H`` is itself a point of ``S``, the two are equal (that point is as near on ``S``). GJK on a
hull of a few vertices costs microseconds (the same as a box: :mod:`~weldopt.planning.cell.
mesh_cull` makes ``H`` the mesh pairs' proxy), where coal's distance to the mesh's tree costs
30-100 µs for a capsule by a dense face of the 196,608-triangle shelf. Most of a real
fixture's surface is on its hull (the outer faces of a plate with a pocket, of a block with a
dent or a hole); only over its concavities (an L's inner corner, a pocket's opening) is the
hull's nearest point off the mesh, and there the pair is computed on the tree as before.

**Which points of ``H``'s boundary are on ``S``** (:func:`mesh_cover`, once per mesh). The
hull's facets are grouped by plane (qhull gives a flat facet's triangles the same plane);
the mesh's triangles lying in a group's plane (every corner within :data:`CONVEX_TOL_M` of it)
cover part ``U`` of that facet polygon ``Pg``. ``U``'s boundary inside ``Pg`` is made of the
*cuts*: those triangles' edges not shared with another of them on the edge's other side, and
not lying along ``Pg``'s own boundary. A group without cuts is covered whole (``U`` is open and
closed in ``Pg``'s interior: all of it, when it holds a triangle) or not at all. A group with
cuts gets a grid in its plane (cells of about the mesh's triangle size, at most
:data:`GRID_CELLS` cells in all): a cell no cut comes within the tolerance of is wholly
covered or wholly not (the same argument in the cell's part of ``Pg``, which is convex), and
its centre decides which; a cell a cut crosses is not trusted. A query (:meth:`Cover.covers`)
finds the groups whose plane holds the point and its cell in each, the point on the group's
polygon too (a point within :data:`ON_PLANE_M` of a plane reaches ``ON_PLANE_M / sin θ`` beyond
its polygon on a facet next to it at the angle ``θ``: 0.1 mm at 1 mrad).

Every mistake this could make errs low: where a point is taken as on ``S`` when it is not,
the distance given is ``H``'s, a lower bound of the surface's, so no collision is missed; where
the test is unsure, the tree computes the pair. Lying within the tolerance of the plane, a
covering triangle is at most :data:`CONVEX_TOL_M` from the hull's point: the distance is at
most that below the surface's (as a convex mesh's hull is: :mod:`~weldopt.planning.cell.convex`).
Hand-written: neither coal nor trimesh says which part of a hull's boundary a mesh covers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from weldopt.planning.cell.convex import (
    CONVEX_TOL_M,
    convex_shape,
    hull_mesh,
    qhull,
    well_formed,
)
from weldopt.planning.cell.swept import SweptCore, core_distance

__all__ = ["GRID_CELLS", "ON_PLANE_M", "Cover", "core_gap", "mesh_cover"]

GRID_CELLS = 1 << 16
"""About how many grid cells a mesh's cut facets get in all (their area shared out)."""

ON_PLANE_M = 1e-7
"""How near [m] a facet's plane a queried point must be to be on that facet (GJK's nearest
point on the hull is within its tolerance, 1e-10 m, of the hull's boundary)."""


@dataclass(frozen=True)
class Cover:
    """The part of a mesh's hull boundary the mesh covers, by facet plane.

    Attributes:
        shape: The hull as a ``coal.Convex`` in the mesh's frame.
        normals: ``(G, 3)`` the facet groups' outward unit normals, in the frame the cover
            is placed in (the mesh's, or the world's: :meth:`placed`).
        offsets: ``(G,)`` their planes' offsets ``c`` (``n · x + c = 0``) [m].
        rims: Per group, ``(m (E, 3), c (E,) [m])`` the planes ``m · x + c = 0`` through its
            polygon's rim edges, perpendicular to it (``m`` unit, outward): the polygon is
            where they are all at most 0 (a point within ``ON_PLANE_M`` of a group's plane may
            be off its polygon, on a nearly coplanar facet next to it, far from the mesh).
        whole: Per group: 1 covered whole, 0 not at all, -1 by its grid.
        grids: Per group with a grid: ``(A (2, 3) [1/m], b (2,), status (nu, nv) bool)``: a
            point ``x`` of the plane is in cell ``floor(A x - b)``, covered and trusted where
            ``status`` is true; ``None`` for the others.
    """

    shape: Any
    normals: np.ndarray
    offsets: np.ndarray
    rims: tuple[tuple[np.ndarray, np.ndarray], ...]
    whole: tuple[int, ...]
    grids: tuple[tuple[np.ndarray, np.ndarray, np.ndarray] | None, ...]

    def placed(self, R: np.ndarray, t: np.ndarray) -> Cover:
        """The cover with its planes and grids in the frame where the mesh's frame is at ``(R, t)``."""
        normals = self.normals @ R.T
        grids = tuple(
            None if g is None else (g[0] @ R.T, g[1] + (g[0] @ R.T) @ t, g[2]) for g in self.grids
        )
        offsets = self.offsets - normals @ t
        rims = tuple((m @ R.T, c - (m @ R.T) @ t) for m, c in self.rims)
        return Cover(self.shape, normals, offsets, rims, self.whole, grids)

    def covers(self, p: np.ndarray) -> bool:
        """Whether the point ``p`` ``(3,)`` of the hull's boundary (in the cover's frame) is on the mesh."""
        h = self.normals @ p + self.offsets
        if len(h) > 32:
            near = np.flatnonzero(np.abs(h) <= ON_PLANE_M).tolist()
        else:
            near = [g for g, x in enumerate(h.tolist()) if -ON_PLANE_M <= x <= ON_PLANE_M]
        for g in near:
            if self.whole[g] != 1:
                grid = self.grids[g]
                if grid is None:
                    continue
                A, b, status = grid
                x, y = (A @ p - b).tolist()
                i, j = math.floor(x), math.floor(y)
                if not (0 <= i < status.shape[0] and 0 <= j < status.shape[1] and status[i, j]):
                    continue
            m, c = self.rims[g]
            if max((m @ p + c).tolist()) <= ON_PLANE_M:  # on its polygon
                return True
        return False


def mesh_cover(vertices: np.ndarray, faces: np.ndarray) -> Cover | None:
    """The mesh's hull and which part of its boundary the mesh covers, or ``None``.

    ``None`` where the hull has more than :data:`~weldopt.planning.cell.convex.HULL_MAX_VERTICES`
    vertices (decided on a sample first, as for a convex mesh), or cannot be made (flat,
    non-finite); the mesh pairs are then computed on the tree alone.

    Args:
        vertices: ``(V, 3)`` [m], in the body frame.
        faces: ``(F, 3)`` vertex indices.
    """
    mesh = well_formed(vertices, faces)
    if mesh is None:
        return None
    v, f = mesh
    hull = qhull(v)
    if hull is None:
        return None
    planes, group = np.unique(hull.equations, axis=0, return_inverse=True)
    group = np.asarray(group).ravel()
    points, triangles = hull_mesh(v, hull)
    a, b, c = (points[triangles[:, k]] for k in range(3))
    on = _on_plane(v[f], planes)  # (F,) the group each triangle lies in, or -1
    facet_area = np.zeros(len(planes))
    np.add.at(facet_area, group, 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1))
    cells = max(float(facet_area.sum()) / GRID_CELLS, 1e-18) ** 0.5  # one cell's side [m]
    whole = [0] * len(planes)
    grids: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None] = [None] * len(planes)
    # each polygon's rim: the edges of one of its hull triangles only, by group
    rim_keys, rim_edges = _lone_edges(hull.simplices, group, len(v))
    rim_group = rim_keys // (len(v) * len(v))  # ascending: the keys lead with the group
    ends = np.searchsorted(rim_group, np.arange(len(planes) + 1))
    rim = [v[rim_edges[ends[g] : ends[g + 1]]] for g in range(len(planes))]  # (R, 2, 3) each
    held = on >= 0
    cuts = _cuts(f[held], on[held], v, planes[:, :3], rim_keys, rim)
    for g in np.unique(on[held]).tolist():
        whole[g] = 1  # no cut: covered whole
    for g, seg in cuts.items():
        whole[g] = -1
        grids[g] = _grid(v, f[on == g], seg, planes[g, :3], rim[g], cells)
    shape = convex_shape(points, triangles)
    normals, offsets = planes[:, :3].copy(), planes[:, 3].copy()
    rims = _rim_planes(v, rim_edges, rim_group, hull.simplices, group, normals)
    return Cover(shape, normals, offsets, rims, tuple(whole), tuple(grids))


def _on_plane(tri: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """``(F,)`` the plane (index) each triangle ``(F, 3, 3)`` lies in, its corners within the tolerance; -1."""
    from scipy.spatial import cKDTree

    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1)
    out = np.full(len(tri), -1, dtype=np.int64)
    if len(planes) <= 32:  # few planes (a box's six): every corner's height over each
        flat = np.abs(tri @ planes[:, :3].T + planes[:, 3]).max(axis=1) <= CONVEX_TOL_M  # (F, G)
        flat &= (length > 0.0)[:, None]
        hit = flat.any(axis=1)
        out[hit] = np.argmax(flat[hit], axis=1)
        return out
    unit = normal / np.where(length > 0.0, length, 1.0)[:, None]
    k = min(2, len(planes))
    tree = cKDTree(planes[:, :3])
    for sign in (1.0, -1.0):  # an open mesh's triangles may be wound either way
        _, near = tree.query(sign * unit, k=k)
        near = np.asarray(near).reshape(len(tri), k)
        for column in range(k):
            eq = planes[near[:, column]]
            off = np.einsum("fj,fcj->fc", eq[:, :3], tri) + eq[:, 3:4]
            hit = (out < 0) & (np.abs(off).max(axis=1) <= CONVEX_TOL_M) & (length > 0.0)
            out[hit] = near[hit, column]
    return out


def _edge_keys(tris: np.ndarray, grp: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(keys (3T,), vertex pairs (3T, 2) ascending)`` of triangles' ``(T, 3)`` edges by group."""
    e = np.stack([tris, tris[:, [1, 2, 0]]], axis=2).reshape(-1, 2)  # (0,1), (1,2), (2,0)
    e = np.sort(e, axis=1)
    return (np.repeat(grp, 3) * n + e[:, 0]) * n + e[:, 1], e


def _lone_edges(tris: np.ndarray, grp: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(keys ascending, vertex pairs (E, 2))`` of the edges in one triangle only of their group.

    The keys as :func:`_edge_keys`' over ``n`` vertices.
    """
    keys, e = _edge_keys(tris, grp, n)
    _, first, count = np.unique(keys, return_index=True, return_counts=True)
    lone = first[count == 1]
    return keys[lone], e[lone]


def _cuts(
    tris: np.ndarray,
    grp: np.ndarray,
    v: np.ndarray,
    normals: np.ndarray,
    rim_keys: np.ndarray,
    rim: list[np.ndarray],
) -> dict[int, np.ndarray]:
    """Per group, ``(C, 2, 3)`` its covering triangles' edges bounding their union inside its polygon.

    An edge is inside the union where exactly two triangles of its group share it (by vertex
    index) with their third corners on its two sides; an edge of the polygon's rim (the lone
    edges of the hull's triangles in that group, or lying along one) bounds nothing inside it.
    Every other edge is a cut (conservative: a cut only costs tree queries). Groups without a
    cut are left out.

    Args:
        tris: ``(T, 3)`` the mesh triangles lying in some group's plane.
        grp: ``(T,)`` that group.
        v: ``(V, 3)`` the vertices.
        normals: ``(G, 3)`` the groups' normals.
        rim_keys: The rim edges' keys (:func:`_lone_edges` over ``V`` vertices).
        rim: Per group, ``(R, 2, 3)`` its rim's segments.
    """
    n = len(v)
    third = np.concatenate([tris[:, [2]], tris[:, [0]], tris[:, [1]]], axis=1).ravel()
    keys, e = _edge_keys(tris, grp, n)
    g_e = np.repeat(grp, 3)
    side = np.einsum(
        "ij,ij->i", np.cross(v[e[:, 1]] - v[e[:, 0]], v[third] - v[e[:, 0]]), normals[g_e]
    )
    order = np.argsort(keys, kind="stable")
    k = keys[order]
    first = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    count = np.diff(np.r_[first, len(k)])
    inside = np.zeros(len(first), dtype=bool)
    two = count == 2
    inside[two] = side[order[first[two]]] * side[order[first[two] + 1]] < 0.0
    border = order[first[~inside]]
    border = border[~np.isin(keys[border], rim_keys)]  # a rim edge itself
    out: dict[int, np.ndarray] = {}
    for g in np.unique(g_e[border]).tolist():
        mine = border[g_e[border] == g]
        seg = np.stack([v[e[mine, 0]], v[e[mine, 1]]], axis=1)  # (E, 2, 3)
        along = np.zeros(len(seg), dtype=bool)
        for r0, r1 in rim[g]:  # an edge along a rim segment
            along |= (_to_segment(seg[:, 0], r0, r1) <= CONVEX_TOL_M) & (
                _to_segment(seg[:, 1], r0, r1) <= CONVEX_TOL_M
            )
        if not along.all():
            out[g] = seg[~along]
    return out


def _rim_planes(
    v: np.ndarray,
    e: np.ndarray,
    g: np.ndarray,
    simplices: np.ndarray,
    facet_group: np.ndarray,
    normals: np.ndarray,
) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """Per group, the outward planes through its polygon's rim edges (:attr:`Cover.rims`).

    Args:
        v: ``(V, 3)`` the vertices [m].
        e: ``(E, 2)`` the rim edges' vertex pairs, by group.
        g: ``(E,)`` their groups, ascending.
        simplices: ``(S, 3)`` the hull's triangles.
        facet_group: ``(S,)`` their groups.
        normals: ``(G, 3)`` the groups' unit normals.
    """
    groups = len(normals)
    centre = np.zeros((groups, 3))  # a point inside each polygon: its triangles' corners' mean
    np.add.at(centre, facet_group, v[simplices].mean(axis=1))
    centre /= np.bincount(facet_group, minlength=groups)[:, None]
    a = v[e[:, 0]]
    m = np.cross(v[e[:, 1]] - a, normals[g])
    m /= np.linalg.norm(m, axis=1)[:, None]
    c = -np.einsum("ij,ij->i", m, a)
    inward = np.einsum("ij,ij->i", m, centre[g]) + c > 0.0
    m[inward], c[inward] = -m[inward], -c[inward]
    cuts = np.searchsorted(g, np.arange(1, groups))
    return tuple(zip(np.split(m, cuts), np.split(c, cuts), strict=True))


def _to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(N,)`` distances of points ``p`` ``(N, 3)`` to the segment ``a``-``b``."""
    ab = b - a
    t = np.clip((p - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _grid(
    v: np.ndarray, mine: np.ndarray, cuts: np.ndarray, n: np.ndarray, rim: np.ndarray, cell: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A cut facet's grid: ``(A, b, status)`` (see :attr:`Cover.grids`)."""
    corners = rim.reshape(-1, 3)
    longest = rim[np.argmax(np.linalg.norm(rim[:, 1] - rim[:, 0], axis=1))]
    u = longest[1] - longest[0]
    u = u - (u @ n) * n
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    uv = np.stack([corners @ u, corners @ w], axis=1)
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    size = max(cell, float((hi - lo).max()) / 4096.0, 1e-9)
    shape = np.maximum(np.ceil((hi - lo) / size).astype(np.int64), 1)
    clean = np.ones(tuple(shape), dtype=bool)
    c2 = np.stack([cuts @ u, cuts @ w], axis=2) - lo  # (C, 2 ends, 2)
    pad = 2.0 * CONVEX_TOL_M
    near = _cells_near(c2, size, shape, pad)
    clean[near[:, 0], near[:, 1]] = False
    status = clean & _centres_covered(v, mine, u, w, lo, size, shape)
    return np.stack([u, w]) / size, lo / size, status


def _cells_near(seg: np.ndarray, size: float, shape: np.ndarray, pad: float) -> np.ndarray:
    """``(N, 2)`` cells (of side ``size``) holding every one within ``pad`` of a 2-D segment ``seg`` ``(C, 2, 2)``.

    Column by column along each segment's longer axis: the cells of a column within ``pad`` of
    the segment are among those within ``pad`` (in each axis) of its part over the column
    widened by ``pad``; a few cells a column, so the work is the segments' length in cells (a
    box of cells a long diagonal cut spans, tested cell by cell, cost 20-50 s for a face of
    thousands of fanned slivers).
    """
    steep = np.abs(seg[:, 1, 1] - seg[:, 0, 1]) > np.abs(seg[:, 1, 0] - seg[:, 0, 0])
    s = np.where(steep[:, None, None], seg[:, :, ::-1], seg) / size  # longer axis first, cells
    lim = np.where(steep[:, None], shape[::-1], shape)  # (C, 2) the grid in that order
    p = pad / size
    a, b = s[:, 0], s[:, 1]
    x_lo, x_hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    i0 = np.clip(np.floor(x_lo - p), 0, lim[:, 0] - 1).astype(np.int64)
    i1 = np.clip(np.floor(x_hi + p), 0, lim[:, 0] - 1).astype(np.int64)
    c, i = _ranges(i0, i1)
    xa, xb = np.maximum(i - p, x_lo[c]), np.minimum(i + 1 + p, x_hi[c])
    dx = b[c, 0] - a[c, 0]
    slope = np.where(dx != 0.0, (b[c, 1] - a[c, 1]) / np.where(dx != 0.0, dx, 1.0), 0.0)
    ya, yb = a[c, 1] + slope * (xa - a[c, 0]), a[c, 1] + slope * (xb - a[c, 0])
    ya, yb = np.where(dx != 0.0, ya, a[c, 1]), np.where(dx != 0.0, yb, b[c, 1])  # a point
    j0 = np.clip(np.floor(np.minimum(ya, yb) - p), 0, lim[c, 1] - 1).astype(np.int64)
    j1 = np.clip(np.floor(np.maximum(ya, yb) + p), 0, lim[c, 1] - 1).astype(np.int64)
    k, j = _ranges(j0, j1)
    cells = np.stack([i[k], j], axis=1)
    return np.where(steep[c[k]][:, None], cells[:, ::-1], cells)


def _ranges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(row, value)``: each ``lo[r]..hi[r]`` (inclusive, ``hi >= lo``) spelt out, with its row."""
    count = hi - lo + 1
    row = np.repeat(np.arange(len(lo)), count)
    return row, lo[row] + np.arange(len(row)) - np.repeat(np.cumsum(count) - count, count)


def _centres_covered(
    v: np.ndarray,
    mine: np.ndarray,
    u: np.ndarray,
    w: np.ndarray,
    lo: np.ndarray,
    size: float,
    shape: np.ndarray,
) -> np.ndarray:
    """``(nu, nv)`` whether each cell's centre lies in one of the triangles ``mine`` (projected).

    Column by column of centres across each triangle: the centres of a column within it are
    those between where the column's line enters and leaves it, so the work is the centres
    covered (each triangle's box of centres, tested one by one, cost 30 s and 11 GB for a face
    of thousands of slivers fanned from one corner).
    """
    tri = (np.stack([v[mine] @ u, v[mine] @ w], axis=2) - lo) / size - 0.5  # centres at integers
    x, y = tri[:, :, 0], tri[:, :, 1]  # (T, 3)
    i0 = np.clip(np.ceil(x.min(axis=1)), 0, shape[0]).astype(np.int64)
    i1 = np.clip(np.floor(x.max(axis=1)), -1, shape[0] - 1).astype(np.int64)
    some = np.flatnonzero(i1 >= i0)
    t, i = _ranges(i0[some], i1[some])
    t = some[t]  # one row per (triangle, column of centres it spans)
    X = i.astype(float)
    low, high = np.full(len(t), np.inf), np.full(len(t), -np.inf)
    for k in range(3):  # where the column's line meets each edge
        px, py, qx, qy = x[t, k], y[t, k], x[t, (k + 1) % 3], y[t, (k + 1) % 3]
        dx = qx - px
        meets = (np.minimum(px, qx) <= X) & (X <= np.maximum(px, qx))
        s = np.clip((X - px) / np.where(dx != 0.0, dx, 1.0), 0.0, 1.0)
        at = py + s * (qy - py)
        a = np.where(dx != 0.0, at, np.minimum(py, qy))  # an edge along the line: both ends
        b = np.where(dx != 0.0, at, np.maximum(py, qy))
        low = np.where(meets, np.minimum(low, a), low)
        high = np.where(meets, np.maximum(high, b), high)
    eps = 1e-9
    j0 = np.clip(np.ceil(low - eps), 0, shape[1]).astype(np.int64)
    j1 = np.clip(np.floor(high + eps), -1, shape[1] - 1).astype(np.int64)
    some = np.flatnonzero(j1 >= j0)
    r, j = _ranges(j0[some], j1[some])
    covered = np.zeros(tuple(shape), dtype=bool)
    covered[i[some[r]], j] = True
    return covered


def core_gap(
    core: SweptCore,
    M_part: Any,
    cover: Cover,
    M_mesh: Any,
    moving: bool,
    request: Any,
    result: Any,
) -> float | None:
    """A part overlapping a mesh's hull: its figure through its core, as the tree would give it.

    :func:`~weldopt.planning.cell.swept.swept_gap`'s figure without the tree, where the cover
    decides it: the core's distance to the hull less the radius where the core is outside the
    hull and its nearest point there is on the mesh (the core's distance to the mesh is then
    the same); minus the radius where the core crosses the hull's boundary at a point on the
    mesh (the core then meets the mesh). ``None`` elsewhere (a core inside the hull, or
    meeting it off the mesh): the tree decides.

    Args:
        core: The part's core.
        M_part: The part's placement (Pinocchio ``SE3``, world).
        cover: The mesh's cover, in the world (``moving`` false) or its own frame.
        M_mesh: The mesh's placement (``SE3``, world).
        moving: Whether the cover is in the mesh's frame (a mesh the positioner moves).
        request: A coal ``DistanceRequest``.
        result: A coal ``DistanceResult`` (cleared here).
    """
    d = core_distance(core, M_part, cover.shape, M_mesh, request, result)
    if d > 1e-12:  # the core outside the hull
        p = result.getNearestPoint2()
        on = cover.covers(M_mesh.actInv(p) if moving else p)
        return d - core.radius if on else None
    if core.half <= 0.0:  # a sphere's centre in the hull
        return None
    ends = [M_part.act(np.array([0.0, 0.0, z])) for z in (-core.half, core.half)]
    if moving:
        ends = [M_mesh.actInv(e) for e in ends]
    a, b = ends
    ha = cover.normals @ a + cover.offsets
    hb = cover.normals @ b + cover.offsets
    enter = ha > 0.0  # the planes the segment enters the hull through (a outside them)
    leave = hb > 0.0  # and leaves it through
    if np.any(enter & leave):  # wholly outside one of them (the core only grazes the hull)
        return None
    step = ha - hb  # nonzero on both kinds
    t0 = float((ha[enter] / step[enter]).max()) if enter.any() else 0.0
    t1 = float((ha[leave] / step[leave]).min()) if leave.any() else 1.0
    if t0 > t1:
        return None
    crossings = ([t0] if enter.any() else []) + ([t1] if leave.any() else [])
    for t in crossings:  # a point of the hull's boundary on the core
        if cover.covers(a + t * (b - a)):
            return -core.radius
    return None
