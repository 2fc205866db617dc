"""The ``ssrms-compare`` command line (argparse subcommands).

Every error the toolkit raises on purpose is printed as one line on stderr with exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from ssrms_compare.errors import SsrmsCompareError

__all__ = ["build_parser", "main"]


def _cmd_list(args: argparse.Namespace) -> int:
    from ssrms_compare.methods import method_descriptions

    print("methods:")
    for name, description in method_descriptions().items():
        print(f"  {name:<14} {description}")
    return 0


def _cmd_fk(args: argparse.Namespace) -> int:
    from ssrms_compare.poses import pose_to_paper
    from ssrms_compare.robot import load_ssrms

    robot = load_ssrms()
    q = robot.check_q(np.array(args.q, dtype=float), "q")
    pose = pose_to_paper(robot.fk(q))
    if args.json:
        print(json.dumps({"q": q.tolist(), "pose": pose.tolist()}))
    else:
        print("position [m]:         " + " ".join(f"{v:.9f}" for v in pose[:3]))
        print("quaternion (w x y z): " + " ".join(f"{v:.9f}" for v in pose[3:]))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="ssrms-compare",
        description="IK-HAN and baseline IK methods for SSRMS-type 7-DOF arms, compared.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p_list = sub.add_parser("list", help="list the IK methods (and experiments)")
    p_list.set_defaults(func=_cmd_list)

    p_fk = sub.add_parser("fk", help="forward kinematics of the SSRMS arm")
    p_fk.add_argument("q", nargs=7, type=float, metavar="q", help="joint angles q1..q7 [rad]")
    p_fk.add_argument("--json", action="store_true", help="print JSON")
    p_fk.set_defaults(func=_cmd_fk)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ssrms-compare``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except SsrmsCompareError as exc:
        print(f"ssrms-compare: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
