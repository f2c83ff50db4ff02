"""Joint torques of a free motion (no contact): Pinocchio's RNEA on the robot's model.

``tau_k = M(q_k) qdd_k + C(q_k, qd_k) qd_k + g(q_k)`` at every sample, with the robot file's
gravity and link inertias (:attr:`weldopt.kinematics.robot.Robot.model`). All samples go to
Pinocchio in one call (``pinocchio.rneaInParallel`` on one thread, on a ``ModelPool`` of its
own): the loop over the samples runs in C++, 2.7x faster on ~10,900 samples than one
``pinocchio.rnea`` call per sample from Python (``bench/README.md``); Pinocchio sets OpenMP's
thread count to that one thread for the process (``omp_set_num_threads``), which nothing else
in weldopt uses. The planned TCP touches the plate without pressing it, so no contact force
enters; :mod:`weldopt.simulation.dynamics` adds the contact wrench for the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from weldopt.errors import InputError

if TYPE_CHECKING:
    from weldopt.core.trajectory import Trajectory
    from weldopt.kinematics.robot import Robot

__all__ = ["JointTorques", "joint_torques"]


@dataclass(frozen=True)
class JointTorques:
    """Actuator torques along a trajectory, and their peaks against the effort limits.

    Attributes:
        tau: ``(K, 6)`` torques [N m].
        effort: ``(6,)`` the effort limits [N m].
        ratio: ``(6,)`` peak ``|tau|`` of each joint over its limit.
        peak_sample: ``(6,)`` sample index of each joint's peak ``|tau|``.
    """

    tau: np.ndarray
    effort: np.ndarray
    ratio: np.ndarray
    peak_sample: np.ndarray


def joint_torques(robot: Robot, trajectory: Trajectory) -> JointTorques:
    """The inverse dynamics (RNEA) of every sample of a free motion.

    Args:
        robot: The robot (its Pinocchio model carries the inertias and gravity).
        trajectory: ``q``, ``qd``, ``qdd`` ``(K, 6)`` [rad, rad/s, rad/s^2].

    Returns:
        The torques and their peaks.

    Raises:
        InputError: The trajectory is empty.
    """
    import pinocchio as pin

    q, qd, qdd = (np.asarray(a, dtype=float) for a in (trajectory.q, trajectory.qd, trajectory.qdd))
    K = q.shape[0]
    if K == 0:
        raise InputError("joint torques: the trajectory is empty")
    model = robot.model
    if hasattr(pin, "rneaInParallel"):  # a Pinocchio built with OpenMP (the PyPI wheels)
        # one thread: a study runs one plan per core, and the controller-rate samples are cheap
        tau = np.ascontiguousarray(
            pin.rneaInParallel(1, pin.ModelPool(model, 1), q.T, qd.T, qdd.T).T
        )
    else:
        data = model.createData()
        tau = np.array([pin.rnea(model, data, *x) for x in zip(q, qd, qdd, strict=True)])
    effort = np.asarray(robot.limits.effort, dtype=float)
    absmax = np.abs(tau)
    peak = np.argmax(absmax, axis=0)
    ratio = absmax[peak, np.arange(robot.nq)] / effort
    for a in (tau, ratio, peak):
        a.setflags(write=False)
    return JointTorques(tau=tau, effort=effort, ratio=ratio, peak_sample=peak)
