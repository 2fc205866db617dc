"""Fuzzing of the shipped configs (issue 12): a mutated config loads and plans, or it is one
ConfigError line (an SsrmsCompareError), never another exception.

The configs are every ``*.toml`` under ``ssrms_compare/experiments`` (``quick/`` and, once it
exists, ``sweeps/`` included: a new directory of TOML files is picked up without a change
here). Experiment configs go through ``load_config`` (text mutations) or ``parse_config`` (a
mutated TOML dict) and ``plan_experiment``; sweep specs (``sweeps/``) through the study's
loader when there is one (``ssrms_compare.study.sweep_spec.load_spec``), else through
``load_config`` (they must then be refused cleanly as experiment configs too). Example
counts: ``pytest -s`` prints them.
"""

from __future__ import annotations

import copy
import importlib
import math
import os
import re
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ssrms_compare.errors import SsrmsCompareError
from ssrms_compare.experiment import load_config, parse_config, plan_experiment
from ssrms_compare.experiment.catalog import SHIPPED_EXPERIMENTS
from ssrms_compare.experiment.sizes import MAX_WAYPOINTS

#: Every TOML file shipped with the package (experiments, quick/, sweeps/ ...).
TOML_FILES = sorted(SHIPPED_EXPERIMENTS.rglob("*.toml"))
#: A config planned in full only up to this many waypoints (planning is ~linear in them).
PLAN_UP_TO = 1_500
#: ``FUZZ_EXAMPLES=2000 pytest tests/test_fuzz_configs.py`` for a long hunt.
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "60"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=not os.environ.get("FUZZ_RANDOM"),
)
COUNTS: dict[str, int] = {}


def _count(name: str) -> None:
    COUNTS[name] = COUNTS.get(name, 0) + 1


@pytest.fixture(scope="module", autouse=True)
def _print_counts():
    yield
    print("\nfuzz example counts:", ", ".join(f"{k}={v}" for k, v in sorted(COUNTS.items())))


def _is_sweep(path: Path) -> bool:
    return "sweeps" in path.relative_to(SHIPPED_EXPERIMENTS).parts


def _sweep_loader() -> Callable[..., Any] | None:
    """The study's sweep-spec loader, when the package has one."""
    for module in (
        "ssrms_compare.study.sweep_spec",
        "ssrms_compare.study.sweep",
        "ssrms_compare.study",
    ):
        try:
            found = importlib.import_module(module)
        except ImportError:
            continue
        for name in ("load_spec", "load_sweep", "load_sweep_spec"):
            if callable(getattr(found, name, None)):
                return getattr(found, name)
    return None


def _expect_clean(call: Callable[[], Any]) -> Any:
    """``call()``'s value, or None after a one-line SsrmsCompareError; anything else fails."""
    try:
        return call()
    except SsrmsCompareError as exc:
        message = str(exc)
        assert message and "\n" not in message, f"not one line: {message!r}"
        assert "Traceback" not in message
        return None


def _check_config(data: dict[str, Any], where: str) -> None:
    config = _expect_clean(lambda: parse_config(data, where, "fuzzed"))
    if config is None:
        _count("refused_by_load")
        return
    n = config.trajectory.n_steps if config.trajectory is not None else config.poses.count
    assert n <= MAX_WAYPOINTS
    if n <= PLAN_UP_TO:
        plan = _expect_clean(lambda: plan_experiment(config))
        _count("refused_by_plan" if plan is None else "planned")
    else:
        _count("loaded_too_large_to_plan")


