"""The shelf of ``examples/job_shelf.toml`` as a mesh, for the mesh tests (issue 27 item 2)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import trimesh

SHELF = (0.7, 0.0, 0.15), (0.2, 0.6, 0.03)  # examples/job_shelf.toml's: centre, size [m]
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"


def shelf_mesh(sub: int, dent: bool = False) -> trimesh.Trimesh:
    """The shelf as a box mesh of ``sub`` subdivisions; ``dent``: 1 mm in its top (not convex)."""
    m = trimesh.creation.box(extents=SHELF[1])
    for _ in range(sub):
        m = m.subdivide()
    if dent:
        v = np.array(m.vertices)
        v[np.argmin(np.linalg.norm(v - [0.0, 0.0, SHELF[1][2] / 2.0], axis=1)), 2] -= 1e-3
        m = trimesh.Trimesh(v, m.faces, process=False)
    return m


def shelf_body(mesh: trimesh.Trimesh | None = None, **extra) -> Any:  # type: ignore[no-untyped-def]
    """The shelf as a body at its place: a box, or ``mesh`` (``extra``: more ``Body`` fields)."""
    from weldopt.planning.cell.bodies import Body

    T = np.eye(4)
    T[:3, 3] = SHELF[0]
    if mesh is None:
        return Body("shelf", "box", T, size=np.array(SHELF[1]))
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    return Body("shelf", "mesh", T, vertices=v, faces=f, **extra)


def near_shelf(robot, n: int, seed: int = 3) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``(n, 6)`` configurations with the torch pointing down near the shelf (the closed form,
    every branch within the limits, each perturbed by 0.05 rad)."""
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    while len(out) < n:
        T = np.eye(4)
        T[:3, :3] = np.diag([-1.0, 1.0, -1.0])
        T[:3, 3] = [rng.uniform(0.6, 0.8), rng.uniform(-0.3, 0.3), rng.uniform(0.2, 0.35)]
        sol = robot.ik(T, frame="tcp")
        out.extend(q + rng.normal(0.0, 0.05, 6) for q in sol.q[sol.within_limits])
    return np.array(out[:n])


def shelf_jobs(folder: Path, mesh: trimesh.Trimesh) -> tuple[Path, Path]:
    """``(box job, mesh job)``: ``job_shelf.toml`` in the given order, its shelf a box or ``mesh``."""
    mesh.export(folder / "shelf.stl")
    box = EXAMPLE.read_text().replace('order = "shortest"', 'order = "given"')
    meshed = box.replace(
        'type = "box"\ncenter = [0.7, 0.0, 0.15]',
        'type = "mesh"\nfile = "shelf.stl"\ncenter = [0.7, 0.0, 0.15]',
    ).replace("size = [0.2, 0.6, 0.03]\n", "", 1)
    assert meshed != box
    (folder / "box.toml").write_text(box)
    (folder / "mesh.toml").write_text(meshed)
    return folder / "box.toml", folder / "mesh.toml"


def assert_same_plans(a, b, atol_q: float, atol_d: float) -> None:  # type: ignore[no-untyped-def]
    """Two plans (``PlanOutcome``) with the same trajectory and closest approach."""
    assert a.trajectory.q.shape == b.trajectory.q.shape
    assert np.allclose(a.trajectory.q, b.trajectory.q, atol=atol_q)
    ca, cb = a.report["collision"], b.report["collision"]
    assert np.isclose(ca["min_distance_m"], cb["min_distance_m"], atol=atol_d)
    assert ca["closest"] == cb["closest"]


def fd_gradient(model, x: np.ndarray, p: int, h: float = 1e-6) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``(dof,)`` central differences of pair ``p``'s distance at ``x`` (each joint by ``h``)."""
    return np.array(
        [
            (model.distances(x + h * e)[0, p] - model.distances(x - h * e)[0, p]) / (2 * h)
            for e in np.eye(len(x))
        ]
    )


def point_to_mesh(tree, p: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    """coal's distance from the point ``p`` to a mesh's tree (a degenerate triangle's)."""
    import coal

    from weldopt.planning.cell.swept import swept_core

    core = swept_core(coal.Sphere(0.0))
    assert core is not None
    tf = coal.Transform3s(np.eye(3), np.asarray(p, dtype=float))
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    return float(coal.distance(core.tree, tf, tree, coal.Transform3s(), request, result))
