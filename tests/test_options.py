"""Method options: one typed dataclass per method, every value checked once, errors naming it.

Every declared option of every registered method is tried with a non-finite value (a number
option) and a value just outside its declared range: each is refused by ``make_method``'s
path (:func:`build_options`) with an :class:`InvalidInputError` naming the option, by a
config with one line naming file and key, and by the command line with exit 2.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path

import pytest

from ssrms_compare.cli import main
from ssrms_compare.errors import ConfigError, InvalidInputError, UnknownOptionError
from ssrms_compare.experiment.parsing import load_config
from ssrms_compare.experiment.plan import plan_experiment
from ssrms_compare.methods import get_method_class, method_names
from ssrms_compare.methods.base import build_options
from ssrms_compare.model.options import MethodOptions, Range, above, at_least, option, within

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.toml"


def _declared() -> list[tuple[str, str, typing.Any, Range | None]]:
    """``(method, option, type hint, range)`` of every option of every registered method."""
    rows = []
    for name in method_names():
        cls = get_method_class(name).Options
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            rows.append((name, f.name, hints[f.name], f.metadata.get("valid")))
    return rows


DECLARED = _declared()
NUMBERS = [(m, o) for m, o, hint, _ in DECLARED if hint in (float, float | None)]
TUPLES = [
    (m, o)
    for m, o, hint, _ in DECLARED
    if typing.get_origin(hint) is tuple and typing.get_args(hint)[:1] == (float,)
]
RANGED = [(m, o, hint, r) for m, o, hint, r in DECLARED if r is not None]


def test_every_method_declares_typed_options():
    for name in method_names():
        assert issubclass(get_method_class(name).Options, MethodOptions), name
    assert len(NUMBERS) > 40 and len(RANGED) > 60 and len(TUPLES) >= 3  # there to be tried


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(("method", "name"), NUMBERS)
def test_non_finite_numbers_are_refused_naming_the_option(method, name, bad):
    cls = get_method_class(method).Options
    with pytest.raises(InvalidInputError, match=rf"^{method}: option '{name}' must be a finite"):
        build_options(cls, {name: bad}, method)
    with pytest.raises(InvalidInputError, match=f"option '{name}'"):
        cls(**{name: bad})  # building it in code runs the same check


@pytest.mark.parametrize(("method", "name"), TUPLES)
def test_non_finite_list_entries_are_refused(method, name):
    cls = get_method_class(method).Options
    default = getattr(cls(), name)
    with pytest.raises(InvalidInputError, match=f"option '{name}' must be a list of"):
        build_options(cls, {name: [math.nan, *default[1:]]}, method)


def _outside(valid: Range, integer: bool) -> list[float]:
    step = 1 if integer else 1e-9
    values = []
    if valid.low is not None:
        values.append(valid.low if valid.low_open else valid.low - step)
    if valid.high is not None:
        values.append(valid.high if valid.high_open else valid.high + step)
    return values


def _inside(valid: Range, integer: bool) -> float:
    step = 1 if integer else 1e-9
    if valid.low is not None:
        return valid.low + step if valid.low_open else valid.low
    assert valid.high is not None
    return valid.high - step if valid.high_open else valid.high


@pytest.mark.parametrize(("method", "name", "hint", "valid"), RANGED)
def test_every_declared_range_is_enforced_at_its_bounds(method, name, hint, valid):
    cls = get_method_class(method).Options
    integer = hint is int or int in typing.get_args(hint)
    default = getattr(cls(), name)
    length = len(default) if isinstance(default, tuple) else 0
    for value in _outside(valid, integer):
        given = [value] * length if length else value
        with pytest.raises(InvalidInputError, match=f"^{method}: option '{name}' must be"):
            build_options(cls, {name: given}, method)
    inside = _inside(valid, integer)
    try:
        built = build_options(cls, {name: [inside] * length if length else inside}, method)
    except InvalidInputError as exc:
        assert exc.option is None  # a rule between options (qp: margin < influence distance)
        return
    assert getattr(built, name) == (tuple([inside] * length) if length else inside)


def test_the_range_words():
    assert (str(above(0)), str(at_least(1)), str(within(0, 1, "(]"))) == (
        "> 0",
        ">= 1",
        "in (0, 1]",
    )
    assert 1.0 in within(0, 1, "(]") and 0.0 not in within(0, 1, "(]")


def test_wrong_types_and_unknown_names_name_the_option():
    with pytest.raises(UnknownOptionError, match=r"^dls: option 'max_iterations' must be an int"):
        build_options(get_method_class("dls").Options, {"max_iterations": 2.5}, "dls")
    with pytest.raises(UnknownOptionError, match=r"^dls: unknown option\(s\) \['dampng'\]"):
        build_options(get_method_class("dls").Options, {"dampng": 1.0}, "dls")
    built = build_options(get_method_class("dls").Options, {"damping": 1}, "dls")
    assert built.damping == 1.0 and isinstance(built.damping, float)  # int -> float


def test_a_plain_dataclass_gets_the_same_field_checks():
    @dataclasses.dataclass(frozen=True)
    class Plain:
        gain: float = 1.0

    with pytest.raises(InvalidInputError, match="option 'gain' must be a finite number"):
        build_options(Plain, {"gain": math.inf}, "plain")


def test_subclass_rules_between_fields():
    @dataclasses.dataclass(frozen=True)
    class Pair(MethodOptions):
        low: float = option(0.0, at_least(0))
        high: float = option(1.0, at_least(0))

        def check(self) -> None:
            if not self.low < self.high:
                raise ValueError("need low < high")

    with pytest.raises(InvalidInputError, match="^need low < high$"):
        Pair(low=2.0)
    assert Pair(low=0.5).low == 0.5


def _config(tmp_path: Path, table: str) -> Path:
    path = tmp_path / "case.toml"
    path.write_text(SMOKE.read_text().replace("[start]", f"{table}\n[start]", 1))
    return path


def test_the_plan_and_the_manifest_carry_the_parsed_options(tmp_path):
    path = _config(tmp_path, "[options.dls]\ndamping = 1e-6\nstep_iterations = 3")
    config = load_config(path)
    table = config.method_options["dls"]
    assert table.given == ("damping", "step_iterations")
    plan = plan_experiment(config, methods=["dls"])
    (job,) = plan.tasks
    assert job.options is table.options  # built once, carried as it is
    assert plan.method_options["dls"] == dataclasses.asdict(table.options)
    assert plan.method_options["dls"]["damping"] == 1e-6


def test_shared_options_fill_only_what_the_table_does_not_set(tmp_path):
    path = _config(tmp_path, "[options.ik-han]\nseed = 4\n\n[safety]\nsafety_margin_m = 0.07")
    config = load_config(path)
    options = config.options_for("ik-han")
    assert (options.seed, options.safety_margin_m) == (4, 0.07)
    assert config.replace(seed=9).options_for("ik-han").seed == 4
    assert config.replace(seed=9).options_for("jpi") == config.options_for("jpi")  # no seed
    assert config.replace(seed=9).options_for("rbf-nn").seed == 9


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ("[options.dls]\ndamping = nan", "options.dls.damping"),
        ("[options.dls]\ndamping = inf", "options.dls.damping"),
        ("[options.jpi]\nkp_per_s = inf", "options.jpi.kp_per_s"),
        ("[options.ik-han]\nparticles = 0", "options.ik-han.particles"),
    ],
)
def test_the_command_line_refuses_with_exit_2_and_one_line(capsys, tmp_path, table, key):
    path = _config(tmp_path, table)
    with pytest.raises(ConfigError, match=f"^{path}: key '{key}' must be"):
        load_config(path)
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    _, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1 and f"key '{key}' must be" in err
    assert not (tmp_path / "out").exists()
