"""The README's promises: two Quick start commands that CI runs, and an API sketch that runs."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def test_quick_start_has_exactly_two_commands_and_ci_runs_them():
    block = re.search(r"^## Quick start\s*\n(?:.*\n)*?```[a-z]*\n(.*?)```", README, re.M | re.S)
    assert block, "no fenced block under '## Quick start'"
    lines = [ln for ln in block.group(1).splitlines() if ln.strip()]
    assert len(lines) == 2
    assert not any(ln.lstrip().startswith(("$", ">")) or ln.rstrip().endswith("\\") for ln in lines)
    assert "pytest" in lines[1] and "weldopt plan" in lines[0]
    for which, line in (("main", lines[0]), ("test", lines[1])):
        out = subprocess.run(
            [sys.executable, str(REPO / ".ci" / "readme_commands.py"), which],
            capture_output=True,
            text=True,
            check=True,
        )
        assert out.stdout.strip() == line
    assert "readme_commands.py test" in (REPO / ".ci" / "run").read_text()


def test_api_sketch_runs(tmp_path):
    code = re.search(r"## API sketch\s*\n\s*```python\n(.*?)```", README, re.S).group(1)
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 12
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.startswith("ok ")
