"""The ``ssrms-compare`` command line (argparse subcommands).

``run``, ``table``, ``list``, ``fk``, ``ik``, ``report``, ``reproduce`` and ``sweep``; ``--help``
on each.
Every bad input - a malformed or invalid config, an unknown method, a bad number - is one line
on stderr (``ssrms-compare: error: ...``) with exit code 2 and no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ssrms_compare.errors import InvalidInputError, SsrmsCompareError
from ssrms_compare.experiment import values
from ssrms_compare.experiment.catalog import SHIPPED_EXPERIMENTS
from ssrms_compare.model.paper import THETA_INI

__all__ = ["build_parser", "default_run_dir", "experiment_dirs", "find_experiment", "main"]

PROG = "ssrms-compare"
#: example-robot-data's q0 of the Panda [rad]: the default seed of ``ik --robot panda``.
PANDA_Q0 = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit code 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {self.prog}: {message} (see '{self.prog} --help')\n")


# ---------------------------------------------------------------------- experiments
def experiment_dirs() -> list[Path]:
    """Where experiment configs are looked up: ``./experiments``, then the shipped ones."""
    candidates = [Path.cwd() / "experiments", SHIPPED_EXPERIMENTS]
    found: list[Path] = []
    for candidate in candidates:
        if candidate.is_dir() and all(candidate.resolve() != f.resolve() for f in found):
            found.append(candidate)
    return found


def _configs(directory: Path) -> list[Path]:
    """The configs of an experiments directory: ``*.toml``, then ``quick/*.toml``."""
    return sorted(directory.glob("*.toml")) + sorted(directory.glob("quick/*.toml"))


def _experiment_name(path: Path, directory: Path) -> str:
    return path.relative_to(directory).with_suffix("").as_posix()


def find_experiment(name_or_path: str) -> Path:
    """A config path: the path itself if it exists, else ``<experiments dir>/<name>.toml``.

    ``free_motion`` and ``quick/free_motion`` name configs of ``experiments/``.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    relative = path if path.suffix == ".toml" else path.with_name(f"{path.name}.toml")
    if not path.is_absolute():
        for directory in experiment_dirs():
            if (directory / relative).is_file():
                return directory / relative
    if path.suffix == ".toml":
        return path  # load_config names the missing file
    known = sorted(
        {_experiment_name(p, d) for d in experiment_dirs() for p in _configs(d)},
    )
    raise InvalidInputError(
        f"no config file or experiment named {name_or_path!r}; experiments: "
        f"{', '.join(known) or 'none found'}"
    )


def default_run_dir(config_path: Path, experiment: str) -> Path:
    """``runs/<experiment>``; ``runs/quick/<experiment>`` for a config of ``experiments/quick``."""
    if config_path.resolve().parent.name == "quick":
        return Path("runs") / "quick" / experiment
    return Path("runs") / experiment


def _describe(path: Path) -> str:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return "(malformed TOML)"
    experiment = data.get("experiment", {})
    return str(experiment.get("description", "")) if isinstance(experiment, dict) else ""


# ---------------------------------------------------------------------- commands
def _cmd_list(args: argparse.Namespace) -> int:
    from ssrms_compare.methods import method_descriptions

    del args  # Unused: no options.
    print("methods:")
    for name, description in method_descriptions().items():
        print(f"  {name:<14} {description}")
    for directory in experiment_dirs():
        print(f"experiments ({directory}):")
        for path in _configs(directory):
            print(f"  {_experiment_name(path, directory):<24} {_describe(path)}")
    return 0


def _robot(name: str):
    from ssrms_compare.experiment import load_robot

    return load_robot(name)


def _cmd_fk(args: argparse.Namespace) -> int:
    from ssrms_compare.model.poses import pose_to_paper

    robot = _robot(args.robot)
    if len(args.q) != robot.nq:
        raise InvalidInputError(
            f"fk: robot {robot.name!r} has {robot.nq} joints: give {robot.nq} angles "
            f"q1..q{robot.nq} [rad], got {len(args.q)}"
        )
    q = robot.check_q(np.array(args.q, dtype=float), "q")
    pose = pose_to_paper(robot.fk(q))
    if args.json:
        print(json.dumps({"robot": robot.name, "q": q.tolist(), "pose": pose.tolist()}))
    else:
        print("position [m]:         " + " ".join(f"{v:.9f}" for v in pose[:3]))
        print("quaternion (w x y z): " + " ".join(f"{v:.9f}" for v in pose[3:]))
    return 0


def _cmd_ik(args: argparse.Namespace) -> int:
    from ssrms_compare.methods import make_method
    from ssrms_compare.model.poses import orientation_error, pose_from_paper, position_error

    robot = _robot(args.robot)
    method_name = args.method
    if method_name is None:
        method_name = "ik-han" if robot.is_ssrms else "dls"
    target = pose_from_paper(args.pose, "--pose", normalize=True)
    default_seed = THETA_INI if robot.is_ssrms else PANDA_Q0
    seed = robot.check_q(np.array(args.seed_q or default_seed, dtype=float), "--seed-q")
    method = make_method(method_name, robot)
    if type(method).NEEDS_PREPARE:
        raise InvalidInputError(
            f"ik: method {method_name!r} learns from the waypoints of an experiment and cannot "
            f"solve a lone pose; run it in one: ssrms-compare run smoke --methods {method_name}"
        )
    result = method.solve(target, seed)
    reached = robot.fk(result.q)
    pos_err = position_error(target, reached)
    rot_err = orientation_error(target, reached)
    if args.json:
        print(
            json.dumps(
                {
                    "method": method_name,
                    "robot": robot.name,
                    "found": bool(result.found),
                    "q": np.asarray(result.q).tolist(),
                    "iterations": int(result.iterations),
                    "solve_time_s": float(result.solve_time_s),
                    "pos_err_xyz_m": pos_err.tolist(),
                    "pos_err_m": float(np.linalg.norm(pos_err)),
                    "rot_err_rad": float(rot_err),
                    "reason": None if result.found else result.extras.get("reason"),
                }
            )
        )
    else:
        print(f"method:            {method_name} ({robot.name})")
        print(
            f"found:             {'yes' if result.found else 'no'} "
            f"({result.iterations} iterations, {result.solve_time_s * 1e6:.0f} us)"
        )
        if not result.found and result.extras.get("reason"):
            print(f"reason:            {result.extras['reason']}")
        print("q [rad]:           " + " ".join(f"{v:.9f}" for v in result.q))
        print(
            f"position error:    {np.linalg.norm(pos_err):.3e} m  "
            f"(x y z: {' '.join(f'{v:.3e}' for v in pos_err)})"
        )
        print(f"orientation error: {rot_err:.3e} rad ({math.degrees(rot_err):.3e} deg)")
    return 0 if result.found else 1


def _cmd_run(args: argparse.Namespace) -> int:
    from ssrms_compare.experiment import execute_plan, plan_experiment
    from ssrms_compare.report.tables import run_table
    from ssrms_compare.rundir.read import load_run

    path = find_experiment(args.config)
    methods = None
    if args.methods is not None:
        methods = [name.strip() for name in args.methods.split(",") if name.strip()]
    plan = plan_experiment(path, methods=methods, seed=args.seed)
    for warning in plan.warnings:
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    out = Path(args.out) if args.out is not None else default_run_dir(path, plan.config.name)
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    run_dir = execute_plan(plan, out, jobs=args.jobs, progress=progress, overwrite=args.overwrite)
    print(run_table(load_run(run_dir, steps=False)).to_markdown(), end="")
    print(f"run directory: {run_dir}")
    return 0


def _cmd_table(args: argparse.Namespace) -> int:
    from ssrms_compare.report.sweep_tables import is_sweep_dir, load_sweep, sweep_table
    from ssrms_compare.report.tables import run_table
    from ssrms_compare.rundir.read import load_run

    if is_sweep_dir(args.run):
        sweep = load_sweep(args.run)
        table = sweep_table(f"sweep_{sweep.name}", f"sweep {sweep.name}", sweep.rows)
    else:
        table = run_table(load_run(Path(args.run), steps=False))
    print(table.render(args.format), end="")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from ssrms_compare.report.write import write_report

    for run in args.runs:
        if not Path(run).is_dir():
            raise InvalidInputError(f"run directory not found: {run!r}")
    print(write_report([Path(run) for run in args.runs], Path(args.out)))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ssrms_compare.report.reproduce import reproduce

    progress = sys.stderr.isatty() if args.progress is None else args.progress
    paper_figs = {} if args.paper_figs is None else {"paper_figs_dir": Path(args.paper_figs)}
    print(reproduce(Path(args.out), args.quick, progress=progress, **paper_figs))
    return 0


# ---------------------------------------------------------------------- view (meshcat)
def _cmd_view(args: argparse.Namespace) -> int:
    import time

    from ssrms_compare.report.viewer import view

    if not Path(args.run).is_dir():
        raise InvalidInputError(f"run directory not found: {args.run!r}")
    if args.html is not None:
        info = view(args.run, method=args.method, html=Path(args.html))
        print(f"{info['path']}: {info['method']}, {info['frames']} frames")
        return 0
    info = view(args.run, method=args.method, open_browser=args.open)
    print(f"meshcat: {info['url']}  ({info['method']}, {info['frames']} frames; Ctrl-C to stop)")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0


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
    p_view.set_defaults(func=_cmd_view)


# ---------------------------------------------------------------------- sweep (issue 11)
def _find_sweep_spec(name_or_path: str) -> Path:
    """A sweep spec: the path itself, else ``<experiments dir>/sweeps/<name>.toml``."""
    path = Path(name_or_path)
    if path.is_file() or path.is_absolute():
        return path
    try:
        return find_experiment(f"sweeps/{name_or_path}")
    except InvalidInputError:
        known = sorted(
            p.relative_to(d / "sweeps").with_suffix("").as_posix()
            for d in experiment_dirs()
            for p in (*(d / "sweeps").glob("*.toml"), *(d / "sweeps").glob("quick/*.toml"))
        )
        raise InvalidInputError(
            f"no sweep spec file or shipped sweep named {name_or_path!r}; sweeps: "
            f"{', '.join(known) or 'none found'}"
        ) from None


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ssrms_compare.study.sweep import run_sweep

    progress = sys.stderr.isatty() if args.progress is None else args.progress
    result = run_sweep(
        _find_sweep_spec(args.spec),
        Path(args.out),
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        yes=args.yes,
        progress=progress,
    )
    for run_id, reason in result.failed:
        print(f"{PROG}: warning: run {run_id} failed: {reason}", file=sys.stderr)
    print(
        f"sweep directory: {result.out_dir} ({len(result.done)} runs done, "
        f"{len(result.skipped)} already complete, {len(result.failed)} failed; "
        f"{result.wall_time_s:.1f} s)"
    )
    return 1 if result.failed else 0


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
    p_sweep.add_argument("--out", metavar="DIR", required=True, help="the sweep directory")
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
    p_sweep.set_defaults(func=_cmd_sweep)


# ---------------------------------------------------------------------- the parser
def _version() -> str:
    from ssrms_compare import __version__

    return __version__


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
    """``--progress`` / ``--no-progress`` (default: a progress bar when stderr is a terminal)."""
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="draw a progress bar on stderr (default: when stderr is a terminal)",
    )
    progress.add_argument(
        "--no-progress", dest="progress", action="store_false", help="no progress bar"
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
    p_run.set_defaults(func=_cmd_run)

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
    p_table.set_defaults(func=_cmd_table)

    p_list = sub.add_parser(
        "list",
        help="list the IK methods and the experiments",
        description="Every registered IK method with its description, and the experiment "
        "configs found in ./experiments and shipped with the package.",
    )
    p_list.set_defaults(func=_cmd_list)

    robots = ("ssrms", "ssrms-table1", "panda")
    p_fk = sub.add_parser(
        "fk",
        help="forward kinematics of the tool",
        description="Tool pose [x y z | qw qx qy qz] of a configuration.",
    )
    p_fk.add_argument(
        "q", nargs="+", type=_finite, metavar="q", help="joint angles q1..q7 [rad] (7 numbers)"
    )
    p_fk.add_argument("--robot", choices=robots, default="ssrms")
    p_fk.add_argument("--json", action="store_true", help="print JSON")
    p_fk.set_defaults(func=_cmd_fk)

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
    p_ik.add_argument("--json", action="store_true", help="print JSON")
    p_ik.set_defaults(func=_cmd_ik)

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
    p_report.set_defaults(func=_cmd_report)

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
    p_reproduce.set_defaults(func=_cmd_reproduce)
    _add_view_parser(sub)
    _add_sweep_parser(sub)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that every cleanup of an interrupt runs."""


def _on_sigterm(signum: int, frame: Any) -> None:
    del frame  # Unused.
    raise _Terminated(signum)


def _catch_sigterm() -> Any:
    """Handle SIGTERM as SIGINT (main thread only); the previous handler, to restore."""
    try:
        return signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave SIGTERM alone
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ssrms-compare``; returns the exit code.

    SIGINT (Ctrl-C) and SIGTERM stop a command the same way: every staging directory is
    removed, one line is printed and the exit code is 128 + the signal (130, 143).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = _catch_sigterm()
    try:
        return int(args.func(args))
    except _Terminated:
        print(f"\n{PROG}: terminated (SIGTERM)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except SsrmsCompareError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an unwritable --out, a full disk...
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\n{PROG}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
