"""URDF in and out: round trips against Pinocchio's and yourdfpy's own URDF readers."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import weldopt
from weldopt.errors import OutputError, RobotFileError
from weldopt.kinematics.robot import JointLimits, LinkInertia, Robot

DATA = Path(__file__).parent / "data"
RNG = np.random.default_rng(2024)


def _offset_robot() -> Robot:
    """An arm with non-zero d, r and offsets everywhere the rows allow, odd inertias, a tool."""
    rows = [
        (0.0, 0.0, 0.3, 0.45),
        (-math.pi / 2, 0.15, -math.pi / 2, 0.07),
        (0.0, 0.61, 0.2, -0.03),
        (-math.pi / 2, -0.02, 0.0, 0.66),
        (math.pi / 2, 0.0, 0.1, 0.0),
        (-math.pi / 2, 0.0, math.pi, 0.08),
    ]
    rng = np.random.default_rng(5)
    links = []
    for k in range(6):
        A = rng.normal(size=(3, 3))
        links.append(
            LinkInertia(1.0 + k, rng.normal(size=3) * 0.1, A @ A.T * 0.01 + np.eye(3) * 1e-3)
        )
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(0.1, 0.5, -0.3)
    T[:3, 3] = [0.01, -0.02, 0.3]
    lim = JointLimits(
        position_lower=-np.array([2.9, 1.9, 2.3, 3.0, 2.0, 6.0]),
        position_upper=np.array([2.8, 2.1, 2.4, 3.1, 2.1, 6.2]),
        velocity=np.array([3.0, 3.1, 3.2, 6.0, 6.1, 7.0]),
        acceleration=np.array([10.0, 11.0, 12.0, 20.0, 21.0, 25.0]),
        jerk=np.array([100.0, 110.0, 120.0, 200.0, 210.0, 250.0]),
        effort=np.array([300.0, 280.0, 150.0, 40.0, 30.0, 20.0]),
    )
    return Robot.from_mdh(
        rows,
        name="offset arm",
        limits=lim,
        links=links,
        T_6_tcp=T,
        home=[0.1] * 6,
        gravity=(0.0, 0.1, -9.8),
        joint_names=[f"a{i}" for i in range(1, 7)],
    )


ROBOTS = {"simsys6": lambda: weldopt.load_robot("simsys6"), "offsets": _offset_robot}


def _pin_fk(path: Path, frame: str, qs: np.ndarray) -> np.ndarray:
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    fid = model.getFrameId(frame)
    out = []
    for q in qs:
        pin.framesForwardKinematics(model, data, q)
        out.append(data.oMf[fid].homogeneous.copy())
    return np.array(out)


@pytest.fixture(params=sorted(ROBOTS))
def written(request, tmp_path):
    robot = ROBOTS[request.param]()
    path = robot.write_urdf(tmp_path / "arm.urdf")
    return robot, path


def test_written_urdf_has_the_named_links_and_fk_in_pinocchio(written):
    robot, path = written
    model = pin.buildModelFromUrdf(str(path))
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    assert links == ["base_link", *(f"link_{i}" for i in range(1, 7)), "flange", "tcp"]
    qs = RNG.uniform(-np.pi, np.pi, (200, 6))
    for frame in ("flange", "tcp"):
        assert np.abs(_pin_fk(path, frame, qs) - robot.fk_explicit(qs, frame)).max() < 1e-12


def test_round_trip_through_load_robot(written):
    robot, path = written
    back = weldopt.load_robot(path)
    qs = RNG.uniform(-np.pi, np.pi, (200, 6))
    for frame in ("flange", "tcp"):
        assert np.abs(back.fk(qs, frame) - robot.fk_explicit(qs, frame)).max() < 1e-12
        assert np.abs(back.fk_explicit(qs, frame) - robot.fk_explicit(qs, frame)).max() < 1e-12
    # rows are not unique (a lateral offset along parallel axes 2, 3 may sit in r2 or r3; the
    # sign of x_i between intersecting axes is free): FK above is the test; the course table,
    # written in the fit's own choices, comes back as written
    if robot.name == "simsys6":
        assert back.rows == robot.rows
    for key in ("position_lower", "position_upper", "velocity", "acceleration", "jerk", "effort"):
        assert np.array_equal(getattr(back.limits, key), getattr(robot.limits, key)), key
    # inertias survive: each body's inertia in the base frame at random q is the same
    da, db = robot.model.createData(), back.model.createData()
    for q in qs[:20]:
        pin.forwardKinematics(robot.model, da, q)
        pin.forwardKinematics(back.model, db, q)
        for j in range(1, 7):
            ya = da.oMi[j].act(robot.model.inertias[j])
            yb = db.oMi[j].act(back.model.inertias[j])
            assert ya.mass == yb.mass
            assert np.abs(ya.lever - yb.lever).max() < 1e-12
            assert np.abs(ya.inertia - yb.inertia).max() < 1e-12
    if robot.name == "simsys6":
        for a, b in zip(robot.links, back.links, strict=True):
            assert a.mass == b.mass and np.abs(a.com - b.com).max() < 1e-12
    assert np.array_equal(back.home, robot.home)
    assert np.array_equal(back.gravity, robot.gravity)
    assert back.name == robot.name and back.joint_names == robot.joint_names


def test_dynamics_of_the_loaded_urdf_equal_pinocchio_on_the_urdf(written):
    """Inertias moved into the MDH frames: RNEA torques equal the URDF model's own."""
    robot, path = written
    back = weldopt.load_robot(path)
    model = pin.buildModelFromUrdf(str(path))
    model.gravity = pin.Motion(np.asarray(robot.gravity), np.zeros(3))
    data, bdata = model.createData(), back.model.createData()
    for _ in range(20):
        q, v, a = RNG.uniform(-3, 3, (3, 6))
        tau_ref = pin.rnea(model, data, q, v, a)
        assert np.abs(pin.rnea(back.model, bdata, q, v, a) - tau_ref).max() < 1e-9 * (
            1 + np.abs(tau_ref).max()
        )


