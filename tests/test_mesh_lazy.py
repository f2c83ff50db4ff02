"""A mesh's tree built only when needed, the STL read and the closed test in numpy (issue 27).

References: coal's own distance between a robot part and the mesh's tree (built here with coal),
trimesh's ``load`` and ``is_watertight`` (the code they replace), and hand-made meshes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from weldopt import load_robot
from weldopt.errors import InputError
from weldopt.planning.cell import mesh_cull
from weldopt.planning.cell.bodies import Body, Cell, load_mesh
from weldopt.planning.cell.collision import CollisionFound, build_collision_model, check_motion
from weldopt.planning.cell.mesh_cull import MESH_CULL_M
from weldopt.planning.cell.solid import MERGE_DIGITS, is_closed, merge_vertices


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


def _ball(centre: list[float], radius: float = 0.15, subdivisions: int = 3) -> Body:
    """A closed ball with a dent on its far side (+x): not convex, so it gets a tree.

    (A convex closed mesh gets its hull instead: ``tests/test_mesh_convex.py``.)
    """
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    v = np.array(m.vertices)
    v[np.argmax(v[:, 0])] *= 0.8  # the dent
    T = np.eye(4)
    T[:3, 3] = centre
    return Body("ball", "mesh", T, vertices=v, faces=np.asarray(m.faces))


def _coal_distances(model, body: Body, q: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``(K, P_mesh)`` coal's distance of each robot part to ``body``'s own tree, by hand."""
    import coal
    import pinocchio as pin

    tree = coal.BVHModelOBBRSS()
    tree.beginModel(len(body.faces), len(body.vertices))
    tree.addVertices(np.asarray(body.vertices, dtype=float))
    tree.addTriangles(np.asarray(body.faces, dtype=np.int64))
    tree.endModel()
    T = body.T_0_body
    tf_body = coal.Transform3s(T[:3, :3], T[:3, 3])
    parts = model.geom_model.geometryObjects
    out = np.empty((len(q), len(model.part_names)))
    data = model.pin_model.createData()
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-10
    for k, qk in enumerate(q):
        pin.forwardKinematics(model.pin_model, data, qk)
        for i in range(len(model.part_names)):
            obj = parts[i]
            M = data.oMi[obj.parentJoint] * obj.placement
            result = coal.DistanceResult()
            out[k, i] = coal.distance(
                obj.geometry,
                coal.Transform3s(M.rotation, M.translation),
                tree,
                tf_body,
                request,
                result,
            )
    return out


def test_the_lazy_tree_gives_coal_distances_where_a_part_comes_near(robot) -> None:  # type: ignore[no-untyped-def]
    ball = _ball([0.75, 0.0, 0.45])  # in front of the arm, among its poses below
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    assert model.mesh_trees == ()  # nothing asked yet: no tree
    rng = np.random.default_rng(5)
    q = np.asarray(robot.home, dtype=float) + rng.normal(0.0, 0.35, (40, 6))
    d = model.distances(q)
    assert model.mesh_trees == ("ball",)  # a part came near its box
    body = model.pairs[:, 1] >= 0  # part i against the ball is pair i
    ref = _coal_distances(model, ball, q)
    mine = d[:, body]
    near = ref < MESH_CULL_M
    apart = ref > 0.0  # an overlap's depth is the capsule core's (test_mesh_swept.py)
    assert 0 < near.sum() < near.size
    assert np.allclose(mine[near & apart], ref[near & apart], atol=1e-9)  # coal on the tree
    assert np.array_equal(mine[near] < 0.0, ref[near] < 0.0)  # the same overlaps
    assert np.all(mine[apart] <= ref[apart] + 1e-9)  # a lower bound elsewhere
    # a model whose tree was built before anything: the same figures, bit for bit (each
    # asked once: coal's GJK starts from its last answer, so a repeated query may differ in
    # the 11th digit, with or without meshes)
    eager = build_collision_model(robot, Cell(bodies=(ball,)))
    eager.geom_data  # noqa: B018  (the exact data: every tree built)
    assert eager.mesh_trees == ("ball",)
    assert np.array_equal(eager.distances(q), d)
    dg, G = model.distance_gradients(q)
    dg_e, G_e = eager.distance_gradients(q)
    assert np.allclose(dg, dg_e, atol=1e-9) and np.allclose(G, G_e, atol=1e-6)
    assert np.allclose(dg, d, atol=1e-9)
    a, b, r = model.witness_points(q[0], 0)
    assert np.isclose(r, ref[0, 0], atol=1e-9) and np.isclose(np.linalg.norm(b - a), abs(r))


