"""``weldopt robot``: print a robot (rows, class, limits, reach, home, tool); write it as URDF."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from weldopt.kinematics.mdh import MDHRow


def add_parser(sub: argparse._SubParsersAction, name: str) -> argparse.ArgumentParser:
    """Register the subcommand."""
    p = sub.add_parser(
        name,
        help="print a robot's MDH rows, limits, reach and home; write it as a URDF",
        description="Print a robot: its source, the MDH rows, the closed-form class and its "
        "seven lengths, the joint limits (deg, deg/s), the reach, the home configuration and "
        "the tool. With --urdf, also write it as a URDF (and the companion FILE.toml).",
    )
    p.add_argument(
        "robot",
        nargs="?",
        default="simsys6",
        metavar="ROBOT",
        help="robot file (TOML or URDF) or bundled robot name (default: simsys6)",
    )
    p.add_argument("--urdf", metavar="FILE", help="write the robot as a URDF file (*.urdf)")
    p.add_argument(
        "--force",
        action="store_true",
        help="with --urdf: replace FILE and FILE.toml even when weldopt did not write them "
        "(without it weldopt replaces only a pair it wrote, unchanged since)",
    )
    return p


def _refuse_foreign_urdf(path: str, force: bool) -> None:
    """Refuse to replace a URDF or companion that weldopt did not write (unless ``force``)."""
    from weldopt.errors import OutputError
    from weldopt.kinematics.urdf_write import foreign_urdf_files

    if force or not path.lower().endswith(".urdf"):  # a bad name: write_urdf says so
        return
    foreign = foreign_urdf_files(path)
    if foreign:
        names = ", ".join(str(p) for p in foreign)
        raise OutputError(
            f"{names}: not written by weldopt (or changed since it wrote them); weldopt only "
            "replaces its own files, so nothing was written. Choose another --urdf FILE, move "
            "them away, or pass --force to let weldopt replace them",
            path=foreign[0],
        )


def _opw_line(rows: Sequence[MDHRow]) -> str:
    from weldopt.errors import InputError
    from weldopt.kinematics.opw import opw_parameters

    try:
        c = opw_parameters(rows)
    except InputError as exc:
        return f"OPW class: no ({exc}); only iterative IK"
    lengths = ", ".join(
        f"{k} = {getattr(c, k):.6g}" for k in ("a1", "a2", "b", "c1", "c2", "c3", "c4")
    )
    return f"OPW class: yes; {lengths} m"


def run(args: argparse.Namespace) -> int:
    """Print the robot; write the URDF when asked."""
    import numpy as np
    from rich.markup import escape
    from rich.table import Table

    from weldopt import load_robot
    from weldopt.cli._common import console

    robot = load_robot(args.robot)
    written = None
    if args.urdf:  # first: a bad path fails before anything is printed
        _refuse_foreign_urdf(args.urdf, args.force)
        written = robot.write_urdf(args.urdf)
    out = console()
    out.print(f"[bold]{escape(robot.name)}[/] ({escape(robot.source or 'built in Python')})")
    t = Table(
        title="modified-DH rows: T(i-1,i) = rotX(alpha) transX(d) rotZ(direction q + offset) transZ(r)"
    )
    for c in ("joint", "name", "alpha [deg]", "d [m]", "theta_offset [deg]", "r [m]", "direction"):
        t.add_column(escape(c), justify="left" if c == "name" else "right")
    for i, row in enumerate(robot.rows):
        t.add_row(
            str(i + 1),
            escape(robot.joint_names[i]),
            f"{np.degrees(row.alpha) + 0.0:.6g}",
            f"{row.d + 0.0:.6g}",
            f"{np.degrees(row.theta_offset) + 0.0:.6g}",
            f"{row.r + 0.0:.6g}",
            f"{row.direction:+.0f}",
        )
    out.print(t)
    out.print(escape(_opw_line(robot.rows)))
    lim = robot.limits
    lt = Table(title="joint limits")
    for c in (
        "joint",
        "lower [deg]",
        "upper [deg]",
        "velocity [deg/s]",
        "acceleration [deg/s^2]",
        "jerk [deg/s^3]",
        "effort [N m]",
    ):
        lt.add_column(escape(c), justify="right")
    for i in range(robot.nq):
        lt.add_row(
            str(i + 1),
            *(
                f"{v:.6g}"
                for v in (
                    np.degrees(lim.position_lower[i]),
                    np.degrees(lim.position_upper[i]),
                    np.degrees(lim.velocity[i]),
                    np.degrees(lim.acceleration[i]),
                    np.degrees(lim.jerk[i]),
                    lim.effort[i],
                )
            ),
        )
    out.print(lt)
    # reach: the longest chain of the rows from joint 2 to the flange, an upper bound [m]
    reach = sum(abs(r.d) + abs(r.r) for r in robot.rows[1:])
    out.print(f"reach (sum of |d| + |r| after joint 1, an upper bound): {reach:.4g} m")
    home = " ".join(f"{v + 0.0:.4g}" for v in np.degrees(robot.home))
    out.print(escape(f"home [deg]: {home}"))
    T = robot.T_flange_tcp
    out.print(
        escape(
            f"tool T_flange_tcp (relative to the controller's flange): translation "
            f"{np.round(T[:3, 3], 6).tolist()} m, rotation rows {np.round(T[:3, :3], 6).tolist()}"
        )
    )
    given = sorted({sh.joint for sh in robot.link_shapes})
    if given:
        shapes = ", ".join(f"{sh.name} ({sh.kind}, joint {sh.joint})" for sh in robot.link_shapes)
        out.print(
            escape(f"collision shapes given for joints {given}: {shapes}; the others generated")
        )
    else:
        out.print("collision shapes: generated from the rows (docs/cell.md)")
    if written is not None:
        from weldopt.kinematics.urdf_write import companion_path

        out.print(f"wrote {escape(str(written))} and {escape(str(companion_path(written)))}")
    return 0