def test_yourdfpy_loads_it_and_agrees(written):
    yourdfpy = pytest.importorskip("yourdfpy")  # the test extra installs it
    robot, path = written
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    names = [j for j in urdf.actuated_joint_names]
    assert names == list(robot.joint_names)
    for q in RNG.uniform(-np.pi, np.pi, (50, 6)):
        urdf.update_cfg(q)
        for frame in ("flange", "tcp"):
            T = urdf.get_transform(frame, "base_link")
            assert np.abs(T - robot.fk_explicit(q, frame)).max() < 1e-12


def test_real_ros_industrial_urdf_abb_irb2400(tmp_path):
    src = DATA / "abb_irb2400.urdf"
    with pytest.raises(RobotFileError, match=r"joint_1.*effort limit is 0.*\[limits\] effort"):
        weldopt.load_robot(src)
    path = tmp_path / "irb2400.urdf"
    shutil.copy(src, path)
    (tmp_path / "irb2400.urdf.toml").write_text(
        "[limits]\neffort = [800, 800, 400, 100, 100, 50]\nacceleration = 5\njerk = 50\n"
        "[tool]\ntranslation = [0, 0, 0.2]\n"
    )
    robot = weldopt.load_robot(path)
    assert robot.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    assert np.array_equal(robot.limits.acceleration, np.full(6, 5.0))
    assert robot.limits.velocity[0] == 2.618 and robot.limits.position_lower[1] == -1.7453
    # the lengths read off the URDF's joint origins by hand: c1 0.615, a1 0.1, c2 0.705,
    # a2 0.135, c3 0.258 + 0.497, c4 0.085
    r = robot.rows
    assert np.allclose(
        [r[0].r, r[1].d, r[2].d, abs(r[3].d), r[3].r, r[5].r],
        [0.615, 0.1, 0.705, 0.135, 0.755, 0.085],
        atol=1e-12,
    )
    qs = RNG.uniform(robot.limits.position_lower, robot.limits.position_upper, (200, 6))
    tool = np.eye(4)
    tool[2, 3] = 0.2
    ref = _pin_fk(path, "tool0", qs) @ tool
    assert np.abs(robot.fk(qs, "tcp") - ref).max() < 1e-12
    assert np.abs(robot.fk_explicit(qs, "tcp") - ref).max() < 1e-12


