"""Air moves between seams: the jerk-limited joint move when it is clear, else an OMPL detour.

:func:`air_move` first tries the synchronised ruckig joint move
(:func:`weldopt.planning.timing.time_law.joint_move`), sampled on the grid and proven collision-free
(:func:`weldopt.planning.cell.collision.check_motion`). When it is not, a joint path is planned with
OMPL (RRTConnect in the 6-D joint box, validity by coal distances at least the margin plus
:data:`DETOUR_INFLATION` — or less, down to the margin, when the move's start or end is itself
closer than that —, seeded with :data:`SEED` so that a plan is reproducible), simplified and
shortcut, densified to straight joint-space pieces of at most :data:`DENSIFY_STEPS`, fitted by the
project's spline (:class:`~weldopt.planning.timing.joint_path.JointPath`, parameter: the joint-space arc
length [rad]) and timed rest to rest by the jerk-limited path time law
(:func:`~weldopt.planning.timing.time_law.time_path`); then it is sampled and proven again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from weldopt.errors import Infeasible
from weldopt.planning.cell.collision import CollisionFound, check_motion
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.time_law import joint_move, time_path

if TYPE_CHECKING:
    from weldopt.kinematics.robot import JointLimits
    from weldopt.planning.cell.collision import CollisionModel

__all__ = ["AirMove", "air_move", "SEED", "TIME_BUDGET_S", "DETOUR_INFLATION", "DENSIFY_STEPS"]

SEED = 14
"""Seed of OMPL's random generator (reproducible detours)."""
TIME_BUDGET_S = 3.0
"""Planning time OMPL gets per move [s]."""
DETOUR_INFLATION = 0.01
"""Extra clearance [m] the OMPL states keep beyond the margin (room for the smoothing and the
motion bound)."""
DENSIFY_STEPS = (math.inf, 0.3, 0.1, 0.02)
"""Longest straight joint-space piece [rad] of the densified detour, tried in turn: the spline
through the OMPL waypoints alone first (smooth, fast), then ever closer to the proven polyline."""


