"""The time law: jerk-limited ruckig profiles on a path parameter, and joint moves.

The time law ``s(t)`` of a :class:`~weldopt.planning.timing.joint_path.JointPath` is one
state-to-state ruckig calculation (1 degree of freedom, from rest at the path's start to rest at
its end, within the bounds of :func:`weldopt.planning.timing.path_bounds.path_bounds`): a jerk-limited
ramp up, the cruise speed exactly, a jerk-limited ramp down (:func:`time_path`). A
synchronised 6-DOF ruckig move (joint velocity, acceleration, jerk and position limits) goes
between two configurations at rest (:func:`joint_move`).

Too-short paths: when a path is shorter than its two ramps, ruckig's time-optimal profile does
not reach the cruise speed; its peak speed is lower and the law has no constant-speed part
(:attr:`PathTimeLaw.cruise_reached`); :func:`holdable_speed` is the highest speed that is held.

Only state-to-state ruckig calculations are used (``Ruckig(dofs)``, ``InputParameter``,
``Trajectory``, ``calculate``); the profile's phases (``Trajectory.profiles``) give the jerk,
which the Python ``at_time`` does not return. Every ruckig failure becomes a
:class:`~weldopt.errors.SolverFailed` naming its result code (:data:`RUCKIG_RESULTS`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from weldopt.errors import Infeasible, SolverFailed
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.path_bounds import PathBounds, SpeedLimit, path_bounds, speed_limit

if TYPE_CHECKING:
    from weldopt.kinematics.robot import JointLimits

__all__ = [
    "RUCKIG_MAX_DURATION",
    "RUCKIG_RESULTS",
    "PathTimeLaw",
    "time_path",
    "holdable_speed",
    "JointMove",
    "joint_move",
    "round_sig",
]

RUCKIG_MAX_DURATION = 7.6e3
"""Longest single motion (a seam piece, an approach or retract line, a joint move) the time law
computes [s]. It is ruckig's own ceiling: ``Result::ErrorTrajectoryDuration`` (-101) above
``7.6e3`` s (``include/ruckig/calculator_target.hpp``, pantor/ruckig), checked here before ruckig
is called so that the message can say which speed is too low."""

RUCKIG_RESULTS = {
    0: ("Working", "the trajectory is calculated normally"),
    1: ("Finished", "the trajectory has reached its final position"),
    -1: ("Error", "unclassified error"),
    -100: ("ErrorInvalidInput", "error in the input parameters"),
    -101: (
        "ErrorTrajectoryDuration",
        f"the trajectory duration exceeds its numerical limits ({RUCKIG_MAX_DURATION:g} s)",
    ),
    -102: ("ErrorPositionalLimits", "the trajectory exceeds the given positional limits"),
    -104: ("ErrorZeroLimits", "the trajectory is not valid due to a conflict with zero limits"),
    -110: ("ErrorExecutionTimeCalculation", "error during the extremal time calculation (step 1)"),
    -111: (
        "ErrorSynchronizationCalculation",
        "error during the synchronization calculation (step 2)",
    ),
}
"""ruckig's ``Result`` codes and their meaning (``include/ruckig/result.hpp``, pantor/ruckig).
The Python binding's ``Result`` enum lacks some of them (a -101 raises ``ValueError: -101 is not
a valid Result``); every code, and ruckig's own exceptions, become a
:class:`~weldopt.errors.SolverFailed` whose ``status`` is the code's name."""


@dataclass(frozen=True)
class _Profile:
    """One DOF of a ruckig trajectory.

    Seven phases of constant jerk (``t`` durations, ``j`` jerks) and the state at the eight phase
    boundaries (``p``, ``v``, ``a``), as ruckig's ``Trajectory.profiles`` gives them.
    """

    t: np.ndarray
    j: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    target: float

    def evaluate(self, tau: np.ndarray) -> np.ndarray:
        """``(4, K)``: position, velocity, acceleration, jerk at local times ``tau`` [s]."""
        return _evaluate_profiles((self,), tau)[:, 0]

    def peak_velocity(self) -> float:
        """Largest ``|velocity|`` over the profile (phase ends and interior extrema)."""
        vals = list(np.abs(self.v))
        for i in range(7):
            if self.j[i] != 0.0 and self.t[i] > 0.0:
                tz = -self.a[i] / self.j[i]
                if 0.0 < tz < self.t[i]:
                    vals.append(abs(self.v[i] + self.a[i] * tz + 0.5 * self.j[i] * tz * tz))
        return float(max(vals))


