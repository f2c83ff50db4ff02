"""A mesh's hull as its distance where the hull's nearest point is on the mesh (issue 27 item 2).

References: coal's distance from a point to the mesh's own tree (is a point of the hull's
boundary on the mesh?), the same model with the cover switched off (every near pair on the
tree: the code before), hand geometry (a dented box, an L of two boxes, a box without its top,
a doubled face), finite differences, and ``distances`` itself for ``min_distance``.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from _shelf import fd_gradient, near_shelf, point_to_mesh, shelf_body, shelf_mesh

from weldopt import load_robot
from weldopt.planning.cell import mesh_cull
from weldopt.planning.cell.bodies import Body, Cell
from weldopt.planning.cell.collision import build_collision_model
from weldopt.planning.cell.convex import CONVEX_TOL_M
from weldopt.planning.cell.cover import mesh_cover
from weldopt.planning.cell.mesh_cull import mesh_tree
from weldopt.planning.cell.swept import swept_core, swept_gap


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


def _on_hull(lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 3)`` random points on the faces of the box ``lo``-``hi``."""
    p = rng.uniform(lo, hi, (n, 3))
    axis = rng.integers(0, 3, n)
    side = rng.random(n) < 0.5
    p[np.arange(n), axis] = np.where(side, lo[axis], hi[axis])
    return p


def _l_of_two_boxes() -> trimesh.Trimesh:
    """An L: a 0.4 x 0.1 x 0.1 m bar and a 0.1 x 0.1 x 0.3 m post on its end (two closed boxes)."""
    bar = trimesh.creation.box(extents=[0.4, 0.1, 0.1])
    post = trimesh.creation.box(extents=[0.1, 0.1, 0.3])
    post.apply_translation([-0.15, 0.0, 0.2])
    m = trimesh.util.concatenate([bar.subdivide().subdivide(), post.subdivide().subdivide()])
    return trimesh.Trimesh(m.vertices, m.faces)  # the corners they share merged


@pytest.mark.parametrize(
    ("mesh", "whole", "cut"),
    [
        (shelf_mesh(5, dent=True), 5, 1),  # the dented top gets a grid
        (shelf_mesh(5), 6, 0),  # every face covered whole
        (_l_of_two_boxes(), 4, 2),  # two sides partly, the corner's bridging facet not at all
    ],
    ids=["dented box", "box", "L of two boxes"],
)
def test_the_cover_says_which_hull_points_are_on_the_mesh(
    mesh: trimesh.Trimesh, whole: int, cut: int
) -> None:
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    cover = mesh_cover(v, f)
    assert cover is not None
    assert cover.whole.count(1) == whole and cover.whole.count(-1) == cut
    tree = mesh_tree(v, f)
    rng = np.random.default_rng(4)
    lo, hi = v.min(axis=0), v.max(axis=0)
    points = _on_hull(lo, hi, rng, 1500)
    if cut:  # and around the dent
        points = np.vstack([points, _on_hull(lo, hi, rng, 500) * [0.05, 0.05, 1.0]])
    height = cover.normals @ points.T + cover.offsets[:, None]  # (G, n) over each facet plane
    on_hull = (height.max(axis=0) <= 1e-12) & (np.abs(height).min(axis=0) <= 1e-12)
    points = points[on_hull]  # the L's box: only the points of its hull's boundary
    said = np.array([cover.covers(p) for p in points])
    gaps = np.array([point_to_mesh(tree, p) for p in points])
    assert np.all(gaps[said] <= CONVEX_TOL_M)  # never a point off the mesh (the errors err low)
    on_mesh = gaps <= 1e-9
    assert said.sum() >= 0.9 * on_mesh.sum()  # and most of those on it
    if cut:
        assert not said[gaps > 1e-4].any() and (gaps > 1e-4).any()


