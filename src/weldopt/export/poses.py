"""``poses.csv``: the TCP of every trajectory sample in the world frame.

Columns ``t_s,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,phase,arc_on,branch``: time [s], position
[mm], KUKA's ``A, B, C`` (Euler ZYX of ``R_world_tcp``, ``R = Rz(A) Ry(B) Rx(C)``) [deg], the
phase label, 1 while the arc is on, and the IK branch of the plan. Numbers are written in full
precision (``repr``), far below 1e-5 mm and 1e-5 deg.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from weldopt._io import write_csv
from weldopt.core.trajectory import Trajectory
from weldopt.export.geometry import euler_zyx_deg

__all__ = ["POSES_HEADER", "write_poses_csv"]

POSES_HEADER = (
    "t_s",
    "x_mm",
    "y_mm",
    "z_mm",
    "a_deg",
    "b_deg",
    "c_deg",
    "phase",
    "arc_on",
    "branch",
)
"""The columns of ``poses.csv``."""


def branch_text(branch: str | Mapping[str, str]) -> str:
    """The branch for a program's head: the label, or each seam's (``lower: front-up-flip, ...``)."""
    if isinstance(branch, str):
        return branch
    return ", ".join(f"{k}: {v}" for k, v in branch.items())


def row_branches(trajectory: Trajectory, branch: str | Mapping[str, str]) -> np.ndarray:
    """``(K,)`` the IK branch of each row.

    The plan's branch; in a job, the branch of the seam whose approach, weld and retract the
    row belongs to (``""`` on the air moves between seams).
    """
    K = len(trajectory)
    if isinstance(branch, str) or trajectory.seam is None:
        label = branch if isinstance(branch, str) else ", ".join(branch.values())
        return np.full(K, label, dtype=object)
    out = np.full(K, "", dtype=object)
    air = np.asarray(trajectory.phase) == "air"
    seam = np.asarray(trajectory.seam)
    k = 0
    while k < K:  # each maximal stretch off the air moves is one seam's block
        if air[k]:
            k += 1
            continue
        j = k
        while j < K and not air[j]:
            j += 1
        names = [n for n in np.unique(seam[k:j]) if n]
        if len(names) == 1:
            out[k:j] = branch.get(names[0], "")
        k = j
    return out


def write_poses_csv(
    path: str | Path,
    trajectory: Trajectory,
    T_world_tcp: np.ndarray,
    branch: str | Mapping[str, str],
) -> Path:
    """Write ``poses.csv`` atomically.

    Args:
        path: The file.
        trajectory: The planned trajectory (``K`` samples).
        T_world_tcp: ``(K, 4, 4)`` the TCP of each sample in the world frame.
        branch: The plan's IK branch label, or each seam's by name (:func:`row_branches`).
    """
    p = T_world_tcp[:, :3, 3] * 1000.0
    abc = euler_zyx_deg(T_world_tcp[:, :3, :3])
    cols = [
        np.asarray(trajectory.t, dtype=float),
        p[:, 0],
        p[:, 1],
        p[:, 2],
        abc[:, 0],
        abc[:, 1],
        abc[:, 2],
        trajectory.phase,
        trajectory.arc_on.astype(int),
        row_branches(trajectory, branch),
    ]
    return write_csv(path, list(POSES_HEADER), cols)