_JOINT = (
    '<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
    '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
    '<limit lower="-3" upper="3" velocity="2" effort="50"/></joint>'
)


def _urdf(tmp_path: Path, joints: list[tuple[str, str, str, str]]) -> Path:
    """joints: (type, xyz, rpy, axis) per joint."""
    links = ["base_link"] + [f"l{i}" for i in range(1, len(joints) + 1)]
    body = "".join(f'<link name="{n}"/>' for n in links)
    for i, (t, xyz, rpy, axis) in enumerate(joints):
        body += _JOINT.format(
            n=f"j{i + 1}", t=t, p=links[i], c=links[i + 1], xyz=xyz, rpy=rpy, axis=axis
        )
    path = tmp_path / "hand.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="hand">{body}</robot>')
    return path


GOOD = [
    ("revolute", "0 0 0.4", "0 0 0", "0 0 1"),
    ("revolute", "0.1 0.05 0", "0 0 0", "0 1 0"),
    ("revolute", "0 0 0.5", "0 0 0", "0 1 0"),
    ("revolute", "0.3 0 0.05", "0 0 0", "1 0 0"),
    ("revolute", "0.1 0 0", "0 0 0", "0 1 0"),
    ("revolute", "0.07 0 0", "0.3 0.2 0.1", "0 1 0"),
]


def test_hand_written_urdf_with_skew_axes_fits(tmp_path):
    """A general (not OPW) chain: rotated joint 6 and lateral offsets still fit exactly."""
    path = _urdf(tmp_path, GOOD)
    robot = weldopt.load_robot(path)
    qs = RNG.uniform(-3, 3, (200, 6))
    assert np.abs(robot.fk(qs, "tcp") - _pin_fk(path, "l6", qs)).max() < 1e-12
    assert robot.limits.acceleration[0] == 10.0 and robot.limits.jerk[0] == 100.0  # defaults
    assert np.array_equal(robot.home, np.zeros(6))


@pytest.mark.parametrize(
    ("k", "joint", "match"),
    [
        (2, ("prismatic", "0 0 0.5", "0 0 0", "0 0 1"), r"joint\[2\].*'j3' is prismatic"),
        (0, ("revolute", "0 0 0.4", "0 0 0", "1 0 0"), r"joint\[0\].*'j1'.*x of the base.*alpha"),
        (
            0,
            ("revolute", "0 0.2 0.4", "0 0 0", "0 0 1"),
            r"joint\[0\].*'j1'.*0.2 m from the x axis",
        ),
        (3, ("continuous", "0.3 0 0.05", "0 0 0", "1 0 0"), r"'j4'.*continuous"),
    ],
)
def test_chains_outside_the_class_are_refused_naming_the_joint(tmp_path, k, joint, match):
    joints = list(GOOD)
    joints[k] = joint
    with pytest.raises(RobotFileError, match=match):
        weldopt.load_robot(_urdf(tmp_path, joints))


def test_a_joint_about_minus_z_loads_with_direction_minus_one(tmp_path):
    # joint 1 about -z (as KUKA's A1): the fit flips the frame and sets direction -1; the URDF's
    # flange link (the child of joint 6, no tool) is weldopt's tcp frame
    joints = list(GOOD)
    joints[0] = ("revolute", "0 0 0.4", "0 0 0", "0 0 -1")
    path = _urdf(tmp_path, joints)
    robot = weldopt.load_robot(path)
    assert robot.rows[0].direction == -1.0
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(7)
    fid = model.getFrameId("l6")  # the flange: the child of joint 6
    for q in rng.uniform(-1.5, 1.5, (20, 6)):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(robot.fk(q, "tcp"), data.oMf[fid].homogeneous, atol=1e-12)


