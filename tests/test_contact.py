"""Contact laws: every branch against the course's formulas, written out again here."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from weldopt.core.workpiece import PlaneMotion, Workpiece
from weldopt.errors import InputError
from weldopt.simulation.contact import (
    ContactParams,
    linear_force,
    nonlinear_force,
    normal_force,
    penetration,
    scalar_law,
    smoothstep,
    tangent_stiffness,
)

K, B, E, XF = 2.0e5, 800.0, 1.5, 2.0e-4


# --- the formulas, independently -------------------------------------------------------------
def linear_ref(x: float, v: float, k: float = K, b: float = B) -> float:
    if x <= 0:
        return 0.0
    if v > 0:
        return k * x + b * v
    return k * x


def nonlinear_ref(
    x: float, v: float, k: float = K, b: float = B, e: float = E, xf: float = XF
) -> float:
    if x <= 0:
        return 0.0
    u = min(max(x / xf, 0.0), 1.0)
    ss = 3 * u**2 - 2 * u**3
    if v > 0:
        return k * x**e + b * v * ss
    return k * x**e


# --- smoothstep --------------------------------------------------------------------------------
def test_smoothstep_endpoints_clipping_and_midpoint():
    u = np.array([-1.0, 0.0, 0.25, 0.5, 1.0, 2.0])
    expected = [0.0, 0.0, 3 * 0.25**2 - 2 * 0.25**3, 0.5, 1.0, 1.0]
    np.testing.assert_allclose(smoothstep(u), expected, rtol=0, atol=1e-15)


@given(st.floats(0.0, 1.0))
def test_smoothstep_is_symmetric_about_one_half(u):
    assert smoothstep(1.0 - u) == pytest.approx(1.0 - smoothstep(u), abs=1e-12)


def test_smoothstep_is_monotone_with_zero_end_slopes():
    u = np.linspace(0, 1, 1001)
    s = smoothstep(u)
    assert np.all(np.diff(s) >= 0)
    h = 1e-6
    assert (smoothstep(h) - smoothstep(0.0)) / h < 1e-5
    assert (smoothstep(1.0) - smoothstep(1.0 - h)) / h < 1e-5


# --- linear law: every branch ------------------------------------------------------------------
@pytest.mark.parametrize(
    "x, v, branch",
    [
        (1e-3, 0.02, "x > 0, v > 0: k x + b v"),
        (1e-3, -0.02, "x > 0, v < 0: k x (no damping while leaving)"),
        (1e-3, 0.0, "x > 0, v = 0: k x"),
        (0.0, 0.02, "x = 0: no force"),
        (-1e-3, 0.02, "x < 0, v > 0: no force"),
        (-1e-3, -0.02, "x < 0, v < 0: no force"),
    ],
)
def test_linear_law_branches(x, v, branch):
    assert float(linear_force(x, v, K, B)) == pytest.approx(linear_ref(x, v), rel=1e-14, abs=0), (
        branch
    )
    p = ContactParams("linear", K, B)
    assert float(normal_force(x, v, p)) == pytest.approx(linear_ref(x, v), rel=1e-14, abs=0)
    assert scalar_law(p)(x, v) == pytest.approx(linear_ref(x, v), rel=1e-14, abs=0)


def test_linear_law_values_by_hand():
    assert float(linear_force(1e-3, 0.02, K, B)) == pytest.approx(200.0 + 16.0)
    assert float(linear_force(1e-3, -0.02, K, B)) == pytest.approx(200.0)
    assert float(linear_force(-1e-9, 5.0, K, B)) == 0.0


# --- nonlinear law: every branch ---------------------------------------------------------------
@pytest.mark.parametrize(
    "x, v, branch",
    [
        (0.5 * XF, 0.02, "0 < x < x_full, v > 0: damping scaled by smoothstep"),
        (0.25 * XF, 0.02, "x small: damping mostly off"),
        (XF, 0.02, "x = x_full: full damping"),
        (3 * XF, 0.02, "x > x_full, v > 0: full damping"),
        (0.5 * XF, -0.02, "0 < x < x_full, v < 0: stiffness only"),
        (3 * XF, -0.02, "x > x_full, v < 0: stiffness only"),
        (3 * XF, 0.0, "v = 0: stiffness only"),
        (0.0, 0.02, "x = 0: no force"),
        (-1e-3, 0.02, "x < 0, v > 0: no force"),
        (-1e-3, -0.02, "x < 0, v < 0: no force"),
    ],
)
def test_nonlinear_law_branches(x, v, branch):
    ref = nonlinear_ref(x, v)
    assert float(nonlinear_force(x, v, K, B, E, XF)) == pytest.approx(ref, rel=1e-13, abs=0), branch
    p = ContactParams("nonlinear", K, B, E, XF)
    assert float(normal_force(x, v, p)) == pytest.approx(ref, rel=1e-13, abs=0)
    assert scalar_law(p)(x, v) == pytest.approx(ref, rel=1e-13, abs=0)


def test_nonlinear_law_values_by_hand():
    x = 0.5 * XF  # smoothstep(1/2) = 1/2
    assert float(nonlinear_force(x, 0.02, K, B, E, XF)) == pytest.approx(
        K * x**1.5 + B * 0.02 * 0.5
    )
    x = 4 * XF
    assert float(nonlinear_force(x, 0.02, K, B, E, XF)) == pytest.approx(K * x**1.5 + B * 0.02)


@given(st.floats(1e-9, 1e-2), st.floats(-1.0, 0.0))
def test_exponent_one_reduces_to_linear_stiffness(x, v):
    assert float(nonlinear_force(x, v, K, B, 1.0, XF)) == pytest.approx(
        float(linear_force(x, v, K, B)), rel=1e-12
    )


@given(st.floats(XF, 1e-2), st.floats(0.0, 1.0))
def test_exponent_one_beyond_full_damping_is_the_linear_law(x, v):
    assert float(nonlinear_force(x, v, K, B, 1.0, XF)) == pytest.approx(
        float(linear_force(x, v, K, B)), rel=1e-12
    )


@settings(max_examples=200)
@given(
    st.sampled_from(["linear", "nonlinear"]),
    st.floats(-5e-3, 5e-3),
    st.floats(-1.0, 1.0),
    st.floats(1.0, 1e8),
    st.floats(0.0, 1e4),
    st.floats(0.5, 3.0),
    st.floats(1e-6, 1e-2),
)
def test_scalar_law_equals_vectorised_law_and_never_pulls(law, x, v, k, b, e, xf):
    p = ContactParams(law, k, b, e, xf)
    f = float(normal_force(x, v, p))
    assert scalar_law(p)(x, v) == pytest.approx(f, rel=1e-12, abs=1e-300)
    assert f >= 0.0
    if x <= 0:
        assert f == 0.0


def test_laws_broadcast_over_arrays():
    x = np.linspace(-1e-3, 1e-3, 7)[:, None]
    v = np.array([-0.1, 0.0, 0.1])[None, :]
    p = ContactParams("nonlinear", K, B, E, XF)
    F = normal_force(x, v, p)
    assert F.shape == (7, 3)
    for i in range(7):
        for j in range(3):
            assert F[i, j] == pytest.approx(nonlinear_ref(x[i, 0], v[0, j]), rel=1e-13, abs=0)


def test_nonlinear_force_is_continuous_at_contact_and_at_x_full():
    p = ContactParams("nonlinear", K, B, E, XF)
    assert float(normal_force(1e-12, 0.1, p)) < 1e-6
    below, above = normal_force([XF * (1 - 1e-9), XF * (1 + 1e-9)], 0.1, p)
    assert above - below < 1e-6


def test_tangent_stiffness_matches_finite_differences():
    for p in (ContactParams("linear", K, B), ContactParams("nonlinear", K, B, E, XF)):
        for x in (5e-5, 1e-3):
            h = 1e-9
            fd = (float(normal_force(x + h, 0.0, p)) - float(normal_force(x - h, 0.0, p))) / (2 * h)
            assert float(tangent_stiffness(x, p)) == pytest.approx(fd, rel=1e-5)
        assert float(tangent_stiffness(-1e-3, p)) == 0.0


# --- parameters --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"k": -1.0}, "stiffness"),
        ({"k": 0.0}, "stiffness"),
        ({"b": -1.0}, "damping"),
        ({"exponent": 0.0}, "exponent"),
        ({"exponent": -1.5}, "exponent"),
        ({"x_full": 0.0}, "x_full"),
        ({"x_full": -1e-4}, "x_full"),
        ({"k": math.nan}, "finite"),
        ({"b": math.inf}, "finite"),
        ({"law": "hertz"}, "linear"),
        ({"k": True}, "number"),
    ],
)
def test_bad_contact_parameters_are_rejected(kwargs, words):
    with pytest.raises(InputError, match=words):
        ContactParams(**kwargs)


def test_contact_params_are_the_contact_table_and_its_report_section(tmp_path):
    from weldopt.taskfile import load_task

    f = tmp_path / "t.toml"
    f.write_text(
        'robot = "simsys6"\n[seam]\npoints = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]\n'
        "orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]\nspeed = 0.01\nstep = 0.002\n"
        '[contact]\nlaw = "nonlinear"\nk = 3e6\nb = 100.0\nexponent = 1.2\nx_full = 5e-5\n'
    )
    p = load_task(f).contact
    assert p == ContactParams("nonlinear", 3e6, 100.0, 1.2, 5e-5)
    assert p.as_dict() == {
        "law": "nonlinear",
        "k": 3e6,
        "b": 100.0,
        "exponent": 1.2,
        "x_full": 5e-5,
    }


def test_params_are_frozen():
    p = ContactParams()
    with pytest.raises(AttributeError):
        p.k = 1.0  # type: ignore[misc]


def test_task_file_rejects_negative_stiffness(tmp_path):
    from weldopt.errors import TaskFileError
    from weldopt.taskfile import load_task

    f = tmp_path / "t.toml"
    f.write_text(
        'robot = "simsys6"\n[seam]\npoints = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]\n'
        "orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]\nspeed = 0.01\nstep = 0.002\n"
        '[contact]\nlaw = "linear"\nk = -1e5\n'
    )
    with pytest.raises(TaskFileError, match="contact.k"):
        load_task(f)


# --- geometry: penetration ----------------------------------------------------------------------
def _plate(motion: PlaneMotion | None = None) -> Workpiece:
    return Workpiece(
        point=np.array([0.6, 0.0, 0.1]),
        normal=np.array([-1.0, 0.0, 0.0]),
        motion=motion or PlaneMotion(),
    )


def test_penetration_sign_convention():
    wp = _plate()
    p = np.array([[0.59, 0.0, 0.1], [0.6, 0.3, -0.2], [0.602, 0.1, 0.0]])
    np.testing.assert_allclose(penetration(wp, p), [-0.01, 0.0, 0.002], atol=1e-15)


def test_plate_motion_towards_the_torch_increases_penetration():
    wp = _plate(PlaneMotion("ramp", {"start": 0.0, "end": 0.003, "t0": 1.0, "t1": 2.0}))
    p = np.array([0.6, 0.0, 0.1])
    x = penetration(wp, np.tile(p, (3, 1)), np.array([0.0, 1.5, 3.0]))
    np.testing.assert_allclose(x, [0.0, 0.0015, 0.003], atol=1e-15)
