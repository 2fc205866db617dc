"""Where experiment configs and sweep specs live, and how a name finds one.

The configs shipped as package data (``ssrms_compare/experiments/``) and ``./experiments`` of the
working directory, which comes first; ``free_motion`` and ``quick/free_motion`` name configs,
``sweeps/seeds`` (or ``seeds`` for the ``sweep`` command) a sweep spec.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "SHIPPED_EXPERIMENTS",
    "configs_in",
    "default_run_dir",
    "default_sweep_dir",
    "describe",
    "experiment_dirs",
    "experiment_name",
    "find_experiment",
    "find_sweep_spec",
    "sweep_specs_in",
]

#: The experiment configs shipped with the package (``ssrms_compare/experiments/``, package data).
SHIPPED_EXPERIMENTS: Path = Path(__file__).resolve().parents[1] / "experiments"


def experiment_dirs() -> list[Path]:
    """Where experiment configs are looked up: ``./experiments``, then the shipped ones."""
    candidates = [Path.cwd() / "experiments", SHIPPED_EXPERIMENTS]
    found: list[Path] = []
    for candidate in candidates:
        if candidate.is_dir() and all(candidate.resolve() != f.resolve() for f in found):
            found.append(candidate)
    return found


def configs_in(directory: Path) -> list[Path]:
    """The configs of an experiments directory: ``*.toml``, then ``quick/*.toml``."""
    return sorted(directory.glob("*.toml")) + sorted(directory.glob("quick/*.toml"))


def experiment_name(path: Path, directory: Path) -> str:
    """``quick/free_motion`` for ``<directory>/quick/free_motion.toml``."""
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
        {experiment_name(p, d) for d in experiment_dirs() for p in configs_in(d)},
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


def default_sweep_dir(spec_path: Path) -> Path:
    """``runs/sweeps/<spec>``; ``runs/sweeps/quick/<spec>`` for a spec of ``sweeps/quick``."""
    if spec_path.resolve().parent.name == "quick":
        return Path("runs") / "sweeps" / "quick" / spec_path.stem
    return Path("runs") / "sweeps" / spec_path.stem


def sweep_specs_in(directory: Path) -> list[Path]:
    """The sweep specs of an experiments directory: ``sweeps/*.toml``, then ``sweeps/quick/``."""
    return sorted((directory / "sweeps").glob("*.toml")) + sorted(
        (directory / "sweeps").glob("quick/*.toml")
    )


def describe(path: Path, table: str = "experiment") -> str:
    """The ``description`` of a config's ``[experiment]`` (or a spec's ``[sweep]``) table.

    ``(malformed TOML)`` when the file cannot be read.
    """
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return "(malformed TOML)"
    section = data.get(table, {})
    return str(section.get("description", "")) if isinstance(section, dict) else ""


def find_sweep_spec(name_or_path: str) -> Path:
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