def _evaluate_profiles(profiles: Sequence[_Profile], tau: np.ndarray) -> np.ndarray:
    """``(4, n, K)``: position, velocity, acceleration, jerk of ``n`` profiles at ``tau`` [s].

    Each profile's phase at each time is its own; the arithmetic is elementwise, so every
    profile's values are those of evaluating it alone (one pass for a joint move's six DOFs
    instead of six).
    """
    t = np.array([p.t for p in profiles])  # (n, 7)
    ends = np.cumsum(t, axis=1)
    starts = ends - t
    # skip zero-length phases: searchsorted on ends picks the first phase not yet finished
    k = np.clip(np.array([np.searchsorted(e, tau, side="right") for e in ends]), 0, 6)
    rows = np.arange(len(profiles))[:, None]
    dtau = np.clip(tau - starts[rows, k], 0.0, None)
    jk = np.array([p.j for p in profiles])[rows, k]
    ak = np.array([p.a for p in profiles])[rows, k]
    vk = np.array([p.v for p in profiles])[rows, k]
    pk = np.array([p.p for p in profiles])[rows, k]
    pos = pk + dtau * (vk + dtau * (ak / 2.0 + dtau * jk / 6.0))
    vel = vk + dtau * (ak + dtau * jk / 2.0)
    acc = ak + dtau * jk
    jerk = jk.copy()
    done = tau >= ends[:, -1:]
    pos = np.where(done, np.array([[p.target] for p in profiles]), pos)
    vel[done], acc[done], jerk[done] = 0.0, 0.0, 0.0
    return np.stack([pos, vel, acc, jerk])


def _ruckig_failure(what: str, code: int, detail: str = "") -> SolverFailed:
    name, meaning = RUCKIG_RESULTS.get(code, (f"code {code}", "an unknown result code"))
    return SolverFailed(
        f"ruckig failed on {what}: {name} ({code}): {meaning}" + (f"; {detail}" if detail else ""),
        status=name,
    )


def _ruckig_calculate(otg: Any, inp: Any, traj: Any, what: str) -> None:
    """``otg.calculate(inp, traj)``, every failure raised as :class:`SolverFailed`.

    Args:
        otg: The ``ruckig.Ruckig`` instance.
        inp: Its ``InputParameter``.
        traj: The ``ruckig.Trajectory`` filled in.
        what: What is being calculated, for the message (``"the seam piece 0"``).

    Raises:
        SolverFailed: ruckig returned an error code (named, with its meaning), returned a code
            its Python binding does not know, or raised its own ``RuckigError``.
    """
    import re

    from ruckig import RuckigError

    try:
        result = otg.calculate(inp, traj)
    except ValueError as exc:  # "-101 is not a valid Result."
        m = re.match(r"\s*(-?\d+) is not a valid", str(exc))
        if m is None:
            raise SolverFailed(f"ruckig failed on {what}: {exc}", status="error") from None
        raise _ruckig_failure(what, int(m.group(1))) from None
    except RuckigError as exc:  # the binding throws where C++ would return -110, -111, -100
        text = str(exc).strip()
        first = text.splitlines()[0].removeprefix("[ruckig] ") if text else "RuckigError"
        step = re.search(r"error in (?:time synchronization|step (\d))", text)
        if step is not None:
            code = -111 if step.group(1) in (None, "2") else -110
            raise _ruckig_failure(what, code) from None
        raise SolverFailed(
            f"ruckig rejected {what} (ErrorInvalidInput): {first}", status="ErrorInvalidInput"
        ) from None
    code = int(result)
    if code not in (0, 1):
        raise _ruckig_failure(what, code)


