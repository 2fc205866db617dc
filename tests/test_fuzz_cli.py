"""Fuzzing of the command line (issue 12): ``run`` on mutated tiny configs, ``ik``/``fk`` on
any numbers. Every outcome is exit 0 (``ik``: 1 when not found), or exit 2 with one line on
stderr and nothing on disk; never a traceback, never an unexpected exit code.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from independent_fk import ssrms_tool_pose
from test_fuzz_configs import mutated

from ssrms_compare.cli import main
from ssrms_compare.errors import SsrmsCompareError
from ssrms_compare.experiment import load_config
from ssrms_compare.experiment.catalog import SHIPPED_EXPERIMENTS

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "15"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=not os.environ.get("FUZZ_RANDOM"),
)
#: Tiny configs to mutate and really run: five waypoints, the fast methods.
TINY_WAYPOINTS = 60


def _tiny(path: Path, out: Path) -> Path:
    """A shipped config cut to a few waypoints and two fast methods, written to ``out``."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    data["experiment"]["methods"] = ["dls", "jpi"]
    if "poses" in data:
        data["poses"]["count"] = 5
    text = toml_text(data)
    out.write_text(text, encoding="utf-8")
    return out


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return (
            "{" + ", ".join(f"{json.dumps(str(k))} = {_value(v)}" for k, v in value.items()) + "}"
        )
    raise TypeError(value)


def toml_text(data: dict[str, Any]) -> str:
    """``data`` as TOML (every table inline: enough for any dict tomllib reads)."""
    return "".join(f"{json.dumps(str(k))} = {_value(v)}\n" for k, v in data.items())


def _call(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


def _one_error_line(err: str) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("ssrms-compare: error: "), err
    assert "Traceback" not in err


def test_toml_text_round_trips():
    for path in sorted(SHIPPED_EXPERIMENTS.rglob("*.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        assert tomllib.loads(toml_text(data)) == data


@pytest.mark.slow
@FUZZ
@given(
    case=mutated(
        [SHIPPED_EXPERIMENTS / "smoke.toml", SHIPPED_EXPERIMENTS / "quick/random_poses.toml"]
    )
)
def test_run_on_mutated_tiny_configs(case):
    _, data = case
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if isinstance(data.get("experiment"), dict) and data["experiment"].get("methods") == "all":
            data["experiment"]["methods"] = ["dls", "jpi"]
        if isinstance(data.get("poses"), dict) and data["poses"].get("count") == 60:
            data["poses"]["count"] = 5
        config = work / "fuzzed.toml"
        config.write_text(toml_text(data), encoding="utf-8")
        try:
            loaded = load_config(config)
            n = loaded.trajectory.n_steps if loaded.trajectory else loaded.poses.count
            assume(n <= TINY_WAYPOINTS)  # a long run is not what this test is for
        except SsrmsCompareError:
            pass
        code, _, err = _call(
            ["run", str(config), "--out", str(work / "runs" / "x"), "--no-progress"]
        )
        assert code in (0, 2), (code, err)
        if code == 2:
            _one_error_line(err)
            assert sorted(p.name for p in work.iterdir()) == ["fuzzed.toml"]  # nothing on disk
        else:
            assert (work / "runs" / "x" / "manifest.json").is_file()
            assert sorted(p.name for p in (work / "runs").iterdir()) == ["x"]


NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-5, 5).map(repr),
    st.sampled_from(
        ["nan", "inf", "-inf", "1e308", "1e309", "-0", "5e-324", "x", "", "1e", "0x10"]
    ),
)


SEVEN = st.lists(NUMBER_TEXT, min_size=7, max_size=7)
ANY_COUNT = st.lists(NUMBER_TEXT, min_size=0, max_size=9)


#: A pose the SSRMS reaches (FK of theta_ini, docs/model.md), as text.
REACHABLE = ["0.5969", "0.4214", "-1.7", "0", "0.53", "-0.848", "0"]


def test_ik_arguments():
    outcomes: dict[int, int] = {}

    @FUZZ
    @given(
        pose=st.one_of(SEVEN, SEVEN, ANY_COUNT, st.just(REACHABLE)),
        method=st.sampled_from([None, "ik-han", "dls", "jpi", "ik-clo", "rbf-nn", "nope"]),
        robot=st.sampled_from(["ssrms", "panda"]),
        as_json=st.booleans(),
    )
    def run(pose, method, robot, as_json):
        argv = ["ik", "--robot", robot, "--pose", *pose]
        argv += [] if method is None else ["--method", method]
        argv += ["--json"] if as_json else []
        code, out, err = _call(argv)
        assert code in (0, 1, 2), (code, err)
        outcomes[code] = outcomes.get(code, 0) + 1
        if code == 2:
            _one_error_line(err)
        elif code == 1:
            not_found = "found:             no"
            assert (json.loads(out)["found"] is False) if as_json else not_found in out
        elif as_json and robot == "ssrms":  # found: the printed q reaches the pose, by hand FK
            result = json.loads(out)
            reached = ssrms_tool_pose(result["q"])[:3, 3]
            wanted = np.array([float(v) for v in pose[:3]])
            assert np.linalg.norm(reached - wanted) == pytest.approx(result["pos_err_m"], abs=1e-9)
            assert result["pos_err_m"] <= 0.5
        assert "Traceback" not in err

    run()
    assert sum(outcomes.values()) >= EXAMPLES
    assert outcomes.get(2, 0) > 0  # the fuzzer reaches the refusals


def test_fk_arguments():
    seen = {"examples": 0, "checked": 0}

    @FUZZ
    @given(
        q=st.one_of(SEVEN, ANY_COUNT, st.lists(st.floats(-5, 5).map(repr), min_size=7, max_size=7)),
        robot=st.sampled_from(["ssrms", "panda"]),
    )
    def run(q, robot):
        seen["examples"] += 1
        code, out, err = _call(["fk", "--robot", robot, "--", *q])
        assert code in (0, 2), (code, err)
        if code == 2:
            _one_error_line(err)
            return
        assert out.startswith("position [m]:")
        # the printed position (9 decimals) is the hand D-H chain's; angles of 1e8 rad lose
        # ~1e-8 of their phase in any two trig implementations, so those are left out
        if robot == "ssrms" and all(abs(float(v)) <= 1e3 for v in q):
            printed = np.array([float(v) for v in out.splitlines()[0].split(":")[1].split()])
            expected = ssrms_tool_pose([float(v) for v in q])[:3, 3]
            np.testing.assert_allclose(printed, expected, rtol=0, atol=1e-8)
            seen["checked"] += 1

    run()
    assert seen["examples"] >= EXAMPLES
    assert seen["checked"] > 0


@pytest.mark.slow
def test_a_real_run_subprocess_succeeds_or_fails_cleanly(tmp_path):
    """Two real ``ssrms-compare run`` processes: a tiny good config, then a broken one."""
    good = _tiny(SHIPPED_EXPERIMENTS / "smoke.toml", tmp_path / "good.toml")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    command = [sys.executable, "-m", "ssrms_compare.cli", "run", "--no-progress"]
    done = subprocess.run(
        [*command, str(good), "--out", str(tmp_path / "g")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text(good.read_text().replace('"dt_s" = 0.1', '"dt_s" = 5e-324'))
    done = subprocess.run(
        [*command, str(bad), "--out", str(tmp_path / "b")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2
    _one_error_line(done.stderr)
    assert "infinitely many waypoints" in done.stderr
    assert not (tmp_path / "b").exists()
