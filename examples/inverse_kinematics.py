"""The 8 closed-form IK branches of a pose, and the iterative solution from home.

Run: ``python examples/inverse_kinematics.py``
"""

import numpy as np

import weldopt


def main() -> None:
    robot = weldopt.load_robot("simsys6")
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]  # the course's torch orientation
    T[:3, 3] = [0.6, 0.0, 0.1]
    sols = robot.ik(T)
    for label, q, ok in zip(sols.branches, sols.q, sols.within_limits, strict=False):
        print(f"{label:>18}: q = {np.round(np.degrees(q), 1)} deg  within limits: {bool(ok)}")
    it = robot.ik_iterative(T, robot.home)
    print(
        f"iterative from home: {it.status} in {it.iterations} iterations, residual {it.residual:.1e}"
    )


if __name__ == "__main__":
    main()