def test_five_joints_bad_xml_and_bad_companion(tmp_path):
    with pytest.raises(RobotFileError, match="6-joint arms.*5 movable"):
        weldopt.load_robot(_urdf(tmp_path, GOOD[:5]))
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='a'></robot>")
    with pytest.raises(RobotFileError, match="bad.urdf.*not valid XML"):
        weldopt.load_robot(bad)
    with pytest.raises(RobotFileError, match="file not found"):
        weldopt.load_robot(tmp_path / "missing.urdf")
    path = _urdf(tmp_path, GOOD)
    for text, field in [
        ("[limits]\njerk = 0\n", "limits.jerk"),
        ("[limits]\njerk = [1, 2]\n", "limits.jerk"),
        ("[limits]\njrek = 1\n", "limits.jrek"),
        ("home = [0, 0, 0, 0, 9, 0]\n", "home"),
        ('flange = "nope"\n', "flange"),
    ]:
        (tmp_path / "hand.urdf.toml").write_text(text)
        with pytest.raises(RobotFileError) as err:
            weldopt.load_robot(path)
        assert err.value.field == field, (text, err.value)


def test_write_errors_name_the_path(tmp_path):
    robot = weldopt.load_robot("simsys6")
    with pytest.raises(OutputError, match=r"arm\.txt.*end in \.urdf"):
        robot.write_urdf(tmp_path / "arm.txt")
    (tmp_path / "dir.urdf").mkdir()
    with pytest.raises(OutputError, match="dir.urdf.*folder"):
        robot.write_urdf(tmp_path / "dir.urdf")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="file"):
        robot.write_urdf(tmp_path / "file" / "arm.urdf")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.urdf", "file"]


@pytest.mark.parametrize("name", ["kuka_kr10r1420", "abb_irb1600_6_120", "fanuc_m10ia"])
def test_catalogue_robots_with_joint_directions_round_trip_through_urdf(tmp_path, name):
    # the KUKA and FANUC files turn some joints the other way (direction = -1): the written
    # joint axis must be -z there, or Pinocchio's parser would build another arm
    robot = weldopt.load_robot(name)
    path = robot.write_urdf(tmp_path / f"{name}.urdf")
    back = weldopt.load_robot(path)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    fid = model.getFrameId("tcp")
    for q in np.random.default_rng(3).uniform(-1.5, 1.5, (40, 6)):
        pin.framesForwardKinematics(model, data, q)
        T = robot.fk(q, "tcp")
        np.testing.assert_allclose(data.oMf[fid].homogeneous, T, atol=1e-12)
        np.testing.assert_allclose(back.fk(q, "tcp"), T, atol=1e-12)


# ------------------------------------------------------------ values under the robot file's rules
_TETRA = (
    "solid t\n"
    + "".join(
        "facet normal 0 0 0\nouter loop\n"
        + "".join(f"vertex {v}\n" for v in tri)
        + "endloop\nendfacet\n"
        for tri in [
            ("0 0 0", "0.1 0 0", "0 0.1 0"),
            ("0 0 0", "0 0.1 0", "0 0 0.1"),
            ("0 0 0", "0 0 0.1", "0.1 0 0"),
            ("0.1 0 0", "0 0 0.1", "0 0.1 0"),
        ]
    )
    + "endsolid t\n"
)
_Q3_ORIGIN = '<origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/><axis'
_Q2_LIMIT = (
    '<limit lower="-2.792526803190927" upper="2.792526803190927" velocity="3.0" effort="250.0"/>'
)
_CYLINDER = '<collision><origin xyz="0.25 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/><geometry><cylinder radius="0.04" length="0.5"/>'
_MESH = '<link name="link_4"><collision><geometry><mesh filename="tetra.stl" scale="{s}"/></geometry></collision>'

