"""Seam NLP cost against the number of samples: build, seed, solve; seeded vs cold start.

Run: ``python bench/bench_plan.py``. The bundled straight seam (0.4 m) is discretised into
N = 100 ... 1600 samples; for each N and each orientation mode the NLP is built once, then
solved from the closed-form branch seed and from a cold start (home repeated). Times are the
best of ``REPEAT`` runs [ms]; "per sample" divides build + seeded solve by N.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from weldopt.planning.seam.branches import seed_branches
from weldopt.planning.seam.nlp import OptimizeOptions, build_seam_nlp, solve_seam_nlp
from weldopt.planning.seam.plan import choose_formulation
from weldopt.taskfile import load_task

SIZES = (100, 200, 400, 800, 1600)
REPEAT = 7


def best_of(fn, repeat=REPEAT):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    base = load_task()
    length = base.seam.length
    print(
        f"seam: {length:.3f} m straight line, robot {base.robot.name}; times in ms (best of {REPEAT})"
    )
    header = f"{'mode':>9} {'N':>5} {'seed':>7} {'build':>7} {'solve':>7} {'it':>3} {'build+solve':>11} {'per sample':>10} {'cold solve':>10} {'cold it':>7} {'cold status':>28}"
    print(header)
    print("-" * len(header))
    rows = []
    for mode in ("fixed", "tool_axis"):
        for n in SIZES:
            task = replace(
                base,
                step=length / (n - 1) * (1 + 1e-12),
                optimize=OptimizeOptions(orientation=mode),
            )
            smp = task.samples()
            assert len(smp) == n, len(smp)
            t_seed, report = best_of(lambda: seed_branches(task.robot, smp))
            seed = report.best()
            form = choose_formulation(task.optimize.orientation, smp)
            t_build, prob = best_of(lambda: build_seam_nlp(task.robot, n, form))
            kw = dict(speed=task.speed, normal=task.workpiece.normal, options=task.optimize)
            t_solve, res = best_of(lambda: solve_seam_nlp(prob, smp, seed.q, **kw))
            cold_x0 = np.tile(task.robot.home, (n, 1))
            t_cold, cold = best_of(
                lambda: solve_seam_nlp(prob, smp, seed.q, x0=cold_x0, **kw), repeat=1
            )
            assert res.ok, res.message
            total = t_build + t_solve
            rows.append(
                (
                    mode,
                    n,
                    t_seed,
                    t_build,
                    t_solve,
                    res.iterations,
                    total,
                    total / n,
                    t_cold,
                    cold.iterations,
                    f"{cold.status}/{cold.ipopt_status}",
                )
            )
            print(
                f"{mode:>9} {n:>5} {t_seed * 1e3:7.1f} {t_build * 1e3:7.1f} {t_solve * 1e3:7.1f} {res.iterations:>3} "
                f"{total * 1e3:11.1f} {total / n * 1e6:8.0f}µs {t_cold * 1e3:10.0f} {cold.iterations:>7} {cold.status + '/' + cold.ipopt_status:>28}",
                flush=True,
            )
    for mode in ("fixed", "tool_axis"):
        r = [x for x in rows if x[0] == mode]
        slope = np.polyfit(np.log([x[1] for x in r]), np.log([x[6] for x in r]), 1)[0]
        print(f"{mode}: build+solve grows as N^{slope:.2f} (1.0 = linear)")


if __name__ == "__main__":
    main()
