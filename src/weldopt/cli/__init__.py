"""The ``weldopt`` command line: one module per subcommand, each with ``add_parser`` and ``run``.

The subcommand modules import only ``argparse`` at load time, so ``weldopt --help`` stays fast;
each imports what it needs inside ``run``. The CLI only parses arguments, calls the library and
writes files; every :class:`~weldopt.errors.WeldoptError` becomes a message on stderr and a
non-zero exit status.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

__all__ = ["main", "COMMANDS"]

COMMANDS = {
    "plan": "weldopt.cli.plan_cmd",
    "view": "weldopt.cli.view_cmd",
    "simulate": "weldopt.cli.simulate_cmd",
    "ik": "weldopt.cli.ik_cmd",
    "jacobian-check": "weldopt.cli.jacobian_check",
}
"""Subcommand name -> module; modules that do not exist (yet) are left out of the parser."""

EXIT_ERROR = 1
"""Exit status for a weldopt error (bad input, unreachable, infeasible, failed solve)."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    from weldopt import __version__

    parser = argparse.ArgumentParser(
        prog="weldopt",
        description="Plan arc-welding motions for a 6-axis arm from its modified-DH table.",
    )
    parser.add_argument("--version", action="version", version=f"weldopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue
            raise
        p = module.add_parser(sub, name)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``weldopt`` command; returns the exit status."""
    from weldopt.errors import WeldoptError

    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except WeldoptError as exc:
        print(f"weldopt {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"weldopt {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
