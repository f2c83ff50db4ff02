"""Air moves between seams: the joint moves a controller takes, straight between few via points.

:func:`air_move` first tries the direct joint move: the straight joint-space segment from start
to target (what a controller's ``PTP``/``MoveAbsJ`` interpolates) must be proven clear
(:func:`prove_segment`), and the synchronised ruckig move
(:func:`weldopt.planning.timing.time_law.joint_move`) sampled on the grid too
(:func:`weldopt.planning.cell.collision.check_motion`). When either is not, joint paths are
planned with OMPL in the joint box (6-D; with a positioner ``6 + n``-D, the stacked
``x = (q, e)``), validity by coal distances at least the margin plus :data:`DETOUR_INFLATION` (or less, down to the margin, when the move's start or end is itself
closer than that — a *tight* end; such a move is also planned a second time asking for that end's
clearance only within :data:`END_RADIUS_RAD` of it, the margin plus the inflation elsewhere, and
both sets of paths are candidates): :data:`N_SEEDS` RRTConnect runs and :data:`N_BIT` BIT* runs of
:data:`BIT_BATCHES` batches (seeded from :data:`SEED`, a fixed amount of work: a plan is
reproducible). Each is shortened by OMPL's own simplifier (vertex reduction, close-vertex
collapse and shortcutting, to convergence; no B-spline smoothing: what is kept must be straight)
and kept only when each of its edges is proven clear (:func:`prove_segment`). The
:data:`N_TIGHTENED` shortest are reduced to the fewest via points whose straight joint-space
segments are each proven clear (:func:`fewest_vias`: greedy, from each kept point
the farthest vertex it sees; on a move with a tight end also from the path cut into pieces of
:data:`VIA_PIECE_RAD`) and pulled taut (:func:`tighten`), both against the margin plus
:data:`VIA_SLACK_M`, except the segments from or to an end closer than that, proven at the
margin (the end does not move; without this every segment from it is refused and the first
vertices are all kept). The shortest is kept (with a tight end: the fewest via points among those
within :data:`VIA_LENGTH_RATIO` of the shortest; should the proof below refuse it, the next is
tried). Its segments are densified to pieces of at most the
steps of :data:`DENSIFY_STEPS`, fitted by the project's spline
(:class:`~weldopt.planning.timing.joint_path.JointPath`, parameter: the joint-space arc length
[rad]: through every piece's ends, so on the segments up to the spline's rounding of each via
point's corner, which decays within a few pieces) and timed rest to rest by the jerk-limited path time law
(:func:`~weldopt.planning.timing.time_law.time_path`); then it is sampled and proven again,
each via point is moved to its nearest sample (so that the program writes a sample of the plan)
and the straight segments between the moved points are proven once more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from weldopt.errors import Infeasible, InputError
from weldopt.planning.cell.collision import CollisionFound, check_motion
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.time_law import joint_move, time_path

if TYPE_CHECKING:
    from weldopt.kinematics.robot import JointLimits
    from weldopt.planning.cell.collision import CollisionModel

__all__ = [
    "AirMove",
    "air_move",
    "prove_segment",
    "fewest_vias",
    "tighten",
    "path_length",
    "shortened_ompl_paths",
    "SEED",
    "N_SEEDS",
    "N_BIT",
    "BIT_BATCHES",
    "END_RADIUS_RAD",
    "VIA_PIECE_RAD",
    "VIA_LENGTH_RATIO",
    "TIME_BUDGET_S",
    "DETOUR_INFLATION",
    "DENSIFY_STEPS",
    "SEGMENT_STEP_RAD",
]

SEED = 14
"""Seed of OMPL's random generator (reproducible detours): run ``i`` uses ``SEED + i``."""
N_SEEDS = 4
"""OMPL RRTConnect runs per blocked move (each a different way round, often)."""
N_BIT = 2
"""OMPL BIT* runs per blocked move, :data:`BIT_BATCHES` batches each."""
BIT_BATCHES = 6
"""Batches of :data:`BIT_SAMPLES` states of each BIT* run (work, not time: reproducible)."""
N_TIGHTENED = 2
"""The shortest shortened OMPL paths pulled taut (:func:`tighten`); the shortest result kept."""
TIME_BUDGET_S = 3.0
"""Planning time OMPL gets per move [s] (split over the :data:`N_SEEDS` runs)."""
DETOUR_INFLATION = 0.01
"""Extra clearance [m] the OMPL states keep beyond the margin (room for the smoothing and the
motion bound)."""
DENSIFY_STEPS = (0.05, 0.02, 0.005)
"""Longest straight joint-space piece [rad] of the densified polyline, tried in turn: the spline
through the pieces' ends rounds each via point's corner within one piece, ever closer to the
proven polyline."""
SEGMENT_STEP_RAD = 0.02
"""Sample spacing [rad, joint-space norm] of :func:`prove_segment` (the proof refines between)."""
VIA_SLACK_M = 0.002
"""Clearance [m] beyond the margin the via points' segments keep while chosen and pulled taut
(the via points then move to their nearest samples, and the segments are proven again at the
margin)."""
EDGE_STEP_RAD = 0.05
"""Spacing [rad] of the states OMPL checks along an edge (its simplifier's shortcuts too)."""
END_RADIUS_RAD = 0.5
"""Joint-space radius [rad] around a move's end closer than the margin plus
:data:`DETOUR_INFLATION` within which OMPL's states need only the end's own clearance."""
VIA_PIECE_RAD = 0.1
"""Longest piece [rad] of the densified OMPL path whose points may also be via points (a move
with an end closer than the margin plus :data:`DETOUR_INFLATION`)."""
VIA_LENGTH_RATIO = 1.2
"""On a move with an end closer than the margin plus :data:`DETOUR_INFLATION`, the via points
kept are the fewest among the candidates at most this many times the shortest candidate's
length (then the shortest of those); elsewhere the shortest candidate."""
BIT_TIME_CAP = 10.0
"""A BIT* run stops at its batches, or (a safety cap, never reached on the examples) after this
many times the time budget."""
BIT_SAMPLES = 100
"""States per batch of BIT*."""
_FAKE_DT = 1e-6
"""Time step [s] of the constant-speed parametrisation :func:`prove_segment` hands the proof."""


