"""Robot collision shapes from a robot file's capsules or a URDF's collision elements."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import weldopt
from weldopt.errors import InputError, RobotFileError
from weldopt.kinematics.mdh import fk_mdh_frames, mdh_transform
from weldopt.planning.cell.bodies import Body, Cell, pose_from
from weldopt.planning.cell.collision import build_collision_model
from weldopt.resources import robot_path

SPHERE_C = np.array([0.45, 0.25, 0.35])
SPHERE_R = 0.05


def _cell() -> Cell:
    return Cell(bodies=(Body("ball", "sphere", pose_from(SPHERE_C, np.zeros(3)), radius=SPHERE_R),))


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    v = b - a
    u = np.clip((p - a) @ v / (v @ v), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + u * v)))


def _configs(robot: weldopt.Robot, n: int = 40) -> np.ndarray:
    rng = np.random.default_rng(5)
    return np.asarray(robot.home) + rng.uniform(-1.0, 1.0, (n, 6))


def test_robot_file_capsules_replace_the_generated_parts_of_their_joint(tmp_path: Path) -> None:
    base = weldopt.load_robot("simsys6")
    o4 = mdh_transform(base.rows[3], 0.0)[:3, 3]  # the wrist centre in frame 3: the forearm
    text = robot_path("simsys6").read_text()
    parts = text.split("[[joint]]")
    parts[3] += (
        f"collision = [{{ from = [0.0, 0.0, 0.0], to = [{o4[0]}, {o4[1]}, {o4[2]}], "
        'radius = 0.07, name = "forearm" }]\n'
    )
    path = tmp_path / "arm.toml"
    path.write_text("[[joint]]".join(parts))
    robot = weldopt.load_robot(path)
    model = build_collision_model(robot, _cell())
    assert "forearm" in model.part_names
    assert "joint3" not in model.part_names and "link4" not in model.part_names  # on joint 3
    assert "joint4" in model.part_names and "link3" in model.part_names  # other joints kept
    p = next(i for i in range(len(model.pairs)) if model.pair_name(i) == ("forearm", "ball"))
    qs = _configs(robot)
    frames = fk_mdh_frames(robot.rows, qs)[2]  # T_0_3 by the MDH product, not Pinocchio
    a, b = frames[:, :3, 3], frames[:, :3, :3] @ o4 + frames[:, :3, 3]
    expected = [_point_segment(SPHERE_C, a[k], b[k]) - 0.07 - SPHERE_R for k in range(len(qs))]
    np.testing.assert_allclose(model.distances(qs)[:, p], expected, atol=1e-9)
    import subprocess
    import sys

    shown = subprocess.run(
        [sys.executable, "-m", "weldopt", "robot", str(path)], capture_output=True, text=True
    )
    assert "collision shapes given for joints [3]: forearm (capsule, joint 3)" in shown.stdout


@pytest.mark.parametrize(
    ("entry", "field"),
    [
        ("{ from = [0, 0, 0], to = [0, 0, 0.1], radius = -0.01 }", "collision[0].radius"),
        (
            "{ from = [0, 0, 0], to = [0, 0, 0.1], radius = 0.01, colour = 1 }",
            "collision[0].colour",
        ),
        ("{ from = [0, 0], to = [0, 0, 0.1], radius = 0.01 }", "collision[0].from"),
    ],
)
def test_bad_robot_file_capsules_name_the_field(tmp_path: Path, entry: str, field: str) -> None:
    parts = robot_path("simsys6").read_text().split("[[joint]]")
    parts[2] += f"collision = [{entry}]\n"
    path = tmp_path / "arm.toml"
    path.write_text("[[joint]]".join(parts))
    with pytest.raises(RobotFileError, match=re.escape(f"joint[1].{field}")):
        weldopt.load_robot(path)


def test_a_capsule_named_like_another_part_is_refused(tmp_path: Path) -> None:
    parts = robot_path("simsys6").read_text().split("[[joint]]")
    parts[5] += (
        'collision = [{ from = [0, 0, 0], to = [0, 0, 0.1], radius = 0.03, name = "torch" }]\n'
    )
    path = tmp_path / "arm.toml"
    path.write_text("[[joint]]".join(parts))
    with pytest.raises(InputError, match="'torch'"):
        build_collision_model(weldopt.load_robot(path), _cell())


def _urdf_with(tmp_path: Path, link: str, collision: str) -> Path:
    robot = weldopt.load_robot("simsys6")
    path = tmp_path / "arm.urdf"
    robot.write_urdf(path, companion=False)
    text = path.read_text()
    text = re.sub(rf'(<link name="{link}">)', rf"\1{collision}", text, count=1)
    path.write_text(text)
    return path


def test_urdf_collision_elements_are_the_parts_of_their_link(tmp_path: Path) -> None:
    yourdfpy = pytest.importorskip("yourdfpy")  # the test extra installs it
    sphere = '<collision><origin xyz="0.03 0.12 -0.02" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>'
    path = _urdf_with(tmp_path, "link_4", sphere)
    robot = weldopt.load_robot(path)
    shape = next(s for s in robot.link_shapes if s.kind == "sphere")
    assert shape.joint == 4 and shape.radius == pytest.approx(0.06)
    model = build_collision_model(robot, _cell())
    p = next(i for i in range(len(model.pairs)) if model.pair_name(i) == (shape.name, "ball"))
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False)  # an independent URDF reader and FK
    qs = _configs(robot, 20)
    d = model.distances(qs)[:, p]
    for k, q in enumerate(qs):
        urdf.update_cfg(dict(zip(robot.joint_names, q, strict=True)))
        c = urdf.get_transform("link_4", urdf.base_link) @ np.array([0.03, 0.12, -0.02, 1.0])
        assert d[k] == pytest.approx(np.linalg.norm(c[:3] - SPHERE_C) - 0.06 - SPHERE_R, abs=1e-9)


def test_urdf_mesh_collision_is_read_and_measured(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    yourdfpy = pytest.importorskip("yourdfpy")
    box = trimesh.creation.box(extents=[0.08, 0.1, 0.3])
    box.export(tmp_path / "forearm.stl")
    mesh = '<collision><origin xyz="0 0.2 0" rpy="1.5707963 0 0"/><geometry><mesh filename="forearm.stl"/></geometry></collision>'
    path = _urdf_with(tmp_path, "link_4", mesh)
    robot = weldopt.load_robot(path)
    shape = next(s for s in robot.link_shapes if s.kind == "mesh")
    model = build_collision_model(robot, _cell())
    p = next(i for i in range(len(model.pairs)) if model.pair_name(i) == (shape.name, "ball"))
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False)
    origin = urdf.link_map["link_4"].collisions[0].origin
    qs = _configs(robot, 10)
    d = model.distances(qs)[:, p]
    compared = 0
    for k, q in enumerate(qs):
        urdf.update_cfg(dict(zip(robot.joint_names, q, strict=True)))
        world = box.copy()
        world.apply_transform(urdf.get_transform("link_4", urdf.base_link) @ origin)
        if world.contains([SPHERE_C])[0]:
            continue
        _, gap, _ = trimesh.proximity.closest_point(world, [SPHERE_C])
        assert d[k] == pytest.approx(gap[0] - SPHERE_R, abs=1e-7)
        compared += 1
    assert compared >= 8


@pytest.mark.parametrize("content", [None, "not a mesh at all"])
def test_urdf_with_a_missing_or_bad_collision_mesh_names_it(
    tmp_path: Path, content: str | None
) -> None:
    if content is not None:
        (tmp_path / "gone.stl").write_text(content)
    mesh = '<collision><geometry><mesh filename="gone.stl"/></geometry></collision>'
    with pytest.raises(RobotFileError) as err:
        weldopt.load_robot(_urdf_with(tmp_path, "link_4", mesh))
    msg = str(err.value)
    assert "collision" in msg and "gone.stl" in msg
    assert "\n" not in msg and ".cpp" not in msg  # one line, without the loader's C++ location
