"""Plan folders: weldopt touches only what it wrote, replaces a plan in one step, one writer.

Signals, ``kill -9`` and the lock are tested with real ``weldopt`` processes.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _plan_folders import debris, snapshot, write_plan

from weldopt._io import atomic_path, write_json
from weldopt.cli import main
from weldopt.core.trajectory import Trajectory
from weldopt.errors import InputError, OutputError
from weldopt.resources import example_path
from weldopt.runs.folder import LOCK, open_plan_folder
from weldopt.runs.manifest import MANIFEST, Provenance
from weldopt.runs.outputs import load_plan_dir
from weldopt.taskfile import load_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ROBOT = Path(__file__).resolve().parents[1] / "robot" / "simsys6.toml"


def _traj(n: int = 50) -> Trajectory:
    t = np.linspace(0.0, 1.0, n)
    q = np.tile(load_task().robot.home, (n, 1))
    z = np.zeros_like(q)
    return Trajectory(
        t=t, q=q, qd=z, qdd=z, phase=np.array(["weld"] * n), arc_on=np.ones(n, dtype=bool)
    )


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> Path:
    """A real plan folder (``weldopt plan --plot``)."""
    out = tmp_path_factory.mktemp("planned") / "out"
    assert main(["plan", "--out", str(out), "--plot"]) == 0
    return out


@pytest.fixture
def previous(tmp_path, planned) -> Path:
    """A copy of :func:`planned` to replan into."""
    out = tmp_path / "out"
    shutil.copytree(planned, out)
    return out


def _slow_task(tmp_path: Path) -> Path:
    """The bundled seam at a 25 um step (16,001 samples): a plan that takes a few seconds."""
    text = (EXAMPLES / "seam_line.toml").read_text()
    assert "step = 0.002" in text
    p = tmp_path / "slow.toml"
    p.write_text(text.replace("step = 0.002", "step = 0.000025"))
    return p


def _weldopt(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "weldopt", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_staging(folder: Path, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    """Until the process holds the folder's lock (its staging folder exists)."""
    end = time.monotonic() + timeout
    while not debris(folder):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "the plan never started"
        time.sleep(0.01)


# --- weldopt touches only what it wrote -------------------------------------------------------


@pytest.mark.parametrize("name", ["report.json", "joints.png", "simulation.csv", "path.csv"])
def test_a_folder_with_a_users_file_of_a_weldopt_name_is_refused_untouched(tmp_path, name, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / name).write_text("the user's own work")
    (out / "notes.txt").write_text("keep me")
    before = snapshot(out)
    assert main(["plan", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert str(out) in err and name in err and "did not write" in err and "--force" in err
    assert snapshot(out) == before  # no lock file, no staging folder, nothing
    assert main(["simulate", "--out", str(out)]) == 1
    assert snapshot(out) == before


def test_a_plan_file_edited_by_the_user_is_no_longer_weldopts(previous, capsys):
    (previous / "report.json").write_text('{"my": "notes"}')
    before = snapshot(previous)
    assert main(["plan", "--out", str(previous)]) == 1
    assert "report.json" in capsys.readouterr().err
    assert snapshot(previous) == before
    with pytest.raises(InputError, match="changed since weldopt wrote them: report.json"):
        load_plan_dir(previous)


def test_force_replaces_the_foreign_files_and_only_them(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.json").write_text("the user's own work")
    (out / "notes.txt").write_text("keep me")
    assert main(["plan", "--out", str(out), "--force"]) == 0
    assert json.loads((out / "report.json").read_text())["status"] == "ok"
    assert (out / "notes.txt").read_text() == "keep me"
    load_plan_dir(out)


def test_a_folder_with_other_files_gets_weldopts_files_beside_them(tmp_path):
    out = tmp_path / "work"
    (out / "sub").mkdir(parents=True)
    (out / "sub" / "a.txt").write_text("a")
    (out / "weld.toml").write_text("b")
    before = snapshot(out)
    write_plan(out, example_path(), _traj())
    after = snapshot(out)
    assert {k: v for k, v in after.items() if k in before} == before
    load_plan_dir(out)


def test_out_dotdot_with_a_users_report_is_refused(tmp_path, monkeypatch):
    (tmp_path / "report.json").write_text("mine")
    (tmp_path / "here").mkdir()
    before = snapshot(tmp_path)
    monkeypatch.chdir(tmp_path / "here")
    assert main(["plan", "--out", ".."]) == 1
    assert snapshot(tmp_path) == before


def test_out_root_removes_nothing(capsys):
    before = sorted(os.listdir("/"))
    assert main(["plan", "--out", "/", "--branch", "front-up-fllip"]) == 1
    assert sorted(os.listdir("/")) == before
    assert "nothing was written to /" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["plan"], ["simulate"]])
def test_an_empty_out_is_a_usage_error(command):
    with pytest.raises(SystemExit) as info:
        main([*command, "--out", ""])
    assert info.value.code == 2
    with pytest.raises(SystemExit) as info:
        main(["view", ""])
    assert info.value.code == 2


# --- file-system errors: a clear error naming the path, exit 1, nothing written ---------------


def test_out_that_is_a_file_or_under_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["plan", "--out", str(f)]) == 1
    assert f"{f}: is a file" in capsys.readouterr().err
    assert main(["plan", "--out", str(f / "sub")]) == 1
    assert f"{f} is a file" in capsys.readouterr().err
    assert f.read_text() == "x" and sorted(os.listdir(tmp_path)) == ["file"]


