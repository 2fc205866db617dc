"""The generated peers section: tie rule, verdict sentences and the rejected-success count."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ssrms_compare.report.document import Document
from ssrms_compare.report.sections_peers import CRITERIA, peers_section, winner
from ssrms_compare.rundir.read import RunData

BY_NAME = {c.name: c for c in CRITERIA}


@pytest.mark.parametrize(
    ("criterion", "ours", "theirs", "expected"),
    [
        ("max position error [mm]", 1e-12, 5e-4, "tie"),  # both within 1e-6 m
        ("max position error [mm]", 1e-12, 2e-3, "ik-han"),
        ("median time [us]", 100.0, 105.0, "tie"),  # within 10 %
        ("median time [us]", 100.0, 50.0, "rtb-lm"),
        ("found rate", 1.0, 0.9, "ik-han"),
        ("min. clearance [mm]", 50.0, -10.0, "ik-han"),
        ("steps in collision", 0.0, 0.0, "tie"),
        ("found rate", float("nan"), 1.0, ""),
    ],
)
def test_winner_rule(criterion, ours, theirs, expected):
    assert winner(BY_NAME[criterion], ours, theirs) == expected


def _run(tmp_path: Path, obstacles: bool, rtb_collisions: int) -> RunData:
    def row(method, time_us, jump, collisions, clearance_m):
        return {
            "method": method,
            "found_rate": "1.0",
            "pos_err_max_mm": "1e-12" if method == "ik-han" else "3e-4",
            "rot_err_max_deg": "1e-13",
            "step_time_median_us": str(time_us),
            "step_time_p95_us": str(2 * time_us),
            "max_joint_jump_rad": str(jump),
            "collisions": str(collisions),
            "min_clearance_m": str(clearance_m),
        }

    n = 10
    steps = {
        "ik-han": {"found": np.ones(n), "joint_jump_rad": np.full(n, 0.02)},
        "rtb-lm": {
            "found": np.ones(n),
            "joint_jump_rad": np.full(n, 0.01),
            "extra_lib_success": np.ones(n),
            "extra_lib_success_rejected": np.array([0, 1, 0, 0, 2, 0, 0, 0, 0, 0], float),
            "extra_restarts": np.array([0, 3, 0, 0, 0, 0, 0, 0, 0, 0], float),
        },
    }
    return RunData(
        path=tmp_path,
        manifest={
            "experiment": "case",
            "mode": "track",
            "obstacles": [{"center_m": [0, 0, 0], "radius_m": 0.1}] if obstacles else [],
        },
        summary=(
            row("ik-han", 60.0, 0.3, 0, 0.05),
            row("rtb-lm", 150.0, 0.05, rtb_collisions, -0.2),
        ),
        steps=steps,
    )


def test_section_sentences_follow_the_numbers(tmp_path):
    w = Document(tmp_path)
    peers_section(w, [_run(tmp_path, True, 4)], ["case"])
    text = "\n".join(w.lines)
    assert "IK-HAN is the better choice for median time [us], p95 time [us], steps in " in text
    assert "rtb-lm is the better choice for max joint jump [rad] and joint path [rad]" in text
    assert "max position error [mm]" in text.split("They do not differ")[1]
    assert "was in collision in 4 of 10 steps" in text
    assert "ik-han is the choice when obstacles are on the path" in text
    assert "Library successes rejected over all these runs: 3." in text
    table = (tmp_path / "peers_found_rule.csv").read_text()
    assert "case,rtb-lm,100.0%,3,3,10" in table


def test_no_peer_no_section(tmp_path):
    run = _run(tmp_path, False, 0)
    run = RunData(path=run.path, manifest=run.manifest, summary=run.summary[:1], steps={})
    w = Document(tmp_path)
    peers_section(w, [run], ["case"])
    assert w.lines == []


def test_quick_reproduce_runs_ikpy_on_the_random_poses_only():
    from ssrms_compare.report.reproduce import CASES

    for case in CASES:
        assert ("ikpy" in case.quick_skip_methods) == (case.name != "random_poses"), case.name
        assert not {"ikpy", "rtb-lm", "rtb-gn", "rtb-nr"} & set(case.skip_methods)


def test_a_run_without_ik_han_says_why_and_what_rtb_lm_did(tmp_path):
    run = _run(tmp_path, False, 0)
    manifest = {
        **run.manifest,
        "robot": "panda",
        "skipped_methods": [{"method": "ik-han", "reason": "method 'ik-han' does not apply"}],
    }
    run = RunData(path=run.path, manifest=manifest, summary=run.summary[1:], steps=run.steps)
    w = Document(tmp_path)
    peers_section(w, [run], ["panda_case"])
    text = "\n".join(w.lines)
    assert "ik-han did not run (method 'ik-han' does not apply); rtb-lm found 100.0 %" in text
