"""Ctrl-C and SIGTERM stay interrupts through code that swallows them (CasADi/IPOPT)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from weldopt._interrupts import interrupts_kept


def _swallowing_solver(then: type[BaseException] | None = None) -> str:
    """What IPOPT does with a KeyboardInterrupt: catch it, return (or fail) as a solve."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)
    except KeyboardInterrupt:
        if then is not None:
            raise then("Error in Function::call for 'seam': KeyboardInterrupt") from None
        return "NonIpopt_Exception_Thrown"
    return "not interrupted"


def test_an_interrupt_the_solver_swallowed_is_raised_after_it():
    with pytest.raises(KeyboardInterrupt), interrupts_kept():
        _swallowing_solver()


def test_an_interrupt_the_solver_turned_into_an_error_is_an_interrupt():
    with pytest.raises(KeyboardInterrupt), interrupts_kept():
        _swallowing_solver(then=RuntimeError)


def test_sigterm_reaches_its_own_handler_after_the_solver():
    class Terminated(KeyboardInterrupt):
        pass

    def on_term(signum, frame):
        raise Terminated

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        with pytest.raises(Terminated), interrupts_kept():
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1.0)
            except KeyboardInterrupt:
                pass  # swallowed, as IPOPT does
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert signal.getsignal(signal.SIGTERM) is previous


def test_without_a_signal_errors_and_results_pass_through_and_handlers_are_restored():
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(ValueError, match="bad seam"), interrupts_kept():
        raise ValueError("bad seam")
    with interrupts_kept():
        x = 1 + 1
    assert x == 2 and signal.getsignal(signal.SIGINT) is before


# ------------------------------------------------------------ Ctrl-C while the command imports
@pytest.mark.parametrize(
    ("argv", "command"),
    [
        (["python", "-m", "weldopt", "plan"], True),
        (["python", "-m", "weldopt.cli", "plan"], True),
        (["python", "-X", "dev", "-mweldopt.cli"], True),
        (["/venv/bin/python", "/venv/bin/weldopt", "plan"], True),
        (["python", "-m", "pytest", "-m", "weldopt"], False),
        (["python", "-c", "import weldopt"], False),
        (["python", "script.py", "weldopt"], False),
        (["python"], False),
    ],
)
def test_the_import_guard_is_for_the_command_only(argv, command):
    from weldopt._cli_start import is_weldopt_command

    assert is_weldopt_command(argv) is command


def test_importing_weldopt_as_a_library_keeps_pythons_sigint_handler():
    import weldopt  # noqa: F401

    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def _before_the_guard(stderr: str) -> bool:
    """Whether a traceback shows the signal landing before weldopt's guard was installed.

    No weldopt frame (``site``, ``.pth`` files, ``runpy`` finding the module), or only the
    guard's own: ``weldopt/__init__.py`` up to its ``import weldopt._cli_start`` line, and
    ``weldopt/_cli_start.py``.
    """
    import re

    import weldopt

    init = Path(weldopt.__file__).resolve()
    guard_line = next(
        (k for k, line in enumerate(init.read_text().splitlines(), 1) if "_cli_start" in line), 0
    )
    sep = re.escape(os.sep)
    frames = re.findall(rf'File "([^"]*{sep}weldopt{sep}[^"]*)", line (\d+)', stderr)
    return all(
        Path(f).name == "_cli_start.py" or (Path(f).resolve() == init and int(n) <= guard_line)
        for f, n in frames
    )


DELAYS_S = (0.01, 0.03, 0.06, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.8, 1.2, 2.0)
"""When SIGINT is sent [s]; the bundled plan runs for seconds, so the last ones land in it."""


@pytest.mark.parametrize("module", ["weldopt", "weldopt.cli"])
def test_ctrl_c_while_the_command_imports_is_one_line_and_status_130(tmp_path, module):
    """SIGINT at delays through the imports (about 0.35 s) and into the plan (issue 23).

    A signal that lands before weldopt's first line (the interpreter's start-up: ``site``, the
    environment's ``.pth`` files, ``runpy`` finding the module) is Python's to report, and shows
    no weldopt frame; every later one must give status 130, one line, no traceback. Most delays
    must land in weldopt: those after the interpreter's start-up, the plan's among them.
    """
    import subprocess
    import sys

    import weldopt

    src = str(Path(weldopt.__file__).resolve().parents[1])  # the weldopt under test
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    in_weldopt, skipped = 0, []
    for delay in DELAYS_S:
        proc = subprocess.Popen(
            [sys.executable, "-m", module, "plan", "--out", str(tmp_path / f"out{delay}")],
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            text=True,
            env=env,
        )
        try:
            time.sleep(delay)
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
        if proc.returncode != 130 and _before_the_guard(err):
            skipped.append((delay, proc.returncode))
            continue  # the interpreter's start-up, before weldopt could install its handler
        in_weldopt += 1
        assert "Traceback" not in err, f"SIGINT at {delay} s:\n{err}"
        assert proc.returncode == 130, f"SIGINT at {delay} s: status {proc.returncode}\n{err}"
        assert err.strip().splitlines()[-1].endswith("interrupted"), err
    assert in_weldopt >= 4, f"only {in_weldopt} interrupts landed in weldopt: {skipped}"