def test_a_far_mesh_builds_no_tree_and_its_distances_are_its_box(robot) -> None:  # type: ignore[no-untyped-def]
    ball = _ball([4.0, 0.0, 0.3])  # out of the arm's reach
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    rng = np.random.default_rng(1)
    q = np.asarray(robot.home, dtype=float) + rng.normal(0.0, 0.5, (30, 6))
    d = model.distances(q)
    assert model.mesh_trees == ()
    ref = _coal_distances(model, ball, q)
    body = model.pairs[:, 1] >= 0
    assert np.all(d[:, body] >= MESH_CULL_M) and np.all(d[:, body] <= ref + 1e-9)
    check_motion(model, q[:1])
    assert model.mesh_trees == ()
    a, b, r = model.witness_points(q[0], 0)  # the viewer's closest approach: on the mesh
    assert model.mesh_trees == ("ball",) and np.isclose(r, ref[0, 0], atol=1e-9)


def test_min_distance_decides_as_the_distances_do(robot) -> None:  # type: ignore[no-untyped-def]
    ball = _ball([0.75, 0.0, 0.45], subdivisions=4)
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    eager = build_collision_model(robot, Cell(bodies=(ball,)))
    eager.geom_data  # noqa: B018
    rng = np.random.default_rng(7)
    q = np.asarray(robot.home, dtype=float) + rng.normal(0.0, 0.5, (80, 6))
    floor = model.margin + 0.01
    true = eager.distances(q).min(axis=1)
    got = np.array([model.min_distance(x, floor) for x in q])
    below = true < floor
    assert 0 < below.sum() < len(q)
    assert np.array_equal(got[below], true[below])  # exact below the floor
    assert np.all(got[~below] >= floor)  # at least the floor elsewhere
    for t in (model.margin, 0.5 * (model.margin + floor), floor):  # same decisions
        assert np.array_equal(got >= t, true >= t)


def test_the_cells_settle_a_part_in_the_box_far_from_the_mesh(robot) -> None:  # type: ignore[no-untyped-def]
    import coal

    ball = _ball([0.75, 0.0, 0.45], radius=0.2)
    floor = 0.005 + 0.01
    rng = np.random.default_rng(9)
    q = np.asarray(robot.home, dtype=float) + rng.normal(0.0, 0.5, (400, 6))
    probe = build_collision_model(robot, Cell(bodies=(ball,)))
    ref = _coal_distances(probe, ball, q)  # every part to the sphere's own tree
    box = coal.Box(0.4, 0.4, 0.4)  # the sphere's bounding box, by hand
    T = ball.T_0_body
    import pinocchio as pin

    data = probe.pin_model.createData()
    in_box = np.zeros(len(q), dtype=bool)
    for k, qk in enumerate(q):
        pin.forwardKinematics(probe.pin_model, data, qk)
        for i, obj in enumerate(probe.geom_model.geometryObjects[: len(probe.part_names)]):
            M = data.oMi[obj.parentJoint] * obj.placement
            d = coal.distance(
                obj.geometry,
                coal.Transform3s(M.rotation, M.translation),
                box,
                coal.Transform3s(T[:3, :3], T[:3, 3]),
                coal.DistanceRequest(),
                coal.DistanceResult(),
            )
            in_box[k] |= bool(d < floor) and ref[k, i] > 0.06
    clear = ref.min(axis=1) > 0.06
    pick = clear & in_box  # some part within the floor of the box, every part 6 cm from the ball
    assert pick.sum() >= 3
    model = build_collision_model(robot, Cell(bodies=(ball,)))
    others = model.pairs[:, 1] < 0  # the torch against the arm
    for x in q[pick]:
        m = model.min_distance(x, floor)
        assert m >= floor or np.isclose(m, probe.distances(x[None])[0, others].min())
    assert model.mesh_trees == ()  # settled by the cells


