"""Real-time factor of the closed-loop simulation at 1 ms with the torch-plate contact acting.

Run: ``python bench/bench_sim.py [--plan DIR] [--window 5] [--repeats 5]``.

Plans the bundled ``examples/seam_contact.toml`` (or reuses the plan in ``--plan DIR``), then
simulates ``--window`` seconds of it starting where the planned TCP first meets the driven
plate, so that the contact acts for the whole window. The real-time factor is simulated seconds
per wall-clock second of the integration loop (``SimulationResult.wall_time``: Pinocchio
RNEA + frame Jacobian + ABA per step, the contact law, semi-implicit Euler); "end to end" adds
the resampling of the plan, the stability bound and the comparison summary. Figures are the
median and the best of ``--repeats`` runs; a run without contact on the same window and one
over the whole plan are given for reference.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from weldopt.resources import example_path
from weldopt.runs.outputs import has_plan, load_plan_dir
from weldopt.simulation.contact import penetration
from weldopt.simulation.simulate import simulate


def load_or_plan(plan_dir: str | None):
    """The plan of the contact example: from ``plan_dir``, or planned into a temporary folder."""
    if plan_dir and has_plan(plan_dir):
        return load_plan_dir(plan_dir)
    from weldopt.runs.plan import run_plan
    from weldopt.taskfile import load_task

    folder = plan_dir or tempfile.mkdtemp(prefix="bench_sim_")
    run_plan(load_task(example_path("seam_contact.toml")), folder)
    return load_plan_dir(folder)


def run(task, traj, repeats: int, **kwargs) -> tuple[list[float], list[float], object]:
    loop, total, res = [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate(task.robot, traj, task.workpiece, task.contact, task.simulation, **kwargs)
        total.append(time.perf_counter() - t0)
        loop.append(res.wall_time)
    return loop, total, res


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--plan", metavar="DIR", help="plan folder of seam_contact.toml (planned if absent)"
    )
    parser.add_argument("--window", type=float, default=5.0, help="simulated span with contact [s]")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--dt", type=float, default=1e-3, help="integration step [s]")
    args = parser.parse_args()

    plan = load_or_plan(args.plan)
    task, traj = plan.task, plan.trajectory
    p = task.robot.fk_explicit(traj.q, "tcp")[:, :3, 3]
    x_plan = penetration(task.workpiece, p, traj.t)
    if not np.any(x_plan > 0):
        raise SystemExit("the plan never meets the plate: nothing to benchmark")
    t_c = float(traj.t[np.argmax(x_plan > 0)])
    t1 = min(t_c + args.window, float(traj.t[-1]))
    window = dict(dt=args.dt, t_start=t_c, t_end=t1)

    run(task, traj, 1, **window)  # warm-up (imports, caches)
    loop, total, res = run(task, traj, args.repeats, **window)
    span = res.duration
    in_contact = float(np.mean(res.normal_force > 0))
    free_loop, _, _ = run(dataclasses.replace(task, contact=None), traj, args.repeats, **window)
    full_loop, full_total, full = run(task, traj, 1, dt=args.dt)

    def rtf(s: float, w: float) -> str:
        return f"{s / w:.1f}x"

    print(
        f"# bench_sim: {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}"
    )
    print(
        f"plan: {Path(str(task.path)).name}, {traj.duration:.2f} s; window {t_c:.2f}-{t1:.2f} s "
        f"({span:.2f} s simulated, {res.steps} steps of {args.dt * 1e3:g} ms, "
        f"contact in {in_contact:.0%} of them, "
        f"mean force {np.mean(res.normal_force):.1f} N); {args.repeats} repeats"
    )
    print()
    print("| run | steps | per step | real-time factor (median) | best | end to end (median) |")
    print("|---|---:|---:|---:|---:|---:|")
    med, best, tot = statistics.median(loop), min(loop), statistics.median(total)
    us = 1e6 / res.steps
    print(
        f"| {span:.0f} s of the weld, contact acting | {res.steps} | {med * us:.1f} us | "
        f"**{rtf(span, med)}** | {rtf(span, best)} | {rtf(span, tot)} |"
    )
    fmed = statistics.median(free_loop)
    print(
        f"| same window, no contact | {res.steps} | {fmed * us:.1f} us | {rtf(span, fmed)} | "
        f"{rtf(span, min(free_loop))} | |"
    )
    print(
        f"| whole plan ({full.duration:.1f} s) | {full.steps} | "
        f"{full_loop[0] / full.steps * 1e6:.1f} us | "
        f"{rtf(full.duration, full_loop[0])} | | {rtf(full.duration, full_total[0])} |"
    )


if __name__ == "__main__":
    main()