def test_a_cover_needs_a_solid_hull_and_is_none_otherwise() -> None:
    sheet = trimesh.creation.box(extents=[0.3, 0.3, 0.1])
    flat = sheet.vertices.copy()
    flat[:, 2] = 0.0  # a flat mesh: no hull
    assert mesh_cover(flat, sheet.faces) is None
    assert mesh_cover(np.full((8, 3), np.nan), sheet.faces) is None
    # a box without its top: the top facet has no triangle, the others are covered whole
    top = np.flatnonzero(sheet.triangles_center[:, 2] > 0.049)
    open_box = np.delete(np.asarray(sheet.faces), top, axis=0)
    cover = mesh_cover(sheet.vertices, open_box)
    assert cover is not None and cover.whole.count(1) == 5
    assert not cover.covers(np.array([0.0, 0.0, 0.05])) and cover.covers(
        np.array([0.0, 0.0, -0.05])
    )


def test_a_doubled_face_errs_low(robot) -> None:  # type: ignore[no-untyped-def]
    """Overlapping triangles on one face (a bad export): never a distance above the tree's."""
    m = shelf_mesh(3, dent=True)
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    top = np.flatnonzero(m.triangles_center[:, 2] > 0.0149)
    faces = np.vstack([np.delete(f, top[::2], axis=0), f[top[1::2]]])  # half the top twice
    body = shelf_body(trimesh.Trimesh(v, faces, process=False))
    q = near_shelf(robot, 40)
    d = build_collision_model(robot, Cell(bodies=(body,))).distances(q)
    ref = _tree_only(robot, body, q)
    assert np.all(d <= ref + CONVEX_TOL_M)


