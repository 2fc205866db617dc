"""The one argparse of the package: ``build_parser()`` and its argument types."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from ssrms_compare.cli import commands
from ssrms_compare.cli._common import PROG
from ssrms_compare.model import values
from ssrms_compare.model.robot import ROBOTS


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit code 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {self.prog}: {message} (see '{self.prog} --help')\n")


def _version() -> str:
    from importlib import metadata

    return metadata.version("ssrms_compare")


def _argument(
    parse: Callable[[str], Any], check: Callable[[Any], Any], what: str
) -> Callable[[str], Any]:
    """An argparse ``type``: ``parse`` the text, then the shared ``check`` (``values``)."""

    def convert(text: str) -> Any:
        try:
            return check(parse(text))
        except ValueError:  # a parse error, or values.ValueCheckError
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None

    return convert


_positive_int = _argument(int, values.integer(1), "an integer >= 1")
_non_negative_int = _argument(int, values.integer(0), "an integer >= 0")


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    try:
        return values.number(value)
    except values.ValueCheckError:
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}") from None


def _add_progress_options(parser: argparse.ArgumentParser) -> None:
    """``--progress`` / ``--no-progress`` (default: on; a bar on a terminal, else lines)."""
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="show progress on stderr (the default): a bar on a terminal, else one line per "
        "finished method, run or stage with the elapsed time and an estimate of what is left",
    )
    progress.add_argument(
        "--no-progress", dest="progress", action="store_false", help="print no progress"
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = _Parser(
        prog=PROG,
        description="IK-HAN and baseline IK methods for SSRMS-type 7-DOF arms, compared.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {_version()}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )

    p_run = sub.add_parser(
        "run",
        help="run an experiment config and write a run directory",
        description="Run every method of an experiment on the same waypoints and write "
        "manifest.json, summary.csv, waypoints.csv and steps/<method>.csv.",
    )
    p_run.add_argument(
        "config", help="a TOML config, or the name of one in experiments/ (quick/NAME too)"
    )
    p_run.add_argument(
        "--methods",
        metavar="A,B",
        help="run these methods instead of the config's experiment.methods: names from "
        "'ssrms-compare list', comma separated (e.g. ik-han,qp)",
    )
    p_run.add_argument(
        "--out",
        metavar="DIR",
        help="run directory (default: runs/<experiment>, runs/quick/<experiment> for quick/)",
    )
    p_run.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        metavar="N",
        help="methods run at once in a process pool (default 1: one after the other, "
        "which keeps the timings clean)",
    )
    p_run.add_argument("--seed", type=_non_negative_int, metavar="S", help="override the seed")
    p_run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a previous run in the run directory (files a run did not write are "
        "never deleted: a directory holding any is refused)",
    )
    _add_progress_options(p_run)
    p_run.set_defaults(func=commands._cmd_run)

    p_table = sub.add_parser(
        "table",
        help="print the per-case table of a run, or the statistics of a sweep",
        description="The per-case table of RUN (one row per method of RUN/summary.csv), "
        "exactly as the report writes it to <case>_summary.md/.csv/.tex: Markdown, CSV or "
        "LaTeX. On a sweep directory (ssrms-compare sweep): one row per point x method, the "
        "median and [5 %%, 95 %%] range over the seeds of the error, the time per step, the "
        "minimum clearance and the fitness gap to ik-han-grid.",
    )
    p_table.add_argument("run", metavar="RUN", help="a run directory or a sweep directory")
    p_table.add_argument("--format", choices=("md", "csv", "latex"), default="md")
    p_table.set_defaults(func=commands._cmd_table)

    p_list = sub.add_parser(
        "list",
        help="list the IK methods and the experiments",
        description="Every registered IK method with its description, and the experiment "
        "configs found in ./experiments and shipped with the package.",
    )
    p_list.set_defaults(func=commands._cmd_list)

    p_compile = sub.add_parser(
        "compile",
        help="compile IK-HAN's kernels now (else the first run does)",
        description="Compile the numba kernels of IK-HAN, ik-han-grid, ik-locked, the "
        "differential methods and the compiled checks into numba's cache (in __pycache__ "
        "beside the sources) and print how long it took. With more than one job the kernels "
        "compile on that many processes, callees first (the package's compile plan). Run once "
        "after installing; every later process loads the cache in about a second.",
    )
    p_compile.add_argument(
        "--jobs",
        type=_positive_int,
        default=2,
        metavar="N",
        help="processes that compile at once (default: 2, the cores of the reference machine)",
    )
    p_compile.add_argument(
        "--json", type=Path, metavar="FILE", help="also write the times, machine and date here"
    )
    p_compile.set_defaults(func=commands._cmd_compile)

    robots = tuple(ROBOTS)

    def _urdf_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("--urdf", metavar="FILE", help="an arm of your own (instead of --robot)")
        p.add_argument(
            "--tool-frame", default="tool", metavar="FRAME", help="with --urdf (default: tool)"
        )

    p_fk = sub.add_parser(
        "fk",
        help="forward kinematics of the tool",
        description="Tool pose [x y z | qw qx qy qz] of a configuration.",
    )
    p_fk.add_argument(
        "q", nargs="+", type=_finite, metavar="q", help="joint angles q1..q7 [rad] (7 numbers)"
    )
    p_fk.add_argument("--robot", choices=robots, default="ssrms")
    _urdf_arguments(p_fk)
    p_fk.add_argument("--json", action="store_true", help="print JSON")
    p_fk.set_defaults(func=commands._cmd_fk)

    p_ik = sub.add_parser(
        "ik",
        help="inverse kinematics of one pose",
        description="Solve one tool pose from a seed configuration and print q, found and the "
        "pose errors. Exit code 1 when the method finds no solution.",
    )
    p_ik.add_argument(
        "--pose",
        nargs=7,
        type=_finite,
        required=True,
        metavar=("X", "Y", "Z", "QW", "QX", "QY", "QZ"),
        help="target position [m] and quaternion (scalar first; normalised when within 1e-3)",
    )
    p_ik.add_argument(
        "--method",
        metavar="NAME",
        help="the IK method: a name from 'ssrms-compare list' (e.g. ik-han, dls, qp); default: "
        "ik-han on the SSRMS arm, dls on the Panda",
    )
    p_ik.add_argument(
        "--seed-q",
        nargs=7,
        type=_finite,
        metavar="Q",
        help="seed configuration [rad] (default: the paper's theta_ini; the Panda's q0)",
    )
    p_ik.add_argument("--robot", choices=robots, default="ssrms")
    _urdf_arguments(p_ik)
    p_ik.add_argument("--json", action="store_true", help="print JSON")
    p_ik.set_defaults(func=commands._cmd_ik)

    p_arm = sub.add_parser(
        "arm",
        help="check whether a URDF is an SSRMS-type arm (IK-HAN applies)",
        description="The structural check of docs/own_arm.md on a URDF: the verdict, and for "
        "an SSRMS-type arm the extracted geometry (c0..c8, home angles, base, tool). Exit "
        "code 2 when the arm is not SSRMS-type (the line names the failed condition).",
    )
    p_arm.add_argument("urdf", metavar="URDF", help="the URDF file")
    p_arm.add_argument("--tool-frame", default="tool", metavar="FRAME", help="default: tool")
    p_arm.add_argument(
        "--angle-tol-deg", type=_finite, default=None, metavar="DEG",
        help="parallel/perpendicular tolerance [deg] (default 1e-3)",
    )  # fmt: skip
    p_arm.add_argument(
        "--distance-tol-m", type=_finite, default=None, metavar="M",
        help="intersection tolerance [m] (default 1e-5)",
    )  # fmt: skip
    p_arm.add_argument(
        "--package-dir", action="append", default=[], metavar="DIR",
        help="where package:// meshes are looked up (repeatable)",
    )  # fmt: skip
    p_arm.add_argument(
        "--lock", action="append", default=[], metavar="JOINT",
        help="lock this joint at 0 (a gripper finger; repeatable)",
    )  # fmt: skip
    p_arm.add_argument("--json", action="store_true", help="print JSON")
    p_arm.set_defaults(func=commands._cmd_arm)

    p_report = sub.add_parser(
        "report",
        help="write a report (tables, figures) from run directories",
        description="Write report.md with its tables and figures from one or more runs; "
        "sweep directories (ssrms-compare sweep) add a sensitivity section: a metric "
        "against the swept parameter, the [5 %%, 95 %%] range over seeds as error bars.",
    )
    p_report.add_argument(
        "runs", nargs="+", metavar="RUN", help="run, complexity or sweep directories"
    )
    p_report.add_argument("--out", metavar="DIR", default="report", help="default: report")
    p_report.set_defaults(func=commands._cmd_report)

    p_reproduce = sub.add_parser(
        "reproduce",
        help="run the paper's experiments and write the report",
        description="Run every experiment of the paper and write the report.",
    )
    p_reproduce.add_argument(
        "--out", metavar="DIR", default="reproduction", help="default: reproduction"
    )
    p_reproduce.add_argument("--quick", action="store_true", help="short versions of the runs")
    p_reproduce.add_argument(
        "--paper-figs",
        metavar="DIR",
        help="also copy the figures that reproduce the paper's, with an index, into DIR",
    )
    _add_progress_options(p_reproduce)
    p_reproduce.set_defaults(func=commands._cmd_reproduce)
    _add_view_parser(sub)
    _add_sweep_parser(sub)
    return parser


def _add_view_parser(sub: Any) -> None:
    p_view = sub.add_parser(
        "view",
        help="show a run in 3-D (meshcat), live or as one HTML file",
        description=(
            "Play a method's joint trajectory of a tracking run in meshcat: the arm's collision "
            "capsules, the obstacles with their safety margin and the tool path. Needs "
            "pip install 'ssrms_compare[viewer]'."
        ),
    )
    p_view.add_argument("run", metavar="RUN", help="run directory")
    p_view.add_argument("--method", metavar="M", help="method to play (default: ik-han)")
    p_view.add_argument(
        "--html", metavar="FILE", help="write one self-contained HTML file instead of serving"
    )
    p_view.add_argument("--open", action="store_true", help="open the live viewer's browser tab")
    p_view.add_argument(
        "--overwrite", action="store_true", help="replace an existing --html file (else refused)"
    )
    p_view.set_defaults(func=commands._cmd_view)


def _add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    p_sweep = sub.add_parser(
        "sweep",
        help="run a sweep (seeds x config overrides), resumable, locally or on Dask",
        description="Run every point x seed of a sweep spec as a run directory under "
        "DIR/points/<id>/ and write DIR/sweep.csv and DIR/manifest.json. A rerun skips the "
        "complete runs. Exit code 1 when a run failed (recorded in the manifest). "
        "See docs/sweeps.md.",
    )
    p_sweep.add_argument(
        "spec",
        metavar="SPEC",
        help="a sweep spec (TOML), or the name of one in experiments/sweeps/ (quick/NAME too)",
    )
    p_sweep.add_argument(
        "--out",
        metavar="DIR",
        help="the sweep directory (default: runs/sweeps/<spec>, runs/sweeps/quick/<spec> for a "
        "quick spec)",
    )
    p_sweep.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="local: a process pool (default); dask: a Dask LocalCluster, or --scheduler",
    )
    p_sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://HOST:8786 (with --executor dask)",
    )
    p_sweep.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        metavar="N",
        help="worker processes of the pool or LocalCluster (default 1: in this process)",
    )
    p_sweep.add_argument("--yes", action="store_true", help="start a plan of more than 200 runs")
    _add_progress_options(p_sweep)
    p_sweep.set_defaults(func=commands._cmd_sweep)
