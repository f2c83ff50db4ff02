"""The whole timed weld: approach, arc strike, seam at the travel speed, crater fill, retract.

:func:`time_parametrize` times the seam pieces (:mod:`weldopt.planning.seam.travel_speed`,
:mod:`weldopt.planning.timing.time_law`), the approach and retract lines
(:mod:`weldopt.planning.timing.lines`) and the joint moves from and to home, lays them on one
timeline and samples it. At a polyline corner the torch stops (``timing.corners = "stop"``):
each piece between corners is timed like a whole seam. The arc strikes at rest on the seam
start (arc on from that instant), an optional ``dwell_start`` follows, and an optional
crater-fill ``dwell_end`` at the end; the arc is off from the retract's first sample. The TCP
must stay on the torch side of the workpiece plane during the approach and the retract
(checked on every sample, :func:`weldopt.core.workpiece.torch_side_violations`).

Everything is sampled on ``t_k = k dt``, every rest starting on that grid
(:mod:`weldopt.planning.timing.segments`).
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from weldopt.core.blend import ORIENTATION_ZONE
from weldopt.core.reductions import column_max
from weldopt.core.workpiece import torch_side_violations
from weldopt.errors import Infeasible, InputError
from weldopt.planning.seam.travel_speed import (
    TravelSpeed,
    check_travel_speed,
    held_speed,
    seam_travel_speed,
    with_held_speed,
    with_margin,
)
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.lines import MIN_STANDOFF, line_paths
from weldopt.planning.timing.path_bounds import SpeedLimit
from weldopt.planning.timing.segments import SegmentTiming, build_timeline, sample_timeline
from weldopt.planning.timing.time_law import PathTimeLaw, joint_move, time_path

if TYPE_CHECKING:
    from weldopt.core.seam import Seam
    from weldopt.core.trajectory import Trajectory
    from weldopt.core.workpiece import Workpiece
    from weldopt.kinematics.positioner import Positioner
    from weldopt.kinematics.robot import JointLimits, Robot
    from weldopt.planning.seam.nlp import PathResult

__all__ = ["TimingOptions", "SegmentTiming", "TimedPlan", "time_parametrize", "seam_travel_speed"]


CORNER_MODES = ("stop", "blend")
"""``corners``: the torch stops at a polyline corner, or the corner is blended by an arc."""


@dataclass(frozen=True)
class TimingOptions:
    """The ``[timing]`` table: time law and approach/retract moves.

    Attributes:
        dt: Sampling period of the trajectory [s].
        standoff: Distance back along the torch axis of the approach/retract point [m].
        approach_speed: Top speed of the straight move onto the seam and off it [m/s].
        dwell_start: Dwell at the seam start with the arc on, before moving [s].
        dwell_end: Crater-fill dwell at the seam end, arc on [s].
        corners: ``"stop"``: the torch comes to rest at each polyline corner; ``"blend"``: the
            corners were replaced by arcs of ``blend_radius`` (:func:`weldopt.core.blend.blend_corners`,
            done on the seam before planning), the travel speed is held through them.
        home: ``(6,)`` start and end configuration [rad], or ``None`` for the robot's home.
        air_speed_scale: Fraction in ``(0, 1]`` of the joint velocity, acceleration and jerk
            limits used off the seam (the moves from and to home, the approach and retract lines).
        blend_radius: The corner arcs' radius [m] with ``corners = "blend"``.
        preflow: ``[process]``: gas on at the seam start, at rest, arc off [s] (before
            ``dwell_start``, the ignition).
        burnback: ``[process]``: arc off, wire burning back, at rest [s] (after ``dwell_end``,
            the crater fill).
        postflow: ``[process]``: gas on, arc off, at rest, then the retract [s].
        orientation_zone: Half-width [m] of travel of a blended corner's orientation window:
            with torch angles, the torch turns from one leg's frame to the next over the
            window centred on the arc (:func:`weldopt.core.blend.orientation_windows`), with
            continuous rate, acceleration and jerk; the position stays on the arc.
        corner_arc: ``[process]``: with torch angles and ``corners = "stop"`` the torch turns at
            rest at each corner; ``True``: the arc stays on through the turn, ``False``: it goes
            off for the turn (the gas stays on) and strikes again at rest after it.
    """

    dt: float = 0.004
    standoff: float = 0.05
    approach_speed: float = 0.05
    dwell_start: float = 0.0
    dwell_end: float = 0.0
    corners: str = "stop"
    home: np.ndarray | None = None
    air_speed_scale: float = 0.5
    blend_radius: float | None = None
    preflow: float = 0.0
    burnback: float = 0.0
    postflow: float = 0.0
    orientation_zone: float = ORIENTATION_ZONE
    corner_arc: bool = True

    def __post_init__(self) -> None:
        """The options' range rules (the task reader names the file and field).

        Raises:
            OptionError: ``dt`` over 0.1 s, ``air_speed_scale`` outside ``(0, 1]``, ``corners``
                unknown, ``corners = "blend"`` without ``blend_radius`` or a radius without it.
        """
        from weldopt.errors import OptionError

        if self.dt > 0.1:
            raise OptionError("dt", f"must be at most 0.1 s, got {self.dt:g}")
        if not 0.0 < self.air_speed_scale <= 1.0:
            raise OptionError(
                "air_speed_scale", f"must be in (0, 1], got {self.air_speed_scale:g}"
            )
        if self.corners not in CORNER_MODES:
            raise OptionError(
                "corners", f"must be one of 'stop', 'blend', got {self.corners!r}"
            )
        if self.corners == "blend" and self.blend_radius is None:
            raise OptionError("blend_radius", 'corners = "blend" needs blend_radius [m]')
        if self.corners != "blend" and self.blend_radius is not None:
            raise OptionError("blend_radius", 'blend_radius needs corners = "blend"')
        if not 0.0 < self.orientation_zone <= 1.0:
            raise OptionError(
                "orientation_zone", f"must be in (0, 1] m, got {self.orientation_zone:g}"
            )


@dataclass(frozen=True)
class TimedPlan:
    """The timed motion and its report.

    Attributes:
        trajectory: The sampled trajectory (with ``qddd`` and ``s``).
        segments: The timeline, in order.
        peak_ratios: ``{"velocity", "acceleration", "jerk"}`` -> ``(6,)`` (``(6 + n,)`` on a
            positioner: the arm's joints, then the axes): the largest ``|qd|/v``, ``|qdd|/a``,
            ``|qddd|/j`` over the samples, per joint.
        speed: The travel speed [m/s].
        speed_limit: The highest feasible travel speed on the seam and where it binds.
        min_plane_distance: ``{phase: signed distance [m]}``: the closest TCP approach to the
            workpiece plane in each phase (> 0: torch side).
        compute_time_s: Wall time of :func:`time_parametrize` [s].
        tcp: ``(K, 4, 4)`` the pose of the seam frame (``frame``, ``T_0_tcp``) at every
            trajectory sample, by the batched MDH product
            (:meth:`~weldopt.kinematics.robot.Robot.fk_explicit`, equal to Pinocchio's
            :meth:`~weldopt.kinematics.robot.Robot.fk` to round-off and 9x faster on a batch) of
            ``trajectory.q`` (computed for the workpiece-plane check; the verifications take it
            instead of computing it again), or ``None``.
    """

    trajectory: Trajectory
    segments: tuple[SegmentTiming, ...]
    peak_ratios: dict[str, np.ndarray]
    speed: float
    speed_limit: SpeedLimit
    min_plane_distance: dict[str, float]
    compute_time_s: float
    tcp: np.ndarray | None = None
    tcp_part: np.ndarray | None = None
    """``(K, 4, 4)`` on a positioner: the seam frame's pose in the table frame (the TCP
    relative to the part: its speed is the travel speed), else ``None``."""

    @property
    def phase_durations(self) -> dict[str, float]:
        """Duration of each phase [s] (from the timeline)."""
        out: dict[str, float] = {}
        for sgm in self.segments:
            out[sgm.phase] = out.get(sgm.phase, 0.0) + sgm.duration
        return out

    @property
    def cruise_windows(self) -> tuple[tuple[float, float], ...]:
        """Absolute ``(t0, t1)`` [s] of each seam piece's constant-speed part."""
        return tuple(
            sgm.cruise for sgm in self.segments if sgm.kind == "seam" and sgm.cruise is not None
        )

    @property
    def cruise_reached(self) -> bool:
        """True when every seam piece reaches the travel speed."""
        return all(sgm.cruise is not None for sgm in self.segments if sgm.kind == "seam")

    @property
    def weld_window(self) -> tuple[float, float]:
        """``(t0, t1)`` [s]: the arc strikes at ``t0`` (at rest, seam start) and ends at ``t1``."""
        w = [sgm for sgm in self.segments if sgm.phase == "weld" and sgm.arc_on]
        return (w[0].t_start, w[-1].t_end)

    @property
    def events(self) -> list[dict[str, Any]]:
        """The arc's timeline: ``[{"t_s", "event"}]`` in order.

        Events: ``gas_on``, ``arc_on``, ``travel_start``, ``travel_end``, ``arc_off``,
        ``gas_off`` (the gas flows with the arc when ``[process]`` gives no pre/post-flow).
        """
        out: list[dict[str, Any]] = []
        gas = arc = False
        seams = [sgm for sgm in self.segments if sgm.kind == "seam"]
        for sgm in self.segments:
            if sgm.gas and not gas:
                out.append({"t_s": sgm.t_start, "event": "gas_on"})
            if sgm.arc_on and not arc:
                out.append({"t_s": sgm.t_start, "event": "arc_on"})
            if sgm is seams[0]:
                out.append({"t_s": sgm.t_start, "event": "travel_start"})
            if arc and not sgm.arc_on:
                out.append({"t_s": sgm.t_start, "event": "arc_off"})
            if gas and not sgm.gas:
                out.append({"t_s": sgm.t_start, "event": "gas_off"})
            if sgm is seams[-1]:
                out.append({"t_s": sgm.t_end, "event": "travel_end"})
            gas, arc = sgm.gas, sgm.arc_on
        return sorted(out, key=lambda e: e["t_s"])

    def report(self) -> dict[str, Any]:
        """The ``timing`` part of ``report.json`` (plain Python)."""
        from weldopt._io import report_dict

        lim = self.speed_limit
        return report_dict(
            self,
            exclude=("trajectory", "speed_limit", "tcp"),
            keys={
                "peak_ratios": "peak_ratio",
                "speed": "speed_m_s",
                "min_plane_distance": "min_plane_distance_m",
            },
            extra={
                "phase_durations_s": self.phase_durations,
                "duration_s": self.trajectory.duration,
                "dt_s": self.trajectory.dt,
                "n_samples": len(self.trajectory),
                "feasible_speed_m_s": lim.speed,
                "feasible_speed_limited_by": {
                    "quantity": lim.quantity,
                    "joint": f"q{lim.joint + 1}",
                    "sample": lim.sample,
                },
                "cruise_reached": self.cruise_reached,
                "events": self.events,
            },
        )


