"""Study files: the task, the sweeps over its numeric keys, the grid, and the objective.

A study file (TOML, see ``docs/study.md``)::

    task = "job.toml"                    # relative to the study file
    [[sweep]]
    key = "seam.points[0][1]"            # a numeric task key, by its dotted path with indices
    range = [-0.1, 0.1, 5]               # lo, hi, count -- or values = [...]
    [objective]
    rank = ["feasible", "min_limit_margin", "-cycle_time_s"]

The grid is the product of the sweeps, the first sweep varying slowest. A point is applied by
changing the task file's parsed TOML data and building the task from it
(:func:`weldopt.taskfile.task_from_data`), so every check of the task reader applies at every point.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from weldopt import ceilings
from weldopt._schema import Table, read_toml
from weldopt.ceilings import count_text
from weldopt.errors import StudyFileError, TaskFileError
from weldopt.study.inputs import digest_of, file_digest, study_inputs

__all__ = [
    "Sweep",
    "Study",
    "load_study",
    "parse_key",
    "RANK_COLUMNS",
    "DEFAULT_RANK",
]

RANK_COLUMNS = ("feasible", "min_limit_margin", "min_distance_m", "cycle_time_s", "plan_time_s")
"""Columns an objective may rank by; a ``-`` in front ranks lower values first."""

DEFAULT_RANK = ("feasible", "min_limit_margin", "-cycle_time_s")
"""The default objective: feasible first, then the largest joint-limit margin, then the
shortest cycle."""

_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*((\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")

Step = str | int
"""One step of a key's path: a table key or a list index."""


