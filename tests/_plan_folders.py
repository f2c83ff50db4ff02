"""Plan folders written the way weldopt writes them (manifest, copies), from given contents."""

from __future__ import annotations

import hashlib
from pathlib import Path

from weldopt._io import write_json
from weldopt.core.trajectory import Trajectory
from weldopt.runs.folder import PlanFolder, open_plan_folder
from weldopt.runs.manifest import Provenance
from weldopt.taskfile import load_task


def write_plan(
    folder: Path | PlanFolder,
    task_file: str | Path,
    trajectory: Trajectory,
    report: dict | None = None,
) -> Path:
    """Commit ``trajectory`` and a minimal ``report.json`` as the plan of ``task_file``.

    ``folder`` is a path (opened and locked here) or a folder already opened for writing.
    """

    def commit(f: PlanFolder) -> Path:
        staging = f.stage()
        trajectory.write_csv(staging / "trajectory.csv")
        data = {"status": "ok", "task_file": str(Path(task_file).resolve()), "branch": "test"}
        write_json(staging / "report.json", {**data, **(report or {})})
        f.commit(staging, provenance=Provenance.of(load_task(task_file)))
        return f.path

    if isinstance(folder, PlanFolder):
        return commit(folder)
    with open_plan_folder(folder) as f:
        return commit(f)


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` (hidden ones too) -> SHA-256 of its bytes, or ``"dir"``."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        out[rel] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def debris(folder: Path) -> list[str]:
    """The names of weldopt's temporary files and folders left in ``folder``."""
    return sorted(p.name for p in folder.glob(".weldopt-tmp-*"))
