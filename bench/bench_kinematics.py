"""Time per call of forward kinematics and of both Jacobians, single and batched, in one run.

Run: ``python bench/bench_kinematics.py [--robot simsys6] [--batch 1000] [--seed 0]``.

Then the single-call section (issue 17): ``robot.ik(T)`` (all 8 branches) against the course's
closed form in plain ``math`` (:func:`course_ik_math`, written here as the yardstick: what
``robot.ik`` returns for the course arm, with the same input checks, representatives and limit
mask; checked against ``robot.ik`` on 200 poses first), ``robot.fk``
against raw Pinocchio (``framesForwardKinematics`` + the frame placement) and the analytic
``robot.jacobian`` against raw ``computeFrameJacobian``, each pair timed alternately in the same
run (:func:`paired`), with the batched ``ik_batch`` per pose on 10,000 poses (goals: 1.5x, 3x,
8x, <= 1 us).

Each figure is the best of several repeats (``time.perf_counter``), each repeat long enough
(>= 0.2 s) to average out timer resolution; batched figures are given per pose. Ratios are
against the single-pose Pinocchio FK call, the in-run reference, so they compare across machines
better than the absolute times.
"""

from __future__ import annotations

import argparse
import itertools
import math
import platform
import time
from collections.abc import Callable

import numpy as np

import weldopt

REPEATS = 5
_TWO_PI = 2.0 * math.pi
MIN_REPEAT_TIME = 0.2  # [s]


def time_per_call(fn: Callable[[], object], per: int = 1) -> float:
    """Best-of-``REPEATS`` time of one call of ``fn``, divided by ``per`` [s]."""
    fn()  # warm-up (lazy imports, caches)
    n = 1
    while True:  # calibrate the loop count
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt >= MIN_REPEAT_TIME:
            break
        n = max(2 * n, int(n * MIN_REPEAT_TIME / max(dt, 1e-9) * 1.2))
    best = dt / n
    for _ in range(REPEATS - 1):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best / per


def paired(
    fn: Callable[[], object], ref: Callable[[], object], rounds: int = 41, block: float = 0.02
) -> tuple[float, float, float, float]:
    """``fn`` against ``ref`` in alternating blocks of calls, so that both see the same load.

    Each of ``rounds`` rounds times a block of calls (about ``block`` seconds) of ``fn``, then
    of ``ref``, in an order that alternates from round to round. The blocks are timed in CPU
    time of this process (``time.process_time``), so that the time the process spends waiting
    for a core taken by other jobs is not counted.

    Returns:
        The best time per call of ``fn`` and of ``ref`` [s], the median and the lowest of the
        per-round ratios ``fn / ref``.
    """
    fn(), ref()  # warm-up
    n = max(1, int(block / max(time_per_call(ref), 1e-9)))
    ts, ts_ref, ratios = [], [], []
    for k in range(rounds):
        pair = []
        for f in (fn, ref) if k % 2 == 0 else (ref, fn):
            t0 = time.process_time()
            for _ in range(n):
                f()
            pair.append((time.process_time() - t0) / n)
        t, t_ref = pair if k % 2 == 0 else pair[::-1]
        ts.append(t)
        ts_ref.append(t_ref)
        ratios.append(t / t_ref)
    return min(ts), min(ts_ref), float(np.median(ratios)), min(ratios)