@dataclass(frozen=True)
class AirMove:
    """A timed move in the air, sampled on the grid from rest to rest.

    Attributes:
        q: ``(K, dof)`` [rad], ``q[0]`` the start and ``q[-1]`` the target: the arm's joints,
            then, with a positioner, its axes (the stacked ``x``; ``dof`` the collision
            model's, a prismatic axis' columns in m).
        qd: ``(K, dof)`` [rad/s].
        qdd: ``(K, dof)`` [rad/s^2].
        qddd: ``(K, dof)`` [rad/s^3].
        method: ``"joint_move"`` (ruckig, no via point) or ``"ompl"`` (a detour).
        planning_time_s: Wall time spent on it [s].
        waypoints: ``(W, dof)`` the program's points [rad]: the start, the via points (each
            ``q[k]`` of a sample ``k`` of :attr:`via_samples`) and the target; every straight
            joint-space segment between two consecutive ones is proven clear.
        via_samples: The sample index in ``q`` of each via point (``W - 2`` of them).
        ompl_waypoints: ``(V, dof)`` OMPL's shortened path [rad] the via points were chosen from
            (``(2, dof)`` for a direct move).
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    method: str
    planning_time_s: float
    waypoints: np.ndarray
    via_samples: tuple[int, ...] = ()
    ompl_waypoints: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """Number of steps times ``dt``; see :func:`air_move` [s]."""
        return float(len(self.q) - 1)

    @property
    def length_rad(self) -> float:
        """Joint-space length [rad] of the polyline through :attr:`waypoints`."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())


def _sample(state: np.ndarray) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(state[i]) for i in range(4))


