"""Sweep specs: a TOML file naming base experiments, methods, seeds and a grid of overrides.

A spec (format in ``docs/sweeps.md``)::

    [sweep]
    description = "PSO size on the paper's two cases"
    base = ["free_motion", "dynamic_obstacles"]   # one name or path, or a list: one more axis
    methods = ["ik-han", "ik-han-grid"]           # default: the base's own methods
    seeds = 3                                     # 0, 1, 2; or a list of seeds [0, 7, 9]

    [grid]                                        # the cartesian product of these
    "options.ik-han.particles" = [5, 10, 15, 25]
    "options.ik-han.iterations" = [5, 10, 15, 25]

    [zip]                                         # these vary together: one axis
    "options.ik-han.weights" = [[0.09, 0.89, 0.01, 0.009], [0.09, 0.089, 0.01, 0.009]]
    "options.ik-han-grid.weights" = [[0.09, 0.89, 0.01, 0.009], [0.09, 0.089, 0.01, 0.009]]
    label = ["paper", "lambda2 x 0.1"]            # optional: a name per zip row

An override key is a dotted path into the experiment config's TOML dict, with ``[i]`` for an
element of an array of tables (``trajectory.segments[0].end_s``, ``obstacles[1].radius_m``).
Missing tables on the way are created (``options.rbf-nn.centers`` on a base without
``[options.rbf-nn]``); whether the key exists and the value is right is then decided by the
config validation itself (:func:`ssrms_compare.experiment.parsing.parse_config`), so a sweep
accepts exactly what a config accepts. Every error is one :class:`ConfigError` line naming
the spec file, the key and the value.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ssrms_compare.errors import ConfigError, InvalidInputError
from ssrms_compare.experiment.parsing import parse_config, read_toml
from ssrms_compare.experiment.schema import ExperimentConfig

__all__ = [
    "SPEC_KEYS",
    "BaseExperiment",
    "Point",
    "SweepSpec",
    "apply_override",
    "count_runs",
    "expand_points",
    "load_spec",
    "parse_spec",
    "resolve_point",
]

#: Keys of the ``[sweep]`` table.
SPEC_KEYS: tuple[str, ...] = ("description", "base", "methods", "seeds")
#: Override keys a sweep sets itself (``methods``, ``seeds``), never through the grid.
_RESERVED = ("experiment.seed", "experiment.methods")
_SEGMENT = re.compile(r"^([^.\[\]]+)((?:\[\d+\])*)$")


@dataclass(frozen=True)
class BaseExperiment:
    """A base experiment of a sweep.

    Attributes:
        name: As written in the spec (``free_motion``, ``quick/free_motion`` or a path).
        path: The config file it resolves to.
        data: Its parsed TOML (never modified).
    """

    name: str
    path: Path
    data: dict[str, Any]


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec.

    Attributes:
        name: The spec's file stem.
        path: The spec file (as given).
        description: One line.
        bases: The base experiments (more than one is one more axis of the grid).
        methods: The methods of every run (``None``: the base's own).
        seeds: The seeds; every point runs once per seed.
        grid: ``(key, values)`` of every grid axis, in spec order.
        zip: ``(key, values)`` of the zip group (all of one length), in spec order.
        labels: A name per zip row (``None`` without a ``label`` key).
        raw: The spec's TOML (for the manifest).
    """

    name: str
    path: str
    description: str
    bases: tuple[BaseExperiment, ...]
    methods: tuple[str, ...] | None
    seeds: tuple[int, ...]
    grid: tuple[tuple[str, tuple[Any, ...]], ...]
    zip: tuple[tuple[str, tuple[Any, ...]], ...]
    labels: tuple[str, ...] | None
    raw: dict[str, Any]

    @property
    def n_runs(self) -> int:
        """Runs of the sweep (points x seeds), from the grid's shape alone."""
        return count_runs(len(self.bases), self.grid, self.zip, len(self.seeds))

    @property
    def override_keys(self) -> tuple[str, ...]:
        """Every override key: the grid's, then the zip group's."""
        return tuple(key for key, _ in self.grid) + tuple(key for key, _ in self.zip)


