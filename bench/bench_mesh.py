"""Meshes at real size (issue 27 item 2): what a mesh body costs against the same body as a box.

Run: ``python bench/bench_mesh.py``. The meshes are made here with trimesh (no big files in
git): the shelf of ``examples/job_shelf.toml`` (a fixture next to the air moves' path) as a
subdivided box of 12 to 196,608 triangles, a 1.3 M-triangle icosphere (a "real part") 1 m away
from every path, and a closed 3 m cube around the cell. Reference measured in the same run:
the same cell with the shelf a box. Printed per mesh: loading the STL (trimesh), building the
collision model (coal's BVH, and the containment triangles of a closed mesh), and the collision
distances per trajectory sample of the shelf job (every 30th; every 300th for the 1.3 M part)
against the box's (medians of 3, alternated, below 100k triangles);
the end-to-end job with the box, and the closed cube refused (its time to refusal).

The issue's goal for the shelf is end to end: ``--shelf-job SUB [SUB ...]`` plans the whole job
with the shelf a mesh of that many subdivisions (3: 768 triangles, 5: 12,288, 7: 196,608),
loading its STL included, between two runs with the box (their median the reference), and
prints the ratio; by default 5 and 7 (a closed convex mesh gets its hull, so these take seconds);
with ``--dent`` the shelf has a 1 mm dent in its top (not convex: its tree, each robot capsule
through its segment). ``--far [N]``: only
the far part (its per-sample figures and its job end to end, N times alternated with the box
job; medians), the costs apart: reading the STL, the closed test, the model, the tree (built
here on purpose after the per-sample figures: the job builds it only when a part comes near).
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from weldopt.errors import WeldoptError
from weldopt.planning.cell.bodies import Body, load_mesh
from weldopt.planning.cell.collision import build_collision_model
from weldopt.runs.plan import plan_task
from weldopt.taskfile import load_task

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"
SHELF = (0.7, 0.0, 0.15), (0.2, 0.6, 0.03)  # centre, size [m] (the example's)


def _stl(mesh: trimesh.Trimesh, folder: Path, name: str) -> Path:
    path = folder / f"{name}.stl"
    mesh.export(path)
    return path


def _cell_with(task, body: Body):  # type: ignore[no-untyped-def]
    """The task's cell with its shelf replaced by ``body``."""
    import dataclasses

    cell = task.job.cell
    bodies = tuple(body if b.name == "shelf" else b for b in cell.bodies)
    return dataclasses.replace(cell, bodies=bodies)


def _shelf_mesh(sub: int, dent: bool = False) -> trimesh.Trimesh:
    """The shelf as a box mesh of ``sub`` subdivisions; ``dent``: a 1 mm dent in its top."""
    m = trimesh.creation.box(extents=SHELF[1])
    for _ in range(sub):
        m = m.subdivide()
    if dent:  # not convex: the mesh keeps its tree
        v = np.array(m.vertices)
        v[np.argmin(np.linalg.norm(v - [0.0, 0.0, SHELF[1][2] / 2.0], axis=1)), 2] -= 1e-3
        m = trimesh.Trimesh(v, m.faces, process=False)
    return m


def shelf_job(task, sub: int, folder: Path, dent: bool = False) -> tuple[float, int]:  # type: ignore[no-untyped-def]
    """``(end-to-end s, triangles)``: the job with its shelf a mesh of ``sub`` subdivisions."""
    m = _shelf_mesh(sub, dent)
    path = _stl(m, folder, f"shelf{sub}")
    from weldopt.planning.cell.solid import is_closed

    t0 = time.perf_counter()
    v, f = load_mesh(path)
    T = np.eye(4)
    T[:3, 3] = SHELF[0]
    body = Body("shelf", "mesh", T, vertices=v, faces=f, solid=is_closed(v, f))
    plan_task(dataclasses.replace(task, cell=_cell_with(task, body)))
    return time.perf_counter() - t0, len(f)