def course_ik_math(T, lo, hi, l1=0.5, l2=0.4):
    """What ``robot.ik(T)`` returns for the course arm, by the formulas of docs/ik.md, plain math.

    The yardstick of the single call: the input checks of a ``T_0_6`` (16 entries, finite, last
    row ``[0, 0, 0, 1]``, an orthonormal right-handed rotation to ``1e-6``), the course's closed
    form for all 8 branches in weldopt's order, each joint value's ``2 pi`` representative within
    the limits nearest 0 (else the one nearest the limit interval) and the limit mask. Not
    handled, unlike ``robot.ik``: other arms, joint offsets and directions, the singular cases,
    the unreachable distance, a reference configuration.

    Args:
        T: The 16 entries of ``T_0_6``, row-major (``r_1 = 0``, the course's table).
        lo: ``(6,)`` lower joint limits, slack included [rad].
        hi: ``(6,)`` upper joint limits, slack included [rad].
        l1: Upper arm ``d_3`` [m].
        l2: Forearm ``r_4`` [m].

    Returns:
        8 lists ``[q1..q6]`` [rad] and 8 within-limits flags, or None when out of reach.
    """
    if len(T) != 16:
        raise ValueError("T must have 16 entries")
    for v in T:
        if not math.isfinite(v):
            raise ValueError("T has a non-finite entry")
    R00, R01, R02, px, R10, R11, R12, py, R20, R21, R22, pz, a, b, c, d = T
    if abs(a) + abs(b) + abs(c) + abs(d - 1.0) > 1e-9:
        raise ValueError("the last row of T must be [0, 0, 0, 1]")
    if (
        abs(R00 * R00 + R10 * R10 + R20 * R20 - 1.0) > 1e-6
        or abs(R01 * R01 + R11 * R11 + R21 * R21 - 1.0) > 1e-6
        or abs(R02 * R02 + R12 * R12 + R22 * R22 - 1.0) > 1e-6
        or abs(R00 * R01 + R10 * R11 + R20 * R21) > 1e-6
        or abs(R00 * R02 + R10 * R12 + R20 * R22) > 1e-6
        or abs(R01 * R02 + R11 * R12 + R21 * R22) > 1e-6
    ):
        raise ValueError("the rotation of T is not orthonormal")
    det = (
        R00 * (R11 * R22 - R12 * R21)
        - R01 * (R10 * R22 - R12 * R20)
        + R02 * (R10 * R21 - R11 * R20)
    )
    if abs(det - 1.0) > 1e-6:
        raise ValueError("the rotation of T is a reflection")
    rho = math.hypot(px, py)
    phi = math.atan2(py, px)
    k = 2.0 * l1 * l2
    out = []
    for X, t1 in ((rho, phi), (-rho, phi + math.pi)):
        c1, s1 = math.cos(t1), math.sin(t1)
        Y = -pz
        D = (X * X + Y * Y - l1 * l1 - l2 * l2) / k
        if abs(D) > 1.0:
            return None
        A0 = (c1 * R00 + s1 * R10, c1 * R01 + s1 * R11, c1 * R02 + s1 * R12)
        A1 = (c1 * R10 - s1 * R00, c1 * R11 - s1 * R01, c1 * R12 - s1 * R02)
        B1 = (-R20, -R21, -R22)
        for sg in (1.0, -1.0) if X >= 0.0 else (-1.0, 1.0):
            sgam = sg * math.sqrt(1.0 - D * D)
            q3 = math.atan2(-D, sgam)  # theta3 = gamma - pi/2
            a, bq = l1 + l2 * D, l2 * sgam
            q2 = math.atan2(a * Y - bq * X, a * X + bq * Y)
            q23 = q2 + q3
            c23, s23 = math.cos(q23), math.sin(q23)
            M02 = c23 * A0[2] + s23 * B1[2]
            M10 = -s23 * A0[0] + c23 * B1[0]
            M11 = -s23 * A0[1] + c23 * B1[1]
            M12 = -s23 * A0[2] + c23 * B1[2]
            M22 = A1[2]
            q4 = math.atan2(M22, -M02)
            q5 = math.atan2(math.sqrt(M02 * M02 + M22 * M22), M12)
            q6 = math.atan2(-M11, M10)
            out.append((t1, q2, q3, q4, q5, q6))
            out.append((t1, q2, q3, q4 + math.pi, -q5, q6 + math.pi))
    rows, within = [], []
    for branch in out:
        row, inside = [], True
        for x, low, high in zip(branch, lo, hi, strict=True):
            o = math.remainder(x, _TWO_PI)  # the representative nearest 0
            if not low <= o <= high:  # one period towards the range, if that is nearer it
                s = o - _TWO_PI if o > high else o + _TWO_PI
                if max(s - high, low - s) < max(o - high, low - o):
                    o = s
                inside = inside and low <= o <= high
            row.append(o)
        rows.append(row)
        within.append(inside)
    return rows, within


