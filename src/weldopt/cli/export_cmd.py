"""``weldopt export DIR``: the plan as ROS 2 YAML, poses CSV, KUKA KRL, ABB RAPID and URDF.

The files go into ``DIR/export/``, replaced in one step under the plan folder's lock: they are
written into a staging folder ``DIR/.weldopt-tmp-*`` first, then the old ``DIR/export`` is
renamed away and the new one renamed into place. ``DIR/export/.weldopt-export.json`` records
what weldopt wrote there (names, SHA-256, the plan's trajectory hash); a file in
``DIR/export/`` that it does not record is foreign, and the export is refused, nothing written.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

EXPORT_DIR = "export"
EXPORT_MANIFEST = ".weldopt-export.json"


def tolerance_argument(text: str) -> float:
    """``--tolerance`` [m]: a finite number > 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number [m], got {text!r}") from None
    if not math.isfinite(x) or not x > 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 [m], got {text!r}")
    if x > 0.01:
        raise argparse.ArgumentTypeError(f"must be at most 0.01 m (10 mm), got {text!r}")
    return x


TARGETS = ("ros", "poses", "krl", "rapid", "urdf")
"""As :data:`weldopt.export.write.TARGETS` (kept here so that ``--help`` imports no numpy)."""


def targets_argument(text: str) -> tuple[str, ...]:
    """``--to ros,krl`` or ``all``: the targets in :data:`TARGETS` order."""
    names = [n.strip() for n in text.split(",")]
    if names == ["all"]:
        return TARGETS
    bad = [n for n in names if n not in TARGETS]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown export target(s) {', '.join(map(repr, bad))}; choose from "
            f"{', '.join(TARGETS)} (comma-separated) or 'all'"
        )
    return tuple(t for t in TARGETS if t in names)


def add_export_arguments(p: argparse.ArgumentParser, *, default: str | None) -> None:
    """``--tolerance`` (and the targets' help) shared with ``plan --export``."""
    p.add_argument(
        "--tolerance",
        type=tolerance_argument,
        default=1e-4,
        metavar="M",
        help="position tolerance of the controller's interpolation [m] (default 0.0001); "
        "orientation 0.1 deg",
    )


def add_parser(sub: argparse._SubParsersAction, name: str) -> argparse.ArgumentParser:
    """Register the subcommand."""
    p = sub.add_parser(
        name,
        help="export a plan: ROS 2 trajectory, poses CSV, KUKA KRL, ABB RAPID, URDF",
        description="Write a plan folder's motion for a robot into DIR/export/: trajectory.yaml "
        "(ROS 2 JointTrajectory), poses.csv (TCP in the world), weld.src/weld.dat (KUKA KRL), "
        "weld.mod (ABB RAPID) and robot.urdf, with the fewest LIN/CIRC points within the "
        "tolerance. DIR/export/ is replaced in one step, only on success.",
    )
    p.add_argument(
        "folder", metavar="DIR", help="a plan folder written by 'weldopt plan --out DIR'"
    )
    p.add_argument(
        "--to",
        type=targets_argument,
        default=TARGETS,
        metavar="TARGETS",
        help="comma-separated targets among ros, poses, krl, rapid, urdf, or 'all' (default)",
    )
    add_export_arguments(p, default="all")
    return p


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _foreign(export: Path) -> list[str]:
    """Files in ``export`` that weldopt did not write (or that changed since)."""
    if not export.exists() and not os.path.islink(export):
        return []
    if export.is_symlink() or not export.is_dir():
        return [f"{export} (not a folder)"]
    try:
        rec = json.loads((export / EXPORT_MANIFEST).read_text())
        files = rec["files"] if rec.get("written_by") == "weldopt" else {}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        files = {}
    out = []
    for p in sorted(export.iterdir()):
        if p.name == EXPORT_MANIFEST and files:
            continue
        if p.is_symlink() or not p.is_file() or files.get(p.name) != _sha(p):
            out.append(p.name)
    return out