BAD_VALUES = {
    "origin-1e7": (
        _Q3_ORIGIN,
        _Q3_ORIGIN.replace('"0.5 ', '"1e7 '),
        "joint[q3].origin",
        r"1e\+07 is out of range.*MAX_COORDINATE",
    ),
    "origin-nan": (
        _Q3_ORIGIN,
        _Q3_ORIGIN.replace('"0.5 ', '"nan '),
        "joint[q3].origin",
        "must be finite",
    ),
    "mass-negative": (
        '<mass value="10.0"/>',
        '<mass value="-6"/>',
        "link[link_2].inertial.mass",
        "must be > 0, got -6",
    ),
    "mass-zero": (
        '<mass value="10.0"/>',
        '<mass value="0"/>',
        "link[link_2].inertial.mass",
        "must be > 0",
    ),
    "mesh-scale-zero": (
        '<link name="link_4">',
        _MESH.format(s="0 0 0"),
        "link[link_4].collision[0].geometry.mesh",
        "scale='0 0 0': must be > 0",
    ),
    "cylinder-radius-negative": (
        _CYLINDER,
        _CYLINDER.replace('"0.04"', '"-0.04"'),
        "link[link_2].collision[0].geometry.cylinder",
        "radius='-0.04': must be > 0",
    ),
    "cylinder-length-zero": (
        _CYLINDER,
        _CYLINDER.replace('"0.5"', '"0"'),
        "link[link_2].collision[0].geometry.cylinder",
        "length='0': must be > 0",
    ),
    "box-size-zero": (
        _CYLINDER,
        _CYLINDER.replace('<cylinder radius="0.04" length="0.5"/>', '<box size="0.1 0 0.1"/>'),
        "link[link_2].collision[0].geometry.box",
        "must be > 0",
    ),
    "sphere-radius-zero": (
        _CYLINDER,
        _CYLINDER.replace('<cylinder radius="0.04" length="0.5"/>', '<sphere radius="0"/>'),
        "link[link_2].collision[0].geometry.sphere",
        "must be > 0",
    ),
    "axis-zero": (
        '<axis xyz="0 0 1.0"/>' + _Q2_LIMIT,
        '<axis xyz="0 0 0"/>' + _Q2_LIMIT,
        "joint[q2].axis",
        "must be non-zero",
    ),
    "axis-not-numbers": (
        '<axis xyz="0 0 1.0"/>' + _Q2_LIMIT,
        '<axis xyz="0 z 1"/>' + _Q2_LIMIT,
        "joint[q2].axis",
        "expected 3 numbers",
    ),
    "mimic": (
        _Q2_LIMIT + "</joint>",
        _Q2_LIMIT + '<mimic joint="q1" multiplier="1"/></joint>',
        "joint[q2].mimic",
        "'q2' mimics joint 'q1'.*does not support mimic",
    ),
}


def simsys6_urdf_with(folder: Path, old: str, new: str) -> Path:
    """The bundled simsys6 as a URDF (with its companion) in ``folder``, ``old`` replaced by ``new``."""
    path = weldopt.load_robot("simsys6").write_urdf(folder / "arm.urdf")
    (folder / "tetra.stl").write_text(_TETRA)
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))
    return path


def test_the_unedited_urdf_and_a_good_mesh_scale_load(tmp_path):
    good = simsys6_urdf_with(tmp_path, '<link name="link_4">', _MESH.format(s="1 2 1"))
    robot = weldopt.load_robot(good)
    assert any(s.kind == "mesh" for s in robot.link_shapes)


@pytest.mark.parametrize("case", sorted(BAD_VALUES))
def test_urdf_values_follow_the_robot_files_rules_naming_the_element(tmp_path, case):
    old, new, field, match = BAD_VALUES[case]
    path = simsys6_urdf_with(tmp_path, old, new)
    with pytest.raises(RobotFileError, match=match) as err:
        weldopt.load_robot(path)
    assert err.value.field == field and err.value.path == str(path), err.value
    assert "\n" not in str(err.value)


def test_the_robot_file_and_the_urdf_word_a_bound_alike(tmp_path):
    text = (Path(__file__).resolve().parents[1] / "robot" / "simsys6.toml").read_text()
    toml = tmp_path / "arm.toml"
    toml.write_text(text.replace("d = 0.5", "d = 1e7", 1))
    with pytest.raises(RobotFileError) as from_toml:
        weldopt.load_robot(toml)
    old, new, _, _ = BAD_VALUES["origin-1e7"]
    with pytest.raises(RobotFileError) as from_urdf:
        weldopt.load_robot(simsys6_urdf_with(tmp_path, old, new))
    tail = "1e+07 is out of range: the magnitude must be at most 1000"
    assert tail in from_toml.value.reason and tail in from_urdf.value.reason
