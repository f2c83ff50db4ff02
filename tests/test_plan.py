"""The seam NLP: seeded by the IK branches, verified against Pinocchio FK, on lines, arcs and corners."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from _paths import seam_plan_of
from scipy.spatial.transform import Rotation

from weldopt.core.seam import Seam
from weldopt.errors import Infeasible, Unreachable
from weldopt.planning.seam.nlp import OptimizeOptions, build_seam_nlp, solve_seam_nlp, torch_angles
from weldopt.taskfile import load_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _angle(Ra, Rb):
    """Rotation angle between two stacks of rotations, by scipy (independent of weldopt)."""
    return Rotation.from_matrix(np.swapaxes(Ra, 1, 2) @ Rb).magnitude()


@pytest.fixture(scope="module", params=["seam_line.toml", "seam_arc.toml", "seam_l.toml"])
def planned(request):
    task = load_task(EXAMPLES / request.param)
    return task, seam_plan_of(task)


def test_every_sample_reaches_its_target(planned):
    task, plan = planned
    T = task.robot.fk(plan.path.q, "tcp")
    smp = plan.samples
    assert np.linalg.norm(T[:, :3, 3] - smp.p, axis=1).max() <= 1e-6
    assert _angle(smp.R, T[:, :3, :3]).max() <= 1e-6
    assert plan.path.status == "ok" and plan.path.ipopt_status == "Solve_Succeeded"


def test_limits_hold_and_no_joint_jumps(planned):
    task, plan = planned
    q, lim = plan.path.q, task.robot.limits
    assert np.all(q >= lim.position_lower) and np.all(q <= lim.position_upper)
    ds = np.diff(plan.samples.s)
    # at the travel speed, every joint increment stays under its velocity limit
    rate = np.abs(np.diff(q, axis=0)) / (ds[:, None] / task.speed)
    assert np.all(rate <= lim.velocity * (1 + 1e-9))
    assert np.abs(np.diff(q, axis=0)).max() < 0.05  # 2 mm steps: milliradians, no flip


def test_the_seed_is_a_continuous_closed_form_branch(planned):
    task, plan = planned
    seed = plan.branches.get(plan.path.branch)
    assert seed.usable
    T = task.robot.fk(seed.q, "tcp")
    assert np.linalg.norm(T[:, :3, 3] - plan.samples.p, axis=1).max() < 1e-9


def test_seeded_solve_needs_fewer_iterations_than_a_cold_start(planned):
    task, plan = planned
    smp = plan.samples
    prob = build_seam_nlp(task.robot, len(smp), "euler_zyx")
    seed = plan.branches.get(plan.path.branch).q
    warm = solve_seam_nlp(prob, smp, seed, speed=task.speed)
    cold = solve_seam_nlp(
        prob, smp, seed, speed=task.speed, x0=np.tile(task.robot.home, (len(smp), 1))
    )
    assert warm.ok
    assert warm.iterations < cold.iterations


def test_the_built_problem_is_reused_across_branches_and_seams():
    task = load_task(EXAMPLES / "seam_line.toml")
    plan = seam_plan_of(task, all_branches=True)
    assert len(plan.candidates) == len(plan.branches.usable) >= 1
    assert plan.path.objective == min(c.objective for c in plan.candidates if c.ok)
    # the same built problem, another seam with the same number of samples: the seam moved 5 cm down
    moved = task.with_seam(seam=Seam.polyline(task.seam.waypoints - [0, 0, 0.05]))
    prob = build_seam_nlp(task.robot, len(task.samples()), "euler_zyx")
    again = seam_plan_of(moved, problem=prob)
    assert again.path.ok
    assert again.path.build_time_s == prob.build_time_s


def test_unreachable_seam_names_the_waypoint(tmp_path):
    text = (
        (EXAMPLES / "seam_line.toml")
        .read_text()
        .replace(
            "points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]",
            "points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1], [0.6, 0.8, 0.1]]",
        )
    )
    path = tmp_path / "far.toml"
    path.write_text(text)
    with pytest.raises(Unreachable) as info:
        seam_plan_of(load_task(path))
    err = info.value
    # the arm reaches 0.9 m: along y at x = 0.6, z = 0.1 it leaves the workspace at y ~ 0.664,
    # on the segment from waypoint 1 to waypoint 2, nearer waypoint 1 ... or 2
    reach_y = np.sqrt(0.9**2 - 0.6**2 - 0.1**2)
    smp = load_task(path).samples()
    assert smp.p[err.sample, 1] == pytest.approx(reach_y, abs=0.003)
    assert err.waypoint in (1, 2)
    assert f"waypoint {err.waypoint}" in str(err)


def test_seam_through_the_wrist_singularity_is_a_clear_error(robot, tmp_path):
    q_sing = np.array([0.1, -0.8, 0.5, 0.3, 0.0, 0.2])  # q5 = 0: the wrist is singular here
    T = robot.fk(q_sing)
    p, R = T[:3, 3], T[:3, :3]
    d = np.cross(R[:, 2], [0, 0, 1.0])
    d /= np.linalg.norm(d)  # a direction across the torch axis
    pts = [p - 0.02 * d, p, p + 0.02 * d]
    text = f"""robot = "simsys6"