def prove_segment(
    model: CollisionModel, a: np.ndarray, b: np.ndarray, *, what: str = "a joint segment"
) -> None:
    """Prove the straight joint-space segment ``a -> b`` clear of every body by the margin.

    The segment is sampled every :data:`SEGMENT_STEP_RAD` and handed to
    :func:`~weldopt.planning.cell.collision.check_motion` as a constant-speed motion (time step
    ``_FAKE_DT``): its motion bound then covers the half step between samples, and its
    refinement, the cubic Hermite interpolation of constant-speed samples, is the segment itself.

    Args:
        model: The collision model.
        a: ``(dof,)`` [rad].
        b: ``(dof,)`` [rad].
        what: For messages.

    Raises:
        CollisionFound: A sample or the motion between two is closer than the margin.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / SEGMENT_STEP_RAD)))
    u = np.linspace(0.0, 1.0, n + 1)[:, None]
    q = a + u * (b - a)
    qd = np.tile((b - a) / (n * _FAKE_DT), (n + 1, 1))
    check_motion(model, q, qd, _FAKE_DT, what=what)


def _clear(model: CollisionModel, a: np.ndarray, b: np.ndarray) -> bool:
    try:
        prove_segment(model, a, b)
    except CollisionFound:
        return False
    return True


EndModels = tuple["CollisionModel | None", "CollisionModel | None"]
"""The models the segments from a polyline's first point and to its last are proven against
(``None``: the polyline's own model)."""


def _seg_clear(
    model: CollisionModel, ends: EndModels, P: list[np.ndarray] | np.ndarray, i: int, j: int
) -> bool:
    """Whether the segment ``P[i] -> P[j]`` is proven clear.

    Against ``ends[0]`` (``ends[1]``) when it starts (ends) at the polyline's first (last) point
    and that model is given (the lower margin if both), else against ``model``.
    """
    m = ends[0] if i == 0 and ends[0] is not None else model
    if j == len(P) - 1 and ends[1] is not None:
        m = ends[1] if m is model else m if m.margin <= ends[1].margin else ends[1]
    return _clear(m, P[i], P[j])


def fewest_vias(
    model: CollisionModel, path: np.ndarray, *, ends: EndModels = (None, None)
) -> np.ndarray:
    """``(W, dof)`` the fewest of ``path``'s vertices whose straight segments are proven clear.

    Greedy: from each kept vertex, the farthest later vertex it sees by a proven straight
    segment (:func:`prove_segment`) is kept next.

    Args:
        model: The collision model.
        path: ``(V, dof)`` a joint path [rad] whose consecutive vertices the caller proved
            clear (at the true margin: ``model`` may ask for more, and then only keeps them).
        ends: The models the segments from ``path[0]`` and to ``path[-1]`` are proven against
            instead (a move's end closer than ``model``'s margin: see :func:`air_move`).
    """
    kept = [0]
    while kept[-1] < len(path) - 1:
        i = kept[-1]
        for j in range(len(path) - 1, i, -1):
            if j == i + 1 or _seg_clear(model, ends, path, i, j):
                kept.append(j)
                break
    return path[kept]


TIGHTEN_SWEEPS = 12
"""Sweeps of :func:`tighten` at most (it stops when a sweep shortens the path by < 0.5 %)."""
TIGHTEN_PIECE_RAD = 0.3
"""Longest piece [rad] of the polyline :func:`tighten` starts from (each piece's end can slide)."""
TIGHTEN_STEPS = (1.0, 0.5, 0.25, 0.125)
"""Fractions of the way to its neighbours' segment a via point is moved, tried in turn."""


def tighten(
    model: CollisionModel, vias: np.ndarray, *, ends: EndModels = (None, None)
) -> np.ndarray:
    """``(W', dof)`` the polyline pulled taut: each via point moved towards its neighbours' segment.

    Sweep after sweep, each inner point is moved the fraction :data:`TIGHTEN_STEPS` of the way
    to its projection on the straight segment between its neighbours (all the way: dropped),
    the first fraction whose two new segments are proven clear (:func:`prove_segment`) kept;
    then :func:`fewest_vias`. Every segment that moved is proven against ``model``, the others
    are pieces of the input's; the ends do not move.

    Args:
        model: The collision model (its margin may exceed the cell's: a slack).
        vias: ``(W, dof)`` [rad] a polyline whose segments are proven clear at the cell's margin.
        ends: As :func:`fewest_vias`'s.
    """
    wp = [np.asarray(vias[0], dtype=float)]
    for u, v in zip(vias[:-1], vias[1:], strict=True):  # a rubber band: points to slide
        m = max(1, int(math.ceil(float(np.linalg.norm(v - u)) / TIGHTEN_PIECE_RAD)))
        wp.extend(u + (v - u) * (i / m) for i in range(1, m + 1))
    for _ in range(TIGHTEN_SWEEPS):
        before = path_length(np.array(wp))
        i = 1
        while i < len(wp) - 1:
            u, v, w = wp[i - 1], wp[i], wp[i + 1]
            d = w - u
            f = float(np.clip((v - u) @ d / max(float(d @ d), 1e-30), 0.0, 1.0))
            target = u + f * d
            mu = ends[0] if i == 1 and ends[0] is not None else model
            mw = ends[1] if i == len(wp) - 2 and ends[1] is not None else model
            muw = mu if mu.margin <= mw.margin else mw
            for step in TIGHTEN_STEPS:
                if step == 1.0:
                    if _clear(muw, u, w):
                        del wp[i]
                        break
                    continue
                x = v + step * (target - v)
                if _clear(mu, u, x) and _clear(mw, x, w):
                    wp[i] = x
                    i += 1
                    break
            else:
                i += 1
        if path_length(np.array(wp)) > (1.0 - 0.005) * before:
            break
    return fewest_vias(model, np.array(wp), ends=ends)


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
        q_start: ``(dof,)`` [rad]: the stacked ``x = (q, e)`` with a positioner.
        q_target: ``(dof,)`` [rad].
        limits: The limits the move respects, ``(dof,)`` (the air limits: scaled by
            ``[timing] air_speed_scale``; with a positioner the stacked ones,
            :func:`~weldopt.planning.cell.carried.stacked_limits`).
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
    a = model.configurations(q_start, what)[0]
    b = model.configurations(q_target, what)[0]
    if np.shape(limits.velocity) != a.shape:
        raise InputError(
            f"{what}: limits of {np.size(limits.velocity)} joints for configurations of "
            f"{len(a)} (with a positioner: the stacked limits, the arm's then the axes')"
        )
    mv = joint_move(a, b, limits, grid=dt)
    n = max(1, int(round(mv.duration / dt)))
    tau = np.arange(n + 1) * dt
    q, qd, qdd, qddd = (
        _sample(mv.joint_state(tau))
        if mv.duration > 0
        else (np.tile(a, (2, 1)), *(np.zeros((2, len(a))) for _ in range(3)))
    )
    if _clear(model, a, b):  # the controller's straight joint move, and the plan's ruckig move
        try:
            check_motion(model, q, qd, dt, what=what)
            wp = np.array([a, b])
            return AirMove(q, qd, qdd, qddd, "joint_move", time.perf_counter() - t0, wp, (), wp)
        except CollisionFound:
            pass
    # an end closer than the margin plus the inflation (a torch at its stand-off by a clamp):
    # OMPL's states then need only that end's clearance, everywhere (the paths hug the bodies)
    # and also, a second set, only near the ends (the margin plus the inflation elsewhere)
    d_ends = model.distances(np.array([a, b])).min(axis=1)
    tight = bool(d_ends.min() < model.margin + DETOUR_INFLATION)
    paths: list[np.ndarray] = []
    for radius in (0.0, END_RADIUS_RAD) if tight else (0.0,):
        found = [  # RRTConnect finds a way fast, BIT* (a fixed number of batches) a short one
            *_try_paths(model, a, b, limits, what, time_budget, seeds=N_SEEDS, end_radius=radius),
            *_try_paths(
                model,
                a,
                b,
                limits,
                what,
                time_budget,
                seeds=N_BIT,
                planner="BITstar",
                batches=BIT_BATCHES,
                end_radius=radius,
            ),
        ]
        paths.extend(sorted(found, key=path_length)[:N_TIGHTENED])
    if not paths:
        raise Infeasible(
            f"no collision-free path found for {what} within {time_budget:g} s of planning "
            f"(OMPL RRTConnect x {N_SEEDS}, BIT* x {N_BIT}, each edge proven); move the obstacle "
            "or the seams"
        )
    # pulled taut against the margin plus a slack: room for moving the via points to samples;
    # a segment from (to) an end closer than that is proven at the margin (the end stays put)
    taut = replace(model, margin=model.margin + VIA_SLACK_M)
    ends: EndModels = (
        model if d_ends[0] < taut.margin else None,
        model if d_ends[1] < taut.margin else None,
    )
    sources = [(P, P) for P in paths]
    if tight:  # the via points may also come from between OMPL's vertices
        sources += [(P, _densify(P, VIA_PIECE_RAD)) for P in paths]
    cands = [(P, tighten(taut, fewest_vias(taut, Q, ends=ends), ends=ends)) for P, Q in sources]
    # the shortest first; with a tight end, the fewest via points among those at most
    # VIA_LENGTH_RATIO x the shortest (then the shortest of those); the others after, shortest
    # first (tried should the proof below refuse the first)
    cap = (VIA_LENGTH_RATIO if tight else 1.0) * min(path_length(V) for _, V in cands)
    cands.sort(
        key=lambda c: (
            path_length(c[1]) > cap,
            len(c[1]) if path_length(c[1]) <= cap else 0,
            path_length(c[1]),
        )
    )
    last: CollisionFound | None = None
    for path, vias in cands:
        for step in DENSIFY_STEPS:  # the smoothest spline first; closer to the polyline if it hits
            q, qd, qdd, qddd = _time_waypoints(vias, limits, dt, step)
            try:
                check_motion(model, q, qd, dt, what=what)  # proven again after smoothing, timing
                ks = tuple(
                    int(np.argmin(np.linalg.norm(q - v, axis=1))) for v in vias[1:-1]
                )  # each via point moved to its nearest sample: the program writes that sample
                wp = np.vstack([a, *(q[k] for k in ks), b])
                for u, v in zip(wp[:-1], wp[1:], strict=True):
                    prove_segment(model, u, v, what=f"{what} (its straight joint segments)")
            except CollisionFound as exc:
                last = exc
                continue
            return AirMove(q, qd, qdd, qddd, "ompl", time.perf_counter() - t0, wp, ks, path)
    assert last is not None
    raise last


def _try_paths(*args: object, **kw: object) -> list[np.ndarray]:
    try:
        return shortened_ompl_paths(*args, **kw)  # type: ignore[arg-type]
    except Infeasible:
        return []


def _densify(P: np.ndarray, step: float) -> np.ndarray:
    """``(V', dof)`` the polyline ``P`` with each segment cut into pieces of at most ``step``."""
    pts = [P[0]]
    for u, v in zip(P[:-1], P[1:], strict=True):
        m = max(1, int(math.ceil(float(np.linalg.norm(v - u)) / step)))
        pts.extend(u + (v - u) * (i / m) for i in range(1, m + 1))
    return np.array(pts)


def _time_waypoints(
    wp: np.ndarray, limits: JointLimits, dt: float, step: float
) -> tuple[np.ndarray, ...]:
    """Densify, fit the spline, time it with the jerk-limited path law; sampled on the grid."""
    pts = [wp[0]]
    for a, b in zip(wp[:-1], wp[1:], strict=True):
        m = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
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


def _path_array(path: object, dof: int) -> np.ndarray:
    return np.array(
        [[path.getState(k)[i] for i in range(dof)] for k in range(path.getStateCount())]  # type: ignore[attr-defined]
    )


def shortened_ompl_paths(
    model: CollisionModel,
    a: np.ndarray,
    b: np.ndarray,
    limits: JointLimits,
    what: str,
    budget: float,
    *,
    seeds: int = N_SEEDS,
    planner: str = "RRTConnect",
    simplify_max: bool = False,
    batches: int = 0,
    end_radius: float = 0.0,
) -> list[np.ndarray]:
    """``[(V, dof)]`` up to ``seeds`` OMPL paths from ``a`` to ``b``, each shortened, each proven.

    Each run (seed ``SEED + i``, ``budget / seeds`` of planning) is shortened by OMPL's
    simplifier to convergence: ``reduceVertices``, ``collapseCloseVertices``,
    ``partialShortcutPath`` until none shortens it, then ``reduceVertices`` once more; with
    ``simplify_max`` by ``simplifyMax`` (which ends with a B-spline smoothing) and then
    ``reduceVertices``. ``planner``: ``"RRTConnect"`` or an asymptotically optimal planner
    (``"RRTstar"``, ``"BITstar"``) given its whole time (the bench's reference). The states keep
    the margin plus :data:`DETOUR_INFLATION`, or, when an end is closer than that, that end's
    clearance (at least the margin): everywhere, or with ``end_radius`` > 0 only within that
    joint-space distance [rad] of the end.

    Raises:
        Infeasible: No run found a path (``what`` is named).
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    dof = int(model.dof)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    lo, hi = np.asarray(limits.position_lower), np.asarray(limits.position_upper)
    for i in range(dof):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    # the inflation is asked for away from the ends; an end that is itself closer (a tilted torch
    # at its stand-off) only needs the margin, or OMPL could never leave it
    high = model.margin + DETOUR_INFLATION
    low = [  # (end, the clearance asked for near it)
        (e, max(model.margin, float(d)))
        for e, d in zip(
            (a, b), model.distances(np.array([a, b], dtype=float)).min(axis=1), strict=True
        )
        if d < high
    ]

    everywhere = min([high, *(c for _, c in low)])  # without end_radius: the closest end's

    def valid(state: object) -> bool:
        q = np.array([state[i] for i in range(dof)])  # type: ignore[index]
        d = model.min_distance(q, high)  # exact below every threshold asked (<= high)
        if end_radius <= 0.0:
            return d >= everywhere
        return d >= high or any(
            d >= c and float(np.linalg.norm(q - e)) <= end_radius for e, c in low
        )

    found: list[np.ndarray] = []
    for run in range(seeds):
        ou.RNG.setSeed(SEED + run)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        # OMPL's edge checks every ~EDGE_STEP_RAD (a fraction of the box's longest extent)
        si.setStateValidityCheckingResolution(EDGE_STEP_RAD / space.getMaximumExtent())
        start, goal = space.allocState(), space.allocState()
        for i in range(dof):
            start[i], goal[i] = float(a[i]), float(b[i])
        ss.setStartAndGoalStates(start, goal)
        pl = getattr(og, planner)(si)
        ss.setPlanner(pl)
        if planner == "BITstar" and batches:  # a fixed amount of work, not of time: reproducible
            pl.setSamplesPerBatch(BIT_SAMPLES)
            ptc = ob.plannerOrTerminationCondition(
                ob.PlannerTerminationCondition(lambda pl=pl: pl.numBatches() > batches),
                ob.timedPlannerTerminationCondition(BIT_TIME_CAP * budget),
            )
            solved = ss.solve(ptc)
        else:
            solved = ss.solve(budget / seeds)
        if not solved or not ss.haveExactSolutionPath():
            continue
        path = ss.getSolutionPath()
        simp = ss.getPathSimplifier()
        # to convergence, not for a time: a time limit would make the path depend on the load
        if simplify_max:
            simp.simplifyMax(path)
        else:
            simp.reduceVertices(path, 0, 0, 0.33)
            simp.collapseCloseVertices(path)
            for _ in range(20):
                if not simp.partialShortcutPath(path):
                    break
        for _ in range(5):
            if not simp.reduceVertices(path):
                break
        P = _path_array(path, dof)
        if all(_clear(model, u, v) for u, v in zip(P[:-1], P[1:], strict=True)):
            found.append(P)  # OMPL checks its edges at discrete states only: each proven here
    if not found:
        raise Infeasible(
            f"no collision-free path found for {what} within {budget:g} s of planning "
            f"(OMPL {planner}, {seeds} runs, each edge proven); move the obstacle or the seams"
        )
    return found


def path_length(P: np.ndarray) -> float:
    """Joint-space length [rad] of the polyline ``P`` ``(V, dof)``."""
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
