"""Issue 13, geometry: torch angles, weave patterns, blended corners, progress on the seam.

References are independent of the code under test: the angles are recomputed from their
definition (atan2 of the axis in a seam frame built here), the weave against closed-form values,
the blend against the polyline by brute force, the progress against dense sampling.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from weldopt.core.blend import blend_corners, polyline_distance
from weldopt.core.seam import Arc, Line, Seam, discretize
from weldopt.core.torch_angles import TorchAngles, angles_of, torch_orientation
from weldopt.core.weave import Weave, weave_samples
from weldopt.errors import InputError
from weldopt.planning.checks.weld_checks import seam_progress


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _definition(R, tangent, normal):
    """work = atan2(a.b, -a.n), travel = atan2(a.t, -a.n): the issue's definitions, by hand."""
    n = _unit(normal)
    t = _unit(tangent - (tangent @ n) * n)
    b = np.cross(n, t)
    a = R[:, 2]
    return math.atan2(a @ b, -(a @ n)), math.atan2(a @ t, -(a @ n))


def test_built_orientation_has_exactly_the_requested_angles(rng):
    for _ in range(300):
        normal = _unit(rng.normal(size=3))
        tangent = rng.normal(size=3)
        work, travel = rng.uniform(-1.3, 1.3, size=2)
        roll = rng.uniform(-math.pi, math.pi)
        R = torch_orientation(tangent[None], normal, work, travel, roll)[0]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-13)
        w, tr = _definition(R, tangent, normal)
        assert abs(w - work) < 1e-12 and abs(tr - travel) < 1e-12
        np.testing.assert_allclose(
            angles_of(R, tangent[None], normal)[0], [work, travel, roll], atol=1e-12
        )


def test_roll_zero_puts_x_tcp_in_the_plane_of_the_axis_and_the_travel_direction(rng):
    for _ in range(50):
        normal = _unit(rng.normal(size=3))
        tangent = _unit(np.cross(normal, rng.normal(size=3)))  # in the plate
        R = torch_orientation(tangent[None], normal, 0.3, -0.2)[0]
        x, a = R[:, 0], R[:, 2]
        assert abs(np.cross(a, tangent) @ x) < 1e-12  # x in span(a, t)
        assert x @ tangent > 0.0  # towards +t


def test_push_points_the_torch_ahead_and_zero_angles_are_perpendicular():
    t, n = np.array([[0.0, 1.0, 0.0]]), np.array([-1.0, 0.0, 0.0])
    a_push = torch_orientation(t, n, 0.0, math.radians(10))[0][:, 2]
    assert a_push @ t[0] > 0  # push: the axis points ahead along the travel
    R0 = torch_orientation(t, n, 0.0, 0.0)[0]
    # the bundled examples' matrix: torch along +x0, x_tcp along the travel +y0
    np.testing.assert_allclose(R0, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)


def test_orientation_turns_continuously_with_the_tangent_on_an_arc():
    seam = Seam((Arc([0.6, -0.05, 0.0], [0.6, 0.0, 0.05], [0.6, 0.05, 0.0]),))
    smp = discretize(seam, np.eye(3), 0.001)
    R = TorchAngles(0.2, 0.1).orientations(smp.tangent, [-1.0, 0.0, 0.0])
    for k in range(len(smp)):
        w, tr = _definition(R[k], smp.tangent[k], np.array([-1.0, 0.0, 0.0]))
        assert abs(w - 0.2) < 1e-12 and abs(tr - 0.1) < 1e-12
    step_angle = [
        math.acos(np.clip((np.trace(R[k].T @ R[k + 1]) - 1) / 2, -1, 1)) for k in range(len(R) - 1)
    ]
    assert max(step_angle) < 0.05  # no jump between neighbouring samples


def test_fk_round_trip_of_the_built_orientation(robot, rng):
    # a configuration's FK gives a pose; its angles rebuild exactly the same rotation
    from weldopt.core.rotations import rotation_angle

    t, n = np.array([[0.0, 1.0, 0.0]]), np.array([-1.0, 0.0, 0.0])
    for _ in range(20):
        q = robot.home + rng.uniform(-0.3, 0.3, size=6)
        R = robot.fk(q, "tcp")[:3, :3]
        w, tr, r = angles_of(R, t, n)[0]
        if max(abs(w), abs(tr)) > 1.4:
            continue
        R2 = torch_orientation(t, n, w, tr, r)[0]
        assert float(rotation_angle(R[None], R2[None])[0]) < 1e-12


def test_angles_beyond_90_degrees_are_refused():
    with pytest.raises(InputError, match="work angle"):
        torch_orientation(np.array([[0, 1.0, 0]]), [-1, 0, 0], math.pi / 2, 0.0)


# ----------------------------------------------------------------------------- weave
def test_weave_patterns_against_closed_form():
    v = 0.006
    sine = Weave("sine", 0.002, 1.5)
    lam = v / 1.5
    s = np.array([0.0, lam / 4, lam / 2, 3 * lam / 4, lam * 7.25])
    np.testing.assert_allclose(sine.offset(s, v), [0, 0.002, 0, -0.002, 0.002], atol=1e-15)
    zig = Weave("zigzag", 0.002, 1.0, rounding=0.0)  # the sharp pattern (rounded: test_weld_settings)
    s = np.array([0.0, 0.125, 0.25, 0.5, 0.75]) * v
    np.testing.assert_allclose(zig.offset(s, v), [0, 0.001, 0.002, 0.0, -0.002], atol=1e-15)


