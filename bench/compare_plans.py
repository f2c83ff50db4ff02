"""Compare plan folders with reference ones: the re-layout of issue 11 changes no figure.

Run: ``python bench/compare_plans.py GOLDEN_DIR [--out DIR] [EXAMPLE ...]``

For each example (default: every bundled example, ``examples/*.toml``) it runs
``weldopt plan examples/<ex>.toml --out <DIR>/<ex>`` (unless ``--no-run``) and compares with
``GOLDEN_DIR/<ex>``: ``trajectory.csv`` and ``path.csv`` value by value (numbers to ``--rtol``
relative, default 1e-9, with an absolute floor of the same size; text columns exactly), and every
number of ``report.json`` to the same tolerance, except timings (keys ending in ``_time_s``,
the ``timings`` tables and ``task_file``, which names the checkout; ``robot`` by file name). Exit status 0 when all agree.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

EXAMPLES = tuple(
    sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))
)
SKIP_KEYS = {"timings", "task_file"}


def _skip(key: str) -> bool:
    return key in SKIP_KEYS or key.endswith("_time_s")


def _close(a: float, b: float, rtol: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1.0)


def compare_json(a: object, b: object, rtol: float, where: str = "") -> list[str]:
    """Differences between two JSON values (numbers to ``rtol``), as ``where: a != b`` lines."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if _skip(k):
                continue
            if k not in b:  # a key the new report adds (issue 22: ``seams``): an addition
                continue
            if k not in a:
                out.append(f"{where}/{k}: only in golden")
                continue
            out += compare_json(a[k], b[k], rtol, f"{where}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in compare_json(x, y, rtol, f"{where}[{i}]")
        ]
    num = (int, float)
    if (
        isinstance(a, num)
        and isinstance(b, num)
        and not isinstance(a, bool)
        and not isinstance(b, bool)
    ):
        return [] if _close(float(a), float(b), rtol) else [f"{where}: {a!r} != {b!r}"]
    if isinstance(a, str) and isinstance(b, str) and where == "/robot":  # a path in its checkout
        return [] if Path(a).name == Path(b).name else [f"{where}: {a!r} != {b!r}"]
    if isinstance(a, str) and isinstance(b, str) and where.endswith("/summary"):
        return [] if a == b else [f"{where}: text differs: {a!r} != {b!r}"]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def compare_csv(a: Path, b: Path, rtol: float) -> list[str]:
    """Differences between two CSV files (numbers to ``rtol``)."""
    ra = list(csv.reader(a.open()))
    rb = list(csv.reader(b.open()))
    if ra[:1] != rb[:1]:
        return [f"{a.name}: header {ra[:1]} != {rb[:1]}"]
    if len(ra) != len(rb):
        return [f"{a.name}: {len(ra) - 1} rows != {len(rb) - 1}"]
    out = []
    for i, (x, y) in enumerate(zip(ra[1:], rb[1:], strict=True), start=2):
        for name, u, v in zip(ra[0], x, y, strict=False):
            try:
                fu, fv = float(u), float(v)
            except ValueError:
                if u != v:
                    out.append(f"{a.name} line {i} {name}: {u!r} != {v!r}")
                continue
            d = abs(fu - fv) / max(abs(fu), abs(fv), 1.0)
            if d > rtol:
                out.append(f"{a.name} line {i} {name}: {u} != {v}")
    return out[:20] + ([f"... {len(out) - 20} more"] if len(out) > 20 else [])


def compare_folder(new: Path, golden: Path, rtol: float) -> list[str]:
    """All differences between the plan folder ``new`` and ``golden``."""
    out = []
    for name in ("trajectory.csv", "path.csv"):
        if (golden / name).exists():
            out += compare_csv(new / name, golden / name, rtol)
    ja = json.loads((new / "report.json").read_text())
    jb = json.loads((golden / "report.json").read_text())
    out += [f"report.json{d}" for d in compare_json(ja, jb, rtol)]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("golden", type=Path)
    ap.add_argument("examples", nargs="*", default=list(EXAMPLES))
    ap.add_argument("--out", type=Path, default=Path("/tmp/weldopt-compare"))
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--no-run", action="store_true", help="compare existing folders only")
    args = ap.parse_args(argv)
    repo = Path(__file__).resolve().parents[1]
    failed = 0
    for ex in args.examples:
        folder = args.out / ex
        if not args.no_run:
            cmd = [
                sys.executable,
                "-m",
                "weldopt.cli",
                "plan",
                str(repo / "examples" / f"{ex}.toml"),
                "--out",
                str(folder),
                "--force",
            ]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"{ex}: weldopt plan failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
                failed += 1
                continue
        if not (args.golden / ex / "report.json").exists():
            print(f"{ex}: no golden plan (a new example)")
            continue
        diffs = compare_folder(folder, args.golden / ex, args.rtol)
        print(f"{ex}: " + ("same" if not diffs else f"{len(diffs)} difference(s)"))
        for d in diffs:
            print("   ", d)
        failed += bool(diffs)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
