"""The red team's cases for the mesh cover (issue 27 item 2): odd meshes, each against a reference.

References: coal's distance from a point to the mesh's own tree (is a point the cover takes as
on the mesh within the tolerance of it?), the same model with the cover (and the convex hull)
switched off, and coal's own refusal of a hull whose vertex has 255 neighbours or more.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from _shelf import near_shelf, point_to_mesh, shelf_body

from weldopt import load_robot
from weldopt.planning.cell import mesh_cull
from weldopt.planning.cell.bodies import Cell
from weldopt.planning.cell.collision import build_collision_model
from weldopt.planning.cell.convex import CONVEX_TOL_M, convex_hull, qhull
from weldopt.planning.cell.cover import mesh_cover
from weldopt.planning.cell.mesh_cull import mesh_tree


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


@pytest.mark.parametrize("sections", [256, 300])
def test_a_round_mesh_whose_hull_coal_refuses_keeps_its_tree(robot, sections: int) -> None:  # type: ignore[no-untyped-def]
    """A pipe's or a cylinder's cap of 256 sides: qhull fans it from one vertex (257 neighbours).

    coal's ``buildConvexRepresentation`` raised ``Too many neighbors`` (255 or more) inside
    the first near query, every query after it again (the mesh stayed pending).
    """
    pipe = trimesh.creation.annulus(r_min=0.04, r_max=0.05, height=0.3, sections=sections)
    cylinder = trimesh.creation.cylinder(0.05, 0.3, sections=sections)
    q = near_shelf(robot, 30)
    for mesh in (pipe, cylinder):
        T = np.eye(4)
        T[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # lying along y
        body = shelf_body(mesh)
        body = dataclasses.replace(body, T_0_body=body.T_0_body @ T)
        d = build_collision_model(robot, Cell(bodies=(body,))).distances(q)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(mesh_cull, "mesh_cover", lambda v, f: None)
            mp.setattr(mesh_cull, "convex_hull", lambda v, f: None)
            ref = build_collision_model(robot, Cell(bodies=(body,))).distances(q)
        assert np.allclose(d, ref, atol=1e-12) and (ref < 0.03).any()
    assert (
        qhull(np.asarray(pipe.vertices)) is None and mesh_cover(pipe.vertices, pipe.faces) is None
    )
    assert convex_hull(cylinder.vertices, cylinder.faces) is None


def test_a_pipe_of_fewer_sides_keeps_its_cover() -> None:
    pipe = trimesh.creation.annulus(r_min=0.04, r_max=0.05, height=0.3, sections=200)
    assert mesh_cover(pipe.vertices, pipe.faces) is not None


def _arc_sheet(n: int, radius: float, span: float, slot: int) -> tuple[np.ndarray, np.ndarray]:
    """An open sheet bent along an arc of ``n`` strips (``span`` [rad]), strip ``slot`` cut out."""
    phi = np.linspace(0.0, span, n + 1)
    ring = np.c_[radius * np.cos(phi), radius * np.sin(phi)]
    v = np.vstack([np.c_[ring, np.zeros(n + 1)], np.c_[ring, np.full(n + 1, 0.2)]])
    faces = [
        t for i in range(n) if i != slot for t in ([i, i + 1, n + 2 + i], [i, n + 2 + i, n + 1 + i])
    ]
    return v, np.array(faces)


def test_a_point_near_a_nearly_coplanar_facets_plane_is_not_taken_off_that_facet() -> None:
    """A sheet bent 1 mrad a strip, one strip cut out: the slot's hull facet is not on the mesh.

    Its points within ``ON_PLANE_M`` (0.1 µm) of the next strip's plane reach 0.1 mm from
    their shared edge: they were taken as on that strip (covered whole), 0.1 mm off the mesh
    (the hull's figure there that far below the mesh's, not within the tolerance).
    """
    v, f = _arc_sheet(100, 0.5, 0.1, 50)
    cover = mesh_cover(v, f)
    assert cover is not None
    tree = mesh_tree(v, f)
    a, b = v[50] + [0.0, 0.0, 0.1], v[51] + [0.0, 0.0, 0.1]  # across the slot, mid-height
    across = (b - a) / np.linalg.norm(b - a)
    for e in (1e-5, 3e-5, 1e-4):
        p = a + e * across
        assert point_to_mesh(tree, p) > 0.9 * e  # off the mesh
        assert not cover.covers(p) and not cover.covers(b - e * across)
    assert cover.covers(v[49] + [0.0, 0.0, 0.1] + 0.5 * (a - v[49] - [0.0, 0.0, 0.1]))
    rng = np.random.default_rng(2)  # and the hull's boundary at random: never off the mesh
    from scipy.spatial import ConvexHull

    hull = ConvexHull(v)
    tri = v[hull.simplices]
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    k = rng.choice(len(tri), 3000, p=area / area.sum())
    s, t = rng.random((2, 3000))
    flip = s + t > 1.0
    s[flip], t[flip] = 1.0 - s[flip], 1.0 - t[flip]
    points = tri[k, 0] + s[:, None] * (tri[k, 1] - tri[k, 0]) + t[:, None] * (tri[k, 2] - tri[k, 0])
    said = np.array([cover.covers(p) for p in points])
    gaps = np.array([point_to_mesh(tree, p) for p in points])
    assert said.sum() > 1000 and np.all(gaps[said] <= CONVEX_TOL_M)


def _fanned_box(slivers: int) -> tuple[np.ndarray, np.ndarray]:
    """A 1 m x 1 m x 0.1 m box whose top is ``slivers`` triangles fanned from one corner.

    Unmerged (each triangle its own corners, as an STL before the merge): every edge is a cut,
    the slivers' long edges crossing the top; one corner 1 mm down (not convex).
    """
    box = trimesh.creation.box(extents=[1.0, 1.0, 0.1])
    t = np.linspace(0.0, 1.0, slivers // 2 + 1)
    rim = np.r_[np.c_[np.full_like(t, 0.5), t - 0.5], np.c_[0.5 - t[1:], np.full_like(t[1:], 0.5)]]
    rim = np.c_[rim, np.full(len(rim), 0.05)]
    corner = np.broadcast_to([-0.5, -0.5, 0.05], (len(rim) - 1, 3))
    top = np.stack([corner, rim[:-1], rim[1:]], axis=1)
    rest = box.triangles[box.triangles_center[:, 2] < 0.049]
    v = np.concatenate([top, rest]).reshape(-1, 3)
    v[0, 2] -= 1e-3
    return v, np.arange(len(v)).reshape(-1, 3)


def test_a_face_of_long_fanned_slivers_gets_its_cover_in_bounded_memory() -> None:
    """Each sliver's box of grid cells was tested cell by cell (its centres, and its edges'
    cells): 1,500 slivers took 20 s and 3.4 GB; the work is now the cells they cover (the
    memory is the machine-independent sign of it: 33 MB)."""
    import tracemalloc

    v, f = _fanned_box(1500)
    tracemalloc.start()
    cover = mesh_cover(v, f)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert cover is not None and cover.whole == (-1,) * 6
    assert peak < 300e6
    tree = mesh_tree(v, f)
    rng = np.random.default_rng(5)
    points = rng.uniform(-0.5, 0.5, (800, 3)) * [1.0, 1.0, 0.1]
    points[:400, 2] = 0.05  # on the top (its cells all near a cut: none trusted)
    points[400:, 1] = -0.5  # on a side (two triangles)
    said = np.array([cover.covers(p) for p in points])
    gaps = np.array([point_to_mesh(tree, p) for p in points])
    assert said[400:].sum() > 300 and np.all(gaps[said] <= CONVEX_TOL_M)
