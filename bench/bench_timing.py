"""Our path-following time law against TOPP-RA's time-optimal one, on the same joint paths.

Run: ``python bench/bench_timing.py [--repeats 5] [--markdown]`` (needs ``toppra``, a bench-only
dependency).

For each seam piece of the bundled examples (the joint path from Gauss-Newton IK by continuation
at every seam sample, interpolated by the same not-a-knot cubic spline in both), with the
robot's joint velocity and acceleration limits and no speed cap:

- **ours**: :func:`weldopt.planning.timing.time_law.time_path` (one 1-DOF ruckig profile, rest to rest, bounds on
  the path parameter derived from the joint velocity, acceleration *and jerk* limits) at the
  constant cruise speed that minimises its duration (a scan of 48 speeds up to the highest
  feasible one, refined by golden section);
- **ours, jerk x1000**: the same with the jerk limits relaxed 1000-fold, to separate the cost of
  limiting jerk from the cost of a constant-speed law;
- **TOPP-RA**: ``toppra.algorithm.TOPPRA`` with ``JointVelocityConstraint`` and
  ``JointAccelerationConstraint`` (its default grid), rest to rest, time-optimal; it does not
  limit jerk.

Durations are the time laws' own; the peak ratios are measured on the law sampled at 4 ms by the
finite differences of :mod:`weldopt.planning.checks.verify` (so TOPP-RA's jerk, which it does not bound, shows
up). Compute times are the median of ``--repeats`` runs (``time.perf_counter``): for ours, the
whole speed search, and one law at the chosen speed including building its spline (as TOPP-RA's
time includes building its ``SplineInterpolator``).
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import weldopt
from weldopt.kinematics.robot import JointLimits
from weldopt.planning.checks.verify import finite_differences
from weldopt.planning.seam.travel_speed import seam_pieces
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.path_bounds import speed_limit
from weldopt.planning.timing.time_law import time_path
from weldopt.taskfile import Task, load_task

DT = 0.004  # [s], the sampling period of the peak-ratio check
SEAMS = ("seam_line", "seam_l", "seam_arc")


def ik_path(task: Task, seed: np.ndarray) -> tuple[np.ndarray, np.ndarray, object]:
    """``(s (N,), q (N, 6), samples)``: Gauss-Newton IK at every seam sample, by continuation."""
    robot = task.robot
    samples = task.samples()
    q = np.array(seed, dtype=float)
    out = []
    for p, R in zip(samples.p, samples.R, strict=True):
        for _ in range(60):
            T = robot.fk(q, task.frame)
            e = np.concatenate([p - T[:3, 3], pin.log3(R @ T[:3, :3].T)])
            if np.linalg.norm(e) < 1e-12:
                break
            q = q + np.linalg.lstsq(robot.geometric_jacobian(q, task.frame), e, rcond=None)[0]
        out.append(q.copy())
    return samples.s, np.array(out), samples


def best_constant_speed(jp: JointPath, lim: JointLimits) -> tuple[float, float]:
    """``(speed, duration)`` of our law at the cruise speed that minimises its duration."""
    v_max = speed_limit(jp, lim).speed

    def duration(v: float) -> float:
        try:
            return time_path(jp, lim, v).duration
        except weldopt.Infeasible:
            return math.inf

    grid = v_max * (1.0 - np.geomspace(0.999, 1e-6, 48))
    d = [duration(float(v)) for v in grid]
    k = int(np.argmin(d))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    g = (math.sqrt(5) - 1) / 2
    c, e = b - g * (b - a), a + g * (b - a)
    dc, de = duration(c), duration(e)
    for _ in range(30):
        if dc < de:
            b, e, de = e, c, dc
            c = b - g * (b - a)
            dc = duration(c)
        else:
            a, c, dc = c, e, de
            e = a + g * (b - a)
            de = duration(e)
    best = min([(d[k], float(grid[k])), (dc, c), (de, e)])
    return best[1], best[0]


def toppra_law(
    s: np.ndarray, q: np.ndarray, lim: JointLimits
) -> tuple[float, Callable[[np.ndarray], np.ndarray], int]:
    """``(duration, q(t), gridpoints)``: TOPP-RA's time-optimal law (velocity, acceleration)."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    path = toppra.SplineInterpolator(s - s[0], q)
    vel = constraint.JointVelocityConstraint(np.column_stack([-lim.velocity, lim.velocity]))
    acc = constraint.JointAccelerationConstraint(
        np.column_stack([-lim.acceleration, lim.acceleration])
    )
    inst = algo.TOPPRA([vel, acc], path, parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0.0, 0.0)
    if traj is None:
        raise RuntimeError("TOPP-RA failed")
    return float(traj.duration), traj, len(inst.problem_data.gridpoints)


def sampled_ratios(
    q_of_t: Callable[[np.ndarray], np.ndarray], duration: float, lim: JointLimits
) -> np.ndarray:
    """``(3,)``: worst-joint |qd|/v, |qdd|/a, |jerk|/j of the law sampled at :data:`DT` (by FD)."""
    n = int(math.ceil(duration / DT))
    t = np.minimum(np.arange(n + 1) * DT, duration)
    q = q_of_t(t)
    d1, d2, d3 = finite_differences(q, DT)
    return np.array(
        [
            (np.abs(d1) / lim.velocity).max(),
            (np.abs(d2) / lim.acceleration).max(),
            (np.abs(d3) / lim.jerk).max(),
        ]
    )


