"""The timeline's segments and its sampling on the grid ``t_k = k dt``.

Every instant where the robot is at rest is a grid point: the joint moves and the
approach/retract lines last a whole number of steps (ruckig's ``minimum_duration`` stretches
them to it), and each rest on the seam (corner, end, dwells) is held until the next grid point.
So the sample where the weld starts is the seam start at rest, exactly. A sample on a boundary
belongs to the segment that starts there (:func:`sample_timeline`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from weldopt.ceilings import MAX_TRAJECTORY_SAMPLES
from weldopt.core.trajectory import Trajectory
from weldopt.errors import Infeasible
from weldopt.planning.timing.path_bounds import PathBounds
from weldopt.planning.timing.time_law import PathTimeLaw, round_sig

__all__ = ["SegmentTiming", "Piece", "hold_piece", "law_piece", "build_timeline", "sample_timeline"]


@dataclass(frozen=True)
class SegmentTiming:
    """One segment of the timeline.

    Attributes:
        name: ``"move to stand-off"``, ``"approach line"``, ``"dwell start"``, ``"seam piece 0"``,
            ``"corner 0"``, ``"dwell end"``, ``"retract line"``, ``"move home"``.
        kind: ``"joint_move"``, ``"line"``, ``"seam"``, ``"turn"`` (the torch turning at rest at a corner) or ``"hold"``.
        phase: One of :data:`weldopt.core.trajectory.PHASES`.
        arc_on: True when the arc is on during the segment.
        t_start: [s].
        t_end: [s].
        peak_speed: Largest TCP path speed [m/s] (``line`` and ``seam``), else ``None``.
        cruise: ``(t0, t1)`` absolute times of the constant-speed part [s] (``seam`` and
            ``line`` that reach their speed), else ``None``.
        bounds: The path-parameter bounds (``line`` and ``seam``), else ``None``.
        first_sample: For ``seam``: the first seam sample of the piece.
        last_sample: For ``seam``: the last seam sample of the piece.
        gas_on: True when the shielding gas flows (``None``: as ``arc_on``; the ``[process]``
            pre- and post-flow and the burnback have gas without arc).
    """

    name: str
    kind: str
    phase: str
    arc_on: bool
    t_start: float
    t_end: float
    peak_speed: float | None = None
    cruise: tuple[float, float] | None = None
    bounds: PathBounds | None = None
    first_sample: int | None = None
    last_sample: int | None = None
    gas_on: bool | None = None

    @property
    def gas(self) -> bool:
        """Whether the gas flows during the segment."""
        return self.arc_on if self.gas_on is None else self.gas_on

    @property
    def duration(self) -> float:
        """[s]."""
        return self.t_end - self.t_start

    @property
    def cruise_reached(self) -> bool | None:
        """For ``seam``: whether the travel speed is reached; ``None`` for other kinds."""
        return None if self.kind != "seam" else self.cruise is not None

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        out: dict[str, Any] = {
            "name": self.name,
            "kind": self.kind,
            "phase": self.phase,
            "arc_on": self.arc_on,
            "gas_on": self.gas,
            "t_start_s": self.t_start,
            "t_end_s": self.t_end,
        }
        if self.bounds is not None:
            out.update(
                peak_speed_m_s=self.peak_speed,
                cruise_s=list(self.cruise) if self.cruise else None,
                bounds={
                    "velocity_m_s": self.bounds.velocity,
                    "acceleration_m_s2": self.bounds.acceleration,
                    "jerk_m_s3": self.bounds.jerk,
                },
            )
        if self.kind == "seam":
            out.update(
                first_sample=self.first_sample,
                last_sample=self.last_sample,
                cruise_reached=self.cruise_reached,
            )
        return out


@dataclass(frozen=True)
class Piece:
    """A timeline segment: its summary, and its joint state and seam arc length at local times.

    ``evaluate(tau)`` gives, at local times ``tau`` ``(K,)`` [s], the joint state ``(4, K, 6)``
    (``q``, ``qd``, ``qdd``, ``qddd``) and the seam arc length reached ``(K,)`` [m].
    """

    info: SegmentTiming
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def _at_s(
    state: Callable[[np.ndarray], np.ndarray], s: float
) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """``evaluate`` of a piece off the seam's progress: the joint state, the arc length ``s``."""
    return lambda tau: (state(tau), np.full(len(tau), s))


def hold_piece(
    name: str,
    phase: str,
    arc_on: bool,
    t0: float,
    t1: float,
    q: np.ndarray,
    s: float,
    gas_on: bool | None = None,
) -> Piece:
    """A rest at ``q`` from ``t0`` to ``t1`` [s] (a dwell, a corner stop), seam arc length ``s``."""
    qh = np.array(q, dtype=float)

    def state(tau: np.ndarray) -> np.ndarray:
        out = np.zeros((4, len(tau), len(qh)))
        out[0] = qh
        return out

    return Piece(SegmentTiming(name, "hold", phase, arc_on, t0, t1, gas_on=gas_on), _at_s(state, s))