def test_a_part_inside_a_closed_mesh_collides_without_its_tree(robot) -> None:  # type: ignore[no-untyped-def]
    cube = trimesh.creation.box(extents=(3.0, 3.0, 3.0)).subdivide()
    body = Body("cube", "mesh", np.eye(4), vertices=cube.vertices, faces=cube.faces)
    model = build_collision_model(robot, Cell(bodies=(body,)))
    home = np.asarray(robot.home, dtype=float)
    assert model.min_distance(home, model.margin + 0.01) < 0.0  # inside: minus the distance
    with pytest.raises(CollisionFound, match=r"inside 'cube' \(a closed mesh"):
        check_motion(model, home[None, :])


def test_a_far_part_in_a_job_builds_no_tree(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from weldopt.runs.plan import plan_task
    from weldopt.taskfile import load_task

    built: list[int] = []
    tree = mesh_cull.mesh_tree

    def counted(vertices: np.ndarray, faces: np.ndarray):  # type: ignore[no-untyped-def]
        built.append(len(faces))
        return tree(vertices, faces)

    monkeypatch.setattr(mesh_cull, "mesh_tree", counted)
    part = trimesh.creation.icosphere(subdivisions=5, radius=0.2)  # 20,480 triangles
    part.export(tmp_path / "part.stl")
    example = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"
    text = example.read_text().replace(
        "[sequence]",
        '[[obstacle]]\nname = "part"\ntype = "mesh"\nfile = "part.stl"\n'
        "center = [-3.0, 0.0, 0.3]\n\n[sequence]",
    )
    text = text.replace('order = "shortest"', 'order = "given"').replace('"allow"', '"never"')
    (tmp_path / "job.toml").write_text(text)
    plan = plan_task(load_task(tmp_path / "job.toml"))
    assert plan.report["collision"]["mesh_bodies"] == [
        {"name": "part", "kind": "solid", "triangles": 20480}
    ]
    assert [n for n in built if n > 12] == []  # only the 12-triangle placeholders


def _stl(path: Path, triangles: np.ndarray, header: bytes = b"\0" * 80) -> Path:
    """A binary STL of ``triangles`` ``(F, 3, 3)`` written by hand."""
    rec = np.zeros(len(triangles), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = triangles
    path.write_bytes(header[:80].ljust(80, b"\0") + len(rec).to_bytes(4, "little") + rec.tobytes())
    return path


def _trimesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.load(str(path), force="mesh")
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


def test_a_binary_stl_reads_as_trimesh_reads_it(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    sphere = trimesh.creation.icosphere(subdivisions=3)
    tri = np.asarray(sphere.vertices)[sphere.faces].astype(np.float32)
    nudged = tri.copy()
    nudged[::7, 0, 0] += np.float32(3e-9)  # within the merge grid's rounding: merged or not
    shuffled = tri[rng.permutation(len(tri))]
    with_nan = tri.copy()
    with_nan[5, 1, 2] = np.nan  # trimesh leaves this triangle out
    for name, t, header in (
        ("plain", tri, b"binary"),
        ("nudged", nudged, b"x"),
        ("shuffled", shuffled, b"x"),
        ("nan", with_nan, b"x"),
        ("solid-header", tri, b"solid but binary"),  # the size decides, as for trimesh
        ("scaled", tri * np.float32(1234.5), b"x"),
    ):
        path = _stl(tmp_path / f"{name}.stl", t, header)
        v, f = load_mesh(path)
        v0, f0 = _trimesh(path)
        assert np.array_equal(v, v0) and np.array_equal(f, f0), name
    v, f = load_mesh(tmp_path / "scaled.stl", 0.001)
    v0, f0 = _trimesh(tmp_path / "scaled.stl")
    assert np.array_equal(v, v0 * 0.001) and np.array_equal(f, f0)
    assert MERGE_DIGITS == trimesh.util.decimal_to_digits(trimesh.tol.merge)


def test_merge_vertices_is_trimesh_s(tmp_path: Path) -> None:
    rng = np.random.default_rng(11)
    base = rng.uniform(-1.0, 1.0, (500, 3))
    v = base[rng.integers(0, 500, 6000)]  # many repeats, in any order
    v[::5] += rng.uniform(-4e-9, 4e-9, (len(v[::5]), 3))
    merged, inverse = merge_vertices(v)
    m = trimesh.Trimesh(v, np.arange(len(v)).reshape(-1, 3), process=True)
    assert np.array_equal(merged, m.vertices) and np.array_equal(inverse.reshape(-1, 3), m.faces)


def test_the_binary_stl_errors_name_the_file(tmp_path: Path) -> None:
    empty = _stl(tmp_path / "empty.stl", np.zeros((0, 3, 3), dtype=np.float32))
    with pytest.raises(InputError, match=r"empty\.stl holds no triangles"):
        load_mesh(empty)
    nan = _stl(tmp_path / "nan.stl", np.full((4, 3, 3), np.nan, dtype=np.float32))
    with pytest.raises(InputError, match=r"nan\.stl holds no triangles"):
        load_mesh(nan)
    garbage = tmp_path / "garbage.stl"
    garbage.write_bytes(b"solid x\nthis is not a mesh at all\n" * 3)
    with pytest.raises(InputError, match=r"garbage\.stl (is not a readable mesh|holds no)"):
        load_mesh(garbage)


def _closed_by_trimesh(v: np.ndarray, f: np.ndarray) -> bool:
    return bool(trimesh.Trimesh(v, f, process=True).is_watertight)


def test_the_closed_test_decides_as_trimesh() -> None:
    rng = np.random.default_rng(2)
    box = trimesh.creation.box(extents=(0.2, 0.3, 0.4)).subdivide()
    v, f = np.asarray(box.vertices), np.asarray(box.faces)
    split = v[f].reshape(-1, 3)  # every corner its own vertex: closed once merged
    cases = {
        "closed": (v, f),
        "split corners": (split, np.arange(len(split)).reshape(-1, 3)),
        "open": (v, f[1:]),
        "odd": (v, f[:-3]),
        "non-manifold": (  # a third triangle on an edge
            np.vstack([v, [[5.0, 5.0, 5.0]]]),
            np.vstack([f, [[f[0, 0], f[0, 1], len(v)]]]),
        ),
        "doubled": (v, np.vstack([f, f])),  # every edge four times
        "degenerate": (v, np.vstack([f, [[0, 0, 1], [1, 0, 0]]])),
        "unused vertex": (np.vstack([v, [[9.0, 9.0, 9.0]]]), f),
        "nudged": (
            split + rng.uniform(-3e-9, 3e-9, split.shape),
            np.arange(len(split)).reshape(-1, 3),
        ),
        "scaled": (v * 1e-4, f),
        "nan": (np.vstack([v, [[np.nan, 0.0, 0.0]]]), np.vstack([f, [[0, 1, len(v)]]])),
    }
    for name, (vv, ff) in cases.items():
        assert is_closed(vv, ff) == _closed_by_trimesh(vv, ff), name
    assert is_closed(v, f) and not is_closed(v, f[1:])
    sheet = trimesh.creation.icosphere(subdivisions=2)
    assert not is_closed(
        sheet.vertices, sheet.faces[sheet.vertices[sheet.faces][:, :, 2].min(1) < 0.5]
    )