def test_a_folder_named_report_json_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "report.json").mkdir(parents=True)
    assert main(["plan", "--out", str(out)]) == 1
    assert "report.json (not a regular file)" in capsys.readouterr().err
    assert snapshot(out) == {"report.json": "dir"}


def test_a_read_only_file_system_is_a_clear_error(tmp_path, monkeypatch, capsys):
    out = tmp_path / "ro"
    out.mkdir()
    real_open = os.open

    def read_only(path, *args, **kwargs):
        if str(path).startswith(str(out)):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", read_only)
    assert main(["plan", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Read-only file system" in err and str(out) in err and "Traceback" not in err
    assert list(out.iterdir()) == []


def test_a_rename_refused_during_the_swap_puts_the_old_plan_back(previous, monkeypatch):
    before = snapshot(previous)
    real_replace = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if len(calls) == 4:  # old files moved aside, some new ones in place
            raise OSError(errno.EIO, os.strerror(errno.EIO), str(dst))
        return real_replace(src, dst)

    with open_plan_folder(previous) as folder:
        staging = folder.stage()
        _traj().write_csv(staging / "trajectory.csv")
        write_json(staging / "report.json", {"status": "ok"})
        monkeypatch.setattr(os, "replace", flaky)
        with pytest.raises(OutputError, match="Input/output error"):
            folder.commit(staging, provenance=Provenance.of(load_task()))
        monkeypatch.setattr(os, "replace", real_replace)
        assert "still holds the previous plan" in folder.after_failure()
    assert snapshot(previous) == before
    load_plan_dir(previous)


def test_view_html_into_a_folder_or_over_a_plan_file_is_refused(planned, capsys):
    assert main(["view", str(planned), "--html", str(planned)]) == 1
    assert "is a folder" in capsys.readouterr().err
    assert main(["view", str(planned), "--html", str(planned / "report.json")]) == 1
    assert "plan's own files" in capsys.readouterr().err


def test_atomic_writes_use_weldopt_tmp_names_and_leave_nothing_on_failure(tmp_path):
    seen = []
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "a.csv") as tmp:
        seen.append(tmp.name)
        tmp.write_text("half")
        raise RuntimeError("disk on fire")
    assert seen[0].startswith(".weldopt-tmp-a.csv.")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError, match="is a folder"), atomic_path(tmp_path / "d"):
        pass


