"""A closed convex mesh gets its convex hull, not a tree (issue 27 item 2: a dense fixture near the path).

References: shapes whose convexity is known by construction (trimesh's boxes, spheres, cylinders
and a torus, and the same altered by hand: a dent, a shallow sag, flipped faces, a doubled
shell), trimesh's volumes, the same fixture as a coal ``Box`` primitive (hand geometry: its
distances are the box's), coal's distance to the mesh's own tree, and finite differences.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from _shelf import (
    SHELF,
    assert_same_plans,
    fd_gradient,
    near_shelf,
    shelf_body,
    shelf_jobs,
    shelf_mesh,
)
from scipy.spatial import ConvexHull

from weldopt import load_robot
from weldopt.planning.cell import convex
from weldopt.planning.cell.bodies import Cell
from weldopt.planning.cell.collision import build_collision_model
from weldopt.planning.cell.convex import CONVEX_TOL_M, convex_hull


def _unit(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    n = np.cross(v[f][:, 1] - v[f][:, 0], v[f][:, 2] - v[f][:, 0])
    return n / np.linalg.norm(n, axis=1)[:, None]


@pytest.mark.parametrize(
    "mesh",
    [
        shelf_mesh(6),
        trimesh.creation.icosphere(subdivisions=4, radius=0.3),
        trimesh.creation.cylinder(0.05, 0.3, sections=128),
        trimesh.creation.capsule(0.3, 0.05, count=[32, 32]),
    ],
    ids=["subdivided box", "icosphere", "cylinder", "capsule"],
)
def test_a_convex_mesh_is_its_hull(mesh: trimesh.Trimesh) -> None:
    hull = convex_hull(mesh.vertices, mesh.faces)
    assert hull is not None
    points, triangles = hull
    h = trimesh.Trimesh(points, triangles, process=False)
    assert h.is_watertight and np.isclose(h.volume, mesh.volume, rtol=1e-9)  # outward: +volume
    assert set(map(tuple, points)) <= set(map(tuple, np.asarray(mesh.vertices)))
    # inward-wound faces are the same solid
    assert convex_hull(mesh.vertices, np.asarray(mesh.faces)[:, ::-1]) is not None


def test_a_subdivided_box_s_hull_is_its_eight_corners() -> None:
    m = shelf_mesh(7)
    hull = convex_hull(m.vertices, m.faces)
    assert hull is not None
    points, triangles = hull
    half = np.array(SHELF[1]) / 2.0
    assert len(points) == 8 and len(triangles) == 12
    assert np.allclose(np.abs(points), half)
    shape = convex.convex_shape(points, triangles)  # coal's, with its bounding box
    assert shape.num_points == 8 and shape.num_polygons == 12
    assert np.allclose(shape.aabb_local.min_, -half) and np.allclose(shape.aabb_local.max_, half)
    # float32 coordinates (a binary STL) off the origin: still its box, within the tolerance
    m = shelf_mesh(5)
    v = (np.asarray(m.vertices) + SHELF[0]).astype(np.float32).astype(float)
    assert convex_hull(v, m.faces) is not None


def test_non_convex_and_odd_meshes_keep_their_tree() -> None:
    torus = trimesh.creation.torus(0.3, 0.05)
    assert convex_hull(torus.vertices, torus.faces) is None
    m = shelf_mesh(5)
    v, f = np.array(m.vertices), np.asarray(m.faces)
    top = np.isclose(v[:, 2], SHELF[1][2] / 2.0)
    dent = v.copy()
    dent[np.argmin(np.linalg.norm(v - [0.0, 0.0, SHELF[1][2] / 2.0], axis=1)), 2] -= 1e-4
    assert convex_hull(dent, f) is None  # step 1: a concave edge
    # a sag 10 µm deep over the whole top: every edge convex to the tolerance (step 1 passes),
    # but the top's triangles off the hull's facet plane (step 2)
    sag = v.copy()
    x, y = v[top, 0] / (SHELF[1][0] / 2.0), v[top, 1] / (SHELF[1][1] / 2.0)
    sag[top, 2] -= 1e-5 * (1.0 - x**2) * (1.0 - y**2)
    assert convex._edges_convex(sag, f, _unit(sag, f))
    assert not convex._on_facets(sag[f], _unit(sag, f), ConvexHull(sag).equations)
    assert convex_hull(sag, f) is None
    # a sag within the tolerance is the box: the hull's distances at most 1 µm below the mesh's
    fine = v.copy()
    fine[top, 2] -= 0.5 * CONVEX_TOL_M * (1.0 - x**2) * (1.0 - y**2)
    assert convex_hull(fine, f) is not None
    # two coincident shells: every triangle on the hull (steps 1, 2 pass), but the parity
    # solid is empty (each point inside crosses two faces): the volume test (step 3)
    b = trimesh.creation.box(extents=SHELF[1])
    v2 = np.vstack([b.vertices, b.vertices])
    f2 = np.vstack([b.faces, b.faces + len(b.vertices)])
    assert convex._edges_convex(v2, f2, _unit(v2, f2))
    assert convex._on_facets(v2[f2], _unit(v2, f2), ConvexHull(v2).equations)
    assert convex_hull(v2, f2) is None
    flipped = f.copy()
    flipped[:10] = flipped[:10, ::-1]  # inconsistent winding
    assert convex_hull(v, flipped) is None
    flat = np.c_[np.random.default_rng(0).random((20, 2)), np.zeros(20)]
    assert convex_hull(flat, np.array([[0, 1, 2], [0, 2, 1], [3, 4, 5], [3, 5, 4]])) is None
    assert convex_hull(np.full_like(v, np.nan), f) is None
    sliver = f.copy()
    sliver[0] = [f[0, 0], f[0, 0], f[0, 1]]  # a degenerate triangle
    assert convex_hull(v, sliver) is None


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


def test_the_hull_gives_the_box_s_distances(robot) -> None:  # type: ignore[no-untyped-def]
    q = near_shelf(robot, 60)
    box = build_collision_model(robot, Cell(bodies=(shelf_body(),)))
    mesh = build_collision_model(robot, Cell(bodies=(shelf_body(shelf_mesh(5)),)))
    d_box, d_mesh = box.distances(q), mesh.distances(q)
    assert mesh.mesh_trees == ("shelf",) and mesh.mesh_hulls == ("shelf",)
    body = mesh.pairs[:, 1] >= 0
    near = d_box[:, body] < 0.1 + box.margin
    assert near.sum() > 100 and (d_box[:, body] <= 0.0).sum() > 5  # apart and overlapping
    apart = near & (d_box[:, body] > 0.0)
    assert np.allclose(d_mesh[:, body][apart], d_box[:, body][apart], atol=1e-8)
    assert np.all(d_mesh[:, body][near & ~apart] <= 0.0)  # a collision stays one
    assert np.array_equal(d_mesh[:, ~body], d_box[:, ~body])  # the arm's own pairs
    # the gradients: the box's where apart, and finite differences of the distances
    _, G = mesh.distance_gradients(q)
    _, G_box = box.distance_gradients(q)
    rows, cols = np.nonzero(apart)
    pairs = np.flatnonzero(body)[cols]
    assert np.allclose(G[rows, pairs], G_box[rows, pairs], atol=1e-6)
    k, p = rows[0], pairs[0]
    assert np.allclose(G[k, p], fd_gradient(mesh, q[k], p), atol=1e-5)


def test_the_hull_is_a_lower_bound_of_the_tree_and_a_surface_keeps_its_tree(robot) -> None:  # type: ignore[no-untyped-def]
    q = near_shelf(robot, 30)
    mesh = build_collision_model(robot, Cell(bodies=(shelf_body(shelf_mesh(5)),)))
    surface = build_collision_model(robot, Cell(bodies=(shelf_body(shelf_mesh(5), solid=False),)))
    d, d_tree = mesh.distances(q), surface.distances(q)  # the surface: coal on the tree
    assert surface.mesh_trees == ("shelf",) and surface.mesh_hulls == ()
    assert surface.mesh_bodies == (("shelf", "surface", 12288),)
    apart = d_tree > 0.0
    assert np.all(d[apart] <= d_tree[apart] + 1e-9)
    assert np.allclose(d[apart], d_tree[apart], atol=CONVEX_TOL_M)


def test_a_job_with_the_shelf_a_convex_mesh_plans_as_with_theshelf_mesh(tmp_path: Path) -> None:
    from weldopt.runs.plan import plan_task
    from weldopt.taskfile import load_task

    box, mesh = shelf_jobs(tmp_path, shelf_mesh(4))  # 3,072 triangles
    plan_box, plan_mesh = plan_task(load_task(box)), plan_task(load_task(mesh))
    assert plan_mesh.report["collision"]["mesh_bodies"] == [
        {"name": "shelf", "kind": "solid", "triangles": 3072}
    ]
    assert_same_plans(plan_box, plan_mesh, 1e-6, 1e-8)
