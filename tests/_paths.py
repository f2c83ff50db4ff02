"""Joint paths along seams for the timing and verification tests, without the seam NLP.

Each seam sample is solved by Gauss-Newton on ``robot.fk`` with ``robot.geometric_jacobian``,
continuing from the previous sample's solution (the first from a fixed seed), so the path is
continuous and reproduces every target pose to 1e-12.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin

from weldopt.core.seam import Seam
from weldopt.planning.seam.nlp import PathResult
from weldopt.taskfile import Task, load_task

SEED_Q = np.array([-0.3, -0.5, 0.5, 0.0, -1.0, 0.0])
"""Start of the first sample's Gauss-Newton iteration: the elbow-up, wrist-flipped branch [rad]."""


def gauss_newton(
    robot, T: np.ndarray, q0: np.ndarray, frame: str = "tcp", tol: float = 1e-12
) -> np.ndarray:
    """IK of one pose ``T`` ``(4, 4)`` from ``q0`` ``(6,)``; asserts convergence."""
    q = np.array(q0, dtype=float)
    for _ in range(60):
        Tc = robot.fk(q, frame)
        e = np.concatenate([T[:3, 3] - Tc[:3, 3], pin.log3(T[:3, :3] @ Tc[:3, :3].T)])
        if np.linalg.norm(e) < tol:
            return q
        q = q + np.linalg.lstsq(robot.geometric_jacobian(q, frame), e, rcond=None)[0]
    raise AssertionError(f"Gauss-Newton did not converge (residual {np.linalg.norm(e):.1e})")


def ik_path(task: Task, seed: np.ndarray = SEED_Q) -> PathResult:
    """A verified-looking :class:`PathResult` for ``task``'s seam, by IK with continuation."""
    robot = task.robot
    samples = task.samples()
    qs = []
    q = seed
    for p, R in zip(samples.p, samples.R, strict=True):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        q = gauss_newton(robot, T, q, task.frame)
        qs.append(q)
    q_arr = np.array(qs)
    assert robot.limits.within_position(q_arr).all()
    T = robot.fk(q_arr, task.frame)
    pos_err = float(np.linalg.norm(T[:, :3, 3] - samples.p, axis=1).max())
    return PathResult(
        status="ok",
        ipopt_status="n/a (Gauss-Newton test path)",
        branch="test",
        s=samples.s.copy(),
        q=q_arr,
        samples=samples,
        iterations=0,
        build_time_s=0.0,
        solve_time_s=0.0,
        objective=0.0,
        max_position_error_m=pos_err,
        max_orientation_error_rad=0.0,
    )


def with_seam(task: Task, points: list[list[float]], **changes: object) -> Task:
    """``task`` with a polyline seam through ``points`` and other fields replaced (the seam's own
    fields, ``speed``, ``step``, ..., on its first seam)."""
    seam_keys = {f.name for f in dataclasses.fields(task.first)}
    own = {k: v for k, v in changes.items() if k in seam_keys}
    rest = {k: v for k, v in changes.items() if k not in seam_keys}
    return dataclasses.replace(task.with_seam(seam=Seam.polyline(points), **own), **rest)


def with_timing(task: Task, **changes: object) -> Task:
    """``task`` with some ``timing`` options replaced."""
    return task.with_timing(**changes)


def bundled(name: str = "seam_line") -> Task:
    """A bundled example task (``examples/<name>.toml``)."""
    from weldopt.resources import example_path

    return load_task(example_path().parent / f"{name}.toml")


def timed(task: Task, path: PathResult, **options):
    """:func:`~weldopt.planning.seam.timeline.time_parametrize` with ``task``'s values."""
    from weldopt.planning.seam.timeline import time_parametrize

    return time_parametrize(
        task.robot,
        path,
        task.speed,
        task.first.timing,
        task.workpiece,
        seam=task.seam,
        frame=task.frame,
        step=task.step,
        **options,
    )


def seam_plan_of(task: Task, **options):
    """:func:`~weldopt.planning.seam.plan.plan_seam` with ``task``'s values."""
    from weldopt.runs.plan import plan_task_seam

    return plan_task_seam(task, **options)


@functools.cache
def planned(name: str = "seam_line") -> tuple[Task, PathResult, object]:
    """``(task, path, plan)`` for a bundled example, timed once per test session."""
    task = bundled(name)
    path = ik_path(task)
    return task, path, timed(task, path)