def time_parametrize(
    robot: Robot,
    path: PathResult,
    speed: float | TravelSpeed,
    options: TimingOptions,
    workpiece: Workpiece,
    *,
    seam: Seam | None = None,
    frame: str = "tcp",
    step: float | None = None,
    home: Sequence[float] | np.ndarray | None = None,
    short_seam: str = "error",
    positioner: Positioner | None = None,
    axes: np.ndarray | None = None,
) -> TimedPlan:
    """Time the whole weld: approach, arc strike, seam at the travel speed, crater fill, retract.

    Args:
        robot: The robot (its limits, FK and IK).
        path: The verified joint path along the seam (``path.q`` ``(N, 6)``, ``path.s``,
            ``path.samples``).
        speed: The travel speed [m/s], or the result of :func:`seam_travel_speed` on this
            path (then it is not checked again).
        options: The ``[timing]`` options (``dt``, ``standoff``, ``approach_speed``, dwells,
            ``home``).
        workpiece: The plate; the TCP stays on the torch side of its nominal plane during the
            approach and the retract.
        seam: The seam geometry (decides the corners exactly), if known.
        frame: The robot frame on the seam (``"tcp"``, or ``"flange"`` without a tool).
        step: Largest spacing of the approach/retract line's IK samples [m] (the seam's
            discretisation step); it is at most ``options.standoff / 4`` either way.
        home: ``(6,)`` start and end configuration [rad]; default ``options.home``, else
            ``robot.home``.
        short_seam: ``"error"`` (default, what ``weldopt plan`` does): a seam piece whose ramps
            up to the travel speed and down from it do not fit in it raises
            :class:`~weldopt.errors.Infeasible` naming the piece and the highest speed it can
            hold (:func:`~weldopt.planning.timing.time_law.holdable_speed`); ``"slow"``: the piece is
            run at the lower peak speed ruckig reaches (:attr:`SegmentTiming.cruise_reached`).
        positioner: The positioner carrying the seam, with ``axes``: the time law then runs
            over the stacked ``(q, e)`` against both limits (the axes at rest at ``axes[0]``
            on the approach and at ``axes[-1]`` on the retract, at their home at ``home``),
            and a carried ``workpiece`` is checked in the table frame.
        axes: ``(N, n)`` the positioner's axes at the seam samples (``path.s`` is the part's
            arc length, so the law holds the travel speed relative to the part).

    Returns:
        The timed plan; ``plan.trajectory`` is sampled at ``t_k = k * options.dt``.

    Raises:
        Infeasible: The travel speed (or the approach speed) violates a joint limit somewhere
            (the message names the sample, the joint ``q1..q6`` and the highest feasible speed;
            ``joint``, ``sample`` and ``feasible`` carry them), the travel speed cannot be held
            on a piece (``short_seam="error"``; ``feasible`` is the highest speed every piece
            holds), a speed is so low that a motion would last more than
            :data:`~weldopt.planning.timing.time_law.RUCKIG_MAX_DURATION`, the whole motion needs more
            than :data:`weldopt.ceilings.MAX_TRAJECTORY_SAMPLES` samples, or the TCP crosses
            the workpiece plane during the approach or the retract (the phase and the time are
            named).
        SolverFailed: ruckig returned an error (its code and meaning are named).
        Unreachable: The straight approach or retract line has no IK solution.
        InputError: Malformed path or options (e.g. ``timing.standoff`` below
            :data:`~weldopt.planning.timing.lines.MIN_STANDOFF`).
    """
    t_wall = _time.perf_counter()
    q_path, q_home = _check_inputs(robot, path, options, home, short_seam)
    true = robot.limits  # the ratios are against the robot's own limits
    e_first = e_last = np.zeros(0)
    if positioner is not None:
        from weldopt.kinematics.positioner import stacked_limits

        e_path = np.asarray(axes, dtype=float)
        if e_path.shape != (len(q_path), positioner.n) or not np.all(np.isfinite(e_path)):
            raise InputError(
                f"axes must be finite, ({len(q_path)}, {positioner.n}), got {e_path.shape}"
            )
        e_first, e_last = e_path[0], e_path[-1]
        q_path = np.hstack([q_path, e_path])
        q_home = np.concatenate([q_home[:6], positioner.home])
        true = stacked_limits(robot.limits, positioner)
    lim = with_margin(true)
    s_path = np.asarray(path.s, dtype=float)

    # --- the seam pieces and their laws (speed checked first: the most useful error)
    if isinstance(speed, TravelSpeed):
        travel = speed
        if not np.array_equal(
            np.concatenate([p.q for p in travel.pieces]), _piece_rows(q_path, travel)
        ):
            raise InputError("the travel speed was checked on another path than this one")
    else:
        travel = check_travel_speed(path.samples, q_path, float(speed), lim, seam, s=s_path)
    seam_laws = _seam_laws(travel, lim, true, short_seam)

    # --- approach and retract lines (IK by continuation from the seam's end configurations)
    dt = float(options.dt)
    step = options.standoff / 4.0 if step is None else min(float(step), options.standoff / 4.0)
    T_start = robot.fk(q_path[0, :6], frame)
    T_end = robot.fk(q_path[-1, :6], frame)
    out_in, retract = line_paths(  # the closed form of both lines' points in one batch
        robot,
        [
            (q_path[0, :6], -options.standoff * T_start[:3, 2], "approach line"),
            (q_path[-1, :6], -options.standoff * T_end[:3, 2], "retract line"),
        ],
        step,
        frame=frame,
    )
    approach = _held(out_in, e_first).reversed(label="approach line")
    retract = _held(retract, e_last)
    air = air_limits(lim, options.air_speed_scale)
    law_in = time_path(approach, air, options.approach_speed, grid=dt, what="approach speed")
    law_out = time_path(retract, air, options.approach_speed, grid=dt, what="approach speed")
    move_in = joint_move(q_home, approach.q[0], air, grid=dt)
    move_out = joint_move(retract.q[-1], q_home, air, grid=dt)

    timeline, t_end = build_timeline(
        dt,
        options.dwell_start,
        options.dwell_end,
        q_path,
        s_path,
        seam_laws,
        law_in,
        law_out,
        move_in,
        move_out,
        preflow=options.preflow,
        burnback=options.burnback,
        postflow=options.postflow,
        corner_arc=options.corner_arc,
    )
    traj = sample_timeline(timeline, t_end, dt, q_home)
    tcp = robot.fk_explicit(traj.q, frame)
    tcp.setflags(write=False)
    tcp_part = None
    if positioner is not None:
        tcp_part = np.linalg.inv(positioner.T_0_table(np.asarray(traj.e))) @ tcp
        tcp_part.setflags(write=False)
    min_dist = _torch_side(
        traj, tcp_part if (tcp_part is not None and workpiece.on_positioner) else tcp, workpiece
    )

    ratios = {
        "velocity": column_max(np.abs(traj.xd)) / true.velocity,
        "acceleration": column_max(np.abs(traj.xdd)) / true.acceleration,
        "jerk": column_max(np.abs(np.asarray(traj.xddd))) / true.jerk,
    }
    return TimedPlan(
        trajectory=traj,
        segments=tuple(p.info for p in timeline),
        peak_ratios=ratios,
        speed=float(travel.speed),
        speed_limit=travel.limit,
        min_plane_distance=min_dist,
        compute_time_s=_time.perf_counter() - t_wall,
        tcp=tcp,
        tcp_part=tcp_part,
    )


