"""The complexity study: formulas, fits, synthetic chains, the study itself and its verdicts."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from ssrms_compare import InvalidInputError, method_names
from ssrms_compare.study import (
    ComplexityResults,
    ComplexitySettings,
    agreement_sentences,
    fit_loglog,
    flops_eq59,
    flops_eq60,
    flops_eq61,
    load_complexity,
    run_complexity_study,
    synthetic_chain,
)
from ssrms_compare.study.complexity import HAN_COUNT_COLUMNS
from ssrms_compare.study.formulas import fit_overhead
from ssrms_compare.study.split import SPLIT_CATEGORIES


def test_flop_counts_are_the_papers_formulas():
    # eq. (61) at n = 7, m = 6: 3*6*49 + 343 + 1.5*36*7 - 0.5*6*7 = 882 + 343 + 378 - 21.
    assert flops_eq61(7) == pytest.approx(1582.0)
    assert flops_eq61(50, n_j=2.0) == pytest.approx(2 * (18 * 2500 + 125000 + 54 * 50 - 150))
    assert flops_eq60(7) == pytest.approx(7 + 2 * 49)
    assert flops_eq59(15, 15) == pytest.approx(3 + 3 * math.log(3) + 225)
    np.testing.assert_allclose(flops_eq60(np.array([7, 10])), [105.0, 210.0])


def test_loglog_fit_recovers_a_power_law():
    x = np.array([7, 10, 14, 20, 28, 40, 50], dtype=float)
    fit = fit_loglog(x, 3.0 * x**1.7)
    assert fit.slope == pytest.approx(1.7, abs=1e-12)
    assert fit.slope_upper == pytest.approx(1.7, abs=1e-12)
    assert math.exp(fit.intercept) == pytest.approx(3.0, rel=1e-12)
    # eq. (61) is not a pure power over 7..50: its local slope rises toward 3.
    local = fit_loglog(x, flops_eq61(x))
    assert 2.0 < local.slope < local.slope_upper < 3.0
    with pytest.raises(InvalidInputError, match="two distinct x > 0"):
        fit_loglog([5.0, 5.0], [1.0, 2.0])


def _fk_by_hand(n, q, reach_m=3.5):
    """Product of the chain's transforms, written from the chain's definition."""

    def rot(axis, angle):
        c, s = math.cos(angle), math.sin(angle)
        if axis == 2:
            return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        if axis == 1:
            return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])

    link = reach_m / n
    T = np.eye(4)
    for i in range(n):
        step = np.eye(4)
        step[:3, 3] = [0.1 * link * (i % 2), 0.0, link if i else 0.1]
        joint = np.eye(4)
        joint[:3, :3] = rot((2, 1, 0)[i % 3], q[i])
        T = T @ step @ joint
    tool = np.eye(4)
    tool[2, 3] = link
    return T @ tool


@pytest.mark.parametrize("n", [7, 20, 50])
def test_synthetic_chain_kinematics_match_a_hand_written_product(n):
    robot = synthetic_chain(n)
    assert robot.nq == n and robot.tool_frame == "tool"
    rng = np.random.default_rng(n)
    for _ in range(5):
        q = rng.uniform(-2, 2, n)
        np.testing.assert_allclose(robot.fk(q).homogeneous, _fk_by_hand(n, q), atol=1e-12)
    q = rng.uniform(-1, 1, n)
    J = robot.jacobian(q)
    assert np.linalg.matrix_rank(J) == 6
    np.testing.assert_allclose(robot.upper_rad, math.radians(270.0))
    # Jacobian against finite differences of FK (linear part).
    eps = 1e-7
    for j in (0, n // 2, n - 1):
        dq = np.zeros(n)
        dq[j] = eps
        fd = (robot.fk(q + dq).translation - robot.fk(q - dq).translation) / (2 * eps)
        np.testing.assert_allclose(J[:3, j], fd, atol=1e-6)
    with pytest.raises(InvalidInputError, match=">= 2 joints"):
        synthetic_chain(1)


def test_the_study_measures_what_is_registered_and_notes_the_rest(tmp_path):
    settings = ComplexitySettings(
        particles=(5, 10),
        iterations=(5, 10),
        dof_methods=("dls", "no-such-method"),
        dofs=(7, 14),
        split_steps=5,
        timed_steps=6,
        warmup_steps=1,
        min_timed_steps=3,
    )
    out = run_complexity_study(tmp_path / "cx", settings)
    results = load_complexity(out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["mode"] == "complexity" and manifest["machine"]["cores"] >= 1
    assert "no-such-method: not registered in this installation, skipped" in results.notes
    # The step split: every method in both implementations (ik-han compiled only), the parts
    # adding up to the step, the method's own kind of work present.
    split = {(r["method"], r["variant"]): r for r in results.split}
    expected = {("ik-han", "compiled")} if "ik-han" in method_names() else set()
    for method in ("jpi", "dls", "ik-clo", "qp"):
        expected |= {(method, "numpy"), (method, "compiled")}
    assert set(split) == expected
    for (method, _), row in split.items():
        parts = sum(row[f"{c}_mean_s"] for c in SPLIT_CATEGORIES)
        assert parts == pytest.approx(row["step_time_mean_s"], rel=1e-9)
        assert row["search_mean_s" if method == "ik-han" else "linalg_mean_s"] > 0.0
        assert (row["collision_mean_s"] > 0.0) == (method == "qp")
        assert (row["kinematics_mean_s"] > 0.0) == (method != "ik-han")
    rows = list(csv.DictReader((out / "dof.csv").open()))
    assert [(r["method"], r["dof"]) for r in rows] == [("dls", "7"), ("dls", "14")]
    for row in rows:
        assert 3 <= int(row["n_steps"]) <= 6
        assert float(row["step_time_p25_s"]) <= float(row["step_time_median_s"])
        assert float(row["step_time_median_s"]) <= float(row["step_time_p75_s"])
        assert float(row["found_rate"]) == 1.0  # dls tracks the 2 cm circle
        assert float(row["pos_err_median_m"]) < 1e-9
        assert float(row["flops_eq61"]) == pytest.approx(float(flops_eq61(int(row["dof"]))))
    if "ik-han" in method_names():
        assert {(int(r["particles"]), int(r["iterations"])) for r in results.swarm} == {
            (5, 5),
            (5, 10),
            (10, 5),
            (10, 10),
        }
        # IK-HAN's operations, counted by the study for every swarm point (han_counts.csv)
        counts = list(csv.DictReader((out / "han_counts.csv").open()))
        assert list(counts[0]) == list(HAN_COUNT_COLUMNS)
        assert [(int(r["particles"]), int(r["iterations"])) for r in counts] == [
            (int(r["particles"]), int(r["iterations"])) for r in results.swarm
        ]
        for row in counts:
            particles, iterations = int(row["particles"]), int(row["iterations"])
            assert int(row["evaluations"]) == particles * (1 + iterations)  # the kernel's count
            assert 1 <= int(row["evaluations_counted"]) - int(row["evaluations"]) <= 3
            parts = float(row["closed_form_per_evaluation"]) + float(row["fitness_per_evaluation"])
            assert parts == pytest.approx(float(row["ops_per_evaluation"]))
            assert float(row["max_joint_difference_rad"]) < 1e-12  # the compiled step's joints
            assert results.han_count(particles, iterations)["step_ops"] == int(row["step_ops"])
    else:
        assert results.swarm == ()
        assert "ik-han: not registered in this installation, skipped" in results.notes
        assert results.han_counts == ()
    sentence = agreement_sentences(results)["dls"]
    assert sentence.startswith("dls: the paper makes no O() claim for it")


def _results(method, n, times, swarm=()):
    dof = tuple(
        {"method": method, "dof": float(k), "step_time_median_s": t}
        for k, t in zip(n, times, strict=True)
    )
    return ComplexityResults(path=None, manifest={"notes": []}, swarm=swarm, dof=dof)


def test_verdicts_follow_the_slopes():
    n = np.array([7, 10, 14, 20, 28, 40, 50], dtype=float)
    agrees = agreement_sentences(_results("jpi", n, 1e-9 * flops_eq61(n)))["jpi"]
    assert "claims o(n^3)" in agrees and "the measurement agrees with the claim" in agrees
    flat = agreement_sentences(_results("jpi", n, 1e-4 + 0 * n))["jpi"]
    assert "grows more slowly than the claim" in flat
    steep = agreement_sentences(_results("jpi", n, 1e-9 * n**5))["jpi"]
    assert "grows faster than the claim" in steep
    swarm = tuple(
        {
            "method": "ik-han",
            "particles": float(p),
            "iterations": float(i),
            "flops_eq59": float(flops_eq59(p, i)),
            "step_time_median_s": 1e-6 * p * i,
        }
        for p in (5, 20, 60)
        for i in (5, 20, 60)
    )
    sentence = agreement_sentences(ComplexityResults(None, {}, swarm, ()))["ik-han"]
    assert "the measurement agrees with the paper's claim" in sentence


def test_upper_slope_standard_error_is_scipys_linregress():
    """slope_upper_se: the ordinary least-squares standard error (scipy's linregress)."""
    from scipy.stats import linregress

    rng = np.random.default_rng(4)
    x = np.array([5, 10, 20, 40, 80, 160, 320, 640], dtype=float)
    y = 2e-6 * x**0.7 * np.exp(rng.normal(0.0, 0.1, x.size))
    fit = fit_loglog(x, y)
    upper = x >= np.median(x)
    reference = linregress(np.log(x[upper]), np.log(y[upper]))
    assert fit.slope_upper == pytest.approx(reference.slope, rel=1e-12)
    assert fit.slope_upper_se == pytest.approx(reference.stderr, rel=1e-9)
    assert fit_loglog(x, 3.0 * x**1.2).slope_upper_se == pytest.approx(0.0, abs=1e-12)
    assert math.isnan(fit_loglog([1.0, 2.0, 3.0], [1.0, 2.0, 4.0]).slope_upper_se)  # 2 upper


def test_a_slope_within_its_noise_of_the_tolerance_is_undecided():
    """|gap - 0.3| < 2 se: undecided, in the sentence and in the claims table alike."""
    from ssrms_compare.report.sections_conclusions import UNTESTABLE, ClaimContext, _slope_claim
    from ssrms_compare.study.formulas import LoglogFit
    from ssrms_compare.study.results import slope_undecided

    def fit(slope: float, se: float) -> LoglogFit:
        return LoglogFit(slope, 0.0, slope, 9, se)

    assert slope_undecided(fit(0.69, 0.05), 0.99)  # gap 0.30: on the edge
    assert slope_undecided(fit(0.62, 0.05), 0.99)  # gap 0.37 < 0.3 + 2 x 0.05
    assert not slope_undecided(fit(0.58, 0.05), 0.99)  # gap 0.41: decided
    assert not slope_undecided(fit(0.95, 0.05), 0.99)  # gap 0.04: agrees, decided
    assert not slope_undecided(fit(0.69, math.nan), 0.99)  # no standard error: the rule alone

    # jpi over n = 7..400 against eq. (61): a measured slope 0.3 below the formula's, with
    # scatter, is undecided in the sentence and in the claims table alike
    n = np.array([7, 14, 28, 50, 100, 200, 400], dtype=float)
    formula = fit_loglog(n, flops_eq61(n)).slope_upper
    rng = np.random.default_rng(2)
    times = 1e-9 * n ** (formula - 0.3) * np.exp(rng.normal(0.0, 0.05, n.size))
    results = _results("jpi", n, times)
    assert slope_undecided(results.dof_fit("jpi"), formula)
    assert (
        "so the measurement cannot decide (its slope's standard error"
        in (agreement_sentences(results)["jpi"])
    )
    claim = _slope_claim(ClaimContext(runs={}, complexity=results), "jpi")
    assert claim.verdict == UNTESTABLE and "timing noise would decide it" in claim.why


def _swarm(time_of_work):
    return tuple(
        {
            "method": "ik-han",
            "particles": float(p),
            "iterations": float(i),
            "flops_eq59": float(flops_eq59(p, i)),
            "step_time_median_s": float(time_of_work(p * i)),
        }
        for p in (5, 10, 20, 40, 60)
        for i in (5, 10, 20, 40, 60)
    )


def test_ik_han_linearity_is_judged_on_the_swarm_part_apart_from_the_overhead():
    """t = 50 us + b work: its log-log slope is far below 1, its swarm part is linear."""
    from ssrms_compare.report.sections_conclusions import HOLDS, ClaimContext, _slope_claim
    from ssrms_compare.study.results import swarm_exponent

    results = ComplexityResults(None, {}, _swarm(lambda work: 50e-6 + 0.08e-6 * work), ())
    assert results.swarm_fit().slope_upper < 0.75  # the slope alone would say "does not hold"
    overhead = swarm_exponent(results)
    assert overhead is not None
    assert overhead.a == pytest.approx(50e-6, rel=1e-6) and overhead.k == pytest.approx(1.0)
    sentence = agreement_sentences(results)["ik-han"]
    assert "k = 1.00, on which the verdict is taken" in sentence
    assert "the measurement agrees with the paper's claim" in sentence
    claim = _slope_claim(ClaimContext(runs={}, complexity=results), "ik-han")
    assert claim.verdict == HOLDS and "a = 50 us, k = 1.00" in claim.measured
    # quadratic swarm work: k = 2, the claim does not hold
    quadratic = ComplexityResults(None, {}, _swarm(lambda w: 50e-6 + 1e-10 * w**2), ())
    assert swarm_exponent(quadratic).k == pytest.approx(2.0)
    assert "grows faster than the paper's claim" in agreement_sentences(quadratic)["ik-han"]
    # no overhead to tell apart (a pure power law): the slope rule decides, as for DOF
    assert swarm_exponent(ComplexityResults(None, {}, _swarm(lambda w: 1e-7 * w), ())) is None


def test_settings_are_validated():
    with pytest.raises(InvalidInputError, match="particles must be positive integers"):
        ComplexitySettings(particles=(0, 5))
    with pytest.raises(InvalidInputError, match="step counts"):
        ComplexitySettings(timed_steps=0)
    quick = ComplexitySettings.quick()
    assert min(quick.particles) == 5 and max(quick.particles) == 60
    assert min(quick.dofs) == 7 and max(quick.dofs) >= 400  # the asymptotic regime (issue 17)


def test_ik_clo_is_measured_beside_jpi_against_eq_60(tmp_path):
    """Issue 9: eq. (60)'s o(n^2) for IK-CLO is measured (by default) beside eq. (61)."""
    assert {"jpi", "ik-clo"} <= set(ComplexitySettings().dof_methods)
    settings = ComplexitySettings(
        particles=(5,),
        iterations=(5,),
        dof_methods=("ik-clo",),
        dofs=(7, 14),
        split_steps=5,
        timed_steps=4,
        warmup_steps=1,
        min_timed_steps=3,
        repeats=1,
    )
    results = load_complexity(run_complexity_study(tmp_path / "cx", settings))
    rows = [r for r in results.dof if r["method"] == "ik-clo"]
    assert [int(r["dof"]) for r in rows] == [7, 14]
    assert all(float(r["found_rate"]) == 1.0 for r in rows)
    sentence = agreement_sentences(results)["ik-clo"]
    assert sentence.startswith("ik-clo: the paper claims o(n^2) for IK-CLO (eq. 60")


def test_overhead_fit_finds_the_overhead_and_the_exponent():
    """t = a + b n^k on the DOF grid: the fit recovers a, b, k and the crossover (a / b)^(1/k)."""
    n = np.array([7, 14, 28, 50, 100, 200, 400], dtype=float)
    for a, b, k in ((40e-6, 2e-9, 2.0), (100e-6, 1e-9, 3.0), (30e-6, 3e-7, 1.0)):
        fit = fit_overhead(n, a + b * n**k)
        assert fit.k == pytest.approx(k, abs=1e-9)
        assert fit.a == pytest.approx(a, rel=1e-6) and fit.b == pytest.approx(b, rel=1e-6)
        assert fit.crossover == pytest.approx((a / b) ** (1 / k), rel=1e-6)
    flat = fit_overhead(n, np.full(n.shape, 50e-6))
    assert flat.b == 0.0 and flat.crossover == math.inf
    with pytest.raises(InvalidInputError):
        fit_overhead([7, 14], [1.0, 2.0])
