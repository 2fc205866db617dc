"""The package as a user gets it: the public names, a light import, no cycles, the wheel."""

from __future__ import annotations

import importlib
import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import ssrms_compare
import ssrms_compare.experiment

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "ssrms_compare"

#: What issue 10 asks the top level to export (besides the error family and the old names).
SCRIPT_NAMES = (
    "load_ssrms",
    "load_panda",
    "load_urdf",
    "make_method",
    "method_names",
    "pose_from_paper",
    "position_error",
    "orientation_error",
    "load_config",
    "run_experiment",
    "write_report",
    "reproduce",
)


@pytest.mark.parametrize("module", [ssrms_compare, ssrms_compare.experiment])
def test_every_exported_name_resolves(module):
    for name in module.__all__:
        assert getattr(module, name) is not None, name
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018 - the lazy __getattr__ must not invent names


def test_the_public_api_is_what_a_script_needs():
    exported = set(ssrms_compare.__all__)
    assert set(SCRIPT_NAMES) <= exported
    errors = {
        name
        for name in dir(ssrms_compare.errors)
        if isinstance(getattr(ssrms_compare.errors, name), type)
        and issubclass(getattr(ssrms_compare.errors, name), ssrms_compare.SsrmsCompareError)
    }
    assert errors <= exported and "ConfigError" in errors
    # The lazy names are the very functions of their modules.
    assert (
        ssrms_compare.run_experiment
        is importlib.import_module("ssrms_compare.experiment.execute").run_experiment
    )
    assert (
        ssrms_compare.reproduce
        is importlib.import_module("ssrms_compare.report.reproduce").reproduce
    )


def _python(code: str) -> str:
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=False
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_import_is_light_and_has_no_cycles():
    # A fresh interpreter: the top level does not pull in the report (matplotlib) or the runner.
    loaded = json.loads(
        _python(
            "import json, sys, ssrms_compare; "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith(('ssrms', 'matpl')))))"
        )
    )
    assert not [m for m in loaded if m.startswith(("matplotlib", "ssrms_compare.report"))]
    assert "ssrms_compare.experiment.execute" not in loaded
    # Each entry point imports on its own, first, in a fresh interpreter (no import cycle).
    for module in (
        "ssrms_compare.methods.base",
        "ssrms_compare.model.values",
        "ssrms_compare.rundir.files",
        "ssrms_compare.experiment.execute",
    ):
        _python(f"import {module}")


def _wheel_command(out: Path) -> list[str]:
    """``pip wheel``; without build isolation when this environment's setuptools suffices."""
    command = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), "."]
    try:
        import setuptools

        new_enough = int(setuptools.__version__.split(".")[0]) >= 77  # PEP 639 license string
    except ImportError:
        new_enough = False
    return [*command[:-1], "--no-build-isolation", "."] if new_enough else command


@pytest.mark.slow
def test_the_wheel_ships_every_subpackage_and_the_experiments(tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    shutil.copy(REPO / "pyproject.toml", source)
    shutil.copy(REPO / "README.md", source)
    shutil.copytree(PACKAGE, source / "ssrms_compare", ignore=shutil.ignore_patterns("__pycache__"))
    result = subprocess.run(
        _wheel_command(tmp_path / "dist"), cwd=source, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr
    (wheel,) = (tmp_path / "dist").glob("ssrms_compare-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())

    assert "ssrms_compare/experiments/free_motion.toml" in names
    quick = {p.relative_to(REPO).as_posix() for p in (PACKAGE / "experiments").glob("quick/*.toml")}
    assert quick and quick <= names
    shipped = {p.relative_to(REPO).as_posix() for p in (PACKAGE / "experiments").rglob("*.toml")}
    assert shipped <= names
    subpackages = {
        p.relative_to(REPO).as_posix()
        for p in PACKAGE.rglob("__init__.py")
        if "__pycache__" not in p.parts
    }
    assert len(subpackages) >= 8 and subpackages <= names
    modules = {p.relative_to(REPO).as_posix() for p in PACKAGE.rglob("*.py")}
    assert modules <= names
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert (
        "ssrms-compare = ssrms_compare.cli:main"
        in zipfile.ZipFile(wheel).read(entry_points).decode()
    )