def law_piece(
    name: str,
    kind: str,
    phase: str,
    arc_on: bool,
    t0: float,
    law: PathTimeLaw,
    seam_s: float | None,
    **extra: Any,
) -> Piece:
    """A segment timed by ``law`` from ``t0`` [s] (a line or a seam piece).

    ``seam_s``: the seam arc length held during the segment [m] (a line), or ``None`` for a
    seam piece, whose law's parameter is the arc length (evaluated once for both).
    """
    cruise = None if law.cruise is None else (t0 + law.cruise[0], t0 + law.cruise[1])
    if kind == "seam" and not law.cruise_reached:
        cruise = None
    info = SegmentTiming(
        name,
        kind,
        phase,
        arc_on,
        t0,
        t0 + law.duration,
        law.peak_speed,
        cruise,
        law.bounds,
        **extra,
    )
    if seam_s is not None:
        return Piece(info, _at_s(law.joint_state, seam_s))

    def evaluate(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        st = law.s_state(tau)
        return law.joint_state_at(st), st[0]

    return Piece(info, evaluate)


def build_timeline(
    dt: float,
    dwell_start: float,
    dwell_end: float,
    q_path: np.ndarray,
    s_path: np.ndarray,
    seam_laws: list[PathTimeLaw],
    law_in: PathTimeLaw,
    law_out: PathTimeLaw,
    move_in: Any,
    move_out: Any,
    *,
    preflow: float = 0.0,
    burnback: float = 0.0,
    postflow: float = 0.0,
    corner_arc: bool = True,
) -> tuple[list[Piece], float]:
    """The segments in order, with grid-aligned rests, and the end time [s].

    Args:
        dt: The sampling period [s]; every rest starts on the grid.
        dwell_start: Dwell at the seam start, arc on [s].
        dwell_end: Crater-fill dwell at the seam end [s].
        q_path: ``(N, 6)`` the seam's joint path [rad].
        s_path: ``(N,)`` its arc length [m].
        seam_laws: The time law of every seam piece, in order.
        law_in: The approach line's law.
        law_out: The retract line's law.
        move_in: The joint move from home to the stand-off (a ``JointMove``).
        move_out: The joint move from the stand-off to home.
        preflow: ``[process]`` gas before the arc, at rest on the seam start [s].
        burnback: ``[process]`` arc off, gas on, at rest on the seam end, after the crater fill [s].
        postflow: ``[process]`` gas after the burnback, at rest [s].
        corner_arc: ``[process] corner_arc``: whether the arc stays on while the torch turns at
            rest at a stopped corner (else it goes off for the turn, the gas on, and strikes again
            at rest after it).
    """

    def grid_up(t: float) -> float:
        return math.ceil(t / dt - 1e-9) * dt

    def on_grid(t: float) -> float:
        return round(t / dt) * dt

    s_end = float(s_path[-1])
    timeline: list[Piece] = []
    t = 0.0
    if move_in.duration > 0.0:
        info = SegmentTiming(
            "move to stand-off", "joint_move", "approach", False, t, t + move_in.duration
        )
        timeline.append(Piece(info, _at_s(move_in.joint_state, float(s_path[0]))))
        t = on_grid(t + move_in.duration)
    timeline.append(
        law_piece("approach line", "line", "approach", False, t, law_in, float(s_path[0]))
    )
    t = on_grid(t + law_in.duration)
    if preflow > 0.0:
        t1 = grid_up(t + preflow)
        timeline.append(
            hold_piece("preflow", "weld", False, t, t1, q_path[0], float(s_path[0]), gas_on=True)
        )
        t = t1
    if dwell_start > 0.0:
        t1 = grid_up(t + dwell_start)
        timeline.append(hold_piece("dwell start", "weld", True, t, t1, q_path[0], float(s_path[0])))
        t = t1
    turns = 0
    for n, law in enumerate(seam_laws):
        i0 = law.path.first_sample
        i1 = i0 + len(law.path.s) - 1
        turn = law.path.label.startswith("corner turn")  # the torch turns at rest at a corner
        arc = corner_arc or not turn
        timeline.append(
            law_piece(
                law.path.label.split(" (")[0] if turn else f"seam piece {n - turns}",
                "turn" if turn else "seam",
                "weld",
                arc,
                t,
                law,
                None,
                first_sample=i0,
                last_sample=i1,
                **({} if arc else {"gas_on": True}),
            )
        )
        turns += turn
        t_stop = t + law.duration
        last = n == len(seam_laws) - 1
        t1 = max(grid_up(t_stop + (dwell_end if last else 0.0)), t_stop)
        timeline.append(
            hold_piece(
                "dwell end" if last else f"corner {n}",
                "weld",
                True,
                t_stop,
                t1,
                q_path[i1],
                float(s_path[i1]),
            )
        )
        t = on_grid(t1)
    for name, rest in (("burnback", burnback), ("postflow", postflow)):
        if rest > 0.0:
            t1 = grid_up(t + rest)
            timeline.append(hold_piece(name, "weld", False, t, t1, q_path[-1], s_end, gas_on=True))
            t = t1
    timeline.append(law_piece("retract line", "line", "retract", False, t, law_out, s_end))
    t = on_grid(t + law_out.duration)
    if move_out.duration > 0.0:
        info = SegmentTiming("move home", "joint_move", "retract", False, t, t + move_out.duration)
        timeline.append(Piece(info, _at_s(move_out.joint_state, s_end)))
        t = on_grid(t + move_out.duration)
    return timeline, t


def _too_many_samples(timeline: list[Piece], t: float, dt: float, n_steps: int) -> Infeasible:
    longest = max(timeline, key=lambda pc: pc.info.duration).info
    field_of = {
        "dwell start": "timing.dwell_start",
        "dwell end": "timing.dwell_end",
        "preflow": "process.preflow",
        "burnback": "process.burnback",
        "postflow": "process.postflow",
    }
    cause = field_of.get(longest.name)
    if cause:
        rest = t - longest.duration
        advice = (
            f"shorten {cause} to at most {max(MAX_TRAJECTORY_SAMPLES * dt - rest, 0.0):.6g} s "
            "(or raise timing.dt)"
        )
    else:
        advice = f"use timing.dt >= {round_sig(t / MAX_TRAJECTORY_SAMPLES, 3, up=True):g} s"
    return Infeasible(
        f"the timed motion would last {t:.6g} s: {n_steps} samples of timing.dt = {dt:g} s, "
        f"more than the ceiling of {MAX_TRAJECTORY_SAMPLES:,} samples per plan "
        f"(MAX_TRAJECTORY_SAMPLES); its longest part is the "
        f"{longest.name} ({longest.duration:.6g} s"
        + (f", {cause}" if cause else "")
        + "): "
        + advice,
    )


def sample_timeline(timeline: list[Piece], t: float, dt: float, q_home: np.ndarray) -> Trajectory:
    """The timeline sampled at ``k dt``: a sample on a boundary belongs to the segment after it.

    ``q_home`` is ``(6,)``, or the stacked ``(6 + n,)`` of a plan with a positioner (the
    trajectory's ``e`` columns are then the last ``n``).
    """
    n_steps = round(t / dt)
    if n_steps > MAX_TRAJECTORY_SAMPLES:
        raise _too_many_samples(timeline, t, dt, n_steps)
    tk = np.arange(n_steps + 1) * dt
    starts = np.array([p.info.t_start for p in timeline])
    which = np.clip(np.searchsorted(starts, tk + 1e-9 * dt, side="right") - 1, 0, len(timeline) - 1)
    # every sample belongs to one piece, which writes its state and arc length
    state = np.empty((4, len(tk), len(q_home)))
    s_traj = np.empty(len(tk))
    # the samples of piece i: which == i, a run of the grid when the starts are in order
    ordered = bool(np.all(which[1:] >= which[:-1]))
    present: list[int] = []  # the pieces that have samples
    for i, piece in enumerate(timeline):
        m: slice | np.ndarray
        if ordered:
            a, b = (int(np.searchsorted(which, i, side=side)) for side in ("left", "right"))
            if a == b:
                continue
            m = slice(a, b)
        else:
            m = which == i
            if not np.any(m):
                continue
        present.append(i)
        info = piece.info
        tau = np.clip(tk[m] - info.t_start, 0.0, info.duration)
        state[:, m], s_traj[m] = piece.evaluate(tau)
    # the labels by piece, indexed by each sample's piece (the text width: the present labels')
    slot = np.zeros(len(timeline), dtype=np.intp)
    slot[present] = np.arange(len(present))
    at = slot[which]
    phase = np.array([timeline[i].info.phase for i in present], dtype=str)[at]
    arc = np.array([timeline[i].info.arc_on for i in present], dtype=bool)[at]
    gas = np.array([timeline[i].info.gas for i in present], dtype=bool)[at]
    # the motion ends at rest at home, exactly
    state[0, -1] = q_home
    state[1:, -1] = 0.0
    return Trajectory.stacked(
        tk,
        state[0],
        state[1],
        state[2],
        state[3],
        phase=phase,
        arc_on=arc,
        s=s_traj,
        gas_on=gas,
    )