# ---------------------------------------------------------------------- mutations
BAD_VALUES = st.sampled_from(
    [
        math.nan,
        math.inf,
        -math.inf,
        1e308,
        -1e308,
        5e-324,
        -5e-324,
        0,
        0.0,
        -1,
        -1.0,
        10**30,
        -(10**30),
        2**63,
        "",
        "x",
        "all",
        True,
        False,
        [],
        [math.nan] * 3,
        [1e308] * 7,
        [0.0] * 7,
        [0] * 3,
        {},
        {"kind": "line"},
    ]
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value inside the TOML dict (tables, arrays and leaves)."""
    found = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            found += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            found += _paths(value, (*prefix, index))
    return found


def _parent(data: Any, path: tuple) -> Any:
    for key in path[:-1]:
        data = data[key]
    return data


@st.composite
def mutated(draw, files: list[Path]) -> tuple[Path, dict[str, Any]]:
    """A shipped config's TOML dict with 1-3 keys dropped, retyped or set to bad numbers."""
    path = draw(st.sampled_from(files))
    data = copy.deepcopy(tomllib.loads(path.read_text(encoding="utf-8")))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        target = draw(st.sampled_from(paths))
        parent, key = _parent(data, target), target[-1]
        action = draw(st.sampled_from(["drop", "replace", "scale", "add"]))
        if action == "drop":
            del parent[key]
        elif action == "replace":
            parent[key] = copy.deepcopy(draw(BAD_VALUES))
        elif action == "scale":
            value = parent[key]
            if isinstance(value, int | float) and not isinstance(value, bool):
                factor = draw(st.sampled_from([-1.0, 1e6, 1e-6, 1e300, 0.0, 1.5]))
                parent[key] = value * factor
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "dt_s", "end_s", "count"]))] = copy.deepcopy(
                draw(BAD_VALUES)
            )
    return path, data


NUMBER = re.compile(r"(?<![\w.])-?\d+(\.\d+)?([eE][-+]?\d+)?(?![\w.])")


@st.composite
def mutated_text(draw, files: list[Path]) -> tuple[Path, str]:
    """A shipped config's text, truncated or with a number replaced by nan/inf/huge/negative."""
    path = draw(st.sampled_from(files))
    text = path.read_text(encoding="utf-8")
    if draw(st.booleans()):
        return path, text[: draw(st.integers(0, len(text)))]
    numbers = list(NUMBER.finditer(text))
    match = draw(st.sampled_from(numbers))
    token = draw(st.sampled_from(["nan", "inf", "-inf", "1e308", "-1", "5e-324", "0", "1e999"]))
    return path, text[: match.start()] + token + text[match.end() :]


EXPERIMENTS = [p for p in TOML_FILES if not _is_sweep(p)]


def test_the_shipped_files_are_found():
    names = {p.relative_to(SHIPPED_EXPERIMENTS).as_posix() for p in TOML_FILES}
    assert {"smoke.toml", "quick/random_poses.toml", "quick/panda_generality.toml"} <= names


def _counted(run: Callable[[], None]) -> dict[str, int]:
    """Run a Hypothesis test; the example counts it added."""
    before = dict(COUNTS)
    run()
    return {k: v - before.get(k, 0) for k, v in COUNTS.items() if v != before.get(k, 0)}


def test_mutated_configs_load_and_plan_or_fail_in_one_line():
    @FUZZ
    @given(case=mutated(EXPERIMENTS))
    def run(case):
        path, data = case
        _count("config_dict")
        _check_config(data, str(path))

    counts = _counted(run)
    assert counts["config_dict"] >= EXAMPLES  # Hypothesis ran every example asked for
    # Both outcomes occur: the mutations are refused with one line, or loaded and planned.
    assert counts.get("refused_by_load", 0) > 0
    assert counts.get("planned", 0) + counts.get("refused_by_plan", 0) > 0


def test_truncated_or_retyped_toml_text(tmp_path_factory):
    """Every shipped TOML file: experiment configs and (once shipped) sweep specs."""

    @FUZZ
    @given(case=mutated_text(TOML_FILES))
    def run(case):
        path, text = case
        file = tmp_path_factory.mktemp("fuzz") / path.name
        file.write_text(text, encoding="utf-8")
        if _is_sweep(path):
            _count("sweep_text")
            _expect_clean(lambda: (_sweep_loader() or load_config)(file))
            return
        _count("config_text")
        config = _expect_clean(lambda: load_config(file))
        if config is not None:
            _check_config(tomllib.loads(text), str(file))

    counts = _counted(run)
    assert counts.get("sweep_text", 0) + counts["config_text"] >= EXAMPLES
    assert counts.get("refused_by_load", 0) + counts.get("planned", 0) > 0
