"""Red-team cases of the convex hull test (:mod:`weldopt.planning.cell.convex`).

References: hand geometry (an L-shaped closed sheet, its hull covering the L's inner corner)
and trimesh's volumes and closest points.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from weldopt.planning.cell.convex import CONVEX_TOL_M, convex_hull
from weldopt.planning.cell.solid import is_closed


def _pillow(thickness: float, n: int = 12, size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A closed L-shaped sheet ``size`` [m] across: its rim at ``z = 0``, inside at ``±thickness/2``.

    The L is the cells of an ``n × n`` grid within ``n // 4`` of two sides, each cell four
    triangles about its centre (so none is a sliver: each has a vertex off the rim).
    """
    w = max(2, n // 4)
    cells = {(i, j) for i in range(n) for j in range(n) if i < w or j < w}
    index: dict[tuple, int] = {}
    vertices: list[tuple[float, float, float]] = []

    def vertex(key: tuple, xyz: tuple[float, float, float]) -> int:
        if key not in index:
            index[key] = len(vertices)
            vertices.append(xyz)
        return index[key]

    def rim(a: int, b: int) -> bool:
        return any((a + da, b + db) not in cells for da in (-1, 0) for db in (-1, 0))

    faces = []
    for s in (1, -1):
        for i, j in sorted(cells):
            c = vertex(
                ("c", i, j, s), ((i + 0.5) * size / n, (j + 0.5) * size / n, s * thickness / 2)
            )
            ids = []
            for a, b in ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)):
                z = 0.0 if rim(a, b) else s * thickness / 2
                key = ("n", a, b) if rim(a, b) else ("n", a, b, s)
                ids.append(vertex(key, (a * size / n, b * size / n, z)))
            for k in range(4):
                tri = [ids[k], ids[(k + 1) % 4], c]
                faces.append(tri if s == 1 else tri[::-1])
    return np.array(vertices, dtype=float), np.array(faces)


def test_a_closed_sheet_thinner_than_the_tolerance_is_not_its_hull() -> None:
    # an L 1 m across and 0.1 µm thick: every triangle within the tolerance of the hull's
    # top or bottom facet (steps 1, 2) and its volume within 2 tol x area of the hull's
    # (step 3), but its hull covers the L's inner corner, half a metre from the sheet
    v, f = _pillow(0.1 * CONVEX_TOL_M)
    mesh = trimesh.Trimesh(v, f, process=False)
    assert mesh.is_watertight and is_closed(v, f) and mesh.volume > 0.0
    corner = np.array([[0.7, 0.7, 0.0]])
    assert trimesh.proximity.closest_point(mesh, corner)[1][0] > 0.4
    assert convex_hull(v, f) is None


