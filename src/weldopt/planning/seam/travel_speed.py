"""The travel speed along the seam: split at the corners, checked once, carried on.

The seam is split at its polyline corners (:func:`seam_pieces`: the torch stops at each one,
``timing.corners = "stop"``), each piece becomes a :class:`~weldopt.planning.timing.joint_path.JointPath`
and the travel speed is checked against the highest constant speed of every piece
(:func:`check_travel_speed`). The result, a :class:`TravelSpeed` (the speed, the pieces and
their speed limits), is what the time law then uses, so the check is not repeated.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from weldopt.core.blend import turn_angle
from weldopt.errors import Infeasible
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.path_bounds import SpeedLimit, infeasible_speed, speed_limit
from weldopt.planning.timing.time_law import holdable_speed

if TYPE_CHECKING:
    from weldopt.core.seam import Seam, SeamSamples
    from weldopt.kinematics.robot import JointLimits, Robot
    from weldopt.planning.seam.nlp import PathResult

__all__ = [
    "CORNER_ANGLE_TOL",
    "LIMIT_MARGIN",
    "TravelSpeed",
    "check_travel_speed",
    "held_speed",
    "with_held_speed",
    "seam_pieces",
    "seam_travel_speed",
    "with_margin",
]

CORNER_ANGLE_TOL = 1e-3
"""Turn between consecutive segments above which the torch stops at the corner [rad].

