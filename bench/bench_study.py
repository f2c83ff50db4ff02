"""Study throughput: points/s for a serial in-process loop, 1 Dask worker and all cores.

A placement-like study of the bundled straight seam: the seam moved up and down (z of both
points swept independently, a grid of side x side points; every point is the whole plan in
memory: seed, NLP, time law, verification). With ``--cell``, the bundled placement study instead
(``examples/studies/placement.toml``'s cell job, the robot base moved in x and y over
[-0.3, 0.3] m: seam NLP, time law, verification, air moves and the collision proof).

Each round runs the serial loop (``evaluate_chunk`` in this process, the NLP reused as on a
worker), then ``run_study`` on an embedded cluster (:func:`weldopt.study.runner.local_cluster`)
of 1 worker and of all usable cores, each cluster started and its imports warmed before the
clock (start-up printed apart). Rounds are repeated (``--repeat``) and the medians printed, with
the load average at each round's start: the machine may be shared. Per run: the wall time, the
points/s, the median time of one point on its worker (``plan_time_s``), the overhead
(time x workers - serial time) / serial time, the CPU time of the planning processes (this one
for the serial loop, the workers for Dask) against the serial loop's -- less sensitive to other
jobs than wall times -- and the CPU time of this process during a Dask run (client and
scheduler, which share the cores with the workers).

With ``--goal``, instead, the issue's goal as a user meets it: ``weldopt study`` (a subprocess,
embedded cluster on all cores) on 1,000 points of that seam (40 x 25), timed from the command's
start to its exit -- cluster start-up, progress bar, ``study.csv`` and ``study.png`` included.

    python bench/bench_study.py [--side 10] [--repeat 3] [--cell]
    python bench/bench_study.py --goal
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from weldopt.study.point import evaluate_chunk
from weldopt.study.runner import usable_cores
from weldopt.study.sweep import load_study

SEAM_STUDY = """task = "{task}"
[[sweep]]
key = "seam.points[0][2]"
range = [0.0, 0.2, {side}]
[[sweep]]
key = "seam.points[1][2]"
range = [0.0, 0.2, {side}]
"""

CELL_STUDY = """task = "{task}"
[[sweep]]
key = "cell.robot_base.translation[0]"
range = [-0.3, 0.3, {side}]
[[sweep]]
key = "cell.robot_base.translation[1]"
range = [-0.3, 0.3, {side}]
"""


class Run(NamedTuple):
    wall: float  # [s]
    per_point: float  # median plan_time_s [s]
    cpu: float  # CPU time of the planning processes (the workers, or this one) [s]
    client_cpu: float  # CPU time of this process (client and scheduler) during a Dask run [s]


def _serial(study) -> Run:
    points = list(enumerate(study.points()))
    paths = [s.path for s in study.sweeps]
    evaluate_chunk(study.task_data, str(study.task_path), paths, points[:1])  # warm imports, NLP
    c0, t0 = time.process_time(), time.perf_counter()
    rows = evaluate_chunk(study.task_data, str(study.task_path), paths, points)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return Run(wall, statistics.median(r["plan_time_s"] for _, r in rows), cpu, 0.0)


def _dask(study, workers: int, tmp: Path) -> tuple[Run, float]:
    from distributed import Client

    from weldopt.study.runner import local_cluster, run_study

    t0 = time.perf_counter()
    with local_cluster(workers) as cluster, Client(cluster) as client:
        # warm each worker's imports and NLP as the serial loop is warmed (and as a long study's
        # first chunk does): one point planned on every worker
        first = [(0, next(iter(study.points())))]
        paths = [s.path for s in study.sweeps]
        client.run(evaluate_chunk, study.task_data, str(study.task_path), paths, first)
        start = time.perf_counter() - t0
        w0 = client.run(time.process_time)
        c0, t1 = time.process_time(), time.perf_counter()
        result = run_study(study, tmp, scheduler=cluster.scheduler_address, plot=False)
        wall, client_cpu = time.perf_counter() - t1, time.process_time() - c0
        w1 = client.run(time.process_time)
    cpu = sum(w1[a] - w0[a] for a in w0)
    per = statistics.median(r["plan_time_s"] for r in result.rows)
    return Run(wall, per, cpu, client_cpu), start


def _goal() -> None:
    """1,000 points of the bundled seam through ``weldopt study``, wall time of the command."""
    import csv

    from weldopt.resources import example_path

    study = SEAM_STUDY.format(task=example_path(), side=40).replace(
        'range = [0.0, 0.2, 40]\n[[sweep]]\nkey = "seam.points[1][2]"\nrange = [0.0, 0.2, 40]',
        'range = [0.0, 0.2, 40]\n[[sweep]]\nkey = "seam.points[1][2]"\nrange = [0.0, 0.2, 25]',
    )
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "study.toml"
        f.write_text(study)
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "weldopt", "study", str(f), "--out", str(Path(d) / "out")]
        subprocess.run(cmd, check=True)
        wall = time.perf_counter() - t0
        with open(Path(d) / "out" / "study.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
    ok = sum(r["status"] == "ok" for r in rows)
    print(
        f"\nweldopt study, {len(rows):,} points ({ok:,} feasible), {usable_cores()} usable cores, "
        f"load average {load:.1f} at the start: {wall:.1f} s wall, {len(rows) / wall:.1f} "
        "points/s (goal: 1,000 points in <= 90 s)"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--side", type=int, default=10, help="points per sweep (grid side x side)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds (medians are printed)")
    ap.add_argument("--cell", action="store_true", help="the bundled cell placement study")
    ap.add_argument("--goal", action="store_true", help="1,000 points through weldopt study")
    args = ap.parse_args()
    if args.goal:
        _goal()
        return
    from weldopt.resources import example_path

    task = example_path().parent / "studies" / "kr10_cell.toml" if args.cell else example_path()
    template = CELL_STUDY if args.cell else SEAM_STUDY
    cores = usable_cores()
    names = ("serial loop", "Dask, 1 worker", f"Dask, {cores} workers")
    runs: dict[str, list[Run]] = {n: [] for n in names}
    starts: list[tuple[float, float]] = []
    loads: list[float] = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        f = tmp / "study.toml"
        f.write_text(template.format(task=task, side=args.side))
        study = load_study(f)
        n = study.n_points
        for k in range(args.repeat):
            loads.append(os.getloadavg()[0])
            runs[names[0]].append(_serial(study))
            one, s1 = _dask(study, 1, tmp / f"one{k}")
            alln, sn = _dask(study, cores, tmp / f"all{k}")
            runs[names[1]].append(one)
            runs[names[2]].append(alln)
            starts.append((s1, sn))
            print(
                f"round {k + 1}: load {loads[-1]:.1f}; serial {runs[names[0]][-1].wall:.2f} s, "
                f"1 worker {one.wall:.2f} s, {cores} workers {alln.wall:.2f} s",
                flush=True,
            )
    serial = runs[names[0]]
    med = statistics.median
    print(
        f"\n{n} points, {cores} usable cores, {args.repeat} rounds (medians), load average "
        f"{min(loads):.1f}-{max(loads):.1f} at the rounds' starts"
    )
    print(
        f"{'run':<18}{'time [s]':>9}{'points/s':>9}{'ms/point':>9}{'vs serial':>10}"
        f"{'overhead':>9}{'CPU [s]':>8}{'CPU/serial':>11}{'client CPU':>11}"
    )
    for name, w in zip(names, (1, 1, cores), strict=True):
        rs = runs[name]
        t = med(r.wall for r in rs)
        over = med((r.wall * w - s.wall) / s.wall for r, s in zip(rs, serial, strict=True))
        cpu_ratio = med(r.cpu / s.cpu for r, s in zip(rs, serial, strict=True))
        print(
            f"{name:<18}{t:>9.2f}{n / t:>9.2f}{med(r.per_point for r in rs) * 1e3:>9.1f}"
            f"{med(s.wall for s in serial) / t:>9.2f}x{over:>9.1%}{med(r.cpu for r in rs):>8.1f}"
            f"{cpu_ratio:>10.2f}x{med(r.client_cpu for r in rs):>10.1f}s"
        )
    scale = med(a.wall / b.wall for a, b in zip(runs[names[1]], runs[names[2]], strict=True))
    print(
        f"cluster start-up: 1 worker {med(s for s, _ in starts):.1f} s, "
        f"{cores} workers {med(s for _, s in starts):.1f} s"
    )
    print(f"scaling 1 -> {cores} workers: {scale:.2f}x ({scale / cores:.0%} of linear)")
    rate = n / med(r.wall for r in runs[names[2]])
    print(f"1,000 points at the {cores}-worker rate: {1000 / rate:.0f} s (goal <= 90 s)")
    cpu_pt = med(s.cpu for s in serial) / n
    print(
        f"serial CPU per point {cpu_pt * 1e3:.0f} ms: {cores} cores busy with nothing else "
        f"would plan {cores / cpu_pt:.1f} points/s (goal >= 11)"
    )


if __name__ == "__main__":
    main()
