"""Collision figures: checking per trajectory sample, an air-move detour, a two-seam job end to end.

Run: ``python bench/bench_collision.py``. Reference measured in the same run: one forward
kinematics call per sample (``Robot.fk``), so the checking cost is also given as a ratio.
Goals (issue 14): 10,000 samples checked (all pairs) under 1 s; the two-seam job with OMPL
detours (examples/job_shelf.toml) under 5 s end to end. Also: the tool_axis clearance on the
seam (examples/job_clamp.toml) against the same seam planned without it.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from weldopt.planning.cell.air_moves import air_move
from weldopt.planning.cell.collision import build_collision_model, check_motion
from weldopt.planning.seam.travel_speed import with_margin
from weldopt.runs.plan import plan_task
from weldopt.taskfile import load_task

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"


def main() -> None:
    task = load_task(EXAMPLE)
    assert task.job is not None
    robot = task.robot
    model = build_collision_model(robot, task.job.cell)
    rng = np.random.default_rng(0)
    q = robot.home + rng.normal(0.0, 0.05, (10_000, 6))
    t0 = time.perf_counter()
    d = model.distances(q)
    t_check = time.perf_counter() - t0
    t0 = time.perf_counter()
    for k in range(len(q)):
        robot.fk(q[k], "tcp")
    t_fk = time.perf_counter() - t0
    print(
        f"collision distances, 10,000 samples x {d.shape[1]} pairs: {t_check:.3f} s "
        f"({t_check / len(q) * 1e6:.1f} us/sample; {t_check / t_fk:.1f}x one FK per sample)"
    )
    t0 = time.perf_counter()
    plan = plan_task(task)
    t_job = time.perf_counter() - t0
    job = plan.job
    assert job is not None
    print(f"two-seam job end to end (plan_task): {t_job:.2f} s")
    for m in job.air_moves:
        print(f"  air move: {m.method}, {len(m.q)} samples, planned in {m.planning_time_s:.3f} s")
    traj = job.trajectory
    proof_figures(model, traj.q, traj.qd, traj.dt)
    a, b = job.air_moves[1].q[0], job.air_moves[1].q[-1]
    t0 = time.perf_counter()
    mv = air_move(model, a, b, with_margin(robot.limits), traj.dt, what="bench")
    print(f"one detour planned again ({mv.method}): {time.perf_counter() - t0:.3f} s")
    clearance_on_the_seam()


def proof_figures(model: Any, q: np.ndarray, qd: np.ndarray, dt: float) -> None:
    """The proof of the job trajectory against its distances alone (medians of 7, alternated),
    and a motion whose first bound does not close (issue 23: refined, not refused)."""
    t_proof, t_dist = [], []
    for _ in range(7):
        t0 = time.perf_counter()
        check_motion(model, q, qd, dt)
        t_proof.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        model.distances(q)
        t_dist.append(time.perf_counter() - t0)
    a, b = statistics.median(t_proof), statistics.median(t_dist)
    print(
        f"proof of the job trajectory ({len(q)} samples): {a:.3f} s = {a / b:.3f}x its "
        "distances alone (medians of 7)"
    )
    from weldopt import load_robot
    from weldopt.planning.cell.bodies import Body, Cell
    from weldopt.planning.cell.collision import CollisionFound

    robot = load_robot("kuka_kr10r1420")  # its base turning at 2 rad/s, 15 mm above a ring
    n, z = 90, 0.9262827 - 0.015
    ang = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rim = [np.c_[r * np.cos(ang), r * np.sin(ang), np.full(n, z)] for r in (0.55, 1.15)]
    faces = [
        f
        for i in range(n)
        for f in ((i, (i + 1) % n, n + i), ((i + 1) % n, n + (i + 1) % n, n + i))
    ]
    ring = Body("ring", "mesh", np.eye(4), vertices=np.vstack(rim), faces=np.array(faces))
    m = build_collision_model(robot, Cell(bodies=(ring,)))
    qr = np.tile(np.asarray(robot.home, dtype=float), (11, 1))
    qr[:, 0] = 2.0 * (np.arange(11) - 5) * 0.05
    qdr = np.zeros_like(qr)
    qdr[:, 0] = 2.0
    t0 = time.perf_counter()
    try:
        c = check_motion(m, qr, qdr, 0.05)
        verdict = f"proven, min d - delta {c.min_proven_m * 1e3:.2f} mm"
    except CollisionFound as exc:
        verdict = f"refused ({str(exc)[:60]}...)"
    print(
        f"a motion the first bound refuses (11 samples, 15 mm): {verdict}, {time.perf_counter() - t0:.3f} s"
    )


def clearance_on_the_seam() -> None:
    """tool_axis clearance (examples/job_clamp.toml): the lower seam planned with and without it."""
    from weldopt.core.seam import discretize
    from weldopt.planning.seam.clearance import SeamClearance
    from weldopt.planning.seam.plan import plan_seam

    task = load_task(EXAMPLE.with_name("job_clamp.toml"))
    assert task.job is not None
    js = task.job.seams[0]
    model = build_collision_model(task.robot, task.job.cell)
    samples = discretize(js.seam, js.orientation, js.step)
    kw = dict(speed=js.speed, workpiece=task.workpiece, seam=js.seam, home=task.timing.home)
    times = {}
    for label, clearance in (("free", None), ("kept", SeamClearance(model, task.timing.standoff))):
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            plan = plan_seam(task.robot, samples, task.optimize, clearance=clearance, **kw)  # type: ignore[arg-type]
            best = min(best, time.perf_counter() - t0)
        times[label] = (best, plan)
    (t_free, free), (t_kept, kept) = times["free"], times["kept"]
    d_free = model.distances(free.path.q).min()
    print(
        f"tool_axis seam 'lower' of job_clamp ({len(samples)} samples): unconstrained "
        f"{t_free:.2f} s (min distance {d_free * 1e3:.2f} mm); clearance kept {t_kept:.2f} s "
        f"({kept.path.extras['clearance_rounds']} re-solves, min distance "
        f"{kept.path.extras['seam_min_distance_m'] * 1e3:.2f} mm) = {t_kept / t_free:.1f}x"
    )
    t0 = time.perf_counter()
    plan_task(task)
    print(f"the tool_axis job end to end (plan_task): {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
