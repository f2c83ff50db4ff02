"""Forward kinematics, operational coordinates and both Jacobians of the course's robot.

Run: ``python examples/kinematics.py``
"""

import numpy as np

import weldopt


def main() -> None:
    robot = weldopt.load_robot("simsys6")
    q = robot.home
    T_0_6 = robot.fk(q)
    print("T_0_6 at home:\n", np.round(T_0_6, 4))
    print("X = (x, y, z, alpha, beta, gamma):", np.round(robot.operational(q), 4))
    J_a = robot.jacobian(q, "analytic")
    J_n = robot.jacobian(q, "numeric", step=1e-6)
    print(f"max |J_analytic - J_numeric| = {np.abs(J_a - J_n).max():.2e}")
    print("det of the geometric Jacobian:", f"{np.linalg.det(robot.geometric_jacobian(q)):.4f} m^3")


if __name__ == "__main__":
    main()
