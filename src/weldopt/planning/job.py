"""A welding job: several seams in one cell, ordered, joined by collision-free air moves, proven.

:func:`plan_job` plans every seam (and, with ``reverse = "allow"``, every seam reversed) with
the single-seam stages (:func:`~weldopt.planning.seam_plan.plan_seam`,
:func:`~weldopt.planning.timeline.time_parametrize`, :func:`~weldopt.planning.verify.verify_trajectory`),
keeps of each its approach line, weld and retract line (from rest at the stand-off to rest at
the stand-off), chooses the order (:mod:`weldopt.planning.sequence`), joins the pieces by air
moves (:mod:`weldopt.planning.air_moves`: home -> first seam, seam -> seam, last seam -> home)
and proves the whole trajectory collision-free (:mod:`weldopt.planning.collision`).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from weldopt.core.seam import Arc, Line, Seam, discretize
from weldopt.core.trajectory import Trajectory
from weldopt.errors import WeldoptError
from weldopt.planning.air_moves import AirMove, air_move
from weldopt.planning.collision import CollisionFound, build_collision_model, check_motion
from weldopt.planning.seam_clearance import SeamClearance, clearance_slots
from weldopt.planning.sequence import best_order
from weldopt.planning.time_law import joint_move
from weldopt.planning.travel_speed import with_margin

if TYPE_CHECKING:
    from collections.abc import Callable

    from weldopt.core.seam import SeamSamples
    from weldopt.core.workpiece import Workpiece
    from weldopt.kinematics.robot import Robot
    from weldopt.planning.cell import Cell
    from weldopt.planning.seam_nlp import OptimizeOptions, SeamNLP
    from weldopt.planning.timeline import TimingOptions

DETOUR_FACTOR = 3.0
"""Estimated duration of a detour, relative to the blocked straight move, when ordering seams."""

__all__ = [
    "DETOUR_FACTOR",
    "JobSeam",
    "SequenceOptions",
    "JobSpec",
    "JobPlan",
    "plan_job",
    "reversed_seam",
]


@dataclass(frozen=True)
class JobSeam:
    """One ``[[seam]]`` of a job (frame 0).

    Attributes:
        name: Its name.
        seam: Geometry [m, frame 0].
        orientation: ``(3, 3)`` torch orientation ``R_0_tcp``.
        speed: Travel speed [m/s].
        step: Discretisation step [m].
    """

    name: str
    seam: Seam
    orientation: np.ndarray
    speed: float
    step: float


@dataclass(frozen=True)
class SequenceOptions:
    """``[sequence]``: ``order`` ``"given"`` | ``"shortest"``; ``reverse`` ``"allow"`` | ``"never"``."""

    order: str = "given"
    reverse: str = "allow"


@dataclass(frozen=True)
class JobSpec:
    """The job part of a task: the cell, the seams, the sequencing options."""

    cell: Cell
    seams: tuple[JobSeam, ...]
    sequence: SequenceOptions = field(default_factory=SequenceOptions)


@dataclass(frozen=True)
class JobPlan:
    """The planned job.

    Attributes:
        trajectory: The whole job, sampled at ``timing.dt``; ``seam`` labels the welds.
        order: ``[(seam name, reversed)]`` in the order welded.
        seams: Per seam welded: the single-seam plan's report figures.
        air_moves: The air moves, in order.
        collision: The ``collision`` section of ``report.json``.
        cycle: ``{"cycle_time_s", "weld_time_s", "air_time_s", ...}``.
        compute_time_s: Wall time [s].
    """

    trajectory: Trajectory
    order: tuple[tuple[str, bool], ...]
    seams: tuple[dict, ...]
    air_moves: tuple[AirMove, ...]
    collision: dict
    cycle: dict
    compute_time_s: float
    plans: tuple[Any, ...] = ()

    def report(self) -> dict[str, Any]:
        """The ``job`` part of ``report.json``."""
        return {
            "order": [{"seam": n, "reversed": r} for n, r in self.order],
            "seams": list(self.seams),
            "air_moves": [
                {
                    "method": m.method,
                    "n_samples": len(m.q),
                    "waypoints": len(m.waypoints),
                    "planning_time_s": m.planning_time_s,
                }
                for m in self.air_moves
            ],
            **self.cycle,
            "compute_time_s": self.compute_time_s,
        }


def reversed_seam(seam: Seam) -> Seam:
    """The same seam run from its end to its start."""
    segs: list[Line | Arc] = []
    for sg in seam.segments[::-1]:
        segs.append(
            Line(sg.end, sg.start) if isinstance(sg, Line) else Arc(sg.end, sg.via, sg.start)
        )
    return Seam(tuple(segs))


def _named(exc: WeldoptError, prefix: str) -> WeldoptError:
    exc.args = (f"{prefix}: {exc.args[0] if exc.args else exc}", *exc.args[1:])
    return exc


@dataclass(frozen=True)
class _Piece:
    name: str
    reversed: bool
    plan: Any
    timed: Any
    rows: slice
    verification: Any


def _plan_piece(robot, js, rev, workpiece, optimize, timing, model, nlp=None):  # type: ignore[no-untyped-def]
    from weldopt.planning.seam_plan import plan_seam
    from weldopt.planning.timeline import time_parametrize
    from weldopt.planning.verify import verify_trajectory

    seam = reversed_seam(js.seam) if rev else js.seam
    label = f"seam {js.name!r}" + (" (reversed)" if rev else "")
    try:
        samples = discretize(seam, js.orientation, js.step)
        plan = plan_seam(
            robot,
            samples,
            optimize,
            speed=js.speed,
            workpiece=workpiece,
            seam=seam,
            home=timing.home,
            clearance=SeamClearance(model, float(timing.standoff)),
            problem=None if nlp is None else nlp(samples, clearance_slots(optimize.orientation)),
        )
        try:
            check_motion(model, plan.path.q, what=label, describe=lambda k: f"seam sample {k}")
        except CollisionFound as exc:
            rounds = plan.path.extras.get("clearance_rounds")
            if rounds is not None:  # tool_axis: say what freedom was tried
                exc.args = (
                    f"{exc.args[0]}; the free roll and the work/travel angle windows "
                    f"(±{optimize.work_angle_window_deg:g}°, ±{optimize.travel_angle_window_deg:g}°) "
                    f"could not keep the margin ({rounds} constrained re-solves): widen "
                    "optimize.work_angle_window_deg / travel_angle_window_deg or move the body",
                    *exc.args[1:],
                )
            raise
        timed = time_parametrize(
            robot, plan.path, plan.travel, timing, workpiece, seam=seam, frame="tcp", step=js.step
        )
        ver = verify_trajectory(
            robot,
            timed.trajectory,
            samples=plan.samples,
            speed=js.speed,
            workpiece=workpiece,
            steady=timed.cruise_windows,
            tcp=timed.tcp,
        )
        ver.raise_for_violations()
    except WeldoptError as exc:
        raise _named(exc, label) from None
    dt = timed.trajectory.dt
    segs = timed.segments
    k0 = int(round(segs[0].t_end / dt)) if segs[0].kind == "joint_move" else 0
    k1 = (
        int(round(segs[-1].t_start / dt))
        if segs[-1].kind == "joint_move"
        else len(timed.trajectory) - 1
    )
    rows = slice(k0, k1 + 1)  # without the single-seam plan's joint moves from and to home
    tr = timed.trajectory
    # the approach and retract lines, before any air move is planned to them (the seam's samples
    # are checked above, and the whole job between samples at the end)
    lines = k0 + np.flatnonzero(np.isin(tr.phase[rows], ("approach", "retract")))
    try:
        check_motion(
            model,
            tr.q[lines],
            tr.qd[lines],
            dt,
            what=label,
            describe=lambda k: f"its {tr.phase[lines[k]]} (sample {lines[k]} of its plan)",
        )
    except WeldoptError as exc:
        raise _named(exc, label) from None
    return _Piece(js.name, rev, plan, timed, rows, ver)


def plan_job(
    robot: Robot,
    job: JobSpec,
    workpiece: Workpiece,
    optimize: OptimizeOptions,
    timing: TimingOptions,
    *,
    on_stage: Any = None,
    nlp: Callable[[SeamSamples, int], SeamNLP] | None = None,
) -> JobPlan:
    """Plan a whole job: every seam, the order, the air moves, and the collision proof.

    Args:
        robot: The robot (tool applied).
        job: Cell, seams (frame 0) and sequencing options.
        workpiece: The plate (frame 0).
        optimize: Seam NLP options.
        timing: Time-law options (``dt``, ``home``, stand-off).
        on_stage: Called with a short description as each stage starts.
        nlp: ``nlp(samples, clearance_slots)`` gives a built seam NLP for a seam's samples,
            to reuse (:func:`weldopt.planning.seam_plan.plan_seam`'s ``problem``; a study's
            cache); default: each seam builds its own.

    Returns:
        The plan.

    Raises:
        CollisionFound: At home (an obstacle overlapping the robot), on a seam (naming it, the
            sample, the part and the body), or anywhere on the trajectory.
        WeldoptError: A seam cannot be planned (its name leads the message), or no air move is
            found (naming the two seams).
    """
    t_wall = _time.perf_counter()
    stage = on_stage or (lambda _m: None)
    model = build_collision_model(robot, job.cell)
    home = np.asarray(timing.home if timing.home is not None else robot.home, dtype=float)
    try:
        check_motion(model, home[None], what="the home configuration")
    except CollisionFound as exc:
        raise _named(exc, "a body overlaps the robot (or its base) at home") from None
    dirs = 2 if job.sequence.reverse == "allow" and job.sequence.order == "shortest" else 1
    pieces: dict[tuple[int, int], _Piece] = {}
    for i, js in enumerate(job.seams):
        for d in range(dirs):
            stage(f"seam {js.name!r}" + (" reversed" if d else ""))
            pieces[(i, d)] = _plan_piece(
                robot, js, bool(d), workpiece, optimize, timing, model, nlp
            )
    lim = with_margin(robot.limits)

    def q_first(i: int, d: int) -> np.ndarray:
        p = pieces[(i, d)]
        return p.timed.trajectory.q[p.rows.start]

    def q_last(i: int, d: int) -> np.ndarray:
        p = pieces[(i, d)]
        return p.timed.trajectory.q[p.rows.stop - 1]

    def cost(a: np.ndarray, b: np.ndarray) -> float:
        mv = joint_move(a, b, lim, grid=timing.dt)
        if mv.duration == 0.0:
            return 0.0
        tau = np.arange(int(round(mv.duration / timing.dt)) + 1) * timing.dt
        st = mv.joint_state(tau)
        try:
            check_motion(model, st[0], st[1], timing.dt)
        except CollisionFound:
            return DETOUR_FACTOR * mv.duration  # a detour: estimated, not planned yet
        return mv.duration

    n = len(job.seams)
    if job.sequence.order == "shortest":
        tour, _ = best_order(
            n,
            dirs,
            lambda i, d: cost(home, q_first(i, d)),
            lambda a, b: cost(q_last(*a), q_first(*b)),
            lambda i, d: cost(q_last(i, d), home),
        )
    else:
        tour = [(i, 0) for i in range(n)]
    dt = float(timing.dt)
    stage("air moves")
    blocks: list[tuple[str, Any]] = []
    moves: list[AirMove] = []
    prev_q, prev_name = home, "home"
    for i, d in tour:
        name = job.seams[i].name
        mv = air_move(model, prev_q, q_first(i, d), lim, dt, what=_between(prev_name, name))
        moves.append(mv)
        blocks.append(("air", mv))
        blocks.append(("seam", pieces[(i, d)]))
        prev_q, prev_name = q_last(i, d), name
    mv = air_move(model, prev_q, home, lim, dt, what=_between(prev_name, "home"))
    moves.append(mv)
    blocks.append(("air", mv))
    traj = _concatenate(blocks, dt)
    stage("collision proof")
    phases = traj.phase
    clear = check_motion(
        model,
        traj.q,
        traj.qd,
        dt,
        what="the job trajectory",
        describe=lambda k: f"t = {traj.t[k]:.3f} s (sample {k}, {phases[k]})",
    )
    weld = float(np.count_nonzero(traj.phase == "weld")) * dt
    air = float(np.count_nonzero(traj.phase == "air")) * dt
    seams_report = []
    for i, d in tour:
        p = pieces[(i, d)]
        seams_report.append(
            {
                "name": p.name,
                "reversed": p.reversed,
                "branch": p.plan.path.branch,
                "n_samples": len(p.plan.samples),
                "seam_length_m": float(p.plan.samples.s[-1]),
                "speed_m_s": float(p.timed.speed),
                "max_position_error_m": p.plan.path.max_position_error_m,
                "phase_durations_s": p.timed.phase_durations,
            }
        )
        seams_report[-1]["weld_duration_s"] = p.timed.phase_durations.get("weld", 0.0)
    k = clear.sample
    collision = {
        "checked": True,
        "margin_m": model.margin,
        "min_distance_m": clear.min_distance_m,
        "min_proven_distance_m": clear.min_proven_m,
        "closest": {
            "robot_part": clear.robot_part,
            "body": clear.body,
            "t_s": float(traj.t[k]),
            "phase": str(traj.phase[k]),
            "seam": str(traj.seam[k]) if traj.seam is not None else "",
        },
        "n_samples": clear.n_samples,
        "n_pairs": clear.n_pairs,
        "pairs": [list(model.pair_name(p)) for p in range(len(model.pairs))],
    }
    cycle = {
        "cycle_duration_s": traj.duration,
        "weld_duration_s": weld,
        "air_duration_s": air,
        "approach_retract_duration_s": traj.duration - weld - air,
    }
    return JobPlan(
        trajectory=traj,
        order=tuple((job.seams[i].name, bool(d)) for i, d in tour),
        seams=tuple(seams_report),
        air_moves=tuple(moves),
        collision=collision,
        cycle=cycle,
        compute_time_s=_time.perf_counter() - t_wall,
        plans=tuple(pieces[s] for s in tour),
    )


def _between(a: str, b: str) -> str:
    fa = "home" if a == "home" else f"seam {a!r}"
    fb = "home" if b == "home" else f"seam {b!r}"
    return f"the air move from {fa} to {fb}"


def _concatenate(blocks: list[tuple[str, Any]], dt: float) -> Trajectory:
    """One trajectory: each block's samples after the previous block's last (shared at rest)."""
    qs, qds, qdds, qddds, phases, arcs, seams, ss = [], [], [], [], [], [], [], []
    for j, (kind, b) in enumerate(blocks):
        first = 0 if j == 0 else 1  # the previous block's last sample is this one's first
        if kind == "air":
            sl = slice(first, len(b.q))
            m = len(b.q) - first
            qs.append(b.q[sl])
            qds.append(b.qd[sl])
            qdds.append(b.qdd[sl])
            qddds.append(b.qddd[sl])  # noqa: E702
            phases.append(np.full(m, "air"))
            arcs.append(np.zeros(m, dtype=bool))
            seams.append(np.full(m, "", dtype=object))
            ss.append(np.full(m, np.nan))
        else:
            tr = b.timed.trajectory
            r = slice(b.rows.start + first, b.rows.stop)
            qs.append(tr.q[r])
            qds.append(tr.qd[r])
            qdds.append(tr.qdd[r])  # noqa: E702
            qddds.append(np.asarray(tr.qddd)[r])
            ph = tr.phase[r]
            phases.append(ph)
            arcs.append(tr.arc_on[r])
            seams.append(np.where(ph == "weld", b.name, "").astype(object))
            ss.append(np.asarray(tr.s)[r] if tr.s is not None else np.full(len(ph), np.nan))
    q = np.concatenate(qs)
    return Trajectory(
        t=np.arange(len(q)) * dt,
        q=q,
        qd=np.concatenate(qds),
        qdd=np.concatenate(qdds),
        phase=np.concatenate(phases),
        arc_on=np.concatenate(arcs),
        s=np.concatenate(ss),
        qddd=np.concatenate(qddds),
        seam=np.concatenate(seams).astype(str),
    )
