"""A capsule's distance to a mesh as its segment's, less its radius: coal's pruning tree pair.

coal 3.0.3 computes a primitive against a mesh's tree (``BVHModelOBBRSS``) without pruning
the tree much: a capsule 1 mm from a dense face of the 196,608-triangle shelf costs 7-15 ms,
a sphere 1.2 ms, about what every triangle costs. Between two trees, coal's traversal prunes
by the bounding volumes' distances (its RSS half: PQP's method), and a capsule is the points
within its radius of a segment: so its distance to the mesh is the segment's, as a tree of
one degenerate triangle, less the radius. The same query then costs 0.2 ms, and the figure is
the same to 1e-16 m (measured; ``tests/test_mesh_swept.py`` checks it against coal's own
capsule-to-tree distance). A sphere is its centre, less its radius.

The witness point on the part is the segment's moved by the radius towards the mesh; the
normal is the direction from the segment's witness point to the mesh's (coal leaves a tree
pair's ``normal`` unset). A part overlapping the mesh (its core nearer than its radius) gets
minus its depth along that normal, ``d_core - radius``: how far the part must move out along it
(coal's own figure there is its overlap with the nearest triangles one by one). Where the core
itself touches or crosses the mesh the direction is not defined, and the pair is coal's on the
part's own shape (:func:`swept_distance` returns ``None``).

Hand-written: coal has no swept-sphere query of a tree; this is only its tree-to-tree distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "SweptCore",
    "SweptResult",
    "core_distance",
    "swept_core",
    "swept_distance",
    "swept_gap",
]


@dataclass(frozen=True)
class SweptCore:
    """A part's shape as a core and a radius: a capsule's segment, a sphere's centre.

    Attributes:
        tree: The core as a coal tree of one degenerate triangle, in the shape's frame.
        radius: [m].
        half: The segment's half length [m] along the shape's z axis (0 for a sphere).
    """

    tree: Any
    radius: float
    half: float = 0.0


@dataclass(frozen=True)
class SweptResult:
    """A part-to-mesh pair computed through the part's core, its sides in the pair's order.

    Attributes:
        min_distance: The signed distance [m]: the core's less the radius (negative: the
            part overlaps the mesh by that depth along ``normal``).
        point1: ``(3,)`` the nearest point on the pair's first side [m, world].
        point2: ``(3,)`` the nearest point on its second side [m, world].
        normal: ``(3,)`` the unit vector from the first side's core point towards the second
            side's (coal's convention).
    """

    min_distance: float
    point1: np.ndarray
    point2: np.ndarray
    normal: np.ndarray


def swept_core(shape: Any) -> SweptCore | None:
    """The core of a coal ``Capsule`` (along its z axis) or ``Sphere``; ``None`` for other shapes."""
    import coal

    if isinstance(shape, coal.Capsule):
        h = float(shape.halfLength)
        corners = np.array([[0.0, 0.0, -h], [0.0, 0.0, h], [0.0, 0.0, h]])
    elif isinstance(shape, coal.Sphere):
        h, corners = 0.0, np.zeros((3, 3))
    else:
        return None
    tree = coal.BVHModelOBBRSS()
    tree.beginModel(1, 3)
    tree.addVertices(corners)
    tree.addTriangles(np.array([[0, 1, 2]], dtype=np.int64))
    tree.endModel()
    return SweptCore(tree, float(shape.radius), h)


def swept_distance(
    core: SweptCore,
    M_part: Any,
    tree: Any,
    M_mesh: Any,
    request: Any,
    result: Any,
    part_first: bool = True,
) -> SweptResult | None:
    """The part's distance to a mesh's tree through its core, or ``None`` where the core touches it.

    Args:
        core: The part's core.
        M_part: The part's placement (Pinocchio ``SE3``, world).
        tree: The mesh's coal tree.
        M_mesh: The mesh's placement (``SE3``, world).
        request: A coal ``DistanceRequest``.
        result: A coal ``DistanceResult`` to compute into (cleared here).
        part_first: Whether the part is the pair's first side (else the mesh is).
    """
    d = core_distance(core, M_part, tree, M_mesh, request, result)
    if not d > 1e-12:  # the core touches or crosses the mesh (or no figure): coal on its shape
        return None
    a = result.getNearestPoint1()  # on the core
    b = result.getNearestPoint2()  # on the mesh
    v = b - a
    gap = math.sqrt(float(v @ v))
    if not gap > 1e-12:
        return None
    n = v / gap
    a = a + core.radius * n
    if part_first:
        return SweptResult(d - core.radius, a, b, n)
    return SweptResult(d - core.radius, b, a, -n)


def swept_gap(
    core: SweptCore, M_part: Any, tree: Any, M_mesh: Any, request: Any, result: Any
) -> float:
    """The part's signed distance to a mesh's tree through its core, the figure alone [m].

    The core's distance less the radius; where the core touches or crosses the mesh, minus
    the radius: the part then overlaps the mesh at least that deep (a move shorter than the
    radius leaves the point where the core meets the mesh within the radius of the moved
    core), and coal's own figure there (the part's shape against every triangle near it,
    unpruned) costs about a millisecond a pair on a 196,608-triangle mesh.

    Args: as :func:`swept_distance` (``part_first`` aside: the figure is the pair's).
    """
    d = core_distance(core, M_part, tree, M_mesh, request, result)
    return d - core.radius if d > 1e-12 else -core.radius


def core_distance(
    core: SweptCore, M_part: Any, shape: Any, M_shape: Any, request: Any, result: Any
) -> float:
    """Coal's distance [m] from the part's core to a shape (a tree, or a hull), into ``result``."""
    import coal

    result.clear()
    return float(
        coal.distance(
            core.tree,
            coal.Transform3s(M_part.rotation, M_part.translation),
            shape,
            coal.Transform3s(M_shape.rotation, M_shape.translation),
            request,
            result,
        )
    )
