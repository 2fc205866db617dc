"""Studies of more than one run: the complexity study (Section V-C-2) and parameter sweeps.

* the complexity study: ``complexity`` runs it and writes its results directory, ``formulas``
  holds the flop counts (eqs. 59-61) and the log-log fits, ``chains`` the synthetic chains of
  the DOF sweep, ``results`` reads the results back and judges the paper's O() claims;
* sweeps: ``sweep_spec`` reads a sweep spec (a grid of config overrides x seeds), ``sweep``
  runs every point as a run directory, ``sweep_executors`` spreads them over processes and
  ``sweep_stats`` gives the statistics over seeds (docs/sweeps.md).
"""

from ssrms_compare.study.chains import synthetic_chain
from ssrms_compare.study.complexity import ComplexitySettings, run_complexity_study
from ssrms_compare.study.formulas import LoglogFit, fit_loglog, flops_eq59, flops_eq60, flops_eq61
from ssrms_compare.study.results import ComplexityResults, agreement_sentences, load_complexity

__all__ = [
    "ComplexityResults",
    "ComplexitySettings",
    "LoglogFit",
    "agreement_sentences",
    "fit_loglog",
    "flops_eq59",
    "flops_eq60",
    "flops_eq61",
    "load_complexity",
    "run_complexity_study",
    "synthetic_chain",
]
