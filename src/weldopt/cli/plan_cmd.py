"""``weldopt plan``: IK branches, seam NLP, time law and verification; writes the plan folder."""

from __future__ import annotations

import argparse

from weldopt.cli._common import zmq_url


def add_parser(sub: argparse._SubParsersAction, name: str) -> argparse.ArgumentParser:
    """Register the subcommand."""
    p = sub.add_parser(
        name,
        help="plan a weld: joint path along the seam, timed trajectory, report",
        description="Plan a welding task: follow the 8 closed-form IK branches along the seam, "
        "solve the seam NLP (CasADi/IPOPT) from the best usable branch, time it with ruckig, verify "
        "every limit, and write path.csv, trajectory.csv and report.json. The previous plan in DIR is "
        "replaced only when the new one succeeds; weldopt touches only files it wrote, and one "
        "process at a time writes a folder.",
    )
    p.add_argument(
        "task",
        nargs="?",
        help="task file (TOML), or the name of a bundled example (seam_line, seam_l, ...; "
        "with or without .toml); default: the bundled seam_line",
    )
    p.add_argument(
        "--out",
        default="out",
        type=folder_argument,
        metavar="DIR",
        help="output folder (default: out); its previous plan is replaced only on success",
    )
    p.add_argument("--branch", metavar="LABEL", help="force an IK branch (see the branch report)")
    p.add_argument(
        "--all-branches", action="store_true", help="solve every usable branch, keep the best"
    )
    p.add_argument(
        "--plot", action="store_true", help="also write PNG plots into the output folder"
    )
    add_deg_argument(
        p, "trajectory_deg.csv: trajectory.csv with q in deg, qd in deg/s, qdd in deg/s^2"
    )
    add_force_argument(p)
    from weldopt.cli.export_cmd import add_export_arguments, targets_argument

    p.add_argument(
        "--export",
        type=targets_argument,
        metavar="TARGETS",
        help="after planning, export into DIR/export/ as 'weldopt export' does (e.g. all), "
        "under the same lock",
    )
    add_export_arguments(p, default=None)
    p.add_argument("--view", action="store_true", help="play the result in Meshcat at the end")
    p.add_argument(
        "--zmq-url", type=zmq_url, help="with --view: a running meshcat-server's ZMQ URL"
    )
    return p


def bundled_note(path: object) -> str:
    """`` (the bundled example ...)`` when ``path`` is a bundled example file, else ``""``."""
    from weldopt.resources import is_bundled_example

    if not is_bundled_example(str(path)):
        return ""
    return " (the bundled example shipped with weldopt; copy it to edit it)"


def folder_argument(text: str) -> str:
    """``--out DIR``: any path but the empty one (a usage error, exit status 2)."""
    if text == "":
        raise argparse.ArgumentTypeError("the output folder is an empty path; give a folder name")
    return text


def add_deg_argument(p: argparse.ArgumentParser, what: str) -> None:
    """``--deg``: also write a copy of the CSV in degrees (the radian files stay as they are)."""
    p.add_argument(
        "--deg",
        action="store_true",
        help=f"also write {what} (same rows and column names; the radian CSV is unchanged)",
    )


def add_force_argument(p: argparse.ArgumentParser) -> None:
    """``--force``: replace files with weldopt's names that weldopt did not write."""
    p.add_argument(
        "--force",
        action="store_true",
        help="replace files in DIR that have weldopt's names (report.json, joints.png, ...) "
        "but that weldopt did not write; without it weldopt refuses such a folder",
    )


def print_branch_report(out: object, report: object) -> None:
    """Print the 8-branch table."""
    from rich.table import Table

    t = Table(title="IK branches along the seam")
    t.add_column("branch", no_wrap=True)
    t.add_column("usable", justify="center")
    t.add_column("start dist \\[rad]", justify="right")
    t.add_column("limit margin [% of range]", justify="right")
    t.add_column("first failure (sample, waypoint): why")
    for s in report.seeds:  # type: ignore[attr-defined]
        t.add_row(
            s.branch,
            "[green]yes[/]" if s.usable else "[red]no[/]",
            f"{s.start_distance:.2f}" if s.usable else "",
            f"{s.min_limit_margin:.0%}" if s.usable else "",
            "" if s.usable else f"#{s.first_failure}, wp {s.waypoint}: {s.why}",
        )
    out.print(t)  # type: ignore[attr-defined]


