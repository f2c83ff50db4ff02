"""Meshes as solids or surfaces (issue 27): containment by hand geometry, the triangle ceilings.

References written here: a box mesh of known extent (a point is inside when each coordinate
is within the half sides), the robot's home placement (its parts around frame 0), and the
ceilings' figures.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh

from weldopt import load_robot
from weldopt.errors import InputError
from weldopt.planning.cell.bodies import Body, Cell, load_mesh
from weldopt.planning.cell.collision import CollisionFound, build_collision_model, check_motion
from weldopt.planning.cell.solid import (
    MAX_CELL_TRIANGLES,
    MAX_MESH_TRIANGLES,
    MeshSolid,
    check_cell_triangles,
    is_closed,
)


def _box(
    side: float, subdivisions: int = 0, open_top: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """A cube mesh of ``side`` [m] centred at the origin; ``open_top`` drops its +z face."""
    m = trimesh.creation.box(extents=(side, side, side))
    for _ in range(subdivisions):
        m = m.subdivide()
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    if open_top:
        f = f[~np.all(np.isclose(v[f][:, :, 2], side / 2.0), axis=1)]
    return v, f


def test_containment_of_a_box_mesh_by_hand() -> None:
    v, f = _box(1.0, subdivisions=2)
    solid = MeshSolid.of(v, f)
    rng = np.random.default_rng(0)
    p = rng.uniform(-0.8, 0.8, (400, 3))
    expect = np.all(np.abs(p) < 0.5, axis=1)
    assert solid.contains(p).tolist() == expect.tolist()
    assert 50 < expect.sum() < 350  # both kinds sampled
    assert is_closed(v, f)
    assert not is_closed(*_box(1.0, open_top=True))


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


def test_a_robot_inside_a_closed_mesh_collides_inside_an_open_one_it_does_not(robot) -> None:  # type: ignore[no-untyped-def]
    # a 3 m cube centred on frame 0: every part of the arm at home lies inside it (the arm
    # reaches 1.42 m, the pedestal 0.42 m down), none touches its faces 1.5 m away
    home = np.asarray(robot.home, dtype=float)[None, :]
    v, f = _box(3.0, subdivisions=1)
    dented = v.copy()
    dented[np.argmin(np.linalg.norm(v - [0.0, 0.0, -1.5], axis=1)), 2] += 0.01  # not convex
    closed = Body("cube", "mesh", np.eye(4), vertices=dented, faces=f)
    m = build_collision_model(robot, Cell(bodies=(closed,)))
    assert m.mesh_bodies == (("cube", "solid", len(f)),)
    body = m.pairs[:, 1] >= 0  # the parts against the cube (not the torch against the arm)
    d = m.distances(home)[:, body]
    assert m.mesh_trees == ("cube",) and m.mesh_hulls == ()
    assert body.sum() == len(m.part_names) and np.all(d < 0.0)  # minus the distance to the faces
    with pytest.raises(CollisionFound, match=r"collision .*inside 'cube' \(a closed mesh.*surface"):
        check_motion(m, home)
    # the convex cube gets its hull: coal's penetration depth, at least the distance to a face
    convex = Body("cube", "mesh", np.eye(4), vertices=v, faces=f)
    mh = build_collision_model(robot, Cell(bodies=(convex,)))
    dh = mh.distances(home)[:, body]
    assert mh.mesh_hulls == ("cube",) and np.all(-dh >= -d - 1e-9)
    with pytest.raises(CollisionFound, match=r"collision .*inside 'cube' \(a closed mesh.*deep"):
        check_motion(mh, home)
    vo, fo = _box(3.0, subdivisions=1, open_top=True)
    open_box = Body("cube", "mesh", np.eye(4), vertices=vo, faces=fo)
    mo = build_collision_model(robot, Cell(bodies=(open_box,)))
    assert mo.mesh_bodies == (("cube", "surface", len(fo)),)
    do = mo.distances(home)[:, mo.pairs[:, 1] >= 0]
    assert np.all(do > 0.0)
    assert np.all(do >= -d - 1e-9)  # the same faces but the top: no nearer
    assert check_motion(mo, home).min_distance_m > 0.5
    # moved away: the closed cube no longer holds the arm, and the distances are positive
    far = np.eye(4)
    far[:3, 3] = [4.0, 0.0, 0.0]
    mf = build_collision_model(robot, Cell(bodies=(closed.moved(far),)))
    assert np.all(mf.distances(home)[:, mf.pairs[:, 1] >= 0] > 0.0)


def test_the_triangle_ceilings_name_the_figure(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=f"'big' has {MAX_MESH_TRIANGLES + 1:,} triangles"):
        check_cell_triangles({"big": MAX_MESH_TRIANGLES + 1})
    n = MAX_CELL_TRIANGLES // 3 + 1  # each under the per-mesh ceiling, together over
    assert n <= MAX_MESH_TRIANGLES
    with pytest.raises(InputError, match=f"{3 * n:,} triangles in all.*MAX_CELL_TRIANGLES"):
        check_cell_triangles({"a": n, "b": n, "c": n})
    # a binary STL is refused from its header, before its triangles are read
    path = tmp_path / "huge.stl"
    k = MAX_MESH_TRIANGLES + 1
    with path.open("wb") as fh:
        fh.write(b"\0" * 80 + k.to_bytes(4, "little"))
        fh.truncate(84 + 50 * k)  # a sparse file of the size the header says
    with pytest.raises(InputError, match=f"huge.stl has {k:,} triangles.*MAX_MESH_TRIANGLES"):
        load_mesh(path)


def test_a_mesh_pair_is_exact_near_its_box_and_a_lower_bound_beyond(robot) -> None:  # type: ignore[no-untyped-def]
    from weldopt.planning.cell.mesh_cull import MESH_CULL_M

    m = trimesh.creation.icosphere(subdivisions=3, radius=0.15)
    v = np.array(m.vertices)
    v[np.argmax(v[:, 0])] *= 0.8  # a dent on the far side: not convex, so it gets a tree
    T = np.eye(4)
    T[:3, 3] = [0.75, 0.0, 0.45]  # in front of the arm, among its poses below
    ball = Body("ball", "mesh", T, vertices=v, faces=np.asarray(m.faces))
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    rng = np.random.default_rng(5)
    q = np.asarray(robot.home, dtype=float) + rng.normal(0.0, 0.35, (60, 6))
    d = model.distances(q)
    import pinocchio as pin

    P = len(model.pairs)
    exact = np.empty_like(d)  # every pair by coal on the mesh itself (the full geometry data)
    for k in range(len(q)):
        pin.computeDistances(model.pin_model, model.data, model.geom_model, model.geom_data, q[k])
        exact[k] = [r.min_distance for r in list(model.geom_data.distanceResults)[:P]]
    near = exact < MESH_CULL_M
    apart = exact > 0.0  # an overlap's depth is the capsule core's (test_mesh_swept.py)
    assert 0 < near.sum() < near.size  # both kinds sampled
    assert np.allclose(d[near & apart], exact[near & apart], atol=1e-9)
    assert np.array_equal(d[near] < 0.0, exact[near] < 0.0)  # the same overlaps
    assert np.all(d[apart] <= exact[apart] + 1e-9)  # never more than the distance
    assert np.all(
        (d >= MESH_CULL_M) | np.isclose(d, exact, atol=1e-9) | ~apart
    )  # a bound only beyond
    dg, G = model.distance_gradients(q)  # the same distances; no gradient where culled
    assert np.allclose(dg, d, atol=1e-12)
    culled = ~np.isclose(d, exact, atol=1e-9) & apart
    assert culled.any() and np.all(G[culled] == 0.0)
    assert model.mesh_hulls == ()
    # the ball without its dent is convex: its hull, then every pair exact (no proxy needed)
    convex = Body("ball", "mesh", T, vertices=np.asarray(m.vertices), faces=np.asarray(m.faces))
    mh = build_collision_model(robot, Cell(bodies=(convex,)))
    dh, Gh = mh.distance_gradients(q)
    assert mh.mesh_hulls == ("ball",) and np.allclose(mh.distances(q), dh, atol=1e-12)
    surface = build_collision_model(robot, Cell(bodies=(dataclasses.replace(convex, solid=False),)))
    tree = np.empty_like(d)  # coal on the ball's own tree, every pair
    for k in range(len(q)):
        gd = surface.geom_data
        pin.computeDistances(surface.pin_model, surface.data, surface.geom_model, gd, q[k])
        tree[k] = [r.min_distance for r in list(gd.distanceResults)[:P]]
    apart = tree > 0.0
    assert (apart & (tree >= MESH_CULL_M)).any()  # far pairs among them
    assert np.allclose(dh[apart], tree[apart], atol=1e-8) and np.all(dh <= tree + 1e-9)
    assert (np.linalg.norm(Gh[culled & apart], axis=-1) > 0.0).any()  # far pairs linearised too


EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"


def _job_with(tmp_path: Path, obstacles: str) -> Path:
    text = EXAMPLE.read_text().replace("[sequence]", obstacles + "\n[sequence]")
    text = text.replace('order = "shortest"', 'order = "given"').replace('"allow"', '"never"')
    path = tmp_path / "job.toml"
    path.write_text(text)
    return path


def test_the_report_says_solid_or_surface_and_a_closed_cube_is_refused(tmp_path: Path) -> None:
    from weldopt.runs.plan import plan_task
    from weldopt.taskfile import load_task

    v, f = _box(0.2)
    trimesh.Trimesh(v, f).export(tmp_path / "block.stl")
    vo, fo = _box(0.2, open_top=True)
    trimesh.Trimesh(vo, fo, process=False).export(tmp_path / "sheet.stl")
    far = (
        '[[obstacle]]\nname = "block"\ntype = "mesh"\nfile = "block.stl"\n'
        "center = [-1.0, 0.0, 0.3]\n\n"
        '[[obstacle]]\nname = "sheet"\ntype = "mesh"\nfile = "sheet.stl"\n'
        "center = [-1.0, 0.6, 0.3]\n"
    )
    plan = plan_task(load_task(_job_with(tmp_path, far)))
    section = plan.report["collision"]["mesh_bodies"]
    assert section == [
        {"name": "block", "kind": "solid", "triangles": 12},
        {"name": "sheet", "kind": "surface", "triangles": 10},
    ]
    vc, fc = _box(3.0, subdivisions=1)
    trimesh.Trimesh(vc, fc).export(tmp_path / "cube.stl")
    cube = '[[obstacle]]\nname = "enclosure"\ntype = "mesh"\nfile = "cube.stl"\ncenter = [0.0, 0.0, 0.5]\n'
    with pytest.raises(
        CollisionFound, match=r"home.*inside 'enclosure' \(a closed mesh, a solid\)"
    ):
        plan_task(load_task(_job_with(tmp_path, cube)))
