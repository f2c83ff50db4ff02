"""The output folder of ``weldopt plan`` and how later commands read it back.

``weldopt plan TASK --out DIR`` writes, all or nothing:

- ``DIR/path.csv`` — ``s,q1..q6``: the joint path along the seam (s [m], q [rad]);
- ``DIR/trajectory.csv`` — ``t,q1..q6,...``: the timed trajectory (:mod:`weldopt.trajectory`);
- ``DIR/report.json`` — status, errors, branch report, timing and limit ratios, and
  ``task_file`` (absolute path of the task), which ``view`` and ``simulate`` reload.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError

__all__ = [
    "PlanDir",
    "load_plan_dir",
    "has_plan",
    "load_simulated_motion",
    "clear_simulation",
    "PLAN_PLOTS",
    "SIMULATION_PLOTS",
    "PATH_CSV",
    "TRAJECTORY_CSV",
    "REPORT_JSON",
    "SIMULATION_CSV",
]

PATH_CSV = "path.csv"
TRAJECTORY_CSV = "trajectory.csv"
REPORT_JSON = "report.json"
SIMULATION_CSV = "simulation.csv"
PLAN_PLOTS = ("joints.png", "tcp_speed.png")
"""The PNGs of ``weldopt plan --plot``."""
SIMULATION_PLOTS = ("simulation_force.png", "simulation_penetration.png", "simulation_tracking.png")
"""The PNGs of ``weldopt simulate --plot`` (as in :data:`weldopt.plots.SIMULATION_PLOTS`)."""


def clear_simulation(folder: str | Path) -> list[str]:
    """Remove a folder's simulation outputs (CSV, PNGs, the report's ``simulation`` section).

    Called before a new simulation, so that a failing one leaves the plan without a stale result.

    Returns:
        The names of what was removed.
    """
    from .io import write_json

    folder = Path(folder)
    removed = []
    for name in (SIMULATION_CSV, *SIMULATION_PLOTS):
        f = folder / name
        if f.exists():
            f.unlink()
            removed.append(name)
    report = folder / REPORT_JSON
    if report.is_file():
        data = json.loads(report.read_text())
        if data.pop("simulation", None) is not None:
            write_json(report, data)
            removed.append(f"{REPORT_JSON}:simulation")
    return removed


@dataclass(frozen=True)
class PlanDir:
    """A plan output folder read back.

    Attributes:
        path: The folder.
        report: The parsed ``report.json``.
        task: The task it was planned from (:class:`weldopt.task.Task`).
        trajectory: The timed trajectory (:class:`weldopt.trajectory.Trajectory`).
    """

    path: Path
    report: dict[str, Any]
    task: Any
    trajectory: Any


def has_plan(folder: str | Path) -> bool:
    """Whether ``folder`` holds a complete plan (report and trajectory)."""
    folder = Path(folder)
    return (folder / REPORT_JSON).is_file() and (folder / TRAJECTORY_CSV).is_file()


def load_plan_dir(folder: str | Path) -> PlanDir:
    """Read a plan output folder: report, task (reloaded from ``task_file``) and trajectory.

    Raises:
        InputError: The folder is not a complete, successful plan, or its task file is gone.
    """
    from .task import load_task
    from .trajectory import Trajectory

    folder = Path(folder)
    if not has_plan(folder):
        raise InputError(
            f"{folder}: not a plan folder (needs {REPORT_JSON} and {TRAJECTORY_CSV}; run 'weldopt plan --out {folder}')"
        )
    report = json.loads((folder / REPORT_JSON).read_text())
    if report.get("status") != "ok":
        raise InputError(
            f"{folder}/{REPORT_JSON}: the plan's status is {report.get('status')!r}, not 'ok'"
        )
    task_file = report.get("task_file")
    if not task_file or not Path(task_file).is_file():
        raise InputError(
            f"{folder}/{REPORT_JSON}: task_file {task_file!r} is missing; re-run 'weldopt plan'"
        )
    return PlanDir(
        path=folder,
        report=report,
        task=load_task(task_file),
        trajectory=Trajectory.read_csv(folder / TRAJECTORY_CSV),
    )


def load_simulated_motion(folder: str | Path, planned: Any) -> Any:
    """The simulated joint motion of ``DIR/simulation.csv`` as a trajectory for the viewer.

    The simulation's rows (one per integration step) are resampled onto the planned
    trajectory's grid within the simulated span; phase labels and the arc flag are the plan's
    at the same instants. Velocities and accelerations are finite differences of the positions.

    Args:
        folder: A plan folder in which ``weldopt simulate`` has run.
        planned: The planned :class:`~weldopt.trajectory.Trajectory` (its grid and phases).

    Returns:
        A :class:`~weldopt.trajectory.Trajectory` of the simulated motion.

    Raises:
        InputError: No ``simulation.csv`` in the folder, or it lacks the joint columns.
    """
    import numpy as np

    from .io import read_csv
    from .trajectory import Trajectory

    path = Path(folder) / SIMULATION_CSV
    if not path.is_file():
        raise InputError(f"{path}: no simulation here; run 'weldopt simulate --out {folder}' first")
    cols = read_csv(path)
    names = ["t"] + [f"q{i}" for i in range(1, 7)]
    missing = [n for n in names if n not in cols]
    if missing:
        raise InputError(f"{path}: missing columns {missing}")
    t_sim = cols["t"]
    keep = (planned.t >= t_sim[0] - 1e-12) & (planned.t <= t_sim[-1] + 1e-12)
    t = planned.t[keep]
    q = np.column_stack([np.interp(t, t_sim, cols[f"q{i}"]) for i in range(1, 7)])
    qd = np.gradient(q, t, axis=0) if len(t) > 1 else np.zeros_like(q)
    qdd = np.gradient(qd, t, axis=0) if len(t) > 1 else np.zeros_like(q)
    return Trajectory(
        t=t, q=q, qd=qd, qdd=qdd, phase=planned.phase[keep], arc_on=planned.arc_on[keep]
    )
