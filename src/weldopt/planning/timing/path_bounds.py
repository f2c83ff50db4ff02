"""Bounds on the path parameter that keep every joint within its limits.

With ``v = ds/dt``, ``a = d2s/dt2``, ``j = d3s/dt3`` the joint derivatives along a
:class:`~weldopt.planning.timing.joint_path.JointPath` are::

    qd   = q'(s) v
    qdd  = q'(s) a + q''(s) v^2
    qddd = q'(s) j + 3 q''(s) v a + q'''(s) v^3

Let ``m1, m2, m3`` be the exact suprema over a stretch of ``|q_i'|, |q_i''|, |q_i'''|`` for each
joint ``i`` (:meth:`JointPath.sup_norms`). The ruckig profile keeps ``0 <= v <= V``,
``|a| <= A`` and ``|j| <= J``, so by the triangle inequality every joint stays within its limits
``(v_i, a_i, j_i)`` whenever::

    m1_i V                               <= v_i
    m1_i A + m2_i V^2                    <= a_i
    m1_i J + 3 m2_i V A + m3_i V^3       <= j_i

``V`` is the travel speed. The first line, and the constant-speed motion (``a = j = 0``:
``m2_i V^2 <= a_i``, ``m3_i V^3 <= j_i``), are checked interval by interval of the spline over
the whole piece: the highest feasible travel speed is
``min over intervals and joints of min(v_i / m1_i, sqrt(a_i / m2_i), cbrt(j_i / m3_i))``
(:func:`speed_limit`); above it :class:`~weldopt.errors.Infeasible` names the sample, the joint
and that speed. The ramps need the other two lines only where they run: ``A`` is chosen in
``(0, A_max]``, ``A_max = min_i (a_i - m2_i V^2) / m1_i`` (and ``<= min_i (j_i - m3_i V^3) /
(3 m2_i V)`` so that the jerk budget stays positive), ``J(A) = min_i (j_i - m3_i V^3 - 3 m2_i V
A) / m1_i``, and of 64 candidates the pair with the shortest ramp (``V/A + A/J``, or
``2 sqrt(V/J)`` when ``A`` is not reached) is kept. The suprema are first taken over the whole
piece; then over the stretches of length ``r = V T_ramp / 2`` (the distance one ramp covers) at
both ends of the piece, repeatedly, as long as the new, faster ramps still fit in the stretch
their suprema came from, so each step stays conservative (:func:`path_bounds`); the ruckig
profile is checked to keep every accelerating phase within ``r`` of an end
(:func:`weldopt.planning.timing.time_law.time_path`). The bounds are conservative (suprema, triangle
inequality) and exact for the spline that is then sampled: the trajectory's joint velocity,
acceleration and jerk are within the limits everywhere, not only at the samples. At a speed so
close to the highest feasible one that less than 1e-6 of the acceleration budget is left for the
ramps, :class:`~weldopt.errors.Infeasible` is raised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from weldopt.errors import Infeasible, InputError
from weldopt.planning.timing.joint_path import JointPath

if TYPE_CHECKING:
    from weldopt.kinematics.robot import JointLimits

__all__ = ["SpeedLimit", "speed_limit", "PathBounds", "path_bounds", "infeasible_speed"]

_A_CANDIDATES = 64
_MIN_BUDGET = 1e-6  # fraction of the free acceleration bound below which no ramp is attempted


@dataclass(frozen=True)
class SpeedLimit:
    """The highest constant speed along a path that no joint limit forbids.

    Attributes:
        speed: The highest feasible constant speed [m/s] (velocity-limited: feasible itself;
            acceleration- or jerk-limited: every lower speed is feasible, the ramps need a
            margin).
        quantity: The limiting quantity: ``"velocity"``, ``"acceleration"`` or ``"jerk"``.
        joint: The limiting joint, 0-based.
        sample: The sample nearest to where the limit binds (the caller's numbering).
        s: The path parameter of that sample [m].
        label: The path the limit is on.
    """

    speed: float
    quantity: str
    joint: int
    sample: int
    s: float
    label: str


def speed_limit(path: JointPath, limits: JointLimits) -> SpeedLimit:
    """The highest constant speed along ``path``.

    Interval by interval, ``min_i min(v_i / |q_i'|, sqrt(a_i / |q_i''|), cbrt(j_i / |q_i'''|))``.

    Args:
        path: The joint path.
        limits: The robot's joint limits.

    Returns:
        The speed and where it binds.
    """
    m1, m2, m3, where = path.interval_sups()
    with np.errstate(divide="ignore", over="ignore"):  # a joint at rest: no bound
        cand = np.stack(
            [
                limits.velocity / m1,
                np.sqrt(limits.acceleration / m2),
                np.cbrt(limits.jerk / m3),
            ]
        )  # (3, N-1, 6)
    k = int(np.argmin(cand))
    qty, interval, joint = np.unravel_index(k, cand.shape)
    speed = float(cand[qty, interval, joint])
    local = int(where[qty, interval, joint])
    return SpeedLimit(
        speed=speed,
        quantity=("velocity", "acceleration", "jerk")[qty],
        joint=int(joint),
        sample=path.first_sample + local,
        s=float(path.s[local]),
        label=path.label,
    )


@dataclass(frozen=True)
class PathBounds:
    """Bounds on the path parameter that keep every joint within its limits (module docstring).

    Attributes:
        velocity: ``V``, the cruise speed [m/s].
        acceleration: ``A`` [m/s^2].
        jerk: ``J`` [m/s^3].
        sup_norms: ``(3, 6)`` the suprema of ``|q'|, |q''|, |q'''|`` they were derived from.
        ramp_time: Duration of one ramp from rest to ``V`` with these bounds [s].
        region: Length of the stretch at each end of the path the suprema were taken over [m]
            (half the path length or more: the whole path).
    """

    velocity: float
    acceleration: float
    jerk: float
    sup_norms: np.ndarray
    ramp_time: float
    region: float


def _ramp_time(v: float, a: float, j: float) -> float:
    if not (a > 0.0 and j > 0.0):
        return math.inf
    return v / a + a / j if v >= a * a / j else 2.0 * math.sqrt(v / j)


def infeasible_speed(
    what: str, v: float, lim: SpeedLimit, limits: JointLimits, path: JointPath
) -> Infeasible:
    """The error for ``what`` = ``v`` [m/s] above ``lim`` on ``path``: sample, joint, speed."""
    j = lim.joint
    name = f"q{j + 1}"
    m1, m2, m3 = path.sup_norms()
    if lim.quantity == "velocity":
        need = f"a velocity of {_num(float(m1[j]) * v)} rad/s (limit {limits.velocity[j]:g})"
    elif lim.quantity == "acceleration":
        need = (
            f"an acceleration of {_num(float(m2[j]) * v * v)} rad/s^2 at constant speed "
            f"(limit {limits.acceleration[j]:g})"
        )
    else:
        need = f"a jerk of {_num(float(m3[j]) * v * v * v)} rad/s^3 at constant speed (limit {limits.jerk[j]:g})"
    return Infeasible(
        f"{what} {v:g} m/s is infeasible on the {path.label}: at sample {lim.sample} "
        f"(s = {lim.s:.4f} m) "
        f"joint {name} would need {need}; the highest feasible speed is {lim.speed:.6g} m/s "
        f"at constant speed (limited by {name}'s {lim.quantity}"
        + ("" if lim.quantity == "velocity" else "; the ramps need a margin below it")
        + ")",
        joint=j,
        sample=lim.sample,
        feasible=lim.speed,
    )


def _num(x: float) -> str:
    """``x`` for a message: 4 digits, or "more than 1e308" where it overflowed."""
    return f"{x:.4g}" if math.isfinite(x) else "more than 1e308"


def _ramp_bounds(sup: np.ndarray, limits: JointLimits, v: float) -> tuple[float, float, float]:
    """``(ramp time, A, J)`` from suprema ``(3, 6)`` at cruise speed ``v`` (``inf``: no budget)."""
    m1, m2, m3 = sup
    tiny = 1e-12
    moving = m1 > tiny
    if not np.any(moving):  # no joint moves along this stretch: nothing limits s
        return _ramp_time(v, 1e3, 1e4), 1e3, 1e4
    acc_budget = limits.acceleration - m2 * v * v
    jerk_budget = limits.jerk - m3 * v**3
    a_max = float(np.min(acc_budget[moving] / m1[moving]))
    curved = m2 > tiny
    if np.any(curved):
        a_max = min(a_max, float(np.min(jerk_budget[curved] / (3.0 * m2[curved] * v))))
    a_max = min(a_max, 1e6)
    a_free = float(np.min(limits.acceleration[moving] / m1[moving]))
    best = (math.inf, 0.0, 0.0)
    if a_max > _MIN_BUDGET * a_free:  # else: rounding, not a usable budget
        cands = a_max * np.arange(1, _A_CANDIDATES + 1) / _A_CANDIDATES
        # the jerk budget left at each candidate acceleration, all candidates at once
        jjs = np.min(
            (jerk_budget[moving] - 3.0 * m2[moving] * v * cands[:, None]) / m1[moving], axis=1
        )
        for a, jj in zip(cands.tolist(), jjs.tolist(), strict=True):
            t = _ramp_time(v, a, jj)
            if t < best[0]:
                best = (t, a, jj)
    return best


def path_bounds(
    path: JointPath,
    limits: JointLimits,
    speed: float,
    *,
    what: str = "speed",
    local: bool = True,
    limit: SpeedLimit | None = None,
) -> PathBounds:
    """Conservative bounds ``(V, A, J)`` on the path parameter for a cruise speed.

    The derivation is in the module docstring.

    With ``local`` the suprema are taken only over the stretches the two ramps cover, ``r`` at
    each end of the path: starting from the whole path, ``r`` is set to the ramp distance
    ``V T / 2`` of the current bounds and the bounds are recomputed, as long as the new ramps
    still fit in the stretch their suprema came from (so every step stays conservative; the
    cruise in between is covered by :func:`speed_limit`). When the whole path leaves no budget
    (the travel speed binds in mid-path), shorter end stretches are tried.

    Args:
        path: The joint path.
        limits: The joint limits.
        speed: The cruise speed ``V`` [m/s], > 0.
        what: How to call the speed in error messages (``"travel speed"``).
        local: Take the suprema over the ramp stretches only (default) or over the whole path.
        limit: ``speed_limit(path, limits)`` when the caller has it already (it is not
            recomputed).

    Returns:
        The bounds.

    Raises:
        Infeasible: ``speed`` exceeds :func:`speed_limit` (the message names the sample, the joint,
            1-based, and the highest feasible speed), or leaves no acceleration or jerk budget for
            the ramps.
    """
    if not (math.isfinite(speed) and speed > 0.0):
        raise InputError(f"{what} must be a positive finite number [m/s], got {speed!r}")
    lim = speed_limit(path, limits) if limit is None else limit
    if speed > lim.speed * (1.0 + 1e-12):
        raise infeasible_speed(what, speed, lim, limits, path)
    v = speed
    L = path.length
    m1, m2, m3, _ = path.interval_sups()
    x = path.s - path.s[0]

    def sups(r: float) -> np.ndarray:
        if 2.0 * r >= L:
            return np.stack([m1.max(axis=0), m2.max(axis=0), m3.max(axis=0)])
        m = (x[:-1] < r) | (x[1:] > L - r)
        return np.stack([m1[m].max(axis=0), m2[m].max(axis=0), m3[m].max(axis=0)])

    def attempt(r: float) -> tuple[float, float, float, float, np.ndarray] | None:
        sp = sups(r)
        t, a, j = _ramp_bounds(sp, limits, v)
        if not math.isfinite(t):
            return None
        if 2.0 * r < L and v * t / 2.0 > r:  # the ramps would leave the stretch: not valid
            return None
        return (r, t, a, j, sp)

    best = attempt(L / 2.0)
    if best is None and local:
        r = L / 4.0
        while best is None and r > 1e-9 * L:
            best = attempt(r)
            r /= 2.0
    if best is None:
        raise Infeasible(
            f"{what} {v:g} m/s on the {path.label} leaves no acceleration or jerk budget for the "
            f"ramps (the constant-speed motion alone uses the whole limit); speeds below "
            f"{lim.speed:.6g} m/s "
            f"are feasible (limited by q{lim.joint + 1}'s {lim.quantity} at sample {lim.sample})",
            joint=lim.joint,
            sample=lim.sample,
            feasible=lim.speed,
        )
    if local:
        for _ in range(30):
            r_new = v * best[1] / 2.0 * (1.0 + 1e-9)
            if r_new >= best[0] * (1.0 - 1e-3):
                break
            nxt = attempt(r_new)
            if nxt is None or nxt[1] >= best[1]:
                break
            best = nxt
    r, t, a, j, sp = best
    sp.setflags(write=False)
    return PathBounds(
        velocity=v, acceleration=a, jerk=j, sup_norms=sp, ramp_time=t, region=min(r, L)
    )
