"""Studies that measure more than one run: the complexity study of the paper's Section V-C-2.

``complexity`` runs the study and writes its results directory; ``formulas`` holds the paper's
flop counts (eqs. 59-61) and the log-log fits; ``chains`` builds the synthetic serial chains of
the DOF sweep; ``results`` reads a results directory back and judges the paper's O() claims.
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
