"""``weldopt study``: plan every point of a sweep over task keys on Dask; study.csv and study.png."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {n}")
    return n


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {n}")
    return n


def _scheduler(text: str) -> str:
    if not text.startswith(("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")):
        raise argparse.ArgumentTypeError(
            f"expected a Dask scheduler address such as tcp://HOST:8786, got {text!r}"
        )
    return text


def add_parser(sub: argparse._SubParsersAction, name: str) -> argparse.ArgumentParser:
    """Register the subcommand."""
    from weldopt.cli.plan_cmd import folder_argument

    p = sub.add_parser(
        name,
        help="sweep task keys (robot placement, speed, ...) and plan every point on Dask",
        description="Plan every point of a study (the product of its sweeps over numeric task "
        "keys) in memory on Dask - an embedded cluster of worker processes on this machine, or an "
        "existing one with --scheduler - and write DIR/study.csv (one row per point) and "
        "DIR/study.png. Results are written as chunks finish; rerunning the same study into the "
        "same DIR plans only the points without a result. See docs/study.md.",
    )
    p.add_argument("study", help="study file (TOML)")
    p.add_argument(
        "--out", required=True, type=folder_argument, metavar="DIR", help="the study folder"
    )
    p.add_argument(
        "--scheduler",
        type=_scheduler,
        metavar="tcp://HOST:8786",
        help="run on an existing Dask cluster (default: an embedded one on this machine)",
    )
    p.add_argument(
        "--workers",
        type=_positive,
        metavar="N",
        help="worker processes of the embedded cluster (default: the usable cores; at most one "
        "per core and ~400 MB of memory each)",
    )
    p.add_argument(
        "--keep-best",
        type=_count,
        default=0,
        metavar="K",
        help="write the K best points as plan folders DIR/best/1, ... (default 0)",
    )
    return p


def progress_bar(console: Any, get_time: Callable[[], float] | None = None) -> Any:
    """The study's progress bar: points done of the grid, the rate of this run, the time left.

    The rate is the points planned since the bar's task was added (points found in the folder
    at the start do not count) over the time since then; the time left is the points still to
    plan at that rate.

    Args:
        console: The rich console to draw on (stderr).
        get_time: The clock [s] (default: rich's monotonic clock).

    Returns:
        A :class:`rich.progress.Progress`; add the study as its task with the fields
        ``first`` (points already done when it starts).
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn
    from rich.text import Text

    def rate(task: Any) -> float | None:
        n = task.completed - task.fields["first"]
        dt = task.elapsed
        return n / dt if n > 0 and dt else None

    class Rate(ProgressColumn):
        """Points per second planned in this run."""

        def render(self, task: Any) -> Text:
            r = rate(task)
            return Text("- points/s" if r is None else f"{r:.1f} points/s")

    class TimeLeft(ProgressColumn):
        """The points still to plan at this run's rate, as h:mm:ss."""

        def render(self, task: Any) -> Text:
            r = rate(task)
            if task.finished:
                return Text("0:00:00 left")
            if r is None:
                return Text("-:--:-- left")
            m, sec = divmod(math.ceil((task.total - task.completed) / r), 60)
            h, m = divmod(m, 60)
            return Text(f"{h:d}:{m:02d}:{sec:02d} left")

    return Progress(
        TextColumn("planning"),
        BarColumn(),
        MofNCompleteColumn(),
        Rate(),
        TimeLeft(),
        console=console,
        transient=False,
        get_time=get_time,
    )


def run(args: argparse.Namespace) -> int:
    """Run the study and print a summary."""
    from weldopt.cli._common import console
    from weldopt.errors import InputError
    from weldopt.study import load_study, run_study

    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers sizes the embedded cluster; leave it out with --scheduler")
    if args.workers is not None:
        from weldopt.study.cluster import check_workers

        check_workers(args.workers)  # before anything is read or started
    out = console()
    err = console(stderr=True)
    study = load_study(args.study)
    counts = " x ".join(f"{len(s.values)} {s.key}" for s in study.sweeps)
    out.print(
        f"[bold]weldopt study[/]: {study.path} - {study.n_points:,} points ({counts}), "
        f"task {study.task_path}"
    )
    bar = progress_bar(err)
    state: dict[str, Any] = {}

    def progress(done: int, total: int) -> None:
        if "id" not in state:  # started once the cluster is there: an error before is one line
            bar.start()
            state["id"] = bar.add_task("study", total=total, completed=done, first=done)
        bar.update(state["id"], completed=done)

    try:
        result = run_study(
            study,
            args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            keep_best=args.keep_best,
            on_progress=progress,
        )
    finally:
        if "id" in state:
            bar.stop()
    n_ok = len(result.ranked)
    out.print(
        f"{n_ok:,} of {len(result.rows):,} points feasible; {result.planned:,} planned in this run, "
        f"{len(result.rows) - result.planned:,} found in {args.out}"
    )
    if result.ranked:
        r = result.rows[result.ranked[0]]
        where = ", ".join(f"{k} = {r[k]:g}" for k in study.keys)
        out.print(
            f"best: {where} (branch {r['branch']}, margin {r['min_limit_margin']:.3f}, "
            f"cycle {r['cycle_time_s']:.2f} s)"
        )
    for f in result.files:
        out.print(f"  wrote {f}")
    return 0
