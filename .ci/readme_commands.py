"""Print one of the README's two Quick start commands: `main` (the first) or `test` (the second).

CI runs exactly what the README tells a person to run, so the two cannot drift apart.
"""

import re
import sys
from pathlib import Path

text = Path(__file__).resolve().parents[1].joinpath("README.md").read_text()
m = re.search(r"^## Quick start\s*\n(?:.*\n)*?```[a-z]*\n(.*?)```", text, re.M | re.S)
if not m:
    sys.exit("README.md: no fenced code block under '## Quick start'")
lines = [ln for ln in m.group(1).splitlines() if ln.strip()]
if len(lines) != 2:
    sys.exit(f"README.md: the Quick start block must hold exactly two commands, found {len(lines)}")
print(lines[{"main": 0, "test": 1}[sys.argv[1]]])