def _ruckig_move(
    start: np.ndarray,
    target: np.ndarray,
    v_max: np.ndarray,
    a_max: np.ndarray,
    j_max: np.ndarray,
    grid: float | None,
    what: str,
    p_min: np.ndarray | None = None,
    p_max: np.ndarray | None = None,
) -> tuple[float, list[_Profile]]:
    """A rest-to-rest state-to-state ruckig calculation; duration rounded up to ``grid``."""
    from ruckig import InputParameter, Ruckig
    from ruckig import Trajectory as RuckigTrajectory

    n = len(start)
    otg = Ruckig(n)
    inp = InputParameter(n)
    inp.current_position = [float(x) for x in start]
    inp.current_velocity = [0.0] * n
    inp.current_acceleration = [0.0] * n
    inp.target_position = [float(x) for x in target]
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = [float(x) for x in v_max]
    inp.max_acceleration = [float(x) for x in a_max]
    inp.max_jerk = [float(x) for x in j_max]
    if p_min is not None and p_max is not None:
        inp.min_position = [float(x) for x in p_min]
        inp.max_position = [float(x) for x in p_max]
    traj = RuckigTrajectory(n)
    _ruckig_calculate(otg, inp, traj, f"the {what}")
    if traj.duration > RUCKIG_MAX_DURATION:
        raise _ruckig_failure(f"the {what}", -101, f"it would last {traj.duration:.6g} s")
    if grid is not None and traj.duration > 0.0:
        steps = math.ceil(traj.duration / grid - 1e-9)
        if abs(steps * grid - traj.duration) > 1e-12:
            inp.minimum_duration = steps * grid
            _ruckig_calculate(otg, inp, traj, f"stretching the {what} to the {grid:g} s grid")
    profiles = []
    for d in range(n):
        pr = traj.profiles[0][d]
        if pr.brake.duration > 0.0 or pr.accel.duration > 0.0:  # never from rest within limits
            raise SolverFailed(
                f"ruckig returned a braking pre-profile on the {what}", status="brake"
            )
        profiles.append(
            _Profile(
                t=np.array(pr.t, dtype=float),
                j=np.array(pr.j, dtype=float),
                p=np.array(pr.p, dtype=float),
                v=np.array(pr.v, dtype=float),
                a=np.array(pr.a, dtype=float),
                target=float(target[d]),
            )
        )
    return float(traj.duration), profiles


@dataclass(frozen=True)
class PathTimeLaw:
    """A rest-to-rest time law ``s(t)`` on a :class:`JointPath` (one ruckig 1-DOF calculation).

    Attributes:
        path: The joint path.
        bounds: The bounds it respects.
        duration: [s].
        peak_speed: Largest ``ds/dt`` [m/s].
        cruise: ``(t0, t1)`` local times of the constant-speed part [s], or ``None`` when the
            path is too short to have one.
        cruise_speed: Speed of the constant-speed part [m/s] (0 without one): ``bounds.velocity``
            exactly, unless the law was stretched to the grid.
    """

    path: JointPath
    bounds: PathBounds
    duration: float
    peak_speed: float
    cruise: tuple[float, float] | None
    cruise_speed: float
    _profile: _Profile = field(repr=False, compare=False)

    @property
    def cruise_reached(self) -> bool:
        """True when the law has a constant-speed part at ``bounds.velocity`` (to 1e-9 relative)."""
        return (
            self.cruise is not None
            and abs(self.cruise_speed - self.bounds.velocity) <= 1e-9 * self.bounds.velocity
        )

    def s_state(self, tau: np.ndarray) -> np.ndarray:
        """``(4, K)``: ``s`` [m], ``ds/dt`` [m/s], ``d2s/dt2`` [m/s^2], ``d3s/dt3`` [m/s^3].

        Args:
            tau: ``(K,)`` local times [s].
        """
        st = self._profile.evaluate(np.asarray(tau, dtype=float))
        st[0] += self.path.s[0]
        return st

    def joint_state(self, tau: np.ndarray) -> np.ndarray:
        """``(4, K, 6)``: ``q``, ``qd``, ``qdd``, ``qddd`` at local times ``tau`` [s]."""
        return self.joint_state_at(self.s_state(tau))

    def joint_state_at(self, st: np.ndarray) -> np.ndarray:
        """:meth:`joint_state` from the law's state ``st`` ``(4, K)`` (:meth:`s_state`)."""
        s, v, a, j = st
        q = self.path(s, 0)
        d1, d2, d3 = self.path(s, 1), self.path(s, 2), self.path(s, 3)
        # The chain rule, each product as (K, d) * (K, 1) broadcasting would do it but on the
        # time law's values repeated across the joints: numpy runs a (K, 1) operand in inner
        # loops of d elements, ~5x slower. The powers of v are taken on v itself.
        n = q.shape[1]
        v_, a_, j_, v2, v3 = (np.repeat(x[:, None], n, axis=1) for x in (v, a, j, v**2, v**3))
        out = np.empty((4, *q.shape))
        out[0] = q
        np.multiply(d1, v_, out=out[1])
        acc = np.multiply(d1, a_, out=out[2])
        acc += np.multiply(d2, v2, out=v2)
        jerk = np.multiply(d1, j_, out=out[3])
        t = np.multiply(3.0, d2, out=d2)
        t *= v_
        t *= a_
        jerk += t
        jerk += np.multiply(d3, v3, out=v3)
        return out