def test_a_dense_convex_mesh_keeps_its_tree(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # coal's GJK walks a hull's vertex neighbours: 0.5-1.6 ms a pair for a 655,362-vertex
    # sphere even 1 m away (30-140 µs at 40,962 vertices), and qhull takes seconds for them,
    # where the capsules through their segments against the tree cost 0.05-0.2 ms: a convex mesh
    # whose hull has more than HULL_MAX_VERTICES keeps its tree (decided on a sample of its
    # vertices, before the whole qhull), exact near its box and a lower bound elsewhere; a small
    # hull (642 vertices) still makes the model compute its pairs as a primitive's.
    from weldopt import load_robot
    from weldopt.planning.cell import convex as convex_module
    from weldopt.planning.cell.bodies import Body, Cell
    from weldopt.planning.cell.collision import build_collision_model
    from weldopt.planning.cell.convex import HULL_MAX_VERTICES
    from weldopt.planning.cell.mesh_cull import MESH_CULL_M

    robot = load_robot("kuka_kr10r1420")
    T = np.eye(4)
    T[:3, 3] = [0.75, 0.0, 0.45]
    dense = trimesh.creation.icosphere(subdivisions=6, radius=0.15)  # 40,962 vertices
    assert len(dense.vertices) > HULL_MAX_VERTICES
    import scipy.spatial

    full_qhulls: list[int] = []
    original = scipy.spatial.ConvexHull

    class Counted(original):  # type: ignore[misc, valid-type]
        def __init__(self, points, *args, **kwargs):  # type: ignore[no-untyped-def]
            full_qhulls.append(len(points))
            super().__init__(points, *args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(scipy.spatial, "ConvexHull", Counted)
        assert convex_hull(dense.vertices, dense.faces) is None
    assert full_qhulls == [convex_module.HULL_SAMPLE]  # the sample only, not the whole mesh
    ball = Body("ball", "mesh", T, vertices=np.asarray(dense.vertices), faces=dense.faces)
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    rng = np.random.default_rng(5)
    q = np.asarray(robot.home, dtype=float) + rng.normal(0.0, 0.35, (200, 6))
    d = model.distances(q)
    assert model.mesh_trees == ("ball",) and model.mesh_hulls == ()
    assert model.cull is not None and not model.cull.settled
    exact = model.cull.exact_data()
    import pinocchio as pin

    P = len(model.pairs)
    ref = np.empty_like(d)  # every pair by coal on the capsules and the tree
    for k in range(len(q)):
        pin.computeDistances(model.pin_model, model.data, model.geom_model, exact, q[k])
        ref[k] = [r.min_distance for r in list(exact.distanceResults)[:P]]
    near = (ref < MESH_CULL_M) & (ref > 0.0)  # an overlap's depth: the core's (test_mesh_swept)
    assert 0 < near.sum() < near.size
    # a part inside the closed ball: minus its distance (hand geometry: its centre in the ball)
    assert np.allclose(np.abs(d[near]), ref[near], atol=1e-9)
    for k, p in np.argwhere(near & (d < 0.0)):
        pin.framesForwardKinematics(model.pin_model, model.data, q[k])
        pin.updateGeometryPlacements(model.pin_model, model.data, model.geom_model, exact)
        part = int(model.geom_model.collisionPairs[int(p)].first)
        assert np.linalg.norm(exact.oMg[part].translation - T[:3, 3]) < 0.15
    assert np.all(np.abs(d[ref > 0]) <= ref[ref > 0] + 1e-9)
    small = trimesh.creation.icosphere(subdivisions=3, radius=0.15)  # 642 vertices
    ball = Body("ball", "mesh", T, vertices=np.asarray(small.vertices), faces=small.faces)
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    model.distances(q)
    assert model.mesh_hulls == ("ball",) and model.cull is not None and model.cull.settled


def test_an_interrupted_hull_leaves_the_mesh_to_build_again(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # Ctrl-C (or any error) while a mesh's hull is tested (seconds for a dense mesh): a model
    # kept after it (a notebook) builds that mesh again at its next query, and computes what
    # a fresh model does (it used to loop forever, the mesh neither pending nor built)
    from weldopt import load_robot
    from weldopt.planning.cell import mesh_cull
    from weldopt.planning.cell.bodies import Body, Cell
    from weldopt.planning.cell.collision import build_collision_model

    robot = load_robot("kuka_kr10r1420")
    T = np.eye(4)
    T[:3, 3] = [0.75, 0.0, 0.45]
    m = trimesh.creation.icosphere(subdivisions=3, radius=0.15)
    ball = Body("ball", "mesh", T, vertices=np.asarray(m.vertices), faces=m.faces)
    q = np.asarray(robot.home, dtype=float) + np.random.default_rng(5).normal(0.0, 0.35, (60, 6))
    fresh = build_collision_model(robot, Cell(bodies=(ball,))).distances(q)
    model = build_collision_model(robot, Cell(bodies=(ball,)))

    def interrupted(vertices: np.ndarray, faces: np.ndarray) -> None:
        raise KeyboardInterrupt

    with monkeypatch.context() as patch:
        patch.setattr(mesh_cull, "convex_hull", interrupted)
        with pytest.raises(KeyboardInterrupt):
            model.distances(q)
    assert model.cull is not None
    builds = []
    build_near = model.cull.build_near

    def counted(need):  # type: ignore[no-untyped-def]
        builds.append(need.pair)
        if len(builds) > 10:
            raise RuntimeError("the same tree asked for again and again")
        build_near(need)

    monkeypatch.setattr(model.cull, "build_near", counted)
    assert np.array_equal(model.distances(q), fresh)
    assert model.mesh_hulls == ("ball",)


def test_witness_points_take_a_numpy_integer() -> None:
    # the viewer's closest approach comes from an argmin: a numpy integer pair index
    from weldopt import load_robot
    from weldopt.planning.cell.bodies import Body, Cell
    from weldopt.planning.cell.collision import build_collision_model

    robot = load_robot("kuka_kr10r1420")
    T = np.eye(4)
    T[:3, 3] = [0.75, 0.0, 0.45]
    m = trimesh.creation.icosphere(subdivisions=3, radius=0.15)
    ball = Body("ball", "mesh", T, vertices=np.asarray(m.vertices), faces=m.faces)
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    home = np.asarray(robot.home, dtype=float)
    a, b, d = model.witness_points(home, 0)
    a2, b2, d2 = model.witness_points(home, np.int64(0))
    # (coal's GJK starts from its last answer: a repeated query may differ in the 15th digit)
    assert np.isclose(d, d2, atol=1e-12)  # (the points: where several are nearest, either)
    assert np.allclose(a, a2, atol=1e-6) and np.allclose(b, b2, atol=1e-6)
    assert np.isclose(np.linalg.norm(b - a), d)