@pytest.mark.parametrize(
    "name, content, words",
    [
        ("report.json", b"[1, 2]", "expected a JSON object"),
        ("report.json", b"{not json", "cannot read it as JSON"),
        ("trajectory.csv", b"", "the file is empty"),
        ("trajectory.csv", b"t,q1\n0.0,1.0\n0.1", "line 3 has 1 fields"),
    ],
)
def test_corrupt_plan_files_are_clear_errors(tmp_path, name, content, words, capsys):
    out = tmp_path / "out"
    write_plan(out, example_path(), _traj())
    # the user's edit breaks the manifest ...
    (out / name).write_bytes(content)
    assert main(["view", str(out), "--html", str(tmp_path / "v.html")]) == 1
    assert f"changed since weldopt wrote them: {name}" in capsys.readouterr().err
    # ... and a file weldopt itself recorded that way is still a clear error, not a traceback
    with open_plan_folder(out, force=True) as folder:
        staging = folder.stage()
        keep = [n for n in folder.manifest.files if n != name]
        (staging / name).write_bytes(content)
        folder.commit(staging, keep=keep)
    for command in (["view", str(out), "--html", str(tmp_path / "v.html")], ["simulate"]):
        if command == ["simulate"]:
            command = ["simulate", "--out", str(out)]
        assert main(command) == 1
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err


def test_view_of_a_folder_weldopt_did_not_write(tmp_path, capsys):
    (tmp_path / "report.json").write_text(json.dumps({"status": "ok"}))
    assert main(["view", str(tmp_path), "--html", str(tmp_path / "v.html")]) == 1
    assert "not a plan folder written by weldopt" in capsys.readouterr().err


# --- what a plan was made from travels with it ------------------------------------------------


def _task_and_robot(tmp_path: Path) -> tuple[Path, Path]:
    robot = tmp_path / "arm.toml"
    robot.write_bytes(ROBOT.read_bytes())
    text = (EXAMPLES / "seam_line.toml").read_text().replace('"simsys6"', '"arm.toml"')
    task = tmp_path / "task.toml"
    task.write_text(text)
    return task, robot


@pytest.mark.parametrize("edited", ["task", "robot"])
def test_a_task_or_robot_edited_after_planning_is_refused(tmp_path, edited, capsys):
    task, robot = _task_and_robot(tmp_path)
    out = tmp_path / "out"
    write_plan(out, task, _traj())
    assert (out / ".weldopt-task.toml").read_bytes() == task.read_bytes()
    assert (out / ".weldopt-robot.toml").read_bytes() == robot.read_bytes()
    load_plan_dir(out)
    changed = task if edited == "task" else robot
    changed.write_text(changed.read_text() + "\n# edited after planning\n")
    before = snapshot(out)
    assert main(["view", str(out), "--html", str(tmp_path / "v.html")]) == 1
    err = capsys.readouterr().err
    assert f"{changed} has changed since it was planned into {out}" in err
    assert f".weldopt-{edited}.toml" in err
    assert main(["simulate", "--out", str(out)]) == 1
    assert "has changed since it was planned" in capsys.readouterr().err
    assert snapshot(out) == before
    changed.unlink()
    with pytest.raises(InputError, match="is gone since it was planned"):
        load_plan_dir(out)


def test_a_task_edited_while_it_is_planned_fails_the_plan(tmp_path, monkeypatch, capsys):
    import weldopt.planning.seam.plan as seam_plan

    task, _ = _task_and_robot(tmp_path)
    real = seam_plan.plan_seam

    def plan_and_edit(*args, **kwargs):
        result = real(*args, **kwargs)
        task.write_text(task.read_text().replace("speed = 0.01 ", "speed = 0.02 "))
        return result

    monkeypatch.setattr(seam_plan, "plan_seam", plan_and_edit)
    out = tmp_path / "out"
    assert main(["plan", str(task), "--out", str(out)]) == 1
    assert "changed while it was being planned" in capsys.readouterr().err
    assert not out.exists()


# --- one writer per folder --------------------------------------------------------------------


