"""A capsule's (or sphere's) distance to a mesh's tree through its core (issue 27 item 2).

References: coal's own distance between the part's shape (``Capsule``, ``Sphere``) and the
mesh's tree, the same model with the cores switched off (every pair by coal on the part's
shape, the code before), finite differences of the distances, and hand geometry (a sphere
above a flat face).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from _shelf import assert_same_plans, fd_gradient, near_shelf, shelf_body, shelf_jobs, shelf_mesh

from weldopt import load_robot
from weldopt.planning.cell import mesh_cull
from weldopt.planning.cell.bodies import Cell
from weldopt.planning.cell.collision import build_collision_model
from weldopt.planning.cell.mesh_cull import mesh_tree
from weldopt.planning.cell.swept import swept_core, swept_distance


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


def test_a_sphere_and_a_capsule_through_their_core_match_coal() -> None:
    import coal
    import pinocchio as pin

    m = shelf_mesh(5, dent=True)
    tree = mesh_tree(m.vertices, m.faces)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.gjk_tolerance = 1e-10
    rng = np.random.default_rng(0)
    for shape in (coal.Capsule(0.05, 0.3), coal.Sphere(0.04)):
        core = swept_core(shape)
        assert core is not None and core.radius == shape.radius
        for _ in range(40):
            R = pin.exp3(rng.normal(size=3))
            p = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.3, 0.3), rng.uniform(0.1, 0.4)])
            M = pin.SE3(R, p)
            ref = coal.DistanceResult()
            d = coal.distance(shape, coal.Transform3s(R, p), tree, coal.Transform3s(), request, ref)
            s = swept_distance(core, M, tree, pin.SE3.Identity(), request, result)
            if d <= 0.0:  # an overlap: minus the depth along the normal, or coal's (core inside)
                assert s is None or -core.radius <= s.min_distance <= 0.0
                continue
            assert s is not None and abs(s.min_distance - d) < 1e-9
            assert np.isclose(np.linalg.norm(s.point2 - s.point1), d, atol=1e-9)
            assert np.allclose(s.point2, ref.getNearestPoint2(), atol=1e-6)
            # the sides the other way round: the mesh first
            r = swept_distance(core, M, tree, pin.SE3.Identity(), request, result, False)
            assert (
                r is not None
                and np.allclose(r.point1, s.point2)
                and np.allclose(r.normal, -s.normal)
            )
    # hand geometry: a sphere above the dent-free part of the top face
    sphere = swept_core(coal.Sphere(0.02))
    assert sphere is not None
    s = swept_distance(
        sphere,
        pin.SE3(np.eye(3), np.array([0.05, 0.2, 0.1])),
        tree,
        pin.SE3.Identity(),
        request,
        result,
    )
    assert s is not None and np.isclose(s.min_distance, 0.1 - 0.015 - 0.02, atol=1e-12)
    assert np.allclose(s.normal, [0.0, 0.0, -1.0]) and np.allclose(s.point1, [0.05, 0.2, 0.08])
    assert swept_core(coal.Box(0.1, 0.1, 0.1)) is None  # other shapes: coal as they are


def test_the_model_through_the_cores_equals_coal_on_the_shapes(robot, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    body = shelf_body(shelf_mesh(4, dent=True))
    q = near_shelf(robot, 50)
    calls: list[int] = []
    through = mesh_cull.swept_distance

    def counted(*args):  # type: ignore[no-untyped-def]
        out = through(*args)
        calls.append(out is not None)
        return out

    monkeypatch.setattr(mesh_cull, "swept_distance", counted)
    monkeypatch.setattr(mesh_cull, "mesh_cover", lambda v, f: None)  # the tree alone
    model = build_collision_model(robot, Cell(bodies=(body,)))
    d = model.distances(q)
    dg, G = model.distance_gradients(q)
    assert model.mesh_trees == ("shelf",) and model.mesh_hulls == ()
    assert sum(calls) > 40 and not all(calls)  # through the cores, and overlaps left to coal
    monkeypatch.setattr(mesh_cull, "swept_core", lambda shape: None)  # the code before
    plain = build_collision_model(robot, Cell(bodies=(body,)))
    d0 = plain.distances(q)
    dg0, G0 = plain.distance_gradients(q)
    apart = d0 > 1e-4
    assert np.allclose(d[d0 > 0.0], d0[d0 > 0.0], atol=1e-9) and np.allclose(dg, d, atol=1e-12)
    assert np.array_equal(d < 0.0, d0 < 0.0) and (d < 0.0).any()  # the same overlaps
    assert np.allclose(G[apart], G0[apart], atol=1e-6)
    # and against finite differences at a pair computed through its core
    body_pairs = np.flatnonzero(model.pairs[:, 1] >= 0)
    k, c = np.argwhere((d[:, body_pairs] > 1e-3) & (d[:, body_pairs] < 0.02))[0]
    p = body_pairs[c]
    assert np.allclose(G[k, p], fd_gradient(model, q[k], p), atol=1e-5)


def test_a_job_with_a_non_convex_shelf_plans_as_coal_on_the_shapes(
    tmp_path: Path, monkeypatch
) -> None:  # type: ignore[no-untyped-def]
    from weldopt.runs.plan import plan_task
    from weldopt.taskfile import load_task

    _, job = shelf_jobs(tmp_path, shelf_mesh(3, dent=True))  # 768 triangles
    plan = plan_task(load_task(job))
    monkeypatch.setattr(mesh_cull, "swept_core", lambda shape: None)  # the code before
    monkeypatch.setattr(mesh_cull, "mesh_cover", lambda v, f: None)  # (no hull proxy either)
    before = plan_task(load_task(job))
    assert plan.report["collision"]["mesh_bodies"] == [
        {"name": "shelf", "kind": "solid", "triangles": 768}
    ]
    assert_same_plans(plan, before, 1e-9, 1e-10)