def shelf_jobs(subs: list[int], dent: bool = False) -> None:
    """The end-to-end shelf jobs, each between two box runs (``dent``: the shelf not convex)."""
    task = load_task(EXAMPLE)
    with tempfile.TemporaryDirectory() as tmp:
        for sub in subs:
            t0 = time.perf_counter()
            plan_task(task)
            before = time.perf_counter() - t0
            t_mesh, n = shelf_job(task, sub, Path(tmp), dent)
            t0 = time.perf_counter()
            plan_task(task)
            after = time.perf_counter() - t0
            ref = statistics.median([before, after])
            print(
                f"job_shelf end to end with the shelf a {'dented ' if dent else ''}mesh of {n:,} "
                f"triangles: {t_mesh:.1f} s "
                f"against {ref:.2f} s with the box (runs {before:.2f}, {after:.2f} s): "
                f"{t_mesh / ref:.1f}x (goal <= 1.5x at ~200k)"
            )


def far_part(repeat: int) -> None:
    """The far part only: per sample, then its job end to end alternated with the box job."""
    task = load_task(EXAMPLE)
    assert task.job is not None
    plan = plan_task(task)
    assert plan.job is not None
    q = plan.job.trajectory.x
    box_model = build_collision_model(task.robot, task.job.cell)
    shelf = next(b for b in task.job.cell.bodies if b.name == "shelf")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        part = trimesh.creation.icosphere(subdivisions=8, radius=0.3)
        part.apply_translation([-1.2, 0.0, 0.3])
        _measure(
            task.robot, task, shelf, box_model, q[::300], part, folder, "a part 1 m away", True
        )
        job = _part_job(part, folder)
        t_all, t_read, t_box = [], [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            task_part = load_task(job)
            t_read.append(time.perf_counter() - t0)
            plan_task(task_part)
            t_all.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            plan_task(load_task(EXAMPLE))
            t_box.append(time.perf_counter() - t0)
        a, b = statistics.median(t_all), statistics.median(t_box)
        print(
            f"job_shelf with the 1.3 M-triangle part, end to end: {a:.2f} s (runs "
            f"{', '.join(f'{t:.2f}' for t in t_all)}; reading the task "
            f"{statistics.median(t_read):.2f} s) against {b:.2f} s with the box (runs "
            f"{', '.join(f'{t:.2f}' for t in t_box)}): {a / b:.2f}x (goal <= 4x)"
        )


def _part_job(part: trimesh.Trimesh, folder: Path) -> Path:
    """``job_shelf`` with the part as an obstacle (its STL written in ``folder``)."""
    path = _stl(part, folder, "part")
    text = EXAMPLE.read_text().replace(
        "[sequence]",
        f'[[obstacle]]\nname = "part"\ntype = "mesh"\nfile = "{path}"\n'
        "center = [0.0, 0.0, 0.0]\n\n[sequence]",
    )
    (folder / "job_part.toml").write_text(text)
    return folder / "job_part.toml"


def main() -> None:
    if "--far" in sys.argv:
        rest = sys.argv[sys.argv.index("--far") + 1 :]
        far_part(int(rest[0]) if rest else 3)
        return
    if "--shelf-job" in sys.argv:
        rest = sys.argv[sys.argv.index("--shelf-job") + 1 :]
        shelf_jobs([int(a) for a in rest if a != "--dent"], dent="--dent" in rest)
        return
    task = load_task(EXAMPLE)
    assert task.job is not None
    robot = task.robot
    t0 = time.perf_counter()
    plan = plan_task(task)
    t_job = time.perf_counter() - t0
    assert plan.job is not None
    q = plan.job.trajectory.x
    print(f"job_shelf with the shelf a box: {t_job:.2f} s end to end, {len(q)} trajectory samples")
    box_model = build_collision_model(robot, task.job.cell)
    shelf = next(b for b in task.job.cell.bodies if b.name == "shelf")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for sub in (0, 3, 5, 7):
            m = _shelf_mesh(sub)
            _measure(
                robot, task, shelf, box_model, q[::30], m, folder, f"shelf, {sub} subdivisions"
            )
            if sub >= 5:  # the same shelf not convex (a 1 mm dent in its top): its tree
                label = f"shelf, {sub} subdivisions, a 1 mm dent"
                _measure(
                    robot, task, shelf, box_model, q[::30], _shelf_mesh(sub, True), folder, label
                )
        part = trimesh.creation.icosphere(subdivisions=8, radius=0.3)
        part.apply_translation([-1.2, 0.0, 0.3])  # behind the robot, 1 m from every path
        _measure(robot, task, shelf, box_model, q[::300], part, folder, "a part 1 m away", True)
        job = _part_job(part, folder)
        t0 = time.perf_counter()
        task_part = load_task(job)
        t_read = time.perf_counter() - t0
        plan_task(task_part)
        t_all = time.perf_counter() - t0
        t0 = time.perf_counter()
        plan_task(task)
        t_box = time.perf_counter() - t0
        print(
            f"job_shelf with the 1.3 M-triangle part, end to end: {t_all:.1f} s (reading the task "
            f"{t_read:.1f} s: the STL and its closedness) against {t_box:.2f} s without it, same "
            f"run: {t_all / t_box:.1f}x (goal <= 4x)"
        )
        cube = trimesh.creation.box(extents=(3.0, 3.0, 3.0)).subdivide()
        path = _stl(cube, folder, "cube")
        text = EXAMPLE.read_text().replace(
            "[sequence]",
            f'[[obstacle]]\nname = "enclosure"\ntype = "mesh"\nfile = "{path}"\n'
            "center = [0.0, 0.0, 0.5]\n\n[sequence]",
        )
        job = folder / "job_cube.toml"
        job.write_text(text)
        t0 = time.perf_counter()
        try:
            plan_task(load_task(job))
            verdict = "NOT refused"
        except WeldoptError as exc:
            verdict = f"refused: {str(exc)[:110]}..."
        print(f"a closed 3 m cube around the cell: {verdict} ({time.perf_counter() - t0:.2f} s)")
    shelf_jobs([5, 7])


def _measure(robot, task, shelf, box_model, q, mesh, folder, label, keep_shelf=False):  # type: ignore[no-untyped-def]
    path = _stl(mesh, folder, "m")
    t0 = time.perf_counter()
    v, f = load_mesh(path)
    t_load = time.perf_counter() - t0
    from weldopt.planning.cell.solid import is_closed

    t0 = time.perf_counter()
    solid = is_closed(v, f)
    t_closed = time.perf_counter() - t0
    T = np.eye(4)
    T[:3, 3] = SHELF[0] if not keep_shelf else 0.0
    body = Body("shelf" if not keep_shelf else "part", "mesh", T, vertices=v, faces=f, solid=solid)
    cell = task.job.cell
    if keep_shelf:
        import dataclasses

        cell = dataclasses.replace(cell, bodies=(*cell.bodies, body))
    else:
        cell = _cell_with(task, body)
    t0 = time.perf_counter()
    model = build_collision_model(robot, cell)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    model.geom_data  # noqa: B018  (every mesh's tree: built lazily since issue 27's far goal)
    t_tree = time.perf_counter() - t0
    exact = "hull" if model.mesh_hulls else "tree"  # a closed convex mesh gets its hull
    t_mesh, t_box = [], []
    for _ in range(3 if len(f) < 100_000 else 1):  # medians of 3, alternated, below 100k
        t0 = time.perf_counter()
        model.distances(q)
        t_mesh.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        box_model.distances(q)
        t_box.append(time.perf_counter() - t0)
    a, b = statistics.median(t_mesh), statistics.median(t_box)
    print(
        f"{label}: {len(f):,} triangles ({'solid' if solid else 'surface'}); load {t_load:.2f} s, "
        f"closed? {t_closed:.2f} s, model {t_build:.2f} s, {exact} {t_tree:.2f} s; distances "
        f"{a / len(q) * 1e6:.0f} us/sample = {a / b:.1f}x the box's ({b / len(q) * 1e6:.0f} us)"
    )


if __name__ == "__main__":
    main()
