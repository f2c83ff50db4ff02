"""The straight approach and retract lines: a TCP line at constant orientation, by IK.

From home a joint move goes to the stand-off configuration, then the TCP moves straight along
the torch axis onto the seam start, ``standoff`` [m], with constant orientation; that line is
solved by continuation from the path's first configuration (so the line ends on it exactly),
interpolated like the seam (:class:`~weldopt.planning.timing.joint_path.JointPath`) and timed by the
same 1-DOF law capped at ``approach_speed``. The retract mirrors it from the seam end
(:func:`line_path`).

Continuation: for a robot the closed form solves, every point of the line is solved at once
(:meth:`~weldopt.kinematics.robot.Robot.ik_batch`, all branches) and each takes the solution
nearest the previous point's; that is the iterative IK's answer from the previous point
whenever the solution moves continuously (each joint by at most :data:`CONTINUATION_STEP`
between points, every residual below :data:`IK_TOL` by the batch's own FK check). Otherwise
-- another structure, a jump, a residual too large, a point out of reach or outside the limits
-- the line is solved point by point by the iterative IK (Newton steps from the previous
point), which also names the failing point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from weldopt.errors import Infeasible, InputError, Unreachable
from weldopt.planning.timing.joint_path import JointPath

if TYPE_CHECKING:
    from weldopt.kinematics.robot import Robot

__all__ = ["line_path", "line_paths", "MIN_STANDOFF", "IK_TOL", "CONTINUATION_STEP"]

MIN_STANDOFF = 1e-4
"""Shortest ``timing.standoff`` [m] :func:`time_parametrize` accepts. The approach and retract
lines are solved by IK to 1e-12 at ``standoff / 4`` or finer; on a shorter line that residual
is no longer small against the sample spacing, and the spline's third derivative (the jerk
bound) is round-off."""


IK_TOL = 1e-12
"""Residual the IK of each line point is solved to (position [m] and rotation angle [rad])."""

CONTINUATION_STEP = 0.1
"""Largest change of any joint between two points of a line [rad] that the closed-form
continuation accepts as the same solution moving continuously (the points are at most
``standoff / 4`` apart: a few mrad of joint motion at the bundled robots' reach)."""

_IK_MAX_ITER = 50
_IK_MAX_STEP = 0.2  # largest joint step of one IK iteration [rad]


def line_path(
    robot: Robot,
    q_start: np.ndarray,
    displacement: np.ndarray,
    step: float,
    *,
    frame: str = "tcp",
    label: str = "line",
) -> JointPath:
    """The joint path of a straight TCP line at constant orientation, by IK with continuation.

    Args:
        robot: The robot.
        q_start: ``(6,)`` configuration at the line's start [rad]; it is the path's first sample.
        displacement: ``(3,)`` TCP displacement from the start, frame 0 [m].
        step: Largest distance between IK samples [m].
        frame: The robot frame that moves along the line.
        label: Name of the line in messages.

    Returns:
        The path, parameter ``s`` = distance travelled [m].

    Raises:
        Unreachable: The iterative IK does not converge at a point (the sample is named).
        Infeasible: The line leaves the joint position limits.
    """
    sig, poses, q0 = _line_poses(robot, q_start, displacement, step, frame, label)
    qs = _closed_form_continuation(robot, poses, q0, frame)
    if qs is None:
        qs = _iterative_continuation(robot, poses, sig, q0, frame, label)
    return JointPath(sig, np.vstack([q0, qs]), label=label)


def line_paths(
    robot: Robot,
    lines: Sequence[tuple[np.ndarray, np.ndarray, str]],
    step: float,
    *,
    frame: str = "tcp",
) -> list[JointPath]:
    """:func:`line_path` of each ``(q_start, displacement, label)``, in order: the same paths.

    The closed form solves the points of all the lines in one batch (its answer for a pose
    does not depend on the other poses of the batch; one call's fixed cost, ~1 ms, instead of
    one per line); each line is then followed as :func:`line_path` follows it.

    Args:
        robot: The robot.
        lines: ``(q_start (6,) [rad], displacement (3,) [m], label)`` of each line.
        step: Largest distance between IK samples [m].
        frame: The robot frame that moves along the lines.

    Returns:
        The lines' paths, in the order given.

    Raises:
        Unreachable: As :func:`line_path` (the first line's error first).
        Infeasible: As :func:`line_path`.
    """
    try:
        prepared = [_line_poses(robot, q, d, step, frame, label) for q, d, label in lines]
    except InputError:  # raised in line_path's order: line by line
        return [line_path(robot, q, d, step, frame=frame, label=label) for q, d, label in lines]
    poses = np.concatenate([p for _, p, _ in prepared])
    q_ref = np.concatenate([np.repeat(q0[None], len(p), axis=0) for _, p, q0 in prepared])
    try:
        batch = robot.ik_batch(poses, q_ref=q_ref, frame=frame, residual=True)
    except InputError:  # not the closed form's structure (or a pose it refuses): line by line
        return [line_path(robot, q, d, step, frame=frame, label=label) for q, d, label in lines]
    assert batch.residual is not None
    out = []
    start = 0
    for (sig, pts, q0), (_, _, label) in zip(prepared, lines, strict=True):
        rows = slice(start, start + len(pts))
        start += len(pts)
        qs = _follow(robot, batch.q[rows], batch.valid[rows], batch.residual[rows], q0)
        if qs is None:
            qs = _iterative_continuation(robot, pts, sig, q0, frame, label)
        out.append(JointPath(sig, np.vstack([q0, qs]), label=label))
    return out


def _line_poses(
    robot: Robot,
    q_start: np.ndarray,
    displacement: np.ndarray,
    step: float,
    frame: str,
    label: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The line's parameter ``(n + 1,)`` [m], its poses after the start ``(n, 4, 4)`` and ``q0``."""
    d = np.asarray(displacement, dtype=float)
    length = float(np.linalg.norm(d))
    if not length > 0.0:
        raise InputError(f"{label}: zero-length line")
    u = d / length
    T0 = robot.fk(q_start, frame)
    n = max(2, math.ceil(length / step - 1e-9))
    sig = np.linspace(0.0, length, n + 1)
    poses = np.repeat(T0[None], n, axis=0)
    poses[:, :3, 3] = T0[:3, 3] + sig[1:, None] * u
    return sig, poses, np.array(q_start, dtype=float)


def _closed_form_continuation(
    robot: Robot, poses: np.ndarray, q_start: np.ndarray, frame: str
) -> np.ndarray | None:
    """``(n, 6)`` the closed-form solutions of ``poses`` followed from ``q_start``, or None.

    None when the robot is not of the structure the closed form solves, or when the nearest
    solution of some point is missing, farther than :data:`CONTINUATION_STEP` from the previous
    point's, not within :data:`IK_TOL` of its pose, or outside the position limits (the
    iterative continuation then decides, and names the failure).
    """
    try:
        batch = robot.ik_batch(poses, q_ref=q_start, frame=frame, residual=True)
    except InputError:  # not the closed form's structure
        return None
    assert batch.residual is not None
    return _follow(robot, batch.q, batch.valid, batch.residual, q_start)


def _follow(
    robot: Robot, q: np.ndarray, valid: np.ndarray, residual: np.ndarray, q_start: np.ndarray
) -> np.ndarray | None:
    """``(n, 6)`` the batch's solutions ``q`` ``(n, 8, 6)`` followed from ``q_start``, or None.

    ``valid`` and ``residual`` are the batch's ``(n, 8)``; None as
    :func:`_closed_form_continuation` says.

    Point ``k`` takes the valid solution with the smallest largest joint change from point
    ``k - 1``'s (the first such branch on a tie). Any point that fails makes the answer None,
    so the choices are found for all points at once: each round re-chooses every point from
    the previous round's choice of its predecessor, until nothing changes. Point ``k``'s
    choice is final after ``k + 1`` rounds at most (point 0's comes from ``q_start``) whatever
    the first round starts from, so the rounds end, on the choices of the point-by-point rule.
    They start from each point's solution nearest ``q_start``: a line's points move smoothly,
    so that is already every point's choice but where the branch changes, and two rounds end
    (from branch 0 everywhere, each round fixed one more point: ~25 rounds on the bundled lines).
    """
    n = len(q)
    if not bool(np.all(valid.any(axis=1))):
        return None
    rows = np.arange(n)
    jump = np.abs(q - np.asarray(q_start)[None, None, :]).max(axis=2)  # (n, 8)
    jump[~valid] = np.inf
    pick = np.argmin(jump, axis=1)
    for _ in range(n + 1):
        prev = np.vstack([np.asarray(q_start)[None], q[rows[:-1], pick[:-1]]])  # (n, 6)
        jump = np.abs(q - prev[:, None, :]).max(axis=2)  # (n, 8)
        jump[~valid] = np.inf
        new = np.argmin(jump, axis=1)
        if np.array_equal(new, pick):
            break
        pick = new
    best = jump[rows, pick]
    if not (np.all(best <= CONTINUATION_STEP) and np.all(residual[rows, pick] <= IK_TOL)):
        return None
    out = np.array(q[rows, pick])
    if not bool(np.all(robot.limits.within_position(out))):
        return None
    return out


def _iterative_continuation(
    robot: Robot, poses: np.ndarray, sig: np.ndarray, q_start: np.ndarray, frame: str, label: str
) -> np.ndarray:
    """``(n, 6)`` the iterative IK of each of ``poses`` from the previous point's solution."""
    from weldopt.kinematics.ik_iterative import solve_ik_iterative

    qs = [q_start]
    for k, (T, sk) in enumerate(zip(poses, sig[1:], strict=True), start=1):
        ik = solve_ik_iterative(
            robot, T, qs[-1], tol=IK_TOL, max_iter=_IK_MAX_ITER, max_step=_IK_MAX_STEP, frame=frame
        )
        q, err = np.array(ik.q), ik.residual
        if err > 1e-9:
            raise Unreachable(
                f"{label}: no IK solution by continuation at {sk * 1e3:.1f} mm along the line "
                f"(point {T[:3, 3].round(4).tolist()}, residual {err:.1e})",
                sample=k,
            )
        if not robot.limits.within_position(q):
            j = int(
                np.flatnonzero(
                    (q < robot.limits.position_lower) | (q > robot.limits.position_upper)
                )[0]
            )
            raise Infeasible(
                f"{label}: joint q{j + 1} leaves its position limits at {sk * 1e3:.1f} mm along "
                f"the line ({q[j]:.4f} rad outside [{robot.limits.position_lower[j]:.4f}, "
                f"{robot.limits.position_upper[j]:.4f}])",
                joint=j,
                sample=k,
            )
        qs.append(q)
    return np.array(qs[1:])