def _held(line: JointPath, e: np.ndarray) -> JointPath:
    """The arm's line with the positioner's axes held at ``e`` (unchanged without axes)."""
    if not len(e):
        return line
    q = np.hstack([line.q, np.tile(e, (len(line.s), 1))])
    return JointPath(line.s, q, first_sample=line.first_sample, label=line.label)


def air_limits(limits: JointLimits, scale: float) -> JointLimits:
    """The joint limits off the seam: velocity, acceleration and jerk times ``scale`` in (0, 1]."""
    from dataclasses import replace

    return replace(
        limits,
        velocity=limits.velocity * scale,
        acceleration=limits.acceleration * scale,
        jerk=limits.jerk * scale,
    )


def _piece_rows(q_path: np.ndarray, travel: TravelSpeed) -> np.ndarray:
    """The rows of ``q_path`` the pieces of ``travel`` should hold (corner samples twice)."""
    rows = []
    for p in travel.pieces:
        i0 = p.first_sample
        rows.append(q_path[i0 : i0 + len(p.s)])
    return np.concatenate(rows) if rows else q_path[:0]


def _check_inputs(
    robot: Robot,
    path: PathResult,
    options: TimingOptions,
    home: Sequence[float] | np.ndarray | None,
    short_seam: str,
) -> tuple[np.ndarray, np.ndarray]:
    """The seam's ``(N, 6)`` joint path and the ``(6,)`` home, after checking the inputs."""
    if short_seam not in ("slow", "error"):
        raise InputError(f"short_seam must be 'slow' or 'error', got {short_seam!r}")
    q_path = np.asarray(path.q, dtype=float)
    samples = path.samples
    if (
        q_path.ndim != 2
        or q_path.shape[1] != 6
        or q_path.shape[0] != len(samples)
        or q_path.shape[0] < 2
    ):
        raise InputError(
            f"path.q must be (N, 6) with one row per seam sample (N = {len(samples)}), "
            f"got {q_path.shape}"
        )
    if not getattr(path, "ok", True):
        raise InputError(f"the seam path is not verified (status {path.status!r}): {path.message}")
    if home is None:
        home = options.home if options.home is not None else robot.home
    q_home = np.array(home, dtype=float)
    if q_home.shape != (6,) or not robot.limits.within_position(q_home):
        raise InputError("home must be 6 joint values [rad] within the position limits")
    if not options.standoff >= MIN_STANDOFF:
        raise InputError(
            f"timing.standoff = {options.standoff:g} m is shorter than {MIN_STANDOFF * 1e3:g} mm: "
            "the approach and retract lines would be round-off, not motion; use a stand-off of a "
            "few mm or more"
        )
    return q_path, q_home