Smaller kinks (and tangent joins such as line-to-arc) are traversed at constant speed: the
spline rounds them within one sample step and the joint bounds include the resulting
``q''`` and ``q'''``."""

LIMIT_MARGIN = 1e-6
"""The time law plans against the joint velocity, acceleration and jerk limits reduced by this
fraction, so that the peaks, which the bounds let reach the limits exactly, stay strictly
below them after sampling and round-off (the verification then reports ratios <= 1)."""


def seam_pieces(
    samples: SeamSamples, seam: Seam | None = None, angle_tol: float = CORNER_ANGLE_TOL
) -> list[tuple[int, int]]:
    """Split the seam at its corners: where ``samples.segment`` changes and the direction turns.

    Args:
        samples: The seam samples.
        seam: The seam geometry; its segments' end and start tangents decide the turn (exact).
            Without it, the sample tangents either side of the join are compared.
        angle_tol: Turn above which the join is a corner [rad].

    Returns:
        ``[(i0, i1), ...]`` inclusive sample ranges of the pieces; consecutive pieces share the
        corner sample.
    """
    seg = np.asarray(samples.segment)
    cuts = [0]
    for k in np.flatnonzero(seg[1:] != seg[:-1]):
        a, b = int(seg[k]), int(seg[k + 1])
        if seam is not None and b < len(seam.segments):
            t_in = seam.segments[a].tangent(np.ones(1))[0]
            t_out = seam.segments[b].tangent(np.zeros(1))[0]
        else:
            t_in, t_out = samples.tangent[k], samples.tangent[k + 1]
        if turn_angle(t_in, t_out) > angle_tol:
            cuts.append(int(k))
    for i0, i1 in samples.turns:  # a turn at rest is a piece of its own: from rest to rest
        cuts += [i0, i1]
    cuts.append(len(seg) - 1)
    cuts = sorted(set(cuts))
    return [(cuts[i], cuts[i + 1]) for i in range(len(cuts) - 1) if cuts[i + 1] > cuts[i]]


def with_margin(limits: JointLimits) -> JointLimits:
    """The limits with velocity, acceleration and jerk reduced by :data:`LIMIT_MARGIN`."""
    f = 1.0 - LIMIT_MARGIN
    return replace(
        limits,
        velocity=limits.velocity * f,
        acceleration=limits.acceleration * f,
        jerk=limits.jerk * f,
    )


@dataclass(frozen=True)
class TravelSpeed:
    """A travel speed checked along a seam path: what :func:`check_travel_speed` found.

    Attributes:
        speed: The travel speed [m/s], feasible at constant speed on every piece.
        pieces: The joint paths of the seam pieces (split at the corners), in order.
        piece_limits: The highest constant speed of each piece and where it binds.
        limit: The lowest of them (the seam's highest feasible travel speed).
        turns: Per piece: whether it is a torch's turn at rest at a corner (its path parameter
            the virtual progress of :data:`~weldopt.core.seam.TURN_LENGTH`; timed from rest to
            rest at most at the travel speed, not held to it).
    """

    speed: float
    pieces: tuple[JointPath, ...]
    piece_limits: tuple[SpeedLimit, ...]
    limit: SpeedLimit
    turns: tuple[bool, ...] = ()

    def is_turn(self, n: int) -> bool:
        """Whether piece ``n`` is a turn at rest."""
        return bool(self.turns) and self.turns[n]


def check_travel_speed(
    samples: SeamSamples,
    q: np.ndarray,
    speed: float,
    limits: JointLimits,
    seam: Seam | None = None,
    *,
    s: np.ndarray | None = None,
) -> TravelSpeed:
    """Check that a constant travel speed along a seam path respects every joint limit.

    The seam is split at its corners (:func:`seam_pieces`); on each piece the highest constant
    speed is :func:`~weldopt.planning.timing.path_bounds.speed_limit`'s (joint velocity, and
    acceleration and jerk at constant speed).

    Args:
        samples: The seam samples.
        q: ``(N, 6)`` joint path along them [rad].
        speed: Travel speed [m/s].
        limits: The joint limits.
        seam: The seam geometry (decides the corners exactly), if known.
        s: ``(N,)`` path parameter [m] (default ``samples.s``).

    Returns:
        The checked speed, with the pieces' joint paths and speed limits (the time law uses
        them as they are).

    Raises:
        Infeasible: ``speed`` is above the highest feasible speed of some piece; the message
            names the sample, the joint and that speed, and the highest speed the seam can
            hold (``joint``, ``sample``, ``feasible``).
    """
    s_path = np.asarray(samples.s if s is None else s, dtype=float)
    q_path = np.asarray(q, dtype=float)
    pieces = seam_pieces(samples, seam)
    turn_ranges = set(samples.turns)
    turns = tuple((i0, i1) in turn_ranges for i0, i1 in pieces)

    def label(n: int, i0: int, i1: int) -> str:
        if turns[n]:
            return f"corner turn {sum(turns[:n])} (samples {i0}-{i1})"
        return f"seam piece {n} (samples {i0}-{i1})" if len(pieces) > 1 else "seam"

    seam_paths = tuple(
        JointPath(s_path[i0 : i1 + 1], q_path[i0 : i1 + 1], first_sample=i0, label=label(n, i0, i1))
        for n, (i0, i1) in enumerate(pieces)
    )
    limits_sp = tuple(speed_limit(p, limits) for p in seam_paths)
    travel = [n for n in range(len(seam_paths)) if not turns[n]]  # turns are not held to it
    worst_piece = min(travel, key=lambda n: limits_sp[n].speed)
    worst = limits_sp[worst_piece]
    if speed > worst.speed * (1.0 + 1e-12):
        exc = infeasible_speed("travel speed", speed, worst, limits, seam_paths[worst_piece])
        raise with_held_speed(exc, [seam_paths[n] for n in travel], limits)
    return TravelSpeed(float(speed), seam_paths, limits_sp, worst, turns)


def held_speed(paths: Sequence[JointPath], limits: JointLimits) -> float:
    """The highest speed every path holds.

    :func:`~weldopt.planning.timing.time_law.holdable_speed` against the limits less
    :data:`LIMIT_MARGIN`, as the law plans.
    """
    lim = with_margin(limits)
    return min(holdable_speed(p, lim) for p in paths)


def with_held_speed(exc: Infeasible, paths: Sequence[JointPath], limits: JointLimits) -> Infeasible:
    """``exc`` (a speed too high) extended by the highest travel speed the seam can hold."""
    held = held_speed(paths, limits)
    return Infeasible(
        f"{exc}; the highest travel speed the seam can hold, ramps included, is {held:.4g} m/s",
        joint=exc.joint,
        sample=exc.sample,
        feasible=held,
    )


def seam_travel_speed(
    robot: Robot, path: PathResult, speed: float, seam: Seam | None = None
) -> TravelSpeed:
    """Check the travel speed on a solved seam path, against the limits the time law plans with.

    :func:`~weldopt.planning.seam.travel_speed.check_travel_speed` on ``path`` against the robot's
    limits less :data:`~weldopt.planning.seam.travel_speed.LIMIT_MARGIN`: its result is what
    :func:`weldopt.planning.seam.timeline.time_parametrize` uses (pass it as ``speed``; it is not checked again).

    Args:
        robot: The robot.
        path: The seam path (``path.q`` ``(N, 6)``, ``path.s``, ``path.samples``).
        speed: Travel speed [m/s].
        seam: The seam geometry (decides the corners exactly), if known.

    Raises:
        Infeasible: The speed is above the highest feasible one on some piece.
    """
    return check_travel_speed(
        path.samples,
        np.asarray(path.q, dtype=float),
        speed,
        with_margin(robot.limits),
        seam,
        s=np.asarray(path.s, dtype=float),
    )