def test_a_second_writer_fails_at_once_naming_the_folder(previous):
    before = snapshot(previous)
    with open_plan_folder(previous):
        with pytest.raises(OutputError, match="another weldopt process is writing"):
            with open_plan_folder(previous):
                pass
        t0 = time.monotonic()
        proc = _weldopt("plan", "--out", str(previous))
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 1
        assert f"{previous}: another weldopt process is writing this folder" in err
        assert time.monotonic() - t0 < 30  # at once, not after planning
        proc = _weldopt("simulate", "--out", str(previous))
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 1 and "another weldopt process" in err
    assert snapshot(previous) == before


@pytest.mark.slow
def test_two_concurrent_plans_one_wins_the_other_is_refused(tmp_path, previous):
    slow = _slow_task(tmp_path)
    first = _weldopt("plan", str(slow), "--out", str(previous))
    _wait_for_staging(previous, first)
    second = _weldopt("plan", "--out", str(previous))
    _, err2 = second.communicate(timeout=120)
    _, err1 = first.communicate(timeout=300)
    assert second.returncode == 1 and "another weldopt process is writing" in err2
    assert first.returncode == 0, err1
    plan = load_plan_dir(previous)
    assert Path(plan.report["task_file"]) == slow.resolve()  # one plan, not a mix
    assert debris(previous) == []


# --- interrupted runs leave the previous plan; no debris --------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(
    "sig, status, word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_an_interrupted_plan_leaves_the_previous_plan(tmp_path, previous, sig, status, word):
    before = snapshot(previous)
    proc = _weldopt("plan", str(_slow_task(tmp_path)), "--out", str(previous))
    _wait_for_staging(previous, proc)
    time.sleep(0.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    assert word in err and "still holds the previous plan" in err and "Traceback" not in err
    assert snapshot(previous) == before and debris(previous) == []


@pytest.mark.slow
def test_after_kill_9_the_next_run_removes_the_debris(tmp_path, previous):
    before = snapshot(previous)
    proc = _weldopt("plan", str(_slow_task(tmp_path)), "--out", str(previous))
    _wait_for_staging(previous, proc)
    time.sleep(0.5)
    proc.kill()
    proc.communicate(timeout=60)
    left = debris(previous)
    assert left  # the killed writer's staging folder
    assert {k: v for k, v in snapshot(previous).items() if not k.startswith(".weldopt-tmp-")} == (
        before
    )
    load_plan_dir(previous)  # the previous plan is intact
    assert main(["plan", "--out", str(previous)]) == 0  # the lock died with the process
    assert debris(previous) == []


@pytest.mark.slow
def test_a_writer_killed_in_the_middle_of_the_swap_is_detected_then_cleaned(previous):
    # the child dies (like kill -9) on its 4th rename into the plan folder
    code = (
        "import os, sys\n"
        "real = os.replace\n"
        "n = [0]\n"
        "def dying(src, dst):\n"
        "    if os.path.dirname(os.path.abspath(dst)) == sys.argv[1]:\n"
        "        n[0] += 1\n"
        "        if n[0] == 4:\n"
        "            os._exit(9)\n"
        "    return real(src, dst)\n"
        "os.replace = dying\n"
        "from weldopt.cli import main\n"
        "main(['plan', '--out', sys.argv[1]])\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(previous.resolve())], capture_output=True, timeout=300
    )
    assert proc.returncode == 9, proc.stderr
    with pytest.raises(InputError, match="do not match its manifest"):
        load_plan_dir(previous)  # never a silent mix
    assert debris(previous)
    assert main(["plan", "--out", str(previous)]) == 0  # its own files, so not refused
    assert debris(previous) == []
    load_plan_dir(previous)


def test_stale_temporaries_are_removed_only_under_the_lock(previous):
    stale = previous / ".weldopt-tmp-report.json.abc123"
    stale.write_text("half a file")
    (previous / ".weldopt-tmp-xyz").mkdir()
    load_plan_dir(previous)  # a reader leaves them
    assert len(debris(previous)) == 2
    with open_plan_folder(previous) as folder:
        assert [p.name for p in previous.glob(".weldopt-tmp-*")] == [folder.stage().name]
    assert debris(previous) == [] and (previous / LOCK).exists() and (previous / MANIFEST).exists()
