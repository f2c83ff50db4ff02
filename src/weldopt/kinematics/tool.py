"""The ``[tool]`` table: the TCP relative to the robot's flange as its controller defines it.

A tool given by the user (a robot file's, a URDF companion's or a task's ``[tool]``) is
``T_flange_tcp``: the torch tip in the flange frame of the robot's controller (KUKA's flange,
ABB's ``tool0``, FANUC's faceplate), which is frame 6 of a robot file and, for a URDF, the
link the companion names as ``flange`` (``tool0`` in ROS-Industrial files). The robot keeps
that flange's pose in its fitted MDH frame 6 as ``T_6_flange``
(:class:`~weldopt.kinematics.robot.Robot`), and plans with ``T_6_tcp = T_6_flange T_flange_tcp``.

A task's ``[tool]`` merges with the robot's: its pose keys (``translation`` and ``rotation`` or
``euler_zyx_deg``) are one pose, given whole or not at all. A table with none of them (a task's
``[tool]`` with only ``collision``, read by :func:`weldopt.task_cell.read_torch`) keeps the
robot's tool, ``base``.
"""

from __future__ import annotations

import numpy as np

from weldopt._schema import Table
from weldopt.ceilings import MAX_COORDINATE
from weldopt.core.rotations import check_rotation, rotation_from_euler_zyx
from weldopt.errors import InputError

__all__ = ["POSE_KEYS", "read_tool", "gives_pose"]

POSE_KEYS = ("translation", "rotation", "euler_zyx_deg")
"""The keys of a ``[tool]`` table that give the pose ``T_flange_tcp``."""


def gives_pose(table: Table) -> bool:
    """Whether a ``[tool]`` table gives a pose (any of :data:`POSE_KEYS`)."""
    return any(table.has(k) for k in POSE_KEYS)


def read_tool(table: Table, base: np.ndarray | None = None) -> np.ndarray:
    """Read a ``[tool]`` table into ``T_flange_tcp`` ``(4, 4)``, merged with ``base``.

    Keys: ``translation`` ``[x, y, z]`` [m] and at most one of ``rotation`` (a 3x3 matrix, rows)
    or ``euler_zyx_deg`` ``[alpha, beta, gamma]`` [deg], in the flange frame of the robot's
    controller. The pose is one unit: a table that gives any of these keys gives the whole
    tool (a missing ``translation`` is zeros, a missing rotation the identity); a table that
    gives none of them keeps ``base``. Other keys are refused, except those the caller has
    read already (a task's ``collision``, :func:`weldopt.task_cell.read_torch`).

    Args:
        table: The ``[tool]`` table.
        base: ``(4, 4)`` the tool kept when the table gives no pose: the robot's
            ``T_flange_tcp`` for a task's ``[tool]``; ``None`` for the identity (the flange).

    Returns:
        ``(4, 4)`` ``T_flange_tcp`` [m], a new array.

    Raises:
        RobotFileError or TaskFileError (the table's error, naming the file and field): a
            malformed value, both ``rotation`` and ``euler_zyx_deg``, or an unknown key.
    """
    if not gives_pose(table):
        for key in POSE_KEYS:  # known here: a misspelt key's message lists them
            table.raw(key, default=None)
        table.finish()
        return np.eye(4) if base is None else np.array(base, dtype=float)
    T = np.eye(4)
    T[:3, 3] = table.array("translation", (3,), default=[0.0, 0.0, 0.0], max_abs=MAX_COORDINATE)
    if table.has("rotation") and table.has("euler_zyx_deg"):
        raise table.fail("rotation", "give either 'rotation' or 'euler_zyx_deg', not both")
    if table.has("rotation"):
        R = table.array("rotation", (3, 3))
        try:
            check_rotation(R, "rotation")
        except InputError as exc:
            raise table.fail("rotation", str(exc)) from None
        T[:3, :3] = R
    elif table.has("euler_zyx_deg"):
        a, b, g = np.radians(table.array("euler_zyx_deg", (3,)))
        T[:3, :3] = rotation_from_euler_zyx(a, b, g)
    table.finish()
    return T