def _ramps_within(prof: _Profile, length: float, r: float) -> bool:
    """True when every accelerating phase of a profile lies within ``r`` of an end of the path."""
    slack = 1e-9 * max(length, 1e-12)
    for i in range(7):
        if prof.t[i] <= 0.0 or (prof.j[i] == 0.0 and prof.a[i] == 0.0):
            continue
        if not (prof.p[i + 1] <= r + slack or prof.p[i] >= length - r - slack):
            return False
    return True


def time_path(
    path: JointPath,
    limits: JointLimits,
    speed: float,
    *,
    grid: float | None = None,
    what: str = "speed",
    limit: SpeedLimit | None = None,
) -> PathTimeLaw:
    """Time a joint path from rest to rest with a jerk-limited ruckig profile capped at ``speed``.

    Args:
        path: The joint path ``q(s)``.
        limits: The joint limits.
        speed: Cruise speed [m/s].
        grid: When given, the duration is stretched (ruckig ``minimum_duration``) to a whole
            number of ``grid`` steps [s]; the cruise speed is then slightly lower.
        what: How to call the speed in error messages.
        limit: The path's :func:`~weldopt.planning.timing.path_bounds.speed_limit` against ``limits``,
            when the caller has it (e.g. from :func:`weldopt.planning.seam.travel_speed.check_travel_speed`).

    Returns:
        The time law.

    Raises:
        Infeasible: The speed is infeasible (see :func:`path_bounds`).
    """
    L = path.length
    if math.isfinite(speed) and speed > 0.0 and L / speed > RUCKIG_MAX_DURATION:
        v_min = round_sig(L / RUCKIG_MAX_DURATION * (1.0 + 1e-3), 3, up=True)
        raise Infeasible(
            f"{what} {speed:g} m/s is too low: the {path.label} ({L * 1e3:.4g} mm) would take at "
            f"least {L / speed:.4g} s, more than the longest single motion the time law computes "
            f"({RUCKIG_MAX_DURATION:g} s, ruckig's ceiling); raise the {what} to at least "
            f"{v_min:g} m/s",
            sample=path.first_sample,
        )
    b = path_bounds(path, limits, speed, what=what, limit=limit)
    for local in (True, False):
        if not local:
            b = path_bounds(path, limits, speed, what=what, local=False, limit=limit)
        duration, (prof,) = _ruckig_move(
            np.zeros(1),
            np.array([L]),
            np.array([b.velocity]),
            np.array([b.acceleration]),
            np.array([b.jerk]),
            grid,
            path.label,
        )
        if 2.0 * b.region >= L or _ramps_within(prof, L, b.region):
            break
    cruise = None
    cruise_speed = 0.0
    starts = np.cumsum(prof.t) - prof.t
    for i in range(7):
        if (
            prof.t[i] > 0.0
            and prof.j[i] == 0.0
            and abs(prof.a[i]) <= 1e-12 * max(b.acceleration, 1.0)
            and prof.v[i] > 0.0
        ):
            cruise = (float(starts[i]), float(starts[i] + prof.t[i]))
            cruise_speed = float(prof.v[i])
            break
    return PathTimeLaw(
        path=path,
        bounds=b,
        duration=duration,
        peak_speed=prof.peak_velocity(),
        cruise=cruise,
        cruise_speed=cruise_speed,
        _profile=prof,
    )


