"""weldopt: arc-welding motion planning for a 6-axis arm.

From the robot's modified Denavit-Hartenberg table to a jerk-limited, limit-certified joint
trajectory: Pinocchio kinematics, closed-form and iterative inverse kinematics, a CasADi seam
NLP, ruckig time laws, Meshcat playback and a contact simulation.
"""

from __future__ import annotations

import weldopt._startup  # noqa: F401 - first: Ctrl-C while the command starts (see there)
from weldopt.core.rotations import (
    euler_zyx,
    euler_zyx_rate_matrix,
    rotation_angle,
    rotation_from_columns,
    rotation_from_euler_zyx,
)
from weldopt.core.seam import Arc, Line, Seam, SeamSamples, discretize
from weldopt.core.trajectory import Trajectory
from weldopt.core.workpiece import Workpiece
from weldopt.errors import (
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
from weldopt.kinematics.ik_closed_form import BRANCHES, IKBatch, IKSolutions
from weldopt.kinematics.ik_iterative import IterativeIKResult
from weldopt.kinematics.mdh import MDHRow, fk_mdh, fk_mdh_frames, mdh_transform
from weldopt.kinematics.representatives import nearest_representative
from weldopt.kinematics.robot import JointLimits, LinkInertia, Robot
from weldopt.kinematics.robot_file import load_robot
from weldopt.planning.checks.verify import Verification, verify_trajectory
from weldopt.planning.seam.branches import BranchReport, BranchSeed, seed_branches
from weldopt.planning.seam.nlp import PathResult, SeamNLP, build_seam_nlp, solve_seam_nlp
from weldopt.planning.seam.plan import SeamPlan, plan_seam
from weldopt.planning.seam.timeline import TimedPlan, time_parametrize
from weldopt.runs.plan import PlanOutcome, plan_task
from weldopt.simulation.contact import ContactParams
from weldopt.simulation.dynamics import InverseDynamicsResult, inverse_dynamics
from weldopt.simulation.simulate import SimulationResult, simulate
from weldopt.simulation.stability import StepTooLarge
from weldopt.taskfile import Task, load_task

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
    # inverse kinematics
    "BRANCHES",
    "IKSolutions",
    "IKBatch",
    "IterativeIKResult",
    "nearest_representative",
    # dynamics and simulation
    "ContactParams",
    "InverseDynamicsResult",
    "inverse_dynamics",
    "SimulationResult",
    "StepTooLarge",
    "simulate",
    # task and seam
    "Task",
    "Workpiece",
    "load_task",
    "Seam",
    "Line",
    "Arc",
    "SeamSamples",
    "discretize",
    # seam path
    "BranchSeed",
    "BranchReport",
    "seed_branches",
    "SeamNLP",
    "PathResult",
    "build_seam_nlp",
    "solve_seam_nlp",
    "SeamPlan",
    "plan_seam",
    "PlanOutcome",
    "plan_task",
    "Trajectory",
    # time law and verification
    "TimedPlan",
    "time_parametrize",
    "Verification",
    "verify_trajectory",
    # rotations
    "euler_zyx",
    "rotation_from_euler_zyx",
    "rotation_from_columns",
    "euler_zyx_rate_matrix",
    "rotation_angle",
]
