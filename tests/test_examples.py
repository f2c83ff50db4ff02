"""Every script in examples/ runs (smoke test), in a fresh interpreter."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_example_script_runs(script, tmp_path):
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip()


def test_examples_are_indexed():
    index = (EXAMPLES / "README.md").read_text()
    for p in EXAMPLES.iterdir():
        if p.suffix in (".py", ".toml"):
            assert f"`{p.name}`" in index, f"{p.name} is missing from examples/README.md"
