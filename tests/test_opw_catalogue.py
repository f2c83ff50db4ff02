"""The catalogue robots plan, verify, simulate and display their bundled example seams.

Each example is planned in both orientation modes: ``fixed`` (the file) and ``tool_axis`` (the
same file with the mode changed). The plan's trajectory is checked against the robot's own FK
(the TCP on the seam) apart from weldopt's verification.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import weldopt
from weldopt.cli import main
from weldopt.resources import example_path
from weldopt.taskfile import load_task

CATALOGUE = ("kuka_kr10r1420", "abb_irb1600_6_120", "fanuc_m10ia")


@pytest.mark.parametrize("name", CATALOGUE)
def test_catalogue_example_plans_in_both_modes_simulates_and_views(name, tmp_path, capsys):
    src = example_path(f"seam_{name}.toml").read_text()
    assert 'orientation = "fixed"' in src
    tool_axis = tmp_path / "tool_axis.toml"
    tool_axis.write_text(
        src.replace(
            'orientation = "fixed"',
            'orientation = "tool_axis"\nwork_angle_window_deg = 5.0\ntravel_angle_window_deg = 5.0',
        )
    )
    for mode, task_file in (("fixed", example_path(f"seam_{name}.toml")), ("tool_axis", tool_axis)):
        out = tmp_path / mode
        assert main(["plan", str(task_file), "--out", str(out)]) == 0
        report = json.loads((out / "report.json").read_text())
        assert report["status"] == "ok"
        assert report["orientation_mode"] == mode
        assert report["verification"]["ok"]
    # the fixed-mode plan's joints put the TCP on the seam (FK of the robot file, not the planner)
    task = load_task(example_path(f"seam_{name}.toml"))
    robot = weldopt.load_robot(name).with_tool(task.robot.T_6_tcp)
    assert robot.name == task.robot.name == name
    data = np.genfromtxt(tmp_path / "fixed" / "path.csv", delimiter=",", names=True)
    q = np.column_stack([data[f] for f in data.dtype.names if f.startswith("q")][:6])
    p = np.array([robot.fk(x, frame="tcp")[:3, 3] for x in q[:: max(1, len(q) // 20)]])
    a, b = p[0] * [1, 0, 1] + [0, -0.15, 0], p[0] * [1, 0, 1] + [0, 0.15, 0]  # the file's seam
    assert abs(p[0, 1] + 0.15) < 1e-6
    t = (p - a) @ (b - a) / np.dot(b - a, b - a)
    assert np.abs(p - (a + t[:, None] * (b - a))).max() < 1e-6
    assert robot.limits.within_position(q).all()
    # simulation and viewer on the fixed-mode plan
    assert (
        main(["simulate", str(example_path(f"seam_{name}.toml")), "--out", str(tmp_path / "fixed")])
        == 0
    )
    sim = json.loads((tmp_path / "fixed" / "report.json").read_text())["simulation"]
    assert sim["status"] == "ok"
    html = tmp_path / "view.html"
    assert main(["view", str(tmp_path / "fixed"), "--html", str(html)]) == 0
    assert html.stat().st_size > 10_000
