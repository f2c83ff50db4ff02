"""A closed mesh is a solid: is a point inside it? And the ceilings on triangles.

A mesh body is a *solid* when its triangles close a volume (trimesh's ``is_watertight``: every
edge shared by exactly two triangles, after merging coincident vertices); a robot part inside
it is then a collision, though its distance to the surface is positive. An open mesh (a
sheet, a shell with a hole) is a *surface*: only the distance to its triangles counts.

**Containment** (:meth:`MeshSolid.contains`) is a ray parity test written here (no ray engine
needed): a point is inside when a ray from it crosses the triangles an odd number of times.
Three rays vote, along the axes of a fixed, generic rotation :data:`RAY_FRAME` of the body
frame (not the body's own axes: a robot part centred on a symmetry line of a subdivided box
would send an axis-aligned ray exactly through its edges, where a crossing counts twice or not
at all; a generic ray meets an edge or vertex only for points on a set of measure zero, and two
of three rays would have to). Only the triangles whose projection's bounding box holds the point are tested
exactly, and a point outside the mesh's bounding box is outside at once: a part away from a
large mesh costs a few comparisons.

**Ceilings** (checked before any tree is built): :data:`MAX_MESH_TRIANGLES` per mesh and
:data:`MAX_CELL_TRIANGLES` in all, the figure in the error, naming the body or file.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from weldopt.errors import InputError

__all__ = [
    "MAX_MESH_TRIANGLES",
    "MAX_CELL_TRIANGLES",
    "MeshSolid",
    "SolidPairs",
    "Insides",
    "solid_pairs",
    "is_closed",
    "merge_vertices",
    "check_mesh_triangles",
    "check_cell_triangles",
]


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation about ``axis`` by ``angle`` [rad]."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


RAY_FRAME = _rotation(np.array([1.0, 2.0, 3.0]), 0.7137).T
"""Rows: the three ray directions [body frame] (a rotation about a generic axis)."""

MAX_MESH_TRIANGLES = 2_000_000
"""Most triangles of one mesh body (a 100 MB binary STL)."""
MAX_CELL_TRIANGLES = 4_000_000
"""Most triangles of every mesh body of a cell together."""


def check_mesh_triangles(n: int, what: str) -> None:
    """Refuse a mesh of more than :data:`MAX_MESH_TRIANGLES` triangles (``what`` names it)."""
    if n > MAX_MESH_TRIANGLES:
        raise InputError(
            f"{what} has {n:,} triangles, more than the ceiling of {MAX_MESH_TRIANGLES:,} "
            "(MAX_MESH_TRIANGLES); simplify the mesh"
        )


def check_cell_triangles(counts: dict[str, int]) -> None:
    """Refuse mesh bodies of more than :data:`MAX_CELL_TRIANGLES` triangles in all.

    Args:
        counts: Each mesh body's name -> its triangles.
    """
    for name, n in counts.items():
        check_mesh_triangles(n, f"mesh body {name!r}")
    total = sum(counts.values())
    if total > MAX_CELL_TRIANGLES:
        big = ", ".join(f"{k!r} {v:,}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
        raise InputError(
            f"the cell's mesh bodies have {total:,} triangles in all ({big}), more than the "
            f"ceiling of {MAX_CELL_TRIANGLES:,} (MAX_CELL_TRIANGLES); simplify the meshes"
        )


MERGE_DIGITS = 8
"""Vertices merge when their coordinates rounded to this many decimals [m] agree (trimesh's
``tol.merge`` = 1e-8: :func:`merge_vertices` and :func:`is_closed` decide as trimesh does)."""

_MIX = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9], dtype=np.uint64)


def _distinct_rows(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of ``key`` ``(n, 3)`` int64 in the order they first occur.

    Returns:
        ``(first, inverse)``: ``first`` ``(u,)`` the index of each distinct row's first
        occurrence, in increasing order; ``inverse`` ``(n,)`` each row's position in ``first``
        (``key[first][inverse] == key``). What trimesh's ``unique_rows(keep_order=True)``
        returns, by a hash of each row sorted stably (each run of equal hashes in increasing
        index, so its head is the first occurrence), every row then compared with its run's
        head: were two different rows to share a hash, trimesh's own function answers.
    """
    n = len(key)
    k = key.view(np.uint64)
    h = k[:, 0] * _MIX[0]  # wraps modulo 2**64: a hash of the row
    h += k[:, 1] * _MIX[1]
    h += k[:, 2] * _MIX[2]
    h ^= h >> np.uint64(29)
    order = np.argsort(h, kind="stable")
    hs = h[order]
    start = np.empty(n, dtype=bool)
    start[:1] = True
    np.not_equal(hs[1:], hs[:-1], out=start[1:])
    run = np.cumsum(start) - 1  # each sorted row's run
    heads = order[start]  # the first occurrence of each run
    rank = np.argsort(heads)  # the runs in order of first occurrence
    position = np.empty(len(heads), dtype=np.int64)
    position[rank] = np.arange(len(heads))
    inverse = np.empty(n, dtype=np.int64)
    inverse[order] = position[run]
    first = heads[rank]
    if not np.array_equal(key[first][inverse], key):  # two rows share a hash: the exact way
        from trimesh.grouping import unique_rows

        first, inverse = unique_rows(key, keep_order=True)
        return np.asarray(first, dtype=np.int64), np.asarray(inverse, dtype=np.int64)
    return first, inverse