def round_sig(x: float, digits: int, *, up: bool) -> float:
    """``x > 0`` rounded up or down to ``digits`` significant digits."""
    e = math.floor(math.log10(x)) - digits + 1
    n = math.ceil(x / 10.0**e) if up else math.floor(x / 10.0**e)
    return float(f"{n}e{e}")  # the decimal number itself, not n * 10**e with its round-off


def _holds(path: JointPath, limits: JointLimits, speed: float) -> bool:
    try:
        return time_path(path, limits, speed).cruise_reached
    except Infeasible:
        return False


def holdable_speed(path: JointPath, limits: JointLimits, *, rtol: float = 1e-6) -> float:
    """The highest travel speed whose time law on ``path`` reaches and holds that speed.

    Above it the ramp up to the speed and the ramp down from it (whose length grows with the
    speed, and whose acceleration and jerk budgets shrink as the constant-speed motion uses
    more of the joint limits) no longer fit in the path, and the law peaks below the speed.
    Found by bisection on :func:`time_path`'s ``cruise_reached`` (the ramp-fits-in-the-piece
    condition), between the highest feasible constant speed (:func:`speed_limit`) and a speed
    that holds; the result is rounded down to 4 significant digits when that value still holds
    (so the number a message prints is one that plans).

    Args:
        path: The joint path (a seam piece).
        limits: The joint limits the law plans against.
        rtol: Relative width of the final bisection bracket.

    Returns:
        The speed [m/s]; a law at it has a constant-speed part at exactly that speed.

    Raises:
        Infeasible: No speed down to ``1e-12`` of the speed limit holds (degenerate path).
    """
    hi = speed_limit(path, limits).speed
    if _holds(path, limits, hi):
        return hi
    lo = hi / 2.0
    while not _holds(path, limits, lo):
        hi = lo
        lo /= 2.0
        if lo < 1e-12 * speed_limit(path, limits).speed:
            raise Infeasible(f"no travel speed can be held on the {path.label}")
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        if _holds(path, limits, mid):
            lo = mid
        else:
            hi = mid
    shown = round_sig(lo, 4, up=False)
    return shown if _holds(path, limits, shown) else lo


@dataclass(frozen=True)
class JointMove:
    """A synchronised 6-DOF rest-to-rest ruckig move in joint space.

    Attributes:
        start: ``(6,)`` [rad].
        target: ``(6,)`` [rad].
        duration: [s].
    """

    start: np.ndarray
    target: np.ndarray
    duration: float
    _profiles: tuple = field(repr=False, compare=False)

    def joint_state(self, tau: np.ndarray) -> np.ndarray:
        """``(4, K, 6)``: ``q``, ``qd``, ``qdd``, ``qddd`` at local times ``tau`` [s]."""
        tau = np.asarray(tau, dtype=float)
        return np.ascontiguousarray(np.moveaxis(_evaluate_profiles(self._profiles, tau), 1, 2))


def joint_move(
    q_start: np.ndarray, q_target: np.ndarray, limits: JointLimits, *, grid: float | None = None
) -> JointMove:
    """Jerk-limited, time-synchronised joint move from rest to rest (ruckig, 6 DOF).

    Args:
        q_start: ``(6,)`` [rad].
        q_target: ``(6,)`` [rad].
        limits: Joint velocity, acceleration, jerk and position limits.
        grid: When given, the duration is stretched to a whole number of ``grid`` steps [s].

    Returns:
        The move.
    """
    a = np.array(q_start, dtype=float)
    b = np.array(q_target, dtype=float)
    if np.max(np.abs(b - a)) == 0.0:
        return JointMove(a, b, 0.0, tuple())
    duration, profiles = _ruckig_move(
        a,
        b,
        limits.velocity,
        limits.acceleration,
        limits.jerk,
        grid,
        "joint move",
        limits.position_lower,
        limits.position_upper,
    )
    return JointMove(a, b, duration, tuple(profiles))
