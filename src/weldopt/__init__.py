"""weldopt: arc-welding motion planning for a 6-axis arm.

From the robot's modified Denavit-Hartenberg table to a jerk-limited, limit-certified joint
trajectory: Pinocchio kinematics, closed-form and iterative inverse kinematics, a CasADi seam
NLP, ruckig time laws, Meshcat playback and a contact simulation.
"""

from __future__ import annotations

from .errors import (
    EulerSingularity,
    Infeasible,
    InputError,
    LimitViolation,
    RobotFileError,
    SolverFailed,
    TaskFileError,
    Unreachable,
    WeldoptError,
)
from .mdh import MDHRow, fk_mdh, fk_mdh_frames, mdh_transform
from .robot import JointLimits, LinkInertia, Robot
from .robot_file import load_robot
from .rotations import (
    euler_zyx,
    euler_zyx_rate_matrix,
    rotation_angle,
    rotation_from_columns,
    rotation_from_euler_zyx,
)

__version__ = "0.1.0"

__all__ = [
    "__version__",
    # errors
    "WeldoptError",
    "InputError",
    "RobotFileError",
    "TaskFileError",
    "EulerSingularity",
    "Unreachable",
    "Infeasible",
    "SolverFailed",
    "LimitViolation",
    # model
    "MDHRow",
    "mdh_transform",
    "fk_mdh",
    "fk_mdh_frames",
    "JointLimits",
    "LinkInertia",
    "Robot",
    "load_robot",
    # rotations
    "euler_zyx",
    "rotation_from_euler_zyx",
    "rotation_from_columns",
    "euler_zyx_rate_matrix",
    "rotation_angle",
]