def _tree_only(robot, body: Body, q: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The model's distances with every near mesh pair on the tree (no cover: the code before)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(mesh_cull, "mesh_cover", lambda v, f: None)
        return build_collision_model(robot, Cell(bodies=(body,))).distances(q)


def test_the_model_through_the_cover_equals_the_tree(robot, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    body = shelf_body(shelf_mesh(4, dent=True))
    q = near_shelf(robot, 60)
    used: list[bool] = []
    on_cover = mesh_cull._on_cover

    def counted(*args):  # type: ignore[no-untyped-def]
        out = on_cover(*args)
        used.append(out is not None)
        return out

    gaps: list[float | None] = []
    core_gap = mesh_cull.core_gap

    def gap(*args):  # type: ignore[no-untyped-def]
        gaps.append(core_gap(*args))
        return gaps[-1]

    monkeypatch.setattr(mesh_cull, "_on_cover", counted)
    monkeypatch.setattr(mesh_cull, "core_gap", gap)
    model = build_collision_model(robot, Cell(bodies=(body,)))
    d = model.distances(q)
    dg, G = model.distance_gradients(q)
    assert model.mesh_trees == ("shelf",) and model.mesh_hulls == ()
    assert sum(used) > 50  # through the cover
    decided = [x for x in gaps if x is not None]  # overlaps through the core and the cover
    assert len(decided) > 20 and gaps.count(None) < len(gaps) / 4 and max(decided) < 0.0
    ref = _tree_only(robot, body, q)
    assert np.allclose(d, ref, atol=1e-9) and (d < 0.0).any()  # the overlaps' figures too
    assert np.allclose(dg, d, atol=1e-12)
    # the gradient of a pair given its hull's figure, against finite differences
    body_pairs = np.flatnonzero(model.pairs[:, 1] >= 0)
    k, c = np.argwhere((d[:, body_pairs] > 1e-3) & (d[:, body_pairs] < 0.02))[0]
    p = body_pairs[c]
    assert np.allclose(G[k, p], fd_gradient(model, q[k], p), atol=1e-5)


def test_min_distance_decides_as_the_distances_do(robot) -> None:  # type: ignore[no-untyped-def]
    body = shelf_body(shelf_mesh(4, dent=True))
    model = build_collision_model(robot, Cell(bodies=(body,)))
    q = near_shelf(robot, 80, seed=7)
    floor = 0.015
    for x in q:
        full = float(model.distances(x[None]).min())
        got = model.min_distance(x, floor)
        if 0.0 <= full < floor:
            assert abs(got - full) <= 1e-9  # exact in [0, floor)
        for t in (1e-3, 0.005, floor):
            assert (got >= t) == (full >= t)


def test_a_crossing_core_is_at_least_its_radius_deep() -> None:
    import coal
    import pinocchio as pin

    m = shelf_mesh(4, dent=True)
    tree = mesh_tree(m.vertices, m.faces)
    core = swept_core(coal.Capsule(0.03, 0.2))
    assert core is not None
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    upright = pin.SE3(np.eye(3), np.array([0.02, 0.1, 0.0]))  # through the 30 mm shelf
    assert swept_gap(core, upright, tree, pin.SE3.Identity(), request, result) == -0.03
    above = pin.SE3(np.eye(3), np.array([0.02, 0.1, 0.2]))  # its lower end 0.1 m over the top
    gap = swept_gap(core, above, tree, pin.SE3.Identity(), request, result)
    assert np.isclose(gap, 0.2 - 0.1 - 0.015 - 0.03, atol=1e-12)


def test_a_mesh_the_positioner_turns_gets_its_cover_in_its_own_frame(robot) -> None:  # type: ignore[no-untyped-def]
    """A dented bar on a turntable: the cover's points read in the bar's moving frame."""
    from weldopt.kinematics.limits import JointLimits
    from weldopt.kinematics.positioner import AxisType, Positioner, PositionerAxis

    bar = trimesh.creation.box(extents=[0.5, 0.06, 0.04]).subdivide().subdivide().subdivide()
    v = np.array(bar.vertices)
    v[np.argmin(np.linalg.norm(v - [0.0, 0.0, 0.02], axis=1)), 2] -= 1e-3  # not convex
    T = np.eye(4)
    T[:3, 3] = [0.35, 0.0, 0.0]
    body = Body("bar", "mesh", T, vertices=v, faces=np.asarray(bar.faces), on_positioner=True)
    at = np.eye(4)
    at[:3, 3] = [-0.6, 0.0, -0.2]  # behind the robot: the bar swings into its base
    one = np.ones(1)
    spin = PositionerAxis("spin", AxisType("revolute"), np.eye(4), np.array([0.0, 0.0, 1.0]), ())
    table = Positioner(
        "turntable", at, (spin,), JointLimits(-2.5 * one, 2.5 * one, one, 2 * one, 40 * one, one)
    )
    cell = Cell(bodies=(body,), positioner=table)
    rng = np.random.default_rng(8)
    x = np.c_[robot.home + rng.uniform(-0.3, 0.3, (120, 6)), rng.uniform(-0.6, 0.6, 120)]
    used: list[bool] = []
    on_cover = mesh_cull._on_cover

    def counted(r, sides, objects, oMg, witness):  # type: ignore[no-untyped-def]
        out = on_cover(r, sides, objects, oMg, witness)
        used.append(out is not None and sides[0][2])  # found on the moving mesh's cover
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(mesh_cull, "_on_cover", counted)
        model = build_collision_model(robot, cell)
        d = model.distances(x)
        dg, G = model.distance_gradients(x)
    assert model.mesh_trees == ("bar",) and sum(used) > 5
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(mesh_cull, "mesh_cover", lambda v, f: None)
        ref_model = build_collision_model(robot, cell)
        ref = ref_model.distances(x)
        _, G_ref = ref_model.distance_gradients(x)
    near = (ref > 0.0) & (ref < 0.03)
    assert near.sum() > 5 and (ref < 0.0).any()  # the bar near the base, and into it
    assert np.allclose(d[ref > 0.0], ref[ref > 0.0], atol=1e-9)
    assert np.array_equal(d < 0.0, ref < 0.0)
    assert np.allclose(dg, d, atol=1e-12) and np.allclose(G[near], G_ref[near], atol=1e-6)
