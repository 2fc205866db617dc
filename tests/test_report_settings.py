"""The report's settings table: every method's effective options, from a real run's manifest."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rundir_fixture import write_tiny_run

from ssrms_compare.experiment import run_experiment
from ssrms_compare.methods.han import IkHanOptions
from ssrms_compare.report import write_report
from ssrms_compare.report.sections_settings import format_option, option_group, settings_table
from ssrms_compare.rundir.read import load_run

SMOKE = Path(__file__).resolve().parents[1] / "experiments" / "smoke.toml"


@pytest.mark.slow
def test_a_config_with_particles_10_gives_a_report_that_says_so(tmp_path):
    text = SMOKE.read_text().replace('methods = "all"', 'methods = ["ik-han", "dls"]')
    text = text.replace("end_s = 3.5", "end_s = 0.5").replace("end_s = 5.0", "end_s = 0.8")
    text += "\n[options.ik-han]\nparticles = 10\nweights = [0.2, 0.7, 0.05, 0.05]\n"
    text += "\n[options.dls]\ndamping = 0.003\n"
    config = tmp_path / "ten.toml"
    config.write_text(text)
    run = load_run(run_experiment(config, tmp_path / "run"))
    table = settings_table(run, "ten")
    settings = table.to_markdown()
    rows = [line for line in settings.splitlines() if line.startswith("| ik-han | swarm |")]
    assert (
        len(rows) == 1
        and "particles = 10;" in rows[0]
        and f"iterations = {IkHanOptions().iterations};" in rows[0]
    )
    assert "| ik-han | weights | weights = [0.2, 0.7, 0.05, 0.05] |" in settings
    assert "| dls | solver | damping = 0.003;" in settings
    assert "seed 0" in table.notes[0]


@pytest.mark.slow
def test_the_report_shows_each_case_settings_table(tmp_path):
    run = write_tiny_run(tmp_path / "dyn", n_steps=12)
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["method_options"]["ik-han"] = {"particles": 10, "iterations": 14}
    (run / "manifest.json").write_text(json.dumps(manifest))
    report = write_report([run], tmp_path / "report").read_text()
    settings = (tmp_path / "report" / "dynamic_obstacles_settings.md").read_text()
    title, *body = settings.strip().splitlines()
    assert "### Settings" in report and title in report  # the report's title adds the files
    assert "\n".join(body) in report
    assert "| ik-han | swarm | particles = 10; iterations = 14 |" in settings
    assert "| dls |  | defaults (none recorded) |" in settings.replace("–", "")


@pytest.mark.parametrize(
    ("name", "group"),
    [
        ("particles", "swarm"),
        ("iterations", "swarm"),
        ("max_iterations", "solver"),
        ("tasks", "tasks"),
        ("position_weight", "weights"),
        ("posture_cost", "weights"),
        ("position_tolerance_m", "tolerances"),
        ("safety_margin_m", "safety"),
        ("seed", "seed"),
        ("centres", "other"),
    ],
)
def test_options_are_grouped_by_name(name, group):
    assert option_group(name) == group


def test_option_values_print_as_toml_would():
    assert format_option([0.09, 0.89]) == "[0.09, 0.89]"
    assert format_option(True) == "true"
    assert format_option(None) == "none"
    assert format_option(["X1", "X3"]) == "[X1, X3]"
    assert format_option(1e-10) == "1e-10"