def run(args: argparse.Namespace) -> int:
    """Plan and print a summary."""
    import sys

    import numpy as np

    from weldopt.cli._common import console
    from weldopt.errors import WeldoptError
    from weldopt.pipeline import run_plan
    from weldopt.plan_folder import open_plan_folder
    from weldopt.task import load_task

    out = console()
    err = console(stderr=True)
    task = load_task(args.task)
    out.print(
        f"[bold]weldopt plan[/]: {task.path}{bundled_note(task.path)} ({len(task.samples())} "
        f"samples, {task.seam.length:.3f} m at {task.speed * 1000:.1f} mm/s, robot {task.robot.name})"
    )
    folder = None
    try:
        with open_plan_folder(args.out, force=args.force) as folder:
            with err.status("planning...") as status:
                outcome = run_plan(
                    task,
                    folder,
                    branch=args.branch,
                    all_branches=args.all_branches,
                    plot=args.plot,
                    on_stage=lambda m: status.update(f"planning: {m}..."),
                    deg=args.deg,
                )
            if args.export:  # under the same lock, committed right after the plan
                from weldopt.export_run import export_into

                exported = export_into(folder, args.export, args.tolerance)
    except (WeldoptError, KeyboardInterrupt):
        if folder is not None:  # opened: say what the folder holds now
            print(f"weldopt plan: failed; {folder.after_failure()}", file=sys.stderr)
        raise
    seam = outcome.seam
    print_branch_report(out, seam.branches)
    if args.all_branches and len(seam.candidates) > 1:
        from rich.table import Table

        from weldopt.planning.seam_plan import RANKING_RULE, rank_paths

        t = Table(title="solved branches, best first", caption=f"ranking: {RANKING_RULE}")
        for c in (
            "branch",
            "status",
            "limit margin [% of range]",
            "objective",
            "iterations",
            "joint motion \\[rad]",
        ):
            t.add_column(c)
        for r in rank_paths(seam.candidates):
            mark = " <- chosen" if r is seam.path else ""
            t.add_row(
                r.branch + mark,
                r.status,
                f"{100 * r.extras['min_limit_margin']:.1f} %",
                f"{r.objective:.6g}",
                str(r.iterations),
                f"{r.extras['joint_motion_rad']:.3f}",
            )
        out.print(t)
    p = seam.path
    out.print(
        f"path: branch [bold]{p.branch}[/], IPOPT {p.ipopt_status} in {p.iterations} iterations "
        f"(build {p.build_time_s * 1e3:.0f} ms, solve {p.solve_time_s * 1e3:.0f} ms, {p.extras['formulation']}); "
        f"max errors {p.max_position_error_m:.1e} m, {p.max_orientation_error_rad:.1e} rad"
    )
    if p.extras.get("formulation") == "tool_axis":
        x = p.extras
        saved = (
            1.0 - x["joint_motion_rad"] / x["seed_joint_motion_rad"]
            if x["seed_joint_motion_rad"]
            else 0.0
        )
        out.print(
            f"tool_axis: joint motion {x['joint_motion_rad']:.3f} rad against "
            f"{x['seed_joint_motion_rad']:.3f} rad with the orientation fixed ({saved:+.0%} saved); "
            f"smallest limit margin {x['min_limit_margin']:.1%} against {x['seed_min_limit_margin']:.1%}; "
            f"torch turned from its nominal orientation by up to "
            f"{np.degrees(x['rotation_from_nominal_rad']):.1f} deg (roll about the axis, and tilt within the windows)"
        )
    rep = outcome.report
    timing = rep.get("timing", {})
    if "phase_durations_s" in timing:
        d = timing["phase_durations_s"]
        out.print("trajectory: " + ", ".join(f"{k} {v:.2f} s" for k, v in d.items()))
    ver = rep.get("verification", {})
    for v in ver.get("seams", []):  # a job: one verification per seam
        ok = "[green]ok[/]" if v.get("ok") else "[red]failed[/]"
        out.print(f"verification of seam {v['seam']!r}: {ok} — " + v.get("summary", ""))
    if "collision" in rep:
        c = rep["collision"]
        out.print(
            f"collision: checked, min distance {c['min_distance_m'] * 1e3:.1f} mm "
            f"({c['closest']['robot_part']} to {c['closest']['body']!r} at t = "
            f"{c['closest']['t_s']:.2f} s, {c['closest']['phase']}), margin {c['margin_m'] * 1e3:g} mm"
        )
    if "job" in rep:
        j = rep["job"]
        order = ", ".join(
            f"{o['seam']}{' (reversed)' if o['reversed'] else ''}" for o in j["order"]
        )
        out.print(
            f"job: {order}; cycle {j['cycle_duration_s']:.2f} s (weld {j['weld_duration_s']:.2f} s, "
            f"air {j['air_duration_s']:.2f} s)"
        )
    if ver and "seams" not in ver:
        out.print(
            f"verification: {'[green]ok[/]' if ver.get('ok') else '[red]failed[/]'} — "
            + ver.get("summary", "")
        )
    for f in outcome.files:
        out.print(f"  wrote {f}")
    status = 0
    if args.export:
        from weldopt.cli.export_cmd import report_export

        status = report_export(out, exported)
    if args.view:
        from weldopt.viewer.viewer import serve_and_play

        job = getattr(task, "job", None)
        serve_and_play(
            task.robot,
            outcome.trajectory,
            workpiece=task.workpiece,
            seam_points=task.samples().p,
            zmq_url=args.zmq_url,
            **({} if job is None else _job_view(job, rep)),
        )
    return status


def _job_view(job: object, report: dict) -> dict:
    """The viewer's job keywords: the cell, the reported closest approach, the other seams."""
    from weldopt.core.seam import discretize

    collision = report.get("collision")
    return {
        "cell": job.cell,  # type: ignore[attr-defined]
        "closest": collision.get("closest") if isinstance(collision, dict) else None,
        "more_seams": [
            discretize(s.seam, s.orientation, s.step).p
            for s in job.seams[1:]  # type: ignore[attr-defined]
        ],
    }