def test_trapezoid_holds_each_side_for_its_dwell():
    v, f = 0.005, 1.0
    w = Weave(
        "trapezoid", 0.002, f, dwell_left=0.2, dwell_right=0.1, dwell_center=0.05, rounding=0.0
    )
    s = np.linspace(0.0, v / f, 200001)[:-1]  # one period, uniform in time at speed v
    y = w.offset(s, v)
    frac = lambda m: m.mean() / f  # noqa: E731  (fraction of the period [s])
    assert frac(np.isclose(y, 0.002, atol=1e-12)) == pytest.approx(0.2, abs=1e-4)
    assert frac(np.isclose(y, -0.002, atol=1e-12)) == pytest.approx(0.1, abs=1e-4)
    assert frac(np.isclose(y, 0.0, atol=1e-12)) == pytest.approx(0.05, abs=1e-4)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"pattern": "square"}, "pattern"),
        ({"amplitude": 0.0}, "amplitude"),
        ({"frequency": -1.0}, "frequency"),
        ({"dwell_left": 0.1}, "trapezoid"),
        ({"pattern": "trapezoid", "dwell_left": 0.5, "dwell_right": 0.5}, "no time"),
    ],
)
def test_weave_errors(kw, match):
    with pytest.raises(InputError, match=match):
        Weave(**kw)


def test_weave_moves_the_samples_along_b_in_the_plate_and_keeps_the_progress():
    seam = Seam.polyline([[0.6, -0.1, 0.1], [0.6, 0.1, 0.1]])
    smp = discretize(seam, np.eye(3), 0.0002)
    w = weave_samples(smp, Weave("sine", 0.002, 1.5), 0.006, np.array([-1.0, 0.0, 0.0]))
    np.testing.assert_array_equal(w.s, smp.s)
    d = w.p - smp.p
    np.testing.assert_allclose(d[:, :2], 0.0, atol=1e-15)  # b = n x t = -z0: in the plate x = 0.6
    assert np.max(np.abs(d[:, 2])) == pytest.approx(0.002, rel=1e-3)
    with pytest.raises(InputError, match=r"step <= 0\.0002"):
        weave_samples(
            discretize(seam, np.eye(3), 0.0005), Weave("sine", 0.002, 1.5), 0.006, [-1, 0, 0]
        )


# ----------------------------------------------------------------------------- blends
L_POINTS = [[0.6, -0.2, 0.0], [0.6, 0.1, 0.0], [0.6, 0.1, 0.2]]


def test_blend_arc_is_tangent_to_both_pieces_with_the_radius():
    seam, (c,) = blend_corners(Seam.polyline(L_POINTS), 0.04)
    line_in, arc, line_out = seam.segments
    assert isinstance(arc, Arc) and arc.radius == pytest.approx(0.04, rel=1e-12)
    np.testing.assert_allclose(arc.tangent(np.zeros(1))[0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(arc.tangent(np.ones(1))[0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(line_in.end, arc.start, atol=1e-15)
    # the deviation from the polyline, by brute force, equals r (1 - cos(turn / 2)) <= r
    pts = arc.point(np.linspace(0, 1, 20001))
    dev = polyline_distance(pts, np.array(L_POINTS)).max()
    assert dev == pytest.approx(0.04 * (1 - math.cos(math.pi / 4)), rel=1e-6)
    assert c.deviation == pytest.approx(dev, rel=1e-6) and dev <= 0.04


def test_a_radius_that_does_not_fit_names_the_corner_and_the_largest_that_fits():
    pts = [[0.6, -0.2, 0.0], [0.6, 0.1, 0.0], [0.6, 0.1, 0.02], [0.6, 0.3, 0.02]]
    with pytest.raises(
        InputError, match=r"waypoint 1 .*largest radius that fits there is ([0-9.e-]+) m"
    ) as ei:
        blend_corners(Seam.polyline(pts), 0.05)
    r_max = float(ei.value.args[0].rsplit("is ", 1)[1].split(" m")[0])
    assert r_max == pytest.approx(0.01, rel=1e-3)  # half the 20 mm piece, at a 90 deg turn
    seam, corners = blend_corners(Seam.polyline(pts), r_max)  # the figure given fits
    assert len(corners) == 2


def test_blend_refuses_a_zero_radius_and_a_corner_on_an_arc():
    with pytest.raises(InputError, match="positive"):
        blend_corners(Seam.polyline(L_POINTS), 0.0)
    arc_then_line = Seam(
        (Arc([0, 0, 0], [0.01, 0.01, 0], [0.02, 0, 0]), Line([0.02, 0, 0], [0.02, 0.1, 0]))
    )
    with pytest.raises(InputError, match="arc"):
        blend_corners(arc_then_line, 0.001)


def test_seam_progress_is_the_nearest_point_of_the_centreline(rng):
    seam, _ = blend_corners(Seam.polyline(L_POINTS), 0.04)
    dense = discretize(seam, np.eye(3), 1e-5)
    P = dense.p[rng.integers(0, len(dense), 40)] + rng.normal(scale=0.003, size=(40, 3))
    s, tang, foot = seam_progress(seam, P)
    d = np.linalg.norm(P[:, None, :] - dense.p[None], axis=2)
    k = np.argmin(d, axis=1)
    np.testing.assert_allclose(s, dense.s[k], atol=6e-6)
    np.testing.assert_allclose(np.linalg.norm(P - foot, axis=1), d.min(axis=1), atol=1e-7)
