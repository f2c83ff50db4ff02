"""``weldopt plan`` as a library call: seam path, time law, verification, and the plan folder replaced only on success."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from weldopt._io import write_csv, write_json
from weldopt.errors import Infeasible, InputError
from weldopt.outputs import PATH_CSV, PLAN_PLOTS, REPORT_JSON, TRAJECTORY_CSV
from weldopt.plan_files import TRAJECTORY_DEG_CSV
from weldopt.plan_folder import PlanFolder, open_plan_folder
from weldopt.plan_manifest import Provenance
from weldopt.planning.seam_plan import SeamPlan, plan_seam
from weldopt.task import Task

if TYPE_CHECKING:
    from weldopt.core.seam import SeamSamples
    from weldopt.core.trajectory import Trajectory
    from weldopt.planning.job import JobPlan
    from weldopt.planning.seam_nlp import SeamNLP
    from weldopt.planning.timeline import TimedPlan
    from weldopt.planning.verify import Verification
    from weldopt.planning.weld_checks import WeldCheck

__all__ = ["PlanOutcome", "plan_task", "plan_task_seam", "run_plan", "plan_report", "PLAN_FILES"]

PLAN_FILES = (PATH_CSV, TRAJECTORY_CSV, REPORT_JSON)
"""The files a successful plan writes (and the PNGs with ``plot``, and the hidden manifest and
copies of the task and robot files). They replace the folder's previous plan in one step, and
only when the plan succeeds: the previous plan's other outputs (its simulation, its PNGs) are
removed in that same step. A failed or interrupted plan leaves the folder exactly as it was."""


@dataclass(frozen=True)
class PlanOutcome:
    """What :func:`plan_task` (in memory) or :func:`run_plan` (and its files) produced.

    Attributes:
        seam: The seam path plan (branches, chosen path).
        timed: The time law result (trajectory and its report), from
            :mod:`weldopt.planning.timeline`.
        verification: The independent check of the trajectory, from
            :mod:`weldopt.planning.verify`.
        report: The content of ``report.json``.
        files: The files written (empty from :func:`plan_task`).
        job: For a job (a task with the cell keys): the whole job (its trajectory is the one
            written); ``seam``, ``timed`` and ``verification`` are then the first seam's.
    """

    seam: SeamPlan
    timed: TimedPlan
    verification: Verification
    report: dict
    files: tuple[Path, ...] = ()
    job: JobPlan | None = None

    @property
    def trajectory(self):  # type: ignore[no-untyped-def]
        """The trajectory written to ``trajectory.csv`` (the job's, for a job)."""
        return self.job.trajectory if self.job is not None else self.timed.trajectory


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


def weld_check(task: Task, timed: TimedPlan) -> WeldCheck:
    """The welder's figures of a timed plan (:func:`weldopt.planning.weld_checks.verify_weld`)."""
    import math

    from weldopt.planning.weld_checks import verify_weld

    o = task.optimize
    nominal = None
    if task.torch is not None:
        nominal = (math.degrees(task.torch.work), math.degrees(task.torch.travel))
    tool_axis = o.orientation == "tool_axis"
    return verify_weld(
        task.robot,
        timed.trajectory,
        task.seam,
        task.workpiece.normal,
        speed=task.speed,
        nominal_deg=nominal,
        window_deg=(o.work_angle_window_deg, o.travel_angle_window_deg) if tool_axis else (0, 0),
        weave=task.weave,
        polyline=task.polyline,
        blends=task.blends,
        steady=timed.cruise_windows,
        frame=task.frame,
        tcp=timed.tcp,
    )


def plan_task(
    task: Task,
    *,
    branch: str | None = None,
    all_branches: bool = False,
    on_stage: Callable[[str], None] | None = None,
    problem: SeamNLP | None = None,
    nlp: Callable[[SeamSamples, int], SeamNLP] | None = None,
) -> PlanOutcome:
    """Plan a task in memory: seam path, time law, verification (no files).

    Stages: IK branches and the seam NLP (:func:`weldopt.planning.seam_plan.plan_seam`), the
    time law (:func:`weldopt.planning.timeline.time_parametrize`), the independent
    verification (:func:`weldopt.planning.verify.verify_trajectory`); each is called with the
    task's values it needs. :func:`run_plan` writes the result into a plan folder.

    Args:
        task: The task.
        branch: Force an IK branch (label).
        all_branches: Solve every usable branch and keep the best.
        on_stage: Called with a short description as each stage starts (progress display).
        problem: A built seam NLP to reuse (:func:`weldopt.planning.seam_plan.plan_seam`'s
            ``problem``; rebuilt when its sample count or formulation does not fit).
        nlp: ``nlp(samples, clearance_slots)`` gives a built seam NLP for a seam's samples (a
            cache, as a study's workers keep), for the task's seam when ``problem`` is not given
            and for each seam of a job (whose ``tool_axis`` seams have clearance rows).

    Returns:
        The outcome (``files`` empty).

    Raises:
        WeldoptError: A stage failed (unreachable, infeasible, solver, limits, bad option);
            a trajectory that fails its verification raises
            :class:`~weldopt.errors.LimitViolation` naming the worst violation.
    """
    from weldopt._interrupts import interrupts_kept

    stage = on_stage or (lambda _msg: None)
    try:
        # native code (CasADi building or solving the NLP, ruckig, coal) may swallow a Ctrl-C;
        # one seen anywhere in the stages is raised when they return, before anything is written
        with interrupts_kept():
            return _plan_task(task, branch, all_branches, stage, problem, nlp)
    except Infeasible as exc:
        if task.weave is None:
            raise
        from weldopt.core.weave import weave_infeasible

        raise weave_infeasible(exc, task.weave, task.speed) from None


def plan_task_seam(
    task: Task,
    *,
    branch: str | None = None,
    all_branches: bool = False,
    problem: SeamNLP | None = None,
) -> SeamPlan:
    """:func:`weldopt.planning.seam_plan.plan_seam` called with ``task``'s values.

    The one place that maps a task (its robot, samples, ``[optimize]``, speed, workpiece, seam
    and home) to the seam stage's typed arguments.
    """
    return plan_seam(
        task.robot,
        task.samples(),
        task.optimize,
        speed=task.speed,
        workpiece=task.workpiece,
        seam=task.seam,
        home=task.timing.home,
        branch=branch,
        all_branches=all_branches,
        problem=problem,
    )


def _plan_task(
    task: Task,
    branch: str | None,
    all_branches: bool,
    stage: Callable[[str], None],
    problem: SeamNLP | None = None,
    nlp: Callable[[SeamSamples, int], SeamNLP] | None = None,
) -> PlanOutcome:
    from weldopt.planning.timeline import time_parametrize
    from weldopt.planning.verify import verify_trajectory

    if task.job is not None:
        return _plan_job(task, stage, nlp)
    if problem is None and nlp is not None:
        problem = nlp(task.samples(), 0)
    stage("IK branches and seam NLP")
    seam = plan_task_seam(task, branch=branch, all_branches=all_branches, problem=problem)
    stage("time law (ruckig)")
    timed = time_parametrize(
        task.robot,
        seam.path,
        seam.travel,
        task.timing,
        task.workpiece,
        seam=task.seam,
        frame=task.frame,
        step=task.step,
    )
    stage("verification")
    ver = verify_trajectory(
        task.robot,
        timed.trajectory,
        samples=seam.samples,
        speed=None if task.weave is not None else task.speed,  # woven: the progress speed
        workpiece=task.workpiece,
        steady=timed.cruise_windows,
        frame=task.frame,
        tcp=timed.tcp,
    )
    ver.raise_for_violations()  # LimitViolation naming the worst one
    weld = weld_check(task, timed)
    weld.raise_for_violations()
    report = plan_report(task, seam)
    report["timing"] = timed.report()
    report["verification"] = ver.as_dict()
    report["weld"] = weld.as_dict()
    return PlanOutcome(seam=seam, timed=timed, verification=ver, report=report)


def _plan_job(
    task: Task,
    stage: Callable[[str], None],
    nlp: Callable[[SeamSamples, int], SeamNLP] | None = None,
) -> PlanOutcome:
    """A task with the cell keys: :func:`weldopt.planning.job.plan_job`, and its report."""
    from weldopt.planning.job import plan_job

    assert task.job is not None
    job = plan_job(
        task.robot,
        task.job,
        task.workpiece,
        task.optimize,
        task.timing,
        on_stage=stage,
        nlp=nlp,
    )
    first = job.plans[0]
    report = plan_report(task, first.plan)
    traj = job.trajectory
    report["timing"] = {
        "duration_s": traj.duration,
        "dt_s": traj.dt,
        "n_samples": len(traj),
        "phase_durations_s": {
            p: float((traj.phase == p).sum()) * traj.dt
            for p in ("approach", "weld", "retract", "air")
        },
        "seams": [p.timed.report() for p in job.plans],
    }
    report["verification"] = {
        "seams": [{"seam": p.name, **p.verification.as_dict()} for p in job.plans]
    }
    report["job"] = job.report()
    report["collision"] = job.collision
    return PlanOutcome(
        seam=first.plan, timed=first.timed, verification=first.verification, report=report, job=job
    )


def _weld_plots(task: Task, traj: Trajectory, folder: Path) -> list[str]:
    """``angles.png`` and, with a weave, ``weave.png`` into ``folder``; their names."""
    import math

    from weldopt.plan_files import WELD_PLOTS
    from weldopt.planning.weld_checks import weld_series
    from weldopt.plots import plot_torch_angles, plot_weave

    series = weld_series(task.robot, traj, task.seam, task.workpiece.normal, task.frame)
    nominal = None
    if task.torch is not None:
        nominal = (math.degrees(task.torch.work), math.degrees(task.torch.travel))
    plot_torch_angles(series, nominal, folder / WELD_PLOTS[0])
    if task.weave is None:
        return [WELD_PLOTS[0]]
    plot_weave(series, task.weave.amplitude, folder / WELD_PLOTS[1])
    return list(WELD_PLOTS)


def run_plan(
    task: Task,
    out_dir: str | Path | PlanFolder,
    *,
    branch: str | None = None,
    all_branches: bool = False,
    plot: bool = False,
    force: bool = False,
    on_stage: Callable[[str], None] | None = None,
    deg: bool = False,
) -> PlanOutcome:
    """Plan a task and write ``path.csv``, ``trajectory.csv`` and ``report.json`` into ``out_dir``.

    The stages are :func:`plan_task`'s. The files are written into a staging folder
    ``out_dir/.weldopt-tmp-*`` and replace the folder's previous plan in one step
    (:meth:`weldopt.plan_folder.PlanFolder.commit`) only when every stage succeeds; the previous
    plan's other outputs (its simulation, its PNGs) go in that same step. On any failure,
    Ctrl-C included, the previous plan in ``out_dir`` stays exactly as it was (or, when there
    was none, nothing is left there) and the error is re-raised. The folder is locked for the
    whole run; files with weldopt's names that weldopt did not write make it refuse the folder
    before anything is done (see :func:`weldopt.plan_folder.open_plan_folder`).

    The task and robot files are read again when planning starts, copied into the folder and
    their SHA-256 recorded, so that ``view`` and ``simulate`` use them as planned; a plan
    whose task or robot file changed while it ran fails.

    Args:
        task: The task.
        out_dir: Output folder (created), or a folder already opened by
            :func:`~weldopt.plan_folder.open_plan_folder` (its lock is then the caller's).
        branch: Force an IK branch (label).
        all_branches: Solve every usable branch and keep the best.
        plot: Also write the PNG plots into ``out_dir``.
        force: Replace files with weldopt's names that weldopt did not write.
        on_stage: Called with a short description as each stage starts (progress display).
        deg: Also write ``trajectory_deg.csv`` (the same rows in degrees).

    Returns:
        The outcome.

    Raises:
        OutputError: The folder is refused (foreign files, another writer, file system).
        WeldoptError: A stage failed (unreachable, infeasible, solver, limits, bad option).
    """
    if isinstance(out_dir, PlanFolder):
        return _plan_into(out_dir, task, branch, all_branches, plot, on_stage, deg)
    with open_plan_folder(out_dir, force=force) as folder:
        return _plan_into(folder, task, branch, all_branches, plot, on_stage, deg)


def _plan_into(
    folder: PlanFolder,
    task: Task,
    branch: str | None,
    all_branches: bool,
    plot: bool,
    on_stage: Callable[[str], None] | None,
    deg: bool = False,
) -> PlanOutcome:
    provenance = Provenance.of(task)
    stage = on_stage or (lambda _msg: None)
    planned = plan_task(task, branch=branch, all_branches=all_branches, on_stage=stage)
    seam, report = planned.seam, planned.report
    traj = planned.trajectory
    stage("writing files")
    tmp = folder.stage()
    if planned.job is not None:  # every seam's path, in the order welded, with its name
        plans = planned.job.plans
        q = np.concatenate([p.plan.path.q for p in plans])
        cols = [np.concatenate([p.plan.path.s for p in plans]), *q.T]
        names_ = np.concatenate([np.full(len(p.plan.path.s), p.name) for p in plans])
        write_csv(tmp / PATH_CSV, ["s", *[f"q{i}" for i in range(1, 7)], "seam"], [*cols, names_])
    else:
        q = seam.path.q
        write_csv(tmp / PATH_CSV, ["s", *[f"q{i}" for i in range(1, 7)]], [seam.path.s, *q.T])
    traj.write_csv(tmp / TRAJECTORY_CSV)
    write_json(tmp / REPORT_JSON, report)
    names = list(PLAN_FILES)
    if deg:
        traj.write_csv_deg(tmp / TRAJECTORY_DEG_CSV)
        names.append(TRAJECTORY_DEG_CSV)
    if plot:
        from weldopt.plots import plot_joint_trajectory, plot_tcp_speed

        plot_joint_trajectory(traj, task.robot, tmp / PLAN_PLOTS[0])
        plot_tcp_speed(traj, task.robot, task.speed, tmp / PLAN_PLOTS[1])
        names.extend(PLAN_PLOTS)
        names.extend(_weld_plots(task, traj, tmp))
    changed = provenance.changed()
    if changed:
        raise InputError(
            f"{', '.join(map(str, changed))} changed while it was being planned; "
            f"{folder.after_failure()}; run 'weldopt plan' again"
        )
    folder.commit(tmp, provenance=provenance)
    files = tuple(folder.path / n for n in names)
    return dataclasses.replace(planned, files=files)
