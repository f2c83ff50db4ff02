"""A robot without link masses is planned against 1 kg placeholders, and says so (issue 23)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import weldopt
from weldopt.cli import main
from weldopt.kinematics.robot import LinkInertia

ROBOT = Path(__file__).resolve().parents[1] / "robot" / "simsys6.toml"
LINE = "torques certified against assumed inertias (the robot gives no link masses)"
TASK = """\
robot = "{robot}"
[seam]
points = [[0.6, -0.1, 0.1], [0.6, 0.1, 0.1]]
orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
speed = 0.01
step = 0.004
"""


def _massless(tmp_path: Path, keep: int = 0) -> Path:
    """simsys6's robot file without its ``link`` tables (the first ``keep`` kept)."""
    lines = ROBOT.read_text().splitlines(keepends=True)
    links = [k for k, line in enumerate(lines) if line.startswith("link = {")]
    for k in links[keep:]:
        lines[k] = ""
    path = tmp_path / "massless.toml"
    path.write_text("".join(lines))
    return path


def test_a_robot_with_link_masses_has_no_assumed_inertias():
    robot = weldopt.load_robot("simsys6")
    assert not robot.assumed_inertias and robot.assumed_inertia_joints == ()
    assert not any(link.assumed for link in robot.links)


def test_robot_file_without_link_masses_flags_its_placeholders(tmp_path):
    robot = weldopt.load_robot(_massless(tmp_path))
    assert robot.assumed_inertias and robot.assumed_inertia_joints == robot.joint_names
    assert all(link.assumed and link.mass == 1.0 for link in robot.links)
    partial = weldopt.load_robot(_massless(tmp_path, keep=4))
    assert partial.assumed_inertia_joints == ("q5", "q6")
    assert partial.with_tool(partial.T_flange_tcp).assumed_inertia_joints == ("q5", "q6")


def test_a_robot_built_without_links_is_flagged_and_with_links_is_not():
    rows = weldopt.load_robot("simsys6").rows
    assert weldopt.Robot.from_mdh(rows).assumed_inertias
    assert not weldopt.Robot.from_mdh(rows, links=[LinkInertia(2.0)] * 6).assumed_inertias


def test_urdf_without_inertial_flags_its_placeholders_and_round_trips(tmp_path):
    path = weldopt.load_robot("simsys6").write_urdf(tmp_path / "arm.urdf")
    text = path.read_text()
    no_inertial = re.sub(r"<inertial>.*?</inertial>", "", text)
    path.write_text(no_inertial)
    robot = weldopt.load_robot(path)
    assert robot.assumed_inertias and robot.assumed_inertia_joints == robot.joint_names
    again = robot.write_urdf(tmp_path / "again.urdf")
    assert "<inertial>" not in again.read_text()  # a placeholder is not written as a mass
    assert weldopt.load_robot(again).assumed_inertias
    path.write_text(text)
    assert not weldopt.load_robot(path).assumed_inertias


@pytest.mark.parametrize("massless", [True, False], ids=["massless", "with-masses"])
def test_plan_says_when_torques_rest_on_assumed_inertias(tmp_path, capsys, massless):
    robot = _massless(tmp_path) if massless else ROBOT
    task = tmp_path / "task.toml"
    task.write_text(TASK.format(robot=robot))
    out = tmp_path / "plan"
    assert main(["plan", str(task), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (LINE in printed) is massless, printed
    report = json.loads((out / "report.json").read_text())
    assert report["verification"]["torques_assumed_inertias"] is massless
    dynamics = report["dynamics"]
    assert dynamics["assumed_inertias"] is massless
    if massless:
        assert dynamics["assumed_inertia_joints"] == ["q1", "q2", "q3", "q4", "q5", "q6"]
        assert LINE in dynamics["note"] and "placeholder" in dynamics["note"]
    else:
        assert dynamics["note"] is None and dynamics["assumed_inertia_joints"] == []