def weld_specs(task: Any, report: dict[str, Any]) -> tuple[Any, ...]:
    """The plan's seams for the programs: speeds as planned (``report.json``), geometry and weave.

    A job's seams by name (their travel speeds from the report's ``job.seams``); a single seam
    with the report's ``speed_m_s``, its centreline and weave (the progress of a woven seam).
    """
    from weldopt.export.program import WeldSpec

    if task.job is None:
        speed = float(report.get("speed_m_s", task.speed))
        return (WeldSpec("", speed, task.seam, task.weave),)
    planned = {
        s.get("name"): s.get("speed_m_s")
        for s in (report.get("job") or {}).get("seams", [])
        if isinstance(s, dict)
    }
    return tuple(
        WeldSpec(js.name, float(planned.get(js.name) or js.speed), js.seam, None)
        for js in task.job.seams
    )


def export_plan_folder(
    folder: str | Path, targets: tuple[str, ...], tolerance: float
) -> tuple[list[Path], dict[str, str], Any]:
    """Export the plan in ``folder`` into ``folder/export/``, atomically and under its lock.

    Returns:
        The files written, the targets that failed and why, and the export result.

    Raises:
        InputError: ``folder`` is not a plan, or the plan cannot be exported.
        OutputError: Foreign files in ``folder/export``, another writer, a file-system error.
    """
    from weldopt._io import output_error
    from weldopt.errors import InputError, OutputError
    from weldopt.export.write import write_export
    from weldopt.outputs import has_plan, load_plan_dir
    from weldopt.plan_folder import open_plan_folder

    folder = Path(folder)
    if not folder.is_dir() or not has_plan(folder):
        load_plan_dir(folder)  # raises the reader's message
        raise InputError(f"{folder}: not a plan folder; run 'weldopt plan --out {folder}' first")
    export = folder / EXPORT_DIR
    foreign = _foreign(export)
    if foreign:
        raise OutputError(
            f"{export}: holds {', '.join(foreign)} that weldopt did not write (or that changed "
            "since); weldopt only replaces its own files, so nothing was written. Move them away",
            path=export,
            files=tuple(foreign),
        )
    with open_plan_folder(folder) as pf:
        plan = load_plan_dir(folder)
        if _foreign(export):
            raise OutputError(
                f"{export}: changed while exporting; nothing was written", path=export
            )
        task = plan.task
        staging = pf.stage() / EXPORT_DIR
        try:
            staging.mkdir()
        except OSError as exc:
            raise output_error(staging, exc) from None
        result = write_export(
            staging,
            targets,
            task.robot,
            plan.trajectory,
            branch=str(plan.report.get("branch", "")),
            welds=weld_specs(task, plan.report),
            tolerance=tolerance,
            options=task.export,
            T_world_base=None if task.job is None else task.job.cell.T_world_base,
        )
        record = {
            "written_by": "weldopt",
            "trajectory_sha256": _sha(folder / "trajectory.csv"),
            "tolerance_m": tolerance,
            "files": {p.name: _sha(p) for p in result.files},
        }
        try:
            (staging / EXPORT_MANIFEST).write_text(json.dumps(record, indent=2) + "\n")
        except OSError as exc:
            raise output_error(staging, exc) from None
        old = staging.parent / "old-export"
        from weldopt.plan_folder import signals_deferred

        with signals_deferred():
            moved = False
            try:
                if export.exists():
                    os.replace(export, old)
                    moved = True
                os.replace(staging, export)
            except OSError as exc:
                if moved and not export.exists():
                    os.replace(old, export)
                raise output_error(export, exc) from None
        shutil.rmtree(old, ignore_errors=True)
    return [export / p.name for p in result.files], result.failed, result


def report_export(out: Any, files: list[Path], failed: dict[str, str], result: Any) -> int:
    """Print what was written; the exit status (1 when a target failed)."""
    import sys

    out.print(
        f"export: {result.n_weld_moves} weld moves (LIN/CIRC) for {result.n_weld_samples} weld samples"
    )
    for f in files:
        out.print(f"  wrote {f}")
    for t, why in failed.items():
        print(f"weldopt export: error: target {t!r} not written: {why}", file=sys.stderr)
    return 1 if failed else 0


def run(args: argparse.Namespace) -> int:
    """Export and print the files written."""
    from weldopt.cli._common import console

    files, failed, result = export_plan_folder(args.folder, args.to, args.tolerance)
    return report_export(console(), files, failed, result)