@dataclass(frozen=True)
class Point:
    """One point of the sweep (all seeds of it share it).

    Attributes:
        base: The base experiment.
        overrides: ``(key, value)`` in :attr:`SweepSpec.override_keys` order.
        label: The zip row's label, if any.
    """

    base: BaseExperiment
    overrides: tuple[tuple[str, Any], ...]
    label: str | None = None


def count_runs(
    n_bases: int,
    grid: tuple[tuple[str, tuple[Any, ...]], ...],
    zipped: tuple[tuple[str, tuple[Any, ...]], ...],
    n_seeds: int,
) -> int:
    """Runs of a sweep from its shape: bases x every grid axis x zip rows x seeds."""
    n_rows = len(zipped[0][1]) if zipped else 1
    return n_bases * math.prod(len(values) for _, values in grid) * n_rows * n_seeds


def too_many_runs(where: str, n_runs: int, n_seeds: int, limit: int) -> InvalidInputError:
    """The error of a sweep of more than ``limit`` runs without ``--yes``."""
    return InvalidInputError(
        f"{where}: the sweep has {n_runs} runs ({n_runs // max(n_seeds, 1)} points x {n_seeds} "
        f"seeds), more than {limit}: pass --yes"
    )


def _shown(value: Any) -> str:
    """A value as one short line of TOML-like text."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return json.dumps(value)


# ---------------------------------------------------------------------- overrides
def _path(key: str) -> list[str | int]:
    """``"a.b[2].c"`` -> ``["a", "b", 2, "c"]``; :class:`ValueError` on a malformed key."""
    steps: list[str | int] = []
    for part in key.split("."):
        match = _SEGMENT.match(part)
        if match is None:
            raise ValueError("is not a dotted key (name.name[index].name)")
        steps.append(match.group(1))
        steps.extend(int(i) for i in re.findall(r"\[(\d+)\]", match.group(2)))
    return steps


def apply_override(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``key`` (dotted, ``[i]`` for array elements) to ``value`` in a config's TOML dict.

    Missing tables on the way are created; an index must exist.

    Raises:
        ValueError: a malformed key, an index into something that is not an array (or out of
            range), a table key into something that is not a table.
    """
    steps = _path(key)
    node: Any = data
    for depth, step in enumerate(steps[:-1]):
        here = ".".join(str(s) for s in steps[:depth]) or "the top level"
        if isinstance(step, int):
            if not isinstance(node, list) or step >= len(node):
                raise ValueError(f"has no element [{step}] at {here}")
            node = node[step]
        else:
            if not isinstance(node, dict):
                raise ValueError(f"cannot go into {step!r}: {here} is not a table")
            node = node.setdefault(step, {})
    last = steps[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ValueError(f"has no element [{last}]")
        node[last] = copy.deepcopy(value)
    else:
        if not isinstance(node, dict):
            raise ValueError(f"cannot set {last!r}: its parent is not a table")
        node[last] = copy.deepcopy(value)


def resolve_point(
    point: Point, methods: tuple[str, ...] | None, seed: int
) -> tuple[dict[str, Any], ExperimentConfig]:
    """The TOML dict and the validated config of one point at one seed.

    Raises:
        ConfigError: the config rejects the overrides (the message names the base file).
        ValueError: an override key that cannot be applied (:func:`apply_override`).
    """
    data = copy.deepcopy(point.base.data)
    for key, value in point.overrides:
        apply_override(data, key, value)
    experiment = data.setdefault("experiment", {})
    if not isinstance(experiment, dict):
        raise ConfigError(f"{point.base.path}: key 'experiment' must be a table")
    experiment["seed"] = seed
    if methods is not None:
        experiment["methods"] = list(methods)
    return data, parse_config(data, str(point.base.path), point.base.path.stem)


# ---------------------------------------------------------------------- reading
def _base(name: Any, where: str, spec_dir: Path) -> BaseExperiment:
    from ssrms_compare.experiment.catalog import find_experiment

    if not isinstance(name, str) or not name:
        raise ConfigError(
            f"{where}: key 'sweep.base' must be an experiment name or path, or a list of "
            f"them, got {_shown(name)}"
        )
    beside = spec_dir / name
    try:
        path = beside if name.endswith(".toml") and beside.is_file() else find_experiment(name)
    except InvalidInputError as exc:
        raise ConfigError(f"{where}: key 'sweep.base' = {_shown(name)}: {exc}") from None
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{where}: key 'sweep.base' = {_shown(name)}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: key 'sweep.base' = {_shown(name)}: {path}: {exc}") from None
    return BaseExperiment(name=name, path=path, data=data)


def _seeds(value: Any, where: str) -> tuple[int, ...]:
    def integer(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0

    if integer(value) and value >= 1:
        return tuple(range(value))
    listed = isinstance(value, list) and value and all(integer(v) for v in value)
    if listed and len(set(value)) == len(value):
        return tuple(value)
    raise ConfigError(
        f"{where}: key 'sweep.seeds' must be a count >= 1 or a non-empty list of distinct "
        f"integers >= 0, got {_shown(value)}"
    )


def _methods(value: Any, where: str) -> tuple[str, ...] | None:
    from ssrms_compare.methods import get_method_class

    if value is None:
        return None
    ok = isinstance(value, list) and value and all(isinstance(v, str) for v in value)
    if not ok or len(set(value)) != len(value):
        raise ConfigError(
            f"{where}: key 'sweep.methods' must be a non-empty list of distinct method names, "
            f"got {_shown(value)}"
        )
    for name in value:
        try:
            get_method_class(name)
        except Exception as exc:  # UnknownMethodError, with the known names
            raise ConfigError(f"{where}: key 'sweep.methods' = {_shown(name)}: {exc}") from None
    return tuple(value)


def _axes(table: Any, section: str, where: str) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    if table is None:
        return ()
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: key '{section}' must be a table, got {_shown(table)}")
    axes = []
    for key, values in table.items():
        label = f'{section}."{key}"'
        if section == "zip" and key == "label":
            continue
        if not isinstance(values, list) or not values:
            raise ConfigError(
                f"{where}: key '{label}' must be a non-empty list of values, got {_shown(values)}"
            )
        if key in _RESERVED:
            raise ConfigError(
                f"{where}: key '{label}' is set by the sweep itself: use 'sweep."
                f"{key.split('.')[1] + ('s' if key.endswith('seed') else '')}'"
            )
        try:
            _path(key)
        except ValueError as exc:
            raise ConfigError(f"{where}: key '{label}' {exc}") from None
        axes.append((key, tuple(values)))
    return tuple(axes)


def parse_spec(
    data: dict[str, Any], where: str, stem: str, spec_dir: Path, max_runs: int | None = None
) -> SweepSpec:
    """Validate a spec given as its TOML dict, every override against every base.

    The runs are counted from the grid's shape first: over ``max_runs`` is refused before any
    base is read or any point is expanded or validated.

    Args:
        data: The parsed TOML.
        where: The spec file (named in errors).
        stem: The spec's name.
        spec_dir: Where a base given as a relative ``.toml`` path is looked up first.
        max_runs: Refuse a spec of more runs (``None``: no limit).

    Raises:
        ConfigError: one line naming the spec file, the key and the value.
        InvalidInputError: more than ``max_runs`` runs.
    """
    unknown = sorted(set(data) - {"sweep", "grid", "zip"})
    if unknown:
        raise ConfigError(
            f"{where}: unknown key '{unknown[0]}' (valid keys at the top level: grid, sweep, zip)"
        )
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise ConfigError(f"{where}: key 'sweep' is missing or not a table")
    unknown = sorted(set(sweep) - set(SPEC_KEYS))
    if unknown:
        raise ConfigError(
            f"{where}: unknown key 'sweep.{unknown[0]}' (valid keys in [sweep]: "
            f"{', '.join(SPEC_KEYS)})"
        )
    if "base" not in sweep:
        raise ConfigError(f"{where}: key 'sweep.base' is missing")
    description = sweep.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"{where}: key 'sweep.description' must be a string")
    names = sweep["base"] if isinstance(sweep["base"], list) else [sweep["base"]]
    if not names or len(set(map(str, names))) != len(names):
        raise ConfigError(
            f"{where}: key 'sweep.base' must name distinct experiments, got {_shown(names)}"
        )
    seeds = _seeds(sweep.get("seeds", 1), where)
    grid = _axes(data.get("grid"), "grid", where)
    zipped = _axes(data.get("zip"), "zip", where)
    if max_runs is not None:  # count first: a huge grid is refused before it is expanded
        n_runs = count_runs(len(names), grid, zipped, len(seeds))
        if n_runs > max_runs:
            raise too_many_runs(where, n_runs, len(seeds), max_runs)
    bases = tuple(_base(name, where, spec_dir) for name in names)
    methods = _methods(sweep.get("methods"), where)
    labels = None
    if isinstance(data.get("zip"), dict) and "label" in data["zip"]:
        labels = data["zip"]["label"]
        if not isinstance(labels, list) or not all(isinstance(v, str) for v in labels):
            raise ConfigError(
                f"{where}: key 'zip.label' must be a list of strings, got {_shown(labels)}"
            )
        labels = tuple(labels)
    lengths = {len(values) for _, values in zipped} | ({len(labels)} if labels else set())
    if len(lengths) > 1:
        shown = ", ".join(f"{key}: {len(values)}" for key, values in zipped)
        raise ConfigError(f"{where}: key 'zip' lists must have one length, got {shown}")
    if labels and not zipped:
        raise ConfigError(f"{where}: key 'zip.label' names rows of an empty zip group")
    spec = SweepSpec(
        name=stem,
        path=where,
        description=description,
        bases=bases,
        methods=methods,
        seeds=seeds,
        grid=grid,
        zip=zipped,
        labels=labels,
        raw=data,
    )
    _check_values(spec)
    return spec


def _strip(message: str, base: BaseExperiment) -> str:
    prefix = f"{base.path}: "
    return message[len(prefix) :] if message.startswith(prefix) else message


def _check_values(spec: SweepSpec) -> None:
    """Every override value alone on every base (a precise message), then every point."""
    where = spec.path
    seed = spec.seeds[0]
    for section, axes in (("grid", spec.grid), ("zip", spec.zip)):
        for key, values in axes:
            for value in values:
                for base in spec.bases:
                    try:
                        resolve_point(Point(base, ((key, value),)), spec.methods, seed)
                    except (ConfigError, ValueError) as exc:
                        raise ConfigError(
                            f"{where}: key '{section}.\"{key}\"' = {_shown(value)}: "
                            f"base {base.name!r}: {_strip(str(exc), base)}"
                        ) from None
    for point in expand_points(spec):
        try:
            resolve_point(point, spec.methods, seed)
        except (ConfigError, ValueError) as exc:
            shown = ", ".join(f"{k} = {_shown(v)}" for k, v in point.overrides)
            raise ConfigError(
                f"{where}: the point {shown} of base {point.base.name!r}: "
                f"{_strip(str(exc), point.base)}"
            ) from None


def expand_points(spec: SweepSpec) -> list[Point]:
    """Every point: bases x grid axes (cartesian, in spec order) x zip rows."""
    grid_values = [values for _, values in spec.grid]
    grid_keys = [key for key, _ in spec.grid]
    zip_keys = [key for key, _ in spec.zip]
    n_rows = len(spec.zip[0][1]) if spec.zip else 1
    points = []
    for base in spec.bases:
        for combo in itertools.product(*grid_values):
            for row in range(n_rows):
                overrides = list(zip(grid_keys, combo, strict=True))
                overrides += [(key, spec.zip[i][1][row]) for i, key in enumerate(zip_keys)]
                label = spec.labels[row] if spec.labels else None
                points.append(Point(base, tuple(overrides), label))
    return points


def load_spec(path: str | Path, max_runs: int | None = None) -> SweepSpec:
    """Read and validate a sweep spec (TOML); see the module docstring.

    Args:
        path: The spec file.
        max_runs: Refuse a spec of more runs, counted before anything is validated.

    Raises:
        ConfigError: a missing or malformed file, an unknown key, an override the config
            rejects; one line naming the file, the key and the value.
        InvalidInputError: more than ``max_runs`` runs.
    """
    file = Path(path)
    where = str(path)
    data = read_toml(file, "sweep spec")
    return parse_spec(data, where, file.stem, file.resolve().parent, max_runs)