def merge_key(vertices: np.ndarray) -> np.ndarray:
    """``(V, 3)`` int64: the vertices on the merge grid (trimesh's ``merge_vertices`` key)."""
    return np.round(np.asarray(vertices, dtype=float) * float(10**MERGE_DIGITS)).astype(np.int64)


def merge_vertices(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge coincident vertices as trimesh's ``process=True`` does (every vertex used).

    Args:
        vertices: ``(n, 3)`` finite [m], e.g. the three corners of each triangle in turn.

    Returns:
        ``(merged (V, 3), inverse (n,))``: each group of vertices equal on the merge grid
        (:data:`MERGE_DIGITS`) kept as its first member, in the order the groups first occur
        (trimesh's order), and each input vertex's index in ``merged``.
    """
    v = np.asarray(vertices, dtype=float)
    first, inverse = _distinct_rows(merge_key(v))
    return v[first], inverse


def is_closed(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether the triangles close a volume: trimesh's ``is_watertight`` after its vertex merge.

    Every edge of the triangles, its vertices merged on the grid of :data:`MERGE_DIGITS`,
    shared by exactly two triangles (counted in numpy: the sorted edge keys come in pairs);
    a mesh this cannot take as it is (non-finite vertices, indices out of range, no triangles)
    is decided by trimesh itself.
    """
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces)
    usable = (
        v.ndim == 2
        and v.shape[1] == 3
        and f.ndim == 2
        and f.shape[1] == 3
        and len(f) > 0
        and f.dtype.kind in "iu"
        and bool(np.isfinite(v).all())
    )
    if usable:
        f = f.astype(np.int64, copy=False)
        usable = int(f.min()) >= 0 and int(f.max()) < len(v)
    if not usable:
        import trimesh

        return bool(trimesh.Trimesh(v, f, process=True).is_watertight)
    used = np.zeros(len(v), dtype=bool)
    used[f] = True
    group = np.zeros(len(v), dtype=np.int64)  # unused vertices: never in an edge
    group[used] = _distinct_rows(merge_key(v[used]))[1]
    g = group[f]
    a, b = g.ravel(), g[:, [1, 2, 0]].ravel()  # the edges (0, 1), (1, 2), (2, 0) of each
    edges = np.minimum(a, b) * (int(group.max()) + 1) + np.maximum(a, b)
    edges.sort()
    if len(edges) % 2:  # an odd number of edges cannot pair up
        return False
    return bool(np.all(edges[0::2] == edges[1::2]) and np.all(edges[1:-1:2] != edges[2::2]))


@dataclass(frozen=True)
class MeshSolid:
    """A closed mesh, for containment tests in its body frame (its triangles gathered when first asked).

    Attributes:
        vertices: ``(V, 3)`` [m, body frame].
        faces: ``(F, 3)`` vertex indices.
    """

    vertices: np.ndarray
    faces: np.ndarray

    @staticmethod
    def of(vertices: np.ndarray, faces: np.ndarray) -> MeshSolid:
        """The solid of a closed mesh (``vertices (V, 3)``, ``faces (F, 3)``)."""
        return MeshSolid(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64))

    @cached_property
    def triangles(self) -> np.ndarray:
        """``(F, 3, 3)`` the corners [m] in the body frame rotated by :data:`RAY_FRAME`."""
        return (self.vertices @ RAY_FRAME.T)[self.faces]

    @cached_property
    def lower(self) -> np.ndarray:
        """``(3,)`` the lower corner of the triangles' bounding box (rotated) [m]."""
        return (self.vertices @ RAY_FRAME.T).min(axis=0)

    @cached_property
    def upper(self) -> np.ndarray:
        """``(3,)`` its upper corner [m]."""
        return (self.vertices @ RAY_FRAME.T).max(axis=0)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """``(K,)`` whether each point ``(K, 3)`` [m, body frame] is inside (see the module)."""
        p = np.atleast_2d(np.asarray(points, dtype=float)) @ RAY_FRAME.T
        out = np.zeros(len(p), dtype=bool)
        box = np.all((p >= self.lower) & (p <= self.upper), axis=1)
        for k in np.flatnonzero(box):
            votes = sum(self._odd_crossings(p[k], axis) for axis in range(3))
            out[k] = votes >= 2
        return out

    def _odd_crossings(self, point: np.ndarray, axis: int) -> bool:
        """Whether the ray from ``point`` along ray direction ``axis`` crosses an odd number of triangles."""
        u, v = (axis + 1) % 3, (axis + 2) % 3
        tri = self.triangles
        tu, tv = tri[:, :, u], tri[:, :, v]
        pu, pv = point[u], point[v]
        near = (tu.min(axis=1) <= pu) & (tu.max(axis=1) >= pu)
        near &= (tv.min(axis=1) <= pv) & (tv.max(axis=1) >= pv)
        t = tri[near]
        if len(t) == 0:
            return False
        a, b, c = t[:, 0], t[:, 1], t[:, 2]

        def cross2(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:  # orientation of (p0, p1, point)
            return (p1[:, u] - p0[:, u]) * (pv - p0[:, v]) - (p1[:, v] - p0[:, v]) * (pu - p0[:, u])

        s0, s1, s2 = cross2(a, b), cross2(b, c), cross2(c, a)
        inside = ((s0 > 0) & (s1 > 0) & (s2 > 0)) | ((s0 < 0) & (s1 < 0) & (s2 < 0))
        if not inside.any():
            return False
        a, b, c = a[inside], b[inside], c[inside]
        w0, w1, w2 = s1[inside], s2[inside], s0[inside]  # barycentric weights of a, b, c
        height = (w0 * a[:, axis] + w1 * b[:, axis] + w2 * c[:, axis]) / (w0 + w1 + w2)
        return bool(np.count_nonzero(height > point[axis]) % 2)


@dataclass(frozen=True)
class SolidPairs:
    """A closed mesh body and the pairs of robot parts checked against it.

    Attributes:
        body: The body's geometry object index.
        parts: ``(P,)`` the parts' geometry object indices.
        pairs: ``(P,)`` the pairs' indices (:attr:`CollisionModel.pairs` rows).
        solid: Its triangles for the containment test.
    """

    body: int
    parts: np.ndarray
    pairs: np.ndarray
    solid: MeshSolid


def solid_pairs(
    n_parts: int, bodies: list[Any], names: list[str], pairs: list[tuple[int, int]]
) -> tuple[tuple[SolidPairs, ...], tuple[tuple[str, str, int], ...]]:
    """The closed meshes among a collision model's bodies and their pairs with robot parts.

    Args:
        n_parts: The robot parts (geometry objects ``0 .. n_parts - 1``; body ``j`` is object
            ``n_parts + j``).
        bodies: The bodies in the model's order (fixed, then moving: a body or an axis shape).
        names: Their names.
        pairs: The model's pairs ``(part or -1 - moving body, body or -1 - part)``.

    Returns:
        The solids' pairs, and ``(name, "solid" | "surface", triangles)`` of every mesh body.
    """
    out, meshes = [], []
    for j, b in enumerate(bodies):
        vertices, faces = getattr(b, "vertices", None), getattr(b, "faces", None)
        if getattr(b, "kind", "") != "mesh" or vertices is None or faces is None:
            continue
        given = getattr(b, "solid", None)
        solid = bool(given) if given is not None else is_closed(vertices, faces)
        meshes.append((names[j], "solid" if solid else "surface", len(faces)))
        if not solid:
            continue
        rows = [p for p, (a, c) in enumerate(pairs) if a >= 0 and c == j]
        out.append(
            SolidPairs(
                body=n_parts + j,
                parts=np.array([pairs[p][0] for p in rows], dtype=int),
                pairs=np.array(rows, dtype=int),
                solid=MeshSolid.of(vertices, faces),
            )
        )
    return tuple(out), tuple(meshes)


class Insides:
    """The robot parts inside closed meshes, collected sample by sample, their distances negated.

    A part can be inside a solid only where it overlaps the solid's proxy (its bounding box, or
    once its tree is built its convex hull: the proxy's distance <= 0,
    :mod:`weldopt.planning.cell.mesh_cull`) and not its surface (its distance > 0): only those
    part centres are tested.
    """

    def __init__(self, solids: tuple[SolidPairs, ...], mesh_pairs: list[int]) -> None:
        slot = {p: c for c, p in enumerate(mesh_pairs)}
        self.solids = solids
        self.members = [
            [(g, p, slot[p]) for g, p in zip(sp.parts.tolist(), sp.pairs.tolist(), strict=True)]
            for sp in solids
        ]
        self.found: list[list[tuple[int, int, np.ndarray]]] = [[] for _ in solids]

    def collect(self, k: int, row: list[float], lbs: list[float], oMg: Any) -> None:
        """Note sample ``k``'s candidates (``row``: its distances, ``lbs``: the proxies')."""
        for sp, mem, hits in zip(self.solids, self.members, self.found, strict=True):
            for g, p, c in mem:
                if lbs[c] <= 0.0 and row[p] > 0.0:  # the part centre in the body frame
                    M = oMg[sp.body]
                    hits.append((k, p, M.rotation.T @ (oMg[g].translation - M.translation)))

    def apply(self, out: np.ndarray) -> None:
        """Negate the distances ``out`` ``(K, P)`` of the parts found inside."""
        for sp, hits in zip(self.solids, self.found, strict=True):
            if hits:
                inside = sp.solid.contains(np.array([h[2] for h in hits]))
                for (k, p, _), yes in zip(hits, inside.tolist(), strict=True):
                    out[k, p] = -out[k, p] if yes else out[k, p]