def regular_configurations(robot: weldopt.Robot, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 6)`` configurations within the limits, away from the Euler singularity."""
    out = np.empty((0, robot.nq))
    for _ in range(100):
        if out.shape[0] >= n:
            break
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper, (2 * n, robot.nq))
        R = robot.fk_explicit(q)[:, :3, :3]
        out = np.vstack([out, q[np.hypot(R[:, 0, 0], R[:, 1, 0]) > 0.1]])
    if out.shape[0] < n:
        raise SystemExit(
            f"{robot.name}: fewer than {n} configurations away from the Euler singularity"
        )
    return out[:n]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="simsys6")
    parser.add_argument("--batch", type=int, default=1000, help="poses per batched call")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    robot = weldopt.load_robot(args.robot)
    rng = np.random.default_rng(args.seed)
    N = args.batch
    Q = regular_configurations(robot, rng, N)
    q = Q[0]

    import casadi
    import pinocchio as pin

    q_sym = casadi.SX.sym("q", robot.nq)
    fk_casadi = casadi.Function("fk", [q_sym], [weldopt.fk_mdh(robot.rows, q_sym)])
    fk_casadi_map = fk_casadi.map(N)
    Q_T = Q.T.copy()

    # (label, callable, poses per call)
    cases: list[tuple[str, Callable[[], object], int]] = [
        ("FK Pinocchio, single", lambda: robot.fk(q), 1),
        (f"FK Pinocchio, looped batch of {N}", lambda: robot.fk(Q), N),
        ("FK explicit numpy, single", lambda: robot.fk_explicit(q), 1),
        (f"FK explicit numpy, batched {N}", lambda: robot.fk_explicit(Q), N),
        ("FK CasADi SX function, single", lambda: fk_casadi(q), 1),
        (f"FK CasADi map, batched {N}", lambda: fk_casadi_map(Q_T), N),
        ("geometric Jacobian, single", lambda: robot.geometric_jacobian(q), 1),
        ("Jacobian analytic, single", lambda: robot.jacobian(q, "analytic"), 1),
        ("Jacobian numeric, single", lambda: robot.jacobian(q, "numeric"), 1),
        (f"Jacobian analytic, batched {N}", lambda: robot.jacobian(Q, "analytic"), N),
        (f"Jacobian numeric, batched {N}", lambda: robot.jacobian(Q, "numeric"), N),
    ]
    times = {label: time_per_call(fn, per) for label, fn, per in cases}
    ref = times["FK Pinocchio, single"]

    print(f"weldopt {weldopt.__version__} kinematics benchmark, robot {robot.name}")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, pinocchio "
        f"{pin.__version__}, casadi {casadi.__version__}, {platform.machine()}, "
        f"best of {REPEATS} repeats of >= {MIN_REPEAT_TIME} s"
    )
    print()
    w = max(len(label) for label in times)
    print(f"| {'call':<{w}} | time per pose [us] | x FK Pinocchio single |")
    print(f"|{'-' * (w + 2)}|-------------------:|----------------------:|")
    for label, t in times.items():
        print(f"| {label:<{w}} | {t * 1e6:18.2f} | {t / ref:21.2f} |")
    print()
    single = times["Jacobian numeric, single"] / times["Jacobian analytic, single"]
    batched = times[f"Jacobian numeric, batched {N}"] / times[f"Jacobian analytic, batched {N}"]
    print(f"ratio numeric / analytic Jacobian: single {single:.2f}, batched {batched:.2f}")
    if robot.name == "simsys6":
        single_call_section(robot, Q, rng)


def single_call_section(robot: weldopt.Robot, Q: np.ndarray, rng: np.random.Generator) -> None:
    """The three single-call ratios of issue 17 and the batch, in one run."""
    import pinocchio as pin

    model, data = robot.model, robot._data
    fid = robot.frame_id("flange")
    lwa = pin.LOCAL_WORLD_ALIGNED
    q = Q[0]
    Ts = robot.fk(Q[:200])
    lim = robot.limits
    lo = (lim.position_lower - 1e-9).tolist()  # the slack of robot.ik (LIMIT_TOL)
    hi = (lim.position_upper + 1e-9).tolist()
    worst = 0.0  # the yardstick returns what robot.ik returns: check it on 200 poses first
    for T in Ts:
        ref = course_ik_math(T.ravel().tolist(), lo, hi)
        assert ref is not None
        sol = robot.ik(T)
        assert ref[1] == sol.within_limits.tolist()
        worst = max(worst, float(np.abs(np.asarray(ref[0]) - sol.q).max()))
    assert worst < 1e-9, worst
    # both sides cycle through the same 200 poses (some outside the limits on some branches)
    poses, poses_ref = itertools.cycle(Ts), itertools.cycle(Ts)

    def raw_fk() -> object:
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].homogeneous

    pairs = [
        (
            "robot.ik(T), all 8",
            lambda: robot.ik(next(poses)),
            "course formulas + checks, representatives, limits, plain math",
            lambda: course_ik_math(next(poses_ref).ravel().tolist(), lo, hi),
            1.5,
        ),
        (
            "robot.fk(q)",
            lambda: robot.fk(q),
            "Pinocchio framesForwardKinematics + oMf",
            raw_fk,
            3.0,
        ),
        (
            "robot.jacobian(q) analytic",
            lambda: robot.jacobian(q),
            "Pinocchio computeFrameJacobian",
            lambda: pin.computeFrameJacobian(model, data, q, fid, lwa),
            8.0,
        ),
    ]
    print()
    print(
        "single call (issue 17), each pair in 41 alternating rounds of ~20 ms blocks: best time "
        "of each, median (and lowest) per-round ratio:"
    )
    print("| call | time [us] | reference | time [us] | ratio, median (lowest) | goal |")
    print("|---|---:|---|---:|---:|---:|")
    for name, fn, ref_name, ref_fn, goal in pairs:
        t, t_ref, ratio, lowest = paired(fn, ref_fn)
        ok = "met" if ratio <= goal else "NOT met"
        print(
            f"| {name} | {t * 1e6:.2f} | {ref_name} | {t_ref * 1e6:.2f} | "
            f"**{ratio:.2f}x** ({lowest:.2f}x) | <= {goal:g}x ({ok}) |"
        )
    Qb = rng.uniform(lim.position_lower, lim.position_upper, size=(10_000, 6))
    Tb = robot.fk_explicit(Qb)
    t_batch = time_per_call(lambda: robot.ik_batch(Tb), per=len(Tb))
    print(
        f"| robot.ik_batch(T), all 8, 10,000 poses, per pose | {t_batch * 1e6:.2f} | | | | "
        f"<= 1 us ({'met' if t_batch <= 1e-6 else 'NOT met'}) |"
    )


if __name__ == "__main__":
    main()