@dataclass(frozen=True)
class AirMove:
    """A timed move in the air, sampled on the grid from rest to rest.

    Attributes:
        q: ``(K, 6)`` [rad], ``q[0]`` the start and ``q[-1]`` the target.
        qd: ``(K, 6)`` [rad/s].
        qdd: ``(K, 6)`` [rad/s^2].
        qddd: ``(K, 6)`` [rad/s^3].
        method: ``"joint_move"`` (ruckig) or ``"ompl"`` (a detour).
        planning_time_s: Wall time spent on it [s].
        waypoints: ``(W, 6)`` the simplified OMPL path (``method == "ompl"``), else ``(2, 6)``.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    method: str
    planning_time_s: float
    waypoints: np.ndarray

    @property
    def duration(self) -> float:
        """Number of steps times ``dt``; see :func:`air_move` [s]."""
        return float(len(self.q) - 1)


def _sample(state: np.ndarray) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(state[i]) for i in range(4))


def air_move(
    model: CollisionModel,
    q_start: np.ndarray,
    q_target: np.ndarray,
    limits: JointLimits,
    dt: float,
    *,
    what: str,
    time_budget: float = TIME_BUDGET_S,
) -> AirMove:
    """A collision-free rest-to-rest move from ``q_start`` to ``q_target`` on the grid ``k dt``.

    Args:
        model: The collision model.
        q_start: ``(6,)`` [rad].
        q_target: ``(6,)`` [rad].
        limits: The (margined) joint limits the move respects.
        dt: Grid [s].
        what: What the move is, for messages (``"the air move from seam 'a' to seam 'b'"``).
        time_budget: OMPL's planning time [s].

    Returns:
        The move.

    Raises:
        Infeasible: No collision-free move found in the time budget (``what`` is named).
    """
    import time

    t0 = time.perf_counter()
    mv = joint_move(q_start, q_target, limits, grid=dt)
    n = max(1, int(round(mv.duration / dt)))
    tau = np.arange(n + 1) * dt
    q, qd, qdd, qddd = (
        _sample(mv.joint_state(tau))
        if mv.duration > 0
        else (np.tile(q_start, (2, 1)), *(np.zeros((2, 6)) for _ in range(3)))
    )
    try:
        check_motion(model, q, qd, dt, what=what)
        wp = np.array([q_start, q_target], dtype=float)
        return AirMove(q, qd, qdd, qddd, "joint_move", time.perf_counter() - t0, wp)
    except CollisionFound:
        pass
    wp = _ompl_path(model, np.asarray(q_start), np.asarray(q_target), limits, what, time_budget)
    last: CollisionFound | None = None
    for step in DENSIFY_STEPS:  # the smoothest spline first; closer to the polyline if it hits
        q, qd, qdd, qddd = _time_waypoints(wp, limits, dt, step)
        try:
            check_motion(model, q, qd, dt, what=what)  # proven again after smoothing and timing
        except CollisionFound as exc:
            last = exc
            continue
        return AirMove(q, qd, qdd, qddd, "ompl", time.perf_counter() - t0, wp)
    assert last is not None
    raise last


def _time_waypoints(
    wp: np.ndarray, limits: JointLimits, dt: float, step: float
) -> tuple[np.ndarray, ...]:
    """Densify, fit the spline, time it with the jerk-limited path law; sampled on the grid."""
    pts = [wp[0]]
    for a, b in zip(wp[:-1], wp[1:], strict=True):
        m = max(1, int(math.ceil(np.linalg.norm(b - a) / step))) if math.isfinite(step) else 1
        pts.extend(a + (b - a) * (i / m) for i in range(1, m + 1))
    P = np.array(pts)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    path = JointPath(s, P, label="air move")
    speed = 10.0  # [rad/s of joint-space arc length]: capped below by the joint limits
    for _ in range(4):
        try:
            law = time_path(path, limits, speed, grid=dt, what="air-move speed")
            break
        except Infeasible as exc:
            if exc.feasible is None:
                raise
            speed = 0.98 * float(exc.feasible)
    else:  # pragma: no cover - time_path's feasible speed is feasible
        raise Infeasible("the air move could not be timed")
    n = max(1, int(round(law.duration / dt)))
    return _sample(law.joint_state(np.arange(n + 1) * dt))


def _ompl_path(
    model: CollisionModel,
    a: np.ndarray,
    b: np.ndarray,
    limits: JointLimits,
    what: str,
    budget: float,
) -> np.ndarray:
    """``(W, 6)`` a simplified RRTConnect path from ``a`` to ``b`` (OMPL, seeded)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.RNG.setSeed(SEED)
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    lo, hi = np.asarray(limits.position_lower), np.asarray(limits.position_upper)
    for i in range(6):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    # the inflation is asked for away from the ends; an end that is itself closer (a tilted torch
    # at its stand-off) only needs the margin, or OMPL could never leave it
    ends = float(model.distances(np.array([a, b], dtype=float)).min())
    clear = max(model.margin, min(model.margin + DETOUR_INFLATION, ends))

    def valid(state: object) -> bool:
        q = np.array([state[i] for i in range(6)])  # type: ignore[index]
        return bool(model.distances(q).min() >= clear)

    ss.setStateValidityChecker(valid)
    ss.getSpaceInformation().setStateValidityCheckingResolution(0.005)
    start, goal = space.allocState(), space.allocState()
    for i in range(6):
        start[i], goal[i] = float(a[i]), float(b[i])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    solved = ss.solve(budget)
    if not solved or not ss.haveExactSolutionPath():
        raise Infeasible(
            f"no collision-free path found for {what} within {budget:g} s of planning "
            "(OMPL RRTConnect); move the obstacle or the seams"
        )
    path = ss.getSolutionPath()
    # to convergence, not for a time: a time limit would make the detour depend on the load
    ss.getPathSimplifier().simplifyMax(path)
    return np.array([[path.getState(k)[i] for i in range(6)] for k in range(path.getStateCount())])
