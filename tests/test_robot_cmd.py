"""``weldopt robot``: prints the robot, writes a URDF that loads back to the same FK."""

from __future__ import annotations

import numpy as np

import weldopt
from weldopt.cli import main


def test_prints_rows_limits_home_and_tool(capsys):
    assert main(["robot"]) == 0
    out = capsys.readouterr().out
    robot = weldopt.load_robot("simsys6")
    assert "simsys6" in out and "modified-DH rows" in out and "OPW class:" in out
    assert "velocity [deg/s]" in out and "-170" in out and "171.887" in out  # 3 rad/s
    home = " ".join(f"{v + 0.0:.4g}" for v in np.degrees(robot.home))
    assert f"home [deg]: {home}" in out
    assert "reach" in out and "tool T_flange_tcp" in out


def test_writes_a_urdf_into_a_new_folder(tmp_path, capsys):
    path = tmp_path / "new" / "arm.urdf"
    assert main(["robot", "simsys6", "--urdf", str(path)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert sorted(p.name for p in path.parent.iterdir()) == ["arm.urdf", "arm.urdf.toml"]
    a, b = weldopt.load_robot("simsys6"), weldopt.load_robot(path)
    q = np.random.default_rng(1).uniform(-3, 3, (50, 6))
    assert np.abs(a.fk_explicit(q, "tcp") - b.fk(q, "tcp")).max() < 1e-12
    assert main(["robot", str(path)]) == 0  # and the URDF prints like any robot
    assert str(path) in capsys.readouterr().out


def test_bad_robot_and_bad_paths_exit_1_writing_nothing(tmp_path, capsys):
    assert main(["robot", "no_such_robot"]) == 1
    err = capsys.readouterr().err
    assert "no_such_robot" in err and "bundled" in err and "Traceback" not in err
    for target in (tmp_path / "arm.txt", tmp_path):
        assert main(["robot", "--urdf", str(target)]) == 1
        cap = capsys.readouterr()
        assert str(target) in cap.err and cap.out == ""
    (tmp_path / "f").write_text("")
    assert main(["robot", "--urdf", str(tmp_path / "f" / "arm.urdf")]) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_a_users_urdf_or_companion_is_not_replaced_without_force(tmp_path, capsys):
    """weldopt replaces only a URDF pair it wrote (the companion's first line records both)."""
    path = tmp_path / "mine.urdf"
    companion = tmp_path / "mine.urdf.toml"
    assert main(["robot", "simsys6", "--urdf", str(path)]) == 0
    first = companion.read_text().splitlines()[0]
    assert first.startswith("# weldopt: urdf sha256 ") and "companion sha256" in first
    assert main(["robot", "simsys6", "--urdf", str(path)]) == 0  # its own pair: replaced
    capsys.readouterr()
    for edit, victim in (("urdf", path), ("companion", companion), ("alone", path)):
        assert main(["robot", "simsys6", "--urdf", str(path), "--force"]) == 0
        capsys.readouterr()
        if edit == "alone":
            companion.unlink()
        else:
            victim.write_text(victim.read_text() + "<!-- the welder's edit -->\n")
        before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
        assert main(["robot", "simsys6", "--urdf", str(path)]) == 1
        cap = capsys.readouterr()
        assert str(victim) in cap.err and "not written by weldopt" in cap.err
        assert "--force" in cap.err and "Traceback" not in cap.err and cap.out == ""
        assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert main(["robot", "simsys6", "--urdf", str(path), "--force"]) == 0
    assert main(["robot", "simsys6", "--urdf", str(path)]) == 0  # weldopt's pair again
    assert weldopt.load_robot(path).name == "simsys6"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.urdf", "mine.urdf.toml"]