[seam]
points = {np.array(pts).tolist()}
orientation = {R.tolist()}
speed = 0.01
step = 0.002
"""
    path = tmp_path / "sing.toml"
    path.write_text(text)
    with pytest.raises(Infeasible) as info:
        seam_plan_of(load_task(path))
    assert "singularity" in str(info.value)
    task = load_task(path)
    from weldopt.planning.seam.branches import seed_branches

    report = seed_branches(task.robot, task.samples())
    reasons = {s.reason for s in report.seeds}
    assert "singularity" in reasons
    # the samples through the singular pose are where the regular branches stop
    mid = task.samples().waypoint_sample[1]
    assert any(s.reason == "singularity" and s.first_failure <= mid for s in report.seeds)


def test_tool_axis_mode_holds_the_torch_axis(tmp_path):
    task = load_task(EXAMPLES / "seam_line.toml")
    task = replace(task, optimize=OptimizeOptions(orientation="tool_axis"))
    plan = seam_plan_of(task)
    T = task.robot.fk(plan.path.q, "tcp")
    a, a_d = T[:, :3, 2], plan.samples.R[:, :, 2]
    axis_err = np.arccos(np.clip(np.einsum("ij,ij->i", a, a_d), -1, 1))
    cross = np.linalg.norm(np.cross(a, a_d), axis=1)
    assert np.maximum(axis_err, cross).max() <= 1e-6
    assert np.linalg.norm(T[:, :3, 3] - plan.samples.p, axis=1).max() <= 1e-6
    # the roll about the axis was used: less joint motion than the fixed-orientation seed
    assert plan.path.extras["joint_motion_rad"] < plan.path.extras["seed_joint_motion_rad"]
    assert _angle(plan.samples.R, T[:, :3, :3]).max() > 1e-3


def test_torch_angle_windows_are_respected():
    task = load_task(EXAMPLES / "seam_torch.toml")
    plan = seam_plan_of(task)
    assert plan.path.ok
    T = task.robot.fk(plan.path.q, "tcp")
    # work/travel angles recomputed here from the seam frame: t along the seam, n the plate normal
    t = plan.samples.tangent
    n = task.workpiece.normal
    b = np.cross(n, t)
    a = T[:, :3, 2]
    work = np.arctan2(a @ np.zeros(3) + np.einsum("ij,ij->i", a, b), -(a @ n))
    travel = np.arctan2(np.einsum("ij,ij->i", a, t), -(a @ n))
    nominal = torch_angles(plan.samples.R, plan.samples, n)
    assert np.abs(work - nominal[:, 0]).max() <= np.radians(5.0) + 1e-6
    assert np.abs(travel - nominal[:, 1]).max() <= np.radians(5.0) + 1e-6
    assert np.linalg.norm(T[:, :3, 3] - plan.samples.p, axis=1).max() <= 1e-6


def test_a_forced_unusable_branch_is_refused():
    task = load_task(EXAMPLES / "seam_line.toml")
    plan = seam_plan_of(task)
    bad = next(s for s in plan.branches.seeds if not s.usable)
    with pytest.raises(Infeasible, match=bad.branch):
        seam_plan_of(task, branch=bad.branch)


def test_branch_report_explains_every_unusable_branch():
    task = load_task(EXAMPLES / "seam_line.toml")
    plan = seam_plan_of(task)
    assert len(plan.branches.seeds) == 8
    for s in plan.branches.seeds:
        if s.usable:
            assert s.first_failure is None and s.reason == ""
        else:
            assert s.reason in ("unreachable", "limit", "singularity", "discontinuity")
            assert f"sample {s.first_failure}" in s.detail
            if s.reason in ("limit", "discontinuity"):
                assert f"q{s.joint + 1}" in s.detail


@pytest.mark.parametrize(
    ("formulation", "slots"),
    [("euler_zyx", 0), ("rotation_matrix", 0), ("tool_axis", 0), ("tool_axis", 3)],
)
def test_the_assembled_constraint_jacobian_equals_casadis_and_finite_differences(
    formulation, slots, robot
):
    """The Jacobian IPOPT gets (block-assembled) against CasADi's AD of the NLP's constraint
    expression, entry by entry and in its pattern, and against central differences of g."""
    import casadi as ca

    from weldopt.planning.seam.nlp import _params

    task = load_task(EXAMPLES / "seam_arc.toml")
    smp = task.samples()
    N = len(smp)
    prob = build_seam_nlp(task.robot, N, formulation, clearance_slots=slots)
    x, p, g = (prob.problem[k] for k in ("x", "p", "g"))
    reference = ca.Function("ref", [x, p], [g, ca.jacobian(g, x)])
    rng = np.random.default_rng(5)
    seed = seam_plan_of(task).path.q
    P = _params(prob, smp, task.workpiece.normal)
    pv = np.concatenate(
        [
            P.ravel(order="F"),
            seed.T.ravel(order="F"),
            1 / np.diff(smp.s),
            [0.8, 0.05],
            rng.standard_normal(6 * N * slots),
        ]
    )
    for _ in range(2):
        q = (seed + 0.05 * rng.standard_normal(seed.shape)).ravel()
        xv = np.concatenate([q, rng.uniform(0.0, 0.01, N * slots)])
        g_got, J_got = prob.jacobian(xv, pv)
        g_ref, J_ref = reference(xv, pv)
        np.testing.assert_array_equal(g_got.full(), g_ref.full())
        A, B = J_got.full(), J_ref.full()
        assert A.shape == B.shape == (g.numel(), x.numel())
        assert np.abs(A - B).max() <= 1e-12 * np.abs(B).max()
        # every entry CasADi finds non-zero is in the assembled pattern
        pattern = np.zeros(A.shape, dtype=bool)
        r, c = J_got.sparsity().get_triplet()
        pattern[r, c] = True
        assert not np.any((B != 0) & ~pattern)
        # central differences of g along a random direction
        d = rng.standard_normal(xv.size)
        h = 1e-6
        fd = (reference(xv + h * d, pv)[0].full() - reference(xv - h * d, pv)[0].full()) / (2 * h)
        np.testing.assert_allclose(A @ d, fd.ravel(), atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("formulation", ["euler_zyx", "rotation_matrix", "tool_axis"])
def test_the_sample_blocks_with_common_subexpressions_are_the_same_floats(formulation, robot):
    """DERIVATIVE_OPTIONS (cse) merge operations only: each block's every value is the one of
    the block built without them, bit for bit, at random joints, targets and multipliers."""
    from weldopt.planning.seam.hessian import _sample_hessian
    from weldopt.planning.seam.jacobian import _sample_jacobian
    from weldopt.planning.seam.nlp import _N_PARAMS, _sample_function
    from weldopt.planning.seam.sample_cache import DERIVATIVE_OPTIONS

    assert DERIVATIVE_OPTIONS == {"cse": True}
    g1 = _sample_function(robot, formulation)
    n_p = _N_PARAMS[formulation]
    rng = np.random.default_rng(7)
    N = 400
    q = robot.home[:, None] + rng.uniform(-1.5, 1.5, (6, N))
    p = rng.standard_normal((n_p, N))
    lam, diag, band = rng.standard_normal((6, N)), rng.standard_normal(N), rng.standard_normal(N)
    for build, args in (
        (_sample_jacobian, (q, p)),
        (_sample_hessian, (q, p, lam, diag, band)),
    ):
        merged, plain = build(g1, n_p, DERIVATIVE_OPTIONS), build(g1, n_p, {})
        assert merged.n_instructions() < plain.n_instructions()
        a = np.asarray(merged.map(N)(*args))
        b = np.asarray(plain.map(N)(*args))
        assert np.all(np.isfinite(b))
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize(
    ("formulation", "slots"),
    [("euler_zyx", 0), ("rotation_matrix", 0), ("tool_axis", 0), ("tool_axis", 2)],
)
def test_the_assembled_hessian_equals_casadis_second_derivatives(formulation, slots, robot):
    import casadi as ca

    from weldopt.planning.seam.nlp import _params

    task = load_task(EXAMPLES / "seam_arc.toml")  # lines and an arc: varying spacing
    smp = task.samples()
    N = len(smp)
    prob = build_seam_nlp(task.robot, N, formulation, clearance_slots=slots)
    x, p, f, g = (prob.problem[k] for k in ("x", "p", "f", "g"))
    lam_f, lam_g = ca.MX.sym("lf"), ca.MX.sym("lg", g.numel())
    reference = ca.Function(
        "ref", [x, p, lam_f, lam_g], [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])]
    )
    rng = np.random.default_rng(3)
    seed = seam_plan_of(task).path.q
    P = _params(prob, smp, task.workpiece.normal)
    rows = rng.standard_normal(6 * N * slots)  # clearance rows: linear, no curvature
    pv = np.concatenate(
        [P.ravel(order="F"), seed.T.ravel(order="F"), 1 / np.diff(smp.s), [0.8, 0.05], rows]
    )
    for _ in range(3):
        q = (seed + 0.05 * rng.standard_normal(seed.shape)).ravel()
        xv = np.concatenate([q, rng.uniform(0.0, 0.01, N * slots)])  # the slacks after q
        lf, lg = rng.uniform(0.1, 2), rng.standard_normal(g.numel())
        A = prob.hessian(xv, pv, lf, lg).full()
        B = reference(xv, pv, lf, lg).full()
        assert np.abs(A - B).max() <= 1e-9 * np.abs(B).max()
        assert (
            np.count_nonzero(np.tril(A, -1)) == 0
        )  # upper triangle only, as IPOPT's interface wants
