"""Mutation testing with mutmut 3, one module at a time, and the kill rate per module.

Each module is mutated in a scratch copy of the repository (``--scratch``, default
``/tmp/ssrms-mutation/<module>``), so the worktree is never touched and two modules can be run
one after the other without mixing their results. The copy replaces the
``ssrms_compare/experiments`` symlink by the directory it points to (mutmut drops symlinks when
it copies the package into ``mutants/``) and writes the module and its test files into the
copy's ``[tool.mutmut]`` section. mutmut runs with ``--max-children 1`` (the machine is shared).

    python scripts/mutation.py                      # every module of MODULES, all mutants
    python scripts/mutation.py poses guard          # some modules
    python scripts/mutation.py --changed            # the modules a change touched (git diff main)
    python scripts/mutation.py --ci                 # the bounded CI subset (CI_MODULES, sample)
    python scripts/mutation.py --sample 5 poses     # every mutant whose number ends in 0 or 5

Exit code 1 when a module's kill rate is below ``--fail-under`` (percent, default 0: report
only). The survivors are printed with their diff (``--show``), or by name.

The numba-compiled modules (``ik_han/closed_form.py``, ``tasks.py``, ``fitness.py``) are
``@jit`` functions, which mutmut does not mutate (it skips every decorated function); for them
``--jit`` strips the ``@jit`` decorators of the one module in the scratch copy and runs its tests
with ``NUMBA_DISABLE_JIT=1`` (pure Python), so only fast tests that call the functions directly
can be used (see docs/testing.md).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Module:
    """One module to mutate and the test files (pytest arguments) that must kill its mutants."""

    path: str
    tests: tuple[str, ...]
    jit: bool = False


#: The modules where a wrong number misleads a reader, and their (fast) test files.
MODULES: dict[str, Module] = {
    "poses": Module(
        "ssrms_compare/model/poses.py",
        ("tests/test_poses.py", "tests/test_independent.py", "-k", "not fitness and not seeded"),
        # -k applies to every file: test_poses has neither word
    ),
    "guard": Module(
        "ssrms_compare/methods/_guard.py",
        (
            "tests/test_mutation_kills.py",
            "tests/test_independent.py::test_found_means_within_half_a_metre_and_half_a_radian",
            "tests/test_independent.py::test_found_is_refused_outside_the_joint_limits",
            "tests/test_guard_fast.py",  # the compiled fast path's Guard (issue 17)
            "tests/test_mutation_kills_guard.py",  # the fast path decides the clear cases
        ),
    ),
    "collision": Module(
        "ssrms_compare/model/collision.py",
        (
            "tests/test_collision.py",
            "tests/test_mutation_kills.py::test_clearance_pairs_name_their_link_joint_and_obstacle",
            "tests/test_independent.py::test_penetration_depths_are_the_capsule_sphere_distance",
        ),
    ),
    "trajectories": Module(
        "ssrms_compare/experiment/trajectories.py",
        ("tests/test_trajectories.py", "tests/test_mutation_kills.py"),
    ),
    "metrics": Module(
        "ssrms_compare/experiment/metrics.py",
        ("tests/test_metrics.py", "tests/test_mutation_kills.py"),
    ),
    "analysis": Module(  # the convergence index (52)
        "ssrms_compare/report/analysis.py",
        ("tests/test_mutation_kills.py", "-k", "convergence_index"),
    ),
    "sweep_stats": Module(
        "ssrms_compare/study/sweep_stats.py",
        (  # test_sweep.py runs whole sweeps: minutes per mutant
            "tests/test_mutation_kills.py::test_fitness_mean_and_gap_to_the_grid_by_hand",
            "tests/test_mutation_kills.py::test_seed_statistics_are_order_statistics_by_hand",
            "tests/test_mutation_kills.py::test_seed_statistics_of_rows_without_status_and_single_seeds",
        ),
    ),
    "table2": Module(
        "ssrms_compare/report/table2.py",  # test_report.py builds a whole report: minutes
        (
            "tests/test_mutation_kills.py::test_table2_rows_are_the_papers_print_beside_the_measured",
            "tests/test_mutation_kills_table2.py",  # the equal-effort sentence
        ),
    ),
    "tasks": Module(
        "ssrms_compare/ik_han/tasks.py",
        (
            "tests/test_ik_han_tasks.py",
            "tests/test_mutation_kills.py",
            "tests/test_mutation_kills_tasks.py",
        ),
        jit=True,
    ),
    "fitness": Module(
        "ssrms_compare/ik_han/fitness.py",
        (
            "tests/test_independent.py::test_fitness_41_with_the_papers_weights_by_hand",
            "tests/test_mutation_kills_fitness.py",  # X2, the nearest score, joints at risk
        ),
        jit=True,
    ),
    "closed_form": Module(
        "ssrms_compare/ik_han/closed_form.py",
        (  # test_ik_han_geometry.py runs thousands of poses: minutes per mutant in pure Python
            "tests/test_mutation_kills_closed_form.py",
        ),
        jit=True,
    ),
}

#: The bounded subset CI runs (under a minute on a quiet machine): a fixed sample of the
#: mutants of the modules whose numbers every table shows (the error, the found rule).
CI_MODULES: tuple[str, ...] = ("poses", "guard")
CI_SAMPLE: int = 5

_JIT_DECORATOR = re.compile(r"^@jit(\(.*\))?\s*$", re.MULTILINE)


def _copy_repository(scratch: Path) -> None:
    """The tracked files (and the working tree's edits to them) in ``scratch``."""
    if scratch.exists():
        shutil.rmtree(scratch)
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.split(b"\0")
    for raw in files:
        if not raw:
            continue
        rel = Path(raw.decode())
        source = ROOT / rel
        if rel.parts[0] == "mutants" or not source.exists():
            continue
        target = scratch / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_symlink() and source.is_dir():
            shutil.copytree(source.resolve(), target)
        elif source.is_file():
            shutil.copy2(source, target)


def _configure(scratch: Path, module: Module) -> None:
    """The copy's ``[tool.mutmut]``: this module and its test files."""
    pyproject = scratch / "pyproject.toml"
    text = pyproject.read_text()
    text = text.split("\n[tool.mutmut]")[0].rstrip() + "\n"
    tests = ", ".join(
        json.dumps(t)
        for t in module.tests
        if not t.startswith("tests/") or (scratch / t.split("::")[0]).is_file()
    )
    text += (
        "\n[tool.mutmut]\n"
        'source_paths = ["ssrms_compare/"]\n'
        'also_copy = ["experiments/", "robots/"]\n'
        f'only_mutate = ["{module.path}"]\n'
        f"pytest_add_cli_args_test_selection = [{tests}]\n"
        'pytest_add_cli_args = ["-x", "-q", "-p", "no:cacheprovider", "-m", "not slow"]\n'
    )
    pyproject.write_text(text)
    if module.jit:
        path = scratch / module.path
        path.write_text(_JIT_DECORATOR.sub("", path.read_text()))


#: The statuses that count as killed (a timeout is a mutant the tests do not let through).
_KILLED = ("killed", "timeout", "caught by type check", "segfault")

_DIFFS = """
import json, sys
from mutmut.mutation.diff_apply import get_diff_for_mutant
print(json.dumps({name: get_diff_for_mutant(name) for name in sys.argv[1:]}))
"""


def _diffs(scratch: Path, env: dict[str, str], mutants: list[str]) -> dict[str, str]:
    """Each mutant's diff, in one process (``mutmut show`` reloads everything per mutant)."""
    if not mutants:
        return {}
    done = subprocess.run(
        [sys.executable, "-c", _DIFFS, *mutants], cwd=scratch, env=env, capture_output=True,
        text=True,
    )  # fmt: skip
    try:
        return json.loads(done.stdout.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        return {}


def _statuses(scratch: Path, module: Module) -> dict[str, str]:
    meta = scratch / "mutants" / (module.path + ".meta")
    if not meta.is_file():
        return {}
    codes = json.loads(meta.read_text())["exit_code_by_key"]
    from mutmut.__main__ import status_by_exit_code  # the tool's own reading of exit codes

    return {name: status_by_exit_code[code] for name, code in codes.items()}


def _pattern(module: Module, sample: int | None) -> list[str]:
    if sample is None:
        return []
    dotted = module.path.removesuffix(".py").replace("/", ".")
    endings = sorted({str(d) for d in range(0, 10, sample)})
    return [f"{dotted}.*__mutmut_*{e}" for e in endings]


def run_module(name: str, scratch_root: Path, sample: int | None, show: bool) -> tuple[int, int]:
    """Mutate one module; print and return (killed, tested)."""
    module = MODULES[name]
    scratch = scratch_root / name
    _copy_repository(scratch)
    _configure(scratch, module)
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)  # mutmut puts mutants/ first; never the worktree's package
    if module.jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    started = time.monotonic()
    command = ["mutmut", "run", "--max-children", "1", *_pattern(module, sample)]
    done = subprocess.run(command, cwd=scratch, env=env, capture_output=True, text=True)
    elapsed = time.monotonic() - started
    statuses = {k: v for k, v in _statuses(scratch, module).items() if v != "not checked"}
    if done.returncode != 0 and not statuses:
        print(f"{name}: mutmut failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
        return 0, 0
    killed = sum(v in _KILLED for v in statuses.values())
    tested = len(statuses)
    rate = 100.0 * killed / tested if tested else float("nan")
    print(f"{name:14s} {module.path:42s} {killed:4d}/{tested:<4d} killed {rate:5.1f} %  "
          f"({elapsed:.0f} s)")  # fmt: skip
    survivors = [m for m, v in sorted(statuses.items()) if v not in _KILLED]
    diffs = _diffs(scratch, env, survivors) if show else {}
    for mutant in survivors:
        print(f"    {statuses[mutant]}: {mutant}")
        for line in diffs.get(mutant, "").splitlines():
            if line.startswith(("-", "+")) and not line.startswith(("---", "+++")):
                print(f"        {line}")
    return killed, tested


def _changed_modules() -> list[str]:
    diff = subprocess.run(
        ["git", "diff", "--name-only", "main", "--"], cwd=ROOT, capture_output=True, text=True
    ).stdout.split()
    return [name for name, m in MODULES.items() if m.path in diff]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help=f"of {', '.join(MODULES)} (default: all)")
    parser.add_argument("--ci", action="store_true", help="the bounded CI subset")
    parser.add_argument("--changed", action="store_true", help="the modules changed vs main")
    parser.add_argument("--sample", type=int, default=None, help="every k-th mutant (k | 10)")
    parser.add_argument("--show", action="store_true", help="print each survivor's diff")
    parser.add_argument("--fail-under", type=float, default=0.0, help="percent killed")
    parser.add_argument("--scratch", type=Path, default=Path("/tmp/ssrms-mutation"))
    args = parser.parse_args(argv)
    if args.sample is not None and (args.sample < 1 or 10 % args.sample):
        parser.error(f"--sample must divide 10, got {args.sample}")
    names = list(args.modules)
    if args.ci:
        names, args.sample = list(CI_MODULES), args.sample or CI_SAMPLE
        args.fail_under = args.fail_under or 90.0
    elif args.changed:
        names = _changed_modules()
    elif not names:
        names = list(MODULES)
    unknown = [n for n in names if n not in MODULES]
    if unknown:
        parser.error(f"unknown module {unknown[0]!r}; one of {', '.join(MODULES)}")
    if shutil.which("mutmut") is None:
        print("mutation testing needs mutmut: pip install 'mutmut>=3.3'")
        return 2
    failed = []
    for name in names:
        killed, tested = run_module(name, args.scratch, args.sample, args.show)
        if tested == 0 or 100.0 * killed / tested < args.fail_under:
            failed.append(name)
    if failed:
        print(f"below {args.fail_under:g} % killed (or not run): {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
