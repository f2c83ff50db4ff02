"""Time per call of forward kinematics and of both Jacobians, single and batched, in one run.

Run: ``python bench/bench_kinematics.py [--robot simsys6] [--batch 1000] [--seed 0]``.

Each figure is the best of several repeats (``time.perf_counter``), each repeat long enough
(>= 0.2 s) to average out timer resolution; batched figures are given per pose. Ratios are
against the single-pose Pinocchio FK call, the in-run reference, so they compare across machines
better than the absolute times.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable

import numpy as np

import weldopt

REPEATS = 5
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


if __name__ == "__main__":
    main()