@dataclass(frozen=True)
class Sweep:
    """One swept task key.

    Attributes:
        key: The dotted key exactly as written (``seam.points[0][1]``): the CSV column's name.
        path: Its steps, table keys and list indices (``("seam", "points", 0, 1)``).
        values: The values it takes, in the task's units (SI: [m], [m/s], ...).
    """

    key: str
    path: tuple[Step, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class Study:
    """A validated study.

    Attributes:
        path: The study file.
        task_path: The task file (absolute).
        task_data: The task file's parsed TOML (never changed; points work on copies).
        sweeps: The sweeps, the first varying slowest in the grid.
        rank: The objective (``-`` in front: lower first), from :data:`RANK_COLUMNS`.
        digest: SHA-256 over every file a point reads (:attr:`inputs`): a rerun into the
            same folder resumes only a study with the same digest.
        inputs: ``{absolute path: SHA-256 of its bytes}`` of the study file, the task file, the
            robot file (a URDF's companion and meshes too) and the bodies' mesh files
            (:func:`weldopt.study.inputs.study_inputs`).
        input_names: ``{absolute path: what it is}`` ("task file", "robot file", ...).
    """

    path: Path
    task_path: Path
    task_data: dict
    sweeps: tuple[Sweep, ...]
    rank: tuple[str, ...]
    digest: str
    inputs: dict[str, str] = dataclasses.field(default_factory=dict)
    input_names: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def keys(self) -> tuple[str, ...]:
        """The sweep keys, as written."""
        return tuple(s.key for s in self.sweeps)

    @property
    def n_points(self) -> int:
        """The number of grid points (the product of the sweeps' counts)."""
        return math.prod(len(s.values) for s in self.sweeps)

    def points(self) -> Iterator[tuple[float, ...]]:
        """The grid's points, in order: one value per sweep."""
        return itertools.product(*(s.values for s in self.sweeps))

    def point_data(self, values: Sequence[float]) -> dict:
        """The task data at a point (a copy)."""
        return apply_point(self.task_data, [s.path for s in self.sweeps], values)


def parse_key(key: str) -> tuple[Step, ...]:
    """The steps of a dotted task key with indices (``"seam.points[0][1]"``).

    Raises:
        ValueError: The key is not dotted names with optional ``[index]`` suffixes.
    """
    steps: list[Step] = []
    for part in key.split("."):
        m = _KEY.fullmatch(part)
        if m is None:
            raise ValueError(
                "expected dotted names with optional [index] suffixes, e.g. 'seam.points[0][1]'"
            )
        steps.append(part[: len(part) - len(m.group(1))])
        steps.extend(int(i) for i in _INDEX.findall(m.group(1)))
    return tuple(steps)


def _lookup(data: Any, path: Sequence[Step]) -> Any:
    """The value at ``path`` in the data; ``LookupError`` naming the first missing step."""
    node = data
    for i, step in enumerate(path):
        where = _spell(path[:i]) or "the task file"
        if isinstance(step, int):
            if not isinstance(node, list):
                raise LookupError(f"{where} is not a list, it cannot take the index [{step}]")
            if step >= len(node):
                raise LookupError(
                    f"index [{step}] is out of range: {where} has {len(node)} entries"
                )
        else:
            if not isinstance(node, dict):
                raise LookupError(f"{where} is not a table, it has no key {step!r}")
            if step not in node:
                known = ", ".join(sorted(node)) or "none"
                raise LookupError(f"{where} has no key {step!r} (it has: {known})")
        node = node[step]
    return node


def _spell(path: Sequence[Step]) -> str:
    out = ""
    for step in path:
        out += f"[{step}]" if isinstance(step, int) else (f".{step}" if out else step)
    return out


def apply_point(data: dict, paths: Sequence[Sequence[Step]], values: Sequence[float]) -> dict:
    """A copy of the task data with each path set to its value.

    A key written as an integer in the task keeps an integer when the value is integral, so
    that ``optimize.max_iter`` can be swept; any other value is set as a float and left to the
    task reader to check.
    """
    out = copy.deepcopy(data)
    for path, value in zip(paths, values, strict=True):
        node = out
        for step in path[:-1]:
            node = node[step]
        old = node[path[-1]]
        v = float(value)
        node[path[-1]] = int(v) if isinstance(old, int) and v.is_integer() else v
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _count(t: Table) -> int:
    """A sweep's number of values, from its ``range`` count or ``values`` list (nothing built)."""
    has_range, has_values = t.has("range"), t.has("values")
    if has_range == has_values:
        raise t.fail(None, "give either 'range = [lo, hi, count]' or 'values = [...]'")
    if has_values:
        raw = t.raw("values")
        if not isinstance(raw, list) or not raw:
            raise t.fail("values", "must be a non-empty list of numbers")
        n = len(raw)
        what = "values"
    else:
        raw = t.raw("range")
        if not isinstance(raw, list) or len(raw) != 3:
            raise t.fail("range", f"must be [lo, hi, count], got {raw!r}")
        n = raw[2]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise t.fail("range", f"count must be a positive integer, got {n!r}")
        what = "range"
    if n > ceilings.MAX_STUDY_POINTS:
        raise t.fail(what, _too_many(n))
    return n


def _values(t: Table) -> tuple[float, ...]:
    """A sweep's values (its count checked by :func:`_count` first)."""
    if t.has("values"):
        raw = t.raw("values")
        for i, v in enumerate(raw):
            if not _is_number(v) or not math.isfinite(v):
                raise t.fail(f"values[{i}]", f"must be a finite number, got {v!r}")
        return tuple(float(v) for v in raw)
    lo, hi, count = t.raw("range")
    for name, v in (("lo", lo), ("hi", hi)):
        if not _is_number(v) or not math.isfinite(v):
            raise t.fail("range", f"{name} must be a finite number, got {v!r}")
    if count == 1 and lo != hi:
        raise t.fail("range", f"a count of 1 needs lo == hi, got {lo:g} and {hi:g}")
    # 12 significant digits: 0.11, not linspace's 0.10999999999999999
    return tuple(float(f"{v:.12g}") for v in np.linspace(float(lo), float(hi), count))


def _too_many(n: int) -> str:
    return (
        f"{count_text(n)} points is more than the ceiling of {ceilings.MAX_STUDY_POINTS:,} "
        "(MAX_STUDY_POINTS); sweep fewer values"
    )


def _rank(t: Table | None) -> tuple[str, ...]:
    if t is None:
        return DEFAULT_RANK
    raw = t.raw("rank", default=list(DEFAULT_RANK))
    if not isinstance(raw, list) or not raw:
        raise t.fail("rank", "must be a non-empty list of column names")
    for i, r in enumerate(raw):
        if not isinstance(r, str) or r.removeprefix("-") not in RANK_COLUMNS:
            raise t.fail(
                f"rank[{i}]",
                f"must be one of {', '.join(RANK_COLUMNS)} (with '-' in front to rank lower "
                f"values first), got {r!r}",
            )
    t.finish()
    return tuple(raw)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file, and check every sweep key against its task file.

    Nothing is planned here: a bad key, range or objective, or a grid over the ceiling
    :data:`~weldopt.ceilings.MAX_STUDY_POINTS`, is refused before any work.

    Args:
        path: The study file (TOML).

    Returns:
        The study.

    Raises:
        StudyFileError: The study file is missing or malformed; a sweep key is not in the task,
            not numeric or its index is out of range (the key and the sweep are named).
        TaskFileError: The task file cannot be read (its own checks run at every point).
    """
    path = Path(path)
    data = read_toml(path, StudyFileError)
    top = Table(data, path, "", StudyFileError)
    ref = top.string("task")
    task_path = (path.parent / ref).resolve()
    try:
        task_data = read_toml(task_path, TaskFileError)
    except TaskFileError as exc:
        raise top.fail("task", str(exc)) from None
    tables = top.tables("sweep")
    if not tables:
        raise top.fail("sweep", "a study needs at least one [[sweep]] table")
    found: list[tuple[Table, str, tuple[Step, ...], int]] = []
    for st in tables:
        key = st.string("key")
        try:
            steps = parse_key(key)
        except ValueError as exc:
            raise st.fail("key", f"{key!r}: {exc}") from None
        try:
            value = _lookup(task_data, steps)
        except LookupError as exc:
            raise st.fail("key", f"{key!r} is not a key of the task {task_path}: {exc}") from None
        if not _is_number(value):
            raise st.fail(
                "key",
                f"{key!r} is not a number in the task {task_path} (it is "
                f"{type(value).__name__} {_short(value)}); sweep a numeric key, with indices for "
                "the entries of a list (e.g. 'seam.points[0][1]')",
            )
        if any(f[2] == steps for f in found):
            raise st.fail("key", f"{key!r} is swept twice")
        found.append((st, key, steps, _count(st)))
        st.finish()
    # the grid's size from the counts alone (exact integers), before any value is built
    n = math.prod(f[3] for f in found)
    if n > ceilings.MAX_STUDY_POINTS:
        counts = " x ".join(str(f[3]) for f in found)
        if len(found) > 8:
            counts = (
                f"{len(found)} sweeps of " + " x ".join(str(f[3]) for f in found[:4]) + " x ..."
            )
        raise top.fail("sweep", f"the grid of {counts} = {_too_many(n)}")
    sweeps = [Sweep(key, steps, _values(st)) for st, key, steps, _ in found]
    rank = _rank(top.sub("objective", default=None))
    top.finish()
    inputs = {str(path.resolve()): file_digest(path.resolve())}
    inputs[str(task_path)] = file_digest(task_path)
    names = {str(path.resolve()): "study file", str(task_path): "task file"}
    for what, f in study_inputs(task_data, task_path).items():
        inputs.setdefault(str(f), file_digest(f))
        names.setdefault(str(f), what)
    return Study(path, task_path, task_data, tuple(sweeps), rank, digest_of(inputs), inputs, names)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
