"""``weldopt plan`` as a library call: seam path, time law, verification, files (all or none)."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .io import write_csv, write_json
from .outputs import (
    PATH_CSV,
    PLAN_PLOTS,
    REPORT_JSON,
    SIMULATION_CSV,
    SIMULATION_PLOTS,
    TRAJECTORY_CSV,
)
from .planner import SeamPlan, plan_seam
from .task import Task

__all__ = ["PlanOutcome", "run_plan", "plan_report", "PLAN_FILES"]

PLAN_FILES = (PATH_CSV, TRAJECTORY_CSV, REPORT_JSON)
"""The files a successful plan writes (and the PNGs with ``plot``); a failed plan leaves none of
them, nor any older plot or simulation output."""


@dataclass(frozen=True)
class PlanOutcome:
    """What :func:`run_plan` produced.

    Attributes:
        seam: The seam path plan (branches, chosen path).
        timed: The time law result (trajectory and its report), from :mod:`weldopt.timing`.
        verification: The independent check of the trajectory, from :mod:`weldopt.verify`.
        report: The content of ``report.json``.
        files: The files written.
    """

    seam: SeamPlan
    timed: Any
    verification: Any
    report: dict
    files: tuple[Path, ...]


def plan_report(task: Task, seam: SeamPlan) -> dict:
    """The seam part of ``report.json``."""
    path = seam.path
    return {
        "status": path.status,
        "ipopt_status": path.ipopt_status,
        "branch": path.branch,
        "formulation": path.extras.get("formulation"),
        "orientation_mode": task.optimize.orientation,
        "max_position_error_m": path.max_position_error_m,
        "max_orientation_error_rad": path.max_orientation_error_rad,
        "iterations": path.iterations,
        "solve_time_s": path.solve_time_s,
        "build_time_s": path.build_time_s,
        "objective": path.objective,
        "n_samples": len(seam.samples),
        "seam_length_m": float(seam.samples.s[-1]),
        "speed_m_s": task.speed,
        "task_file": str(Path(task.path).resolve()) if task.path else None,
        "robot": task.robot.source or task.robot.name,
        "branches": seam.branches.as_list(),
        "candidates": [
            {
                "branch": r.branch,
                "status": r.status,
                "objective": r.objective,
                "iterations": r.iterations,
                "joint_motion_rad": r.extras.get("joint_motion_rad"),
                "message": r.message,
            }
            for r in seam.candidates
        ],
        "extras": path.extras,
    }


def _clear_stale(out: Path) -> list[str]:
    removed = []
    for name in (*PLAN_FILES, *PLAN_PLOTS, SIMULATION_CSV, *SIMULATION_PLOTS):
        f = out / name
        if f.exists():
            f.unlink()
            removed.append(name)
    return removed


def run_plan(
    task: Task,
    out_dir: str | Path,
    *,
    branch: str | None = None,
    all_branches: bool = False,
    plot: bool = False,
    on_stage: Callable[[str], None] | None = None,
) -> PlanOutcome:
    """Plan a task and write ``path.csv``, ``trajectory.csv`` and ``report.json`` into ``out_dir``.

    Stages: IK branches and the seam NLP (:func:`weldopt.planner.plan_seam`), the time law
    (:func:`weldopt.timing.time_parametrize`), the independent verification
    (:func:`weldopt.verify.verify_trajectory`). Files are written only when every stage
    succeeds; on any failure the plan files already in ``out_dir`` are removed, so that nothing
    there can be mistaken for this plan's result, and the error is re-raised.

    Args:
        task: The task.
        out_dir: Output folder (created).
        branch: Force an IK branch (label).
        all_branches: Solve every usable branch and keep the best.
        plot: Also write the PNG plots into ``out_dir``.
        on_stage: Called with a short description as each stage starts (progress display).

    Returns:
        The outcome.
    """
    from .timing import time_parametrize
    from .verify import verify_trajectory

    out = Path(out_dir)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    stage = on_stage or (lambda _msg: None)
    try:
        stage("IK branches and seam NLP")
        seam = plan_seam(task, branch=branch, all_branches=all_branches)
        stage("time law (ruckig)")
        timed = time_parametrize(task, seam.path)
        traj = timed.trajectory
        stage("verification")
        ver = verify_trajectory(
            task.robot,
            traj,
            samples=seam.samples,
            speed=task.speed,
            workpiece=task.workpiece,
            steady=timed.cruise_windows,
        )
        ver.raise_for_violations()  # LimitViolation naming the worst one
        report = plan_report(task, seam)
        report["timing"] = timed.report()
        report["verification"] = ver.as_dict()
        stage("writing files")
        tmp = Path(tempfile.mkdtemp(prefix=".plan-", dir=out))
        try:
            q = seam.path.q
            write_csv(tmp / PATH_CSV, ["s", *[f"q{i}" for i in range(1, 7)]], [seam.path.s, *q.T])
            traj.write_csv(tmp / TRAJECTORY_CSV)
            write_json(tmp / REPORT_JSON, report)
            pngs = []
            if plot:
                from .plots import plot_joint_trajectory, plot_tcp_speed

                pngs.append(plot_joint_trajectory(traj, task.robot, tmp / PLAN_PLOTS[0]))
                pngs.append(plot_tcp_speed(traj, task.robot, task.speed, tmp / PLAN_PLOTS[1]))
            _clear_stale(out)
            files = []
            for f in [tmp / n for n in PLAN_FILES] + pngs:
                os.replace(f, out / f.name)
                files.append(out / f.name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        _clear_stale(out)
        if created and not any(out.iterdir()):
            out.rmdir()  # leave no empty folder behind either
        raise
    return PlanOutcome(seam=seam, timed=timed, verification=ver, report=report, files=tuple(files))
