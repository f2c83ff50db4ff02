"""Running a study on Dask: the study folder, chunks of points, resume, the best plans.

``DIR`` holds ``study.csv``, ``study.png``, ``best/1/``, ... and the hidden state folder
``.weldopt-study/`` (``state.json`` with the study's digest, one ``part-*.csv`` per finished
chunk). Results are written as chunks finish, each file atomically; a rerun of the same study
into the same folder plans only the points without a result. One process writes a folder at a
time (``.weldopt-lock``, the plan folders' lock); weldopt touches only the files it wrote.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from weldopt._io import atomic_path, output_error
from weldopt.errors import InputError, OutputError, WeldoptError
from weldopt.runs.folder import LOCK
from weldopt.study.cluster import (
    CONNECT_TIMEOUT_S,
    QUIET_CLUSTER,
    client_for,
    local_cluster,
    usable_cores,
)
from weldopt.study.inputs import InputsChanged, absolute_refs, describe_changes
from weldopt.study.point import RESULT_COLUMNS, evaluate_chunk
from weldopt.study.sweep import Study

__all__ = [
    "StudyResult",
    "run_study",
    "rank_points",
    "split_chunks",
    "STUDY_CSV",
    "STUDY_PNG",
    "STATE_DIR",
    "BEST_DIR",
    "CONNECT_TIMEOUT_S",
    "usable_cores",
    "local_cluster",
    "QUIET_CLUSTER",
]

STUDY_CSV = "study.csv"
STUDY_PNG = "study.png"
STATE_DIR = ".weldopt-study"
BEST_DIR = "best"
STATE_FORMAT = 1
BEST_ADVICE = "Move them away, or choose another --out"
"""What the refusal of a foreign file in ``DIR/best/K`` advises (``study`` has no ``--force``)."""

MAX_CHUNK = 25
"""The most points a default chunk holds (:func:`split_chunks`)."""
_T = TypeVar("_T")

NUMERIC = ("min_limit_margin", "min_distance_m", "cycle_time_s", "plan_time_s")

Progress = Callable[[int, int], None]
"""Called with (points done, points in the grid) at the start and as chunks finish."""


@dataclass(frozen=True)
class StudyResult:
    """What :func:`run_study` produced.

    Attributes:
        rows: One row per point, in grid order (the swept values by key, then
            :data:`~weldopt.study.point.RESULT_COLUMNS`).
        ranked: The indices of the feasible points, best first (by the study's objective).
        planned: The number of points planned in this run (the others were found in ``DIR``).
        files: The files written.
    """

    rows: tuple[dict[str, Any], ...]
    ranked: tuple[int, ...]
    planned: int
    files: tuple[Path, ...]


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def _write_rows(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([_fmt(r[c]) for c in columns])


def _read_part(path: Path, keys: Sequence[str]) -> dict[int, dict[str, Any]]:
    out: dict[int, dict[str, Any]] = {}
    with open(path, newline="") as fh:
        for rec in csv.DictReader(fh):
            row: dict[str, Any] = {k: float(rec[k]) for k in keys}
            for c in RESULT_COLUMNS:
                v = rec[c]
                row[c] = (float(v) if v else math.nan) if c in NUMERIC else v
            out[int(rec["point"])] = row
    return out


class _StudyFolder:
    """The opened, locked study folder."""

    def __init__(self, path: Path, study: Study) -> None:
        self.path = path
        self.study = study
        self.state = path / STATE_DIR

    def done(self) -> dict[int, dict[str, Any]]:
        """The rows found in the finished chunks' parts."""
        rows: dict[int, dict[str, Any]] = {}
        for part in sorted(self.state.glob("part-*.csv")):
            try:
                rows.update(_read_part(part, self.study.keys))
            except (OSError, KeyError, ValueError):
                continue  # unreadable: its points are planned again
        return {i: r for i, r in rows.items() if 0 <= i < self.study.n_points}

    def write_part(self, results: Sequence[tuple[int, dict[str, Any]]]) -> None:
        first, last = results[0][0], results[-1][0]
        rows = [{"point": i, **r} for i, r in results]
        _write_rows(
            self.state / f"part-{first:07d}-{last:07d}.csv",
            ["point", *self.study.keys, *RESULT_COLUMNS],
            rows,
        )

    def write_csv(self, rows: dict[int, dict[str, Any]]) -> Path:
        path = self.path / STUDY_CSV
        _write_rows(path, [*self.study.keys, *RESULT_COLUMNS], [rows[i] for i in sorted(rows)])
        return path


@contextlib.contextmanager
def _open_study_folder(path: Path, study: Study) -> Iterator[_StudyFolder]:
    from weldopt.runs.folder import lock_folder  # the plan folders' flock, reused

    if str(path) == "":
        raise InputError("the output folder is an empty path; give a folder name")
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: is a file, not a folder; choose another --out", path=path)
    created = not path.exists()
    discard = False
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(path, exc, "cannot create the folder") from None
    fd = lock_folder(path)
    try:
        state = path / STATE_DIR / "state.json"
        ours = [n for n in (STUDY_CSV, STUDY_PNG) if (path / n).exists()]
        if state.exists():
            try:
                recorded = json.loads(state.read_text())
            except (OSError, ValueError):
                recorded = {}
            if recorded.get("digest") != study.digest:
                raise _other_study(path, study, recorded)
        elif ours:
            raise OutputError(
                f"{path}: holds {', '.join(ours)} that weldopt's study did not write (no "
                f"{STATE_DIR}/state.json); choose another --out",
                path=path,
            )
        else:
            record = {
                "format": STATE_FORMAT,
                "digest": study.digest,
                "study_file": str(study.path.resolve()),
                "keys": list(study.keys),
                "n_points": study.n_points,
                "inputs": study.inputs,
            }
            with atomic_path(state) as tmp:
                tmp.write_text(json.dumps(record, indent=2) + "\n")
            discard = True  # until a chunk is finished: this run's state, nothing else
        try:
            yield _StudyFolder(path, study)
        except BaseException:
            if discard and not any(state.parent.glob("part-*.csv")):
                # nothing of the study was finished (an unreachable scheduler, Ctrl-C early):
                # leave no folder behind, or the one found as it was
                with contextlib.suppress(OSError):
                    state.unlink()
                    state.parent.rmdir()
            else:
                discard = False
            raise
        discard = False
    finally:
        os.close(fd)
        with contextlib.suppress(OSError):
            (path / LOCK).unlink()
        if discard and created:
            with contextlib.suppress(OSError):
                path.rmdir()


def _other_study(path: Path, study: Study, recorded: dict[str, Any]) -> OutputError:
    """The refusal of a folder whose state records another study, or other inputs."""
    again = (
        f"its results are kept as they are (no row of the other inputs is mixed with a row "
        f"of these); choose another --out, or delete {path / STATE_DIR} (and {STUDY_CSV}) "
        "to plan the study again from the start"
    )
    old = recorded.get("inputs")
    same_study = recorded.get("study_file") == str(study.path.resolve())
    if same_study and isinstance(old, dict):
        changes = describe_changes(old, study.inputs)
        if changes:
            named = ", ".join(
                f"the {study.input_names.get(p, 'file')} {p} ({how})" for p, how in changes
            )
            return OutputError(
                f"{path}: holds the results of this study planned with other input files: "
                f"{named} since; {again}",
                path=path,
            )
    return OutputError(
        f"{path}: holds the results of another study (recorded: "
        f"{recorded.get('study_file')!r}), or of this one before its files changed; {again}",
        path=path,
    )


def split_chunks(
    pending: Sequence[_T], n_workers: int, chunk_size: int | None = None
) -> list[list[_T]]:
    """The points cut into Dask tasks, in grid order.

    With ``chunk_size``, chunks of that size. By default the sizes are *guided*: each chunk
    holds a quarter of the remaining points' share per worker (``ceil(r / (4 n))`` for ``r``
    points left and ``n`` workers), at most :data:`MAX_CHUNK` points and at least one. A chunk
    is what a worker plans between two written results, so a study's chunks are large while
    many points are left and small towards its end, where a large last chunk would keep one
    worker busy while the others idle (with 25-point chunks of ~70 ms points that tail was up
    to ~1.7 s of a 40 s study on 2 workers).

    Args:
        pending: The points still to plan.
        n_workers: The cluster's workers (at least 1).
        chunk_size: A fixed chunk size instead of the guided one.

    Returns:
        The chunks; together, ``pending`` in order.
    """
    if chunk_size is not None:
        return [list(pending[k : k + chunk_size]) for k in range(0, len(pending), chunk_size)]
    n = max(1, n_workers)
    chunks, k = [], 0
    while k < len(pending):
        size = max(1, min(MAX_CHUNK, math.ceil((len(pending) - k) / (4 * n))))
        chunks.append(list(pending[k : k + size]))
        k += size
    return chunks


def rank_points(rows: Sequence[dict[str, Any]], rank: Sequence[str]) -> tuple[int, ...]:
    """The indices of the feasible (``ok``) rows, best first by the objective.

    Each entry of ``rank`` is a column (higher first) or ``-column`` (lower first);
    ``feasible`` is 1 for an ``ok`` row. Missing values (NaN) rank last; ties keep grid order.
    """

    def key(i: int) -> tuple[float, ...]:
        r = rows[i]
        out = []
        for name in rank:
            col = name.removeprefix("-")
            v = (1.0 if r["status"] == "ok" else 0.0) if col == "feasible" else float(r[col])
            if math.isnan(v):
                out.append(math.inf)
            else:
                out.append(v if name.startswith("-") else -v)
        return tuple(out)

    ok = [i for i, r in enumerate(rows) if r["status"] == "ok"]
    return tuple(sorted(ok, key=key))


def run_study(
    study: Study,
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    keep_best: int = 0,
    chunk_size: int | None = None,
    plot: bool = True,
    on_progress: Progress | None = None,
) -> StudyResult:
    """Plan every point of a study on Dask and write ``study.csv``, ``study.png`` and the best plans.

    Args:
        study: The study (:func:`weldopt.study.sweep.load_study`).
        out_dir: The study folder (created).
        scheduler: An existing Dask scheduler (``tcp://HOST:8786``); default an embedded
            ``LocalCluster`` of worker processes on 127.0.0.1.
        workers: The embedded cluster's worker processes (default: the usable cores; at most
            :func:`weldopt.study.cluster.max_workers`).
        keep_best: Write the ``K`` best feasible points as plan folders ``DIR/best/1``, ...
        chunk_size: Points per Dask task (default: guided sizes, :func:`split_chunks`).
        plot: Write ``study.png``.
        on_progress: Called with (points done, points in the grid).

    Returns:
        The result.

    Raises:
        OutputError: The folder holds another study or files weldopt did not write, another
            process writes it, or the file system refuses.
        OutputError: The folder holds the results of this study planned with other input files
            (:attr:`Study.inputs <weldopt.study.sweep.Study.inputs>`): the message names them.
        InputError: The scheduler cannot be reached, or is not a Dask scheduler; ``workers`` is
            more than this machine takes (:func:`weldopt.study.cluster.check_workers`).
        InputsChanged: An input file changed while the study ran (the chunks finished before
            are kept).
        WeldoptError: A chunk's workers died each time it ran (Dask's
            ``distributed.scheduler.allowed-failures``, 3 by default, then it gives up); the
            finished chunks are kept (a rerun plans the rest).
    """
    out = Path(out_dir)
    progress = on_progress or (lambda _d, _n: None)
    files: list[Path] = []
    with _open_study_folder(out, study) as folder:
        rows = folder.done()
        points = list(study.points())
        pending = [(i, points[i]) for i in range(len(points)) if i not in rows]
        planned = 0
        if not pending:
            progress(len(rows), len(points))
        else:
            with client_for(scheduler, workers) as client:
                progress(len(rows), len(points))  # once the cluster is there: else no bar
                n_workers = max(1, len(client.scheduler_info().get("workers", {})) or workers or 1)
                chunks = split_chunks(pending, n_workers, chunk_size)
                paths = [s.path for s in study.sweeps]
                futures = [
                    client.submit(
                        evaluate_chunk,
                        study.task_data,
                        str(study.task_path),
                        paths,
                        chunk,
                        study.inputs,
                        retries=2,
                        pure=False,
                    )
                    for chunk in chunks
                ]
                from distributed import KilledWorker, as_completed

                span = {
                    f.key: (c[0][0], c[-1][0], len(c)) for f, c in zip(futures, chunks, strict=True)
                }
                try:
                    for fut in as_completed(futures, loop=client.loop):
                        try:
                            done = fut.result()
                        except InputsChanged as exc:
                            raise InputsChanged(f"{exc} (in {out})") from None
                        except KilledWorker as exc:
                            a, b, m = span[fut.key]
                            raise WeldoptError(
                                f"the chunk of {m} points {a} ... {b} (in grid order, from 0) "
                                f"killed every worker that ran it ({type(exc).__name__}: {exc}); "
                                f"the finished points are kept in {out}: find what "
                                "kills the workers (memory? see the workers' logs) and run the "
                                "study again to plan the rest"
                            ) from None
                        results = [
                            (i, {**dict(zip(study.keys, points[i], strict=True)), **r})
                            for i, r in done
                        ]
                        fut.release()
                        folder.write_part(results)
                        rows.update(results)
                        planned += len(results)
                        folder.write_csv(rows)
                        progress(len(rows), len(points))
                except BaseException:
                    client.cancel(futures)
                    raise
        files.append(folder.write_csv(rows))
        ordered = tuple(rows[i] for i in range(len(points)))
        ranked = rank_points(ordered, study.rank)
        if plot:
            from weldopt.study.plot import plot_study

            files.append(plot_study(study, ordered, ranked[0] if ranked else None, out / STUDY_PNG))
        for k, i in enumerate(ranked[:keep_best], start=1):
            files.append(_write_best(study, points[i], out, k))
    return StudyResult(rows=ordered, ranked=ranked, planned=planned, files=tuple(files))


def _write_best(study: Study, values: Sequence[float], out: Path, k: int) -> Path:
    """Plan one point again into the plan folder ``DIR/best/k`` (its task file kept beside)."""
    from weldopt.runs.folder import open_plan_folder
    from weldopt.runs.plan import run_plan
    from weldopt.study.toml_out import dumps
    from weldopt.taskfile import load_task

    data = absolute_refs(study.point_data(values), study.task_path)  # robot and mesh files
    task_file = out / STATE_DIR / "best" / f"{k}.toml"
    header = "".join(f"# {key} = {v!r}\n" for key, v in zip(study.keys, values, strict=True))
    with atomic_path(task_file) as tmp:
        tmp.write_text(
            f"# weldopt study {study.path.name}: best point {k}, the task {study.task_path.name} "
            f"with\n{header}" + dumps(data)
        )
    folder = out / BEST_DIR / str(k)
    with open_plan_folder(folder, advice=BEST_ADVICE) as plan_folder:
        run_plan(load_task(task_file), plan_folder)
    return folder