def _seam_laws(
    travel: TravelSpeed, lim: JointLimits, robot_limits: JointLimits, short_seam: str
) -> list[PathTimeLaw]:
    """The time law of every seam piece at the checked travel speed."""
    seam_paths = travel.pieces
    welded = [p for n, p in enumerate(seam_paths) if not travel.is_turn(n)]
    laws = []
    for n, (seam_path, sp) in enumerate(zip(seam_paths, travel.piece_limits, strict=True)):
        if travel.is_turn(n):  # from rest to rest, at most at the travel speed (virtual progress)
            v = min(travel.speed, sp.speed * (1.0 - 1e-9))
            laws.append(time_path(seam_path, lim, v, what="corner turn speed", limit=sp))
            continue
        try:
            laws.append(time_path(seam_path, lim, travel.speed, what="travel speed", limit=sp))
        except Infeasible as exc:
            if exc.feasible is None:  # not a speed-too-high failure
                raise
            raise with_held_speed(exc, welded, robot_limits) from None
    short = [
        law for n, law in enumerate(laws) if not law.cruise_reached and not travel.is_turn(n)
    ]
    if short and short_seam == "error":
        law = min(short, key=lambda lw: lw.peak_speed / travel.speed)
        held = held_speed(welded, robot_limits)
        raise Infeasible(
            f"travel speed {travel.speed:g} m/s cannot be held on the {law.path.label} "
            f"({law.path.length * 1e3:.4g} mm long): the jerk-limited ramps up to it and down "
            f"from it need more than the piece's length, so the TCP would peak at "
            f"{law.peak_speed:.6g} m/s; the highest travel speed the seam can hold is "
            f"{held:.4g} m/s",
            sample=law.path.first_sample,
            feasible=held,
        )
    return laws


def _torch_side(traj: Trajectory, tcp: np.ndarray, workpiece: Workpiece) -> dict[str, float]:
    """``{phase: closest signed distance to the plane}``; raises when the approach or retract crosses it.

    ``tcp`` is ``(K, 4, 4)``: the seam frame's pose at every sample of ``traj``.
    """
    dist = workpiece.nominal_distance(tcp[:, :3, 3])
    crossing = torch_side_violations(dist)
    min_dist: dict[str, float] = {}
    for ph in ("approach", "weld", "retract"):
        m = traj.phase == ph
        if np.any(m):
            min_dist[ph] = float(dist[m].min())
        behind = np.flatnonzero(m & crossing)
        if ph != "weld" and len(behind):
            k = int(behind[0])
            deepest = float(-dist[behind].min())
            raise Infeasible(
                f"the TCP crosses the workpiece plane during the {ph} at t = {traj.t[k]:.3f} s "
                f"(sample {k}; up to {deepest * 1e3:.2f} mm behind the plate surface); choose "
                "another home configuration or a larger stand-off",
                sample=k,
            )
    return min_dist
