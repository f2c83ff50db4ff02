"""Write time of ``trajectory.csv`` and ``simulation.csv``: the vectorised writer vs the former
cell-by-cell one, in the same run.

Run: ``python bench/bench_io.py [--repeats 5]``.

Plans the bundled ``examples/seam_contact.toml`` into a temporary folder, simulates it (1 ms
step), then writes, best of ``--repeats``:

- ``trajectory.csv`` with :func:`weldopt._io.write_csv` (columns formatted as whole lists,
  joined once) and with :func:`weldopt._io.write_csv_rows` (the former writer: :mod:`csv`, one
  ``repr`` per cell) — the two files must be byte for byte the same;
- ``simulation.csv`` of every 1 ms step with both writers (same bytes), and at the default
  output period (the plan's ``timing.dt``) with the new writer, as ``weldopt simulate`` now
  writes it.

Prints times [ms], sizes and the ratios old / new.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

from weldopt._io import write_csv, write_csv_rows
from weldopt.core.trajectory import TRAJECTORY_HEADER
from weldopt.simulation.simulate import SIMULATION_HEADER, output_stride


def best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    from weldopt.resources import example_path
    from weldopt.runs.plan import plan_task
    from weldopt.simulation.simulate import simulate
    from weldopt.taskfile import load_task

    task = load_task(example_path("seam_contact.toml"))
    traj = plan_task(task).timed.trajectory
    sim = simulate(task.robot, traj, task.workpiece, task.contact, task.simulation)
    tcols = [traj.t, *traj.q.T, *traj.qd.T, *traj.qdd.T, traj.phase, traj.arc_on.astype(int)]
    scols = sim.columns()
    m = output_stride(sim.dt, round(task.timing.dt / sim.dt) * sim.dt)
    out = Path(tempfile.mkdtemp(prefix="bench_io_"))
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"{'file':<38} {'rows':>7} {'size':>9} {'old ms':>8} {'new ms':>8} {'old/new':>8}")
    cases = [
        ("trajectory.csv", TRAJECTORY_HEADER, tcols, True),
        (f"simulation.csv, every {sim.dt * 1e3:g} ms step", SIMULATION_HEADER, scols, True),
        (
            f"simulation.csv, every {m * sim.dt * 1e3:g} ms (default)",
            SIMULATION_HEADER,
            [c[::m] for c in scols],
            False,
        ),
    ]
    ref_full = None
    for name, header, cols, compare in cases:
        a, b = out / "new.csv", out / "old.csv"
        t_new = best(lambda h=header, c=cols: write_csv(a, h, c), args.repeats)
        size = a.stat().st_size
        if compare:
            t_old = best(lambda h=header, c=cols: write_csv_rows(b, h, c), args.repeats)
            assert a.read_bytes() == b.read_bytes(), f"{name}: the writers differ"
            if ref_full is None or "simulation" in name:
                ref_full = t_old
            old, ratio = f"{t_old * 1e3:8.1f}", f"{t_old / t_new:7.1f}x"
        else:
            old, ratio = f"{'':>8}", f"{ref_full / t_new:7.0f}x"
        print(f"{name:<38} {len(cols[0]):>7} {size / 1e6:7.2f} MB {old} {t_new * 1e3:8.1f} {ratio}")
    print("(the last ratio: the old writer at every step / the new writer at the default period)")


if __name__ == "__main__":
    main()