def median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


@dataclass
class Row:
    name: str
    length: float
    ours_speed: float
    ours: float
    ours_relaxed: float
    toppra: float
    t_ours_search: float
    t_ours_one: float
    t_toppra: float
    grid: int
    r_ours: np.ndarray
    r_toppra: np.ndarray


def bench_piece(name: str, jp: JointPath, lim: JointLimits, repeats: int) -> Row:
    relaxed = JointLimits(
        lim.position_lower,
        lim.position_upper,
        lim.velocity,
        lim.acceleration,
        lim.jerk * 1e3,
        lim.effort,
    )
    v, d_ours = best_constant_speed(jp, lim)
    _, d_relaxed = best_constant_speed(jp, relaxed)
    d_top, traj, grid = toppra_law(jp.s, jp.q, lim)
    law = time_path(jp, lim, v)
    t_search = median_time(lambda: best_constant_speed(jp, lim), max(1, repeats // 2))
    t_one = median_time(lambda: time_path(JointPath(jp.s, jp.q), lim, v), repeats)  # spline too
    t_top = median_time(lambda: toppra_law(jp.s, jp.q, lim), repeats)
    r_ours = sampled_ratios(lambda t: law.joint_state(t)[0], law.duration, lim)
    r_top = sampled_ratios(lambda t: traj(t), d_top, lim)
    return Row(
        name, jp.length, v, d_ours, d_relaxed, d_top, t_search, t_one, t_top, grid, r_ours, r_top
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--markdown", action="store_true", help="print a Markdown table (bench/README.md)"
    )
    args = ap.parse_args()
    from weldopt.resources import example_path

    seed = np.array([-0.3, -0.5, 0.5, 0.0, -1.0, 0.0])
    rows = []
    for seam in SEAMS:
        task = load_task(example_path().parent / f"{seam}.toml")
        s, q, samples = ik_path(task, seed)
        lim = task.robot.limits
        pieces = seam_pieces(samples, task.seam)
        for n, (a, b) in enumerate(pieces):
            label = seam if len(pieces) == 1 else f"{seam} piece {n}"
            rows.append(
                bench_piece(
                    label, JointPath(s[a : b + 1], q[a : b + 1], label=label), lim, args.repeats
                )
            )

    print(
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"weldopt {weldopt.__version__}, repeats {args.repeats}"
    )

    def ratios(r: np.ndarray, sep: str) -> str:
        return sep.join(f"{x:.2f}" for x in r)

    if args.markdown:
        print(
            "| path | length | ours: speed | ours | ours, jerk x1000 | TOPP-RA "
            "| ratio ours / TOPP-RA | compute: ours (search / one law) | compute: TOPP-RA (grid) "
            "| peak v, a, j ratios: ours | TOPP-RA |"
        )
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
        for r in rows:
            cells = [
                r.name,
                f"{r.length * 1e3:.0f} mm",
                f"{r.ours_speed:.3f} m/s",
                f"{r.ours:.3f} s",
                f"{r.ours_relaxed:.3f} s",
                f"{r.toppra:.3f} s",
                f"**{r.ours / r.toppra:.2f}**",
                f"{r.t_ours_search * 1e3:.0f} / {r.t_ours_one * 1e3:.2f} ms",
                f"{r.t_toppra * 1e3:.1f} ms ({r.grid})",
                ratios(r.r_ours, ", "),
                ratios(r.r_toppra, ", "),
            ]
            print("| " + " | ".join(cells) + " |")
        tot = [sum(getattr(r, k) for r in rows) for k in ("ours", "ours_relaxed", "toppra")]
        cells = [
            "**all pieces**",
            "",
            "",
            *(f"{x:.3f} s" for x in tot),
            f"**{tot[0] / tot[2]:.2f}**",
        ]
        print("| " + " | ".join(cells + [""] * 4) + " |")
        return
    cols = ("path", "L [mm]", "V [m/s]", "ours [s]", "jerk x1e3", "TOPP-RA", "ratio")
    cols += ("ours search", "one law", "TOPP-RA", "grid")
    widths = (18, 7, 9, 10, 10, 9, 7, 13, 9, 9, 6)
    head = "".join(
        f"{c:<{w}}" if i == 0 else f"{c:>{w}}"
        for i, (c, w) in enumerate(zip(cols, widths, strict=True))
    )
    head += "   peak v/a/j ours | TOPP-RA"
    print(head)
    print("-" * len(head))
    for r in rows:
        vals = (
            r.name,
            f"{r.length * 1e3:.0f}",
            f"{r.ours_speed:.3f}",
            f"{r.ours:.3f}",
            f"{r.ours_relaxed:.3f}",
            f"{r.toppra:.3f}",
            f"{r.ours / r.toppra:.2f}",
            f"{r.t_ours_search * 1e3:.0f}ms",
            f"{r.t_ours_one * 1e3:.2f}ms",
            f"{r.t_toppra * 1e3:.1f}ms",
            f"{r.grid}",
        )
        line = "".join(
            f"{c:<{w}}" if i == 0 else f"{c:>{w}}"
            for i, (c, w) in enumerate(zip(vals, widths, strict=True))
        )
        print(f"{line}   {ratios(r.r_ours, ' ')} | {ratios(r.r_toppra, ' ')}")


if __name__ == "__main__":
    main()
