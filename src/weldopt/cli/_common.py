"""Helpers shared by the subcommands: robot argument, console, progress bars."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_robot_argument", "console", "progress"]


def add_robot_argument(p: argparse.ArgumentParser) -> None:
    """``--robot FILE|NAME`` (default: the bundled ``simsys6``)."""
    p.add_argument(
        "--robot",
        default="simsys6",
        metavar="FILE",
        help="robot file (TOML) or bundled robot name (default: simsys6)",
    )


def console(stderr: bool = False) -> Any:
    """A rich console (stdout, or stderr for progress and warnings)."""
    import sys

    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    # rich folds to 80 columns when not on a terminal; tables read better wider in logs
    width = None if stream.isatty() else 140
    return Console(stderr=stderr, highlight=False, width=width)


def progress(description: str, total: int) -> Any:
    """A context manager yielding ``advance()``: a progress bar on stderr for long loops.

    Example:
        >>> with progress("Sampling", 100) as advance:  # doctest: +SKIP
        ...     for _ in range(100):
        ...         advance()
    """
    from contextlib import contextmanager

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    @contextmanager
    def _cm() -> Any:
        bar = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console(stderr=True),
            transient=False,
        )
        with bar:
            task = bar.add_task(description, total=total)
            yield lambda n=1: bar.advance(task, n)

    return _cm()
