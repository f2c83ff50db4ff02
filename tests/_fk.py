"""Independent references for the plan tests: a forward kinematics written from a robot file's
MDH rows (read with :mod:`tomllib`, not by weldopt), and ``trajectory.csv`` read with :mod:`csv`."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import tomllib

ROBOTS = Path(__file__).resolve().parents[1] / "robot"


def _num(x: object) -> float:
    return float(eval(str(x), {"pi": math.pi}))  # the robot files write "pi/2", "-170/180*pi"


def mdh_fk(robot: str, q: np.ndarray, T_6_tcp: np.ndarray) -> np.ndarray:
    """``(K, 4, 4)`` T_0_tcp: rotX(alpha) transX(d) rotZ(theta) transZ(r) per row, with
    ``theta = direction q + theta_offset`` (docs/robot-file.md: q in the controller's signs)."""
    rows = tomllib.loads((ROBOTS / f"{robot}.toml").read_text())["joint"]
    K = len(q)
    T = np.tile(np.eye(4), (K, 1, 1))
    for j, row in enumerate(rows):
        a, d, r = _num(row["alpha"]), _num(row["d"]), _num(row["r"])
        th = _num(row.get("direction", 1)) * q[:, j] + _num(row.get("theta_offset", 0.0))
        ca, sa, c, s = math.cos(a), math.sin(a), np.cos(th), np.sin(th)
        A = np.zeros((K, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 3] = c, -s, d
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = ca * s, ca * c, -sa, -sa * r
        A[:, 2, 0], A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa * s, sa * c, ca, ca * r
        A[:, 3, 3] = 1.0
        T = T @ A
    return T @ T_6_tcp


def tool(translation, ry_deg: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(math.radians(ry_deg)), math.sin(math.radians(ry_deg))
    T[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    T[:3, 3] = translation
    return T


def read_trajectory(path: Path) -> dict[str, np.ndarray]:
    """``trajectory.csv``'s columns: ``t``, ``q`` (K, 6), ``arc``, ``gas``, ``phase``, ``seam``."""
    with path.open() as f:
        rows = list(csv.DictReader(f))
    flag = ("1", "True", "true")
    return {
        "t": np.array([float(r["t"]) for r in rows]),
        "q": np.array([[float(r[f"q{i}"]) for i in range(1, 7)] for r in rows]),
        "arc": np.array([r["arc_on"] in flag for r in rows]),
        "gas": np.array([r.get("gas_on", r["arc_on"]) in flag for r in rows]),
        "phase": np.array([r["phase"] for r in rows]),
        "seam": np.array([r.get("seam", "") or "" for r in rows]),
    }


def read(folder: Path) -> dict[str, np.ndarray]:
    """A plan folder's ``trajectory.csv`` (:func:`read_trajectory`)."""
    return read_trajectory(folder / "trajectory.csv")
