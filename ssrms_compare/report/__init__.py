"""The report: ``report.md`` with its figures and tables, from run and sweep directories.

``tables`` is the one table renderer (Markdown, CSV, LaTeX; also behind ``ssrms-compare
table``) and ``table2`` the paper's Table 2; ``sweep_tables`` reads a sweep directory and
builds its statistics over seeds; ``figures/`` draws every figure from arrays;
``analysis`` derives numbers (the convergence index); ``document`` and ``sections_*`` assemble
the report, ``write`` holds :func:`write_report`; ``reproduce`` runs every experiment, the
complexity study, the sweeps and the report (:func:`ssrms_compare.report.reproduce.reproduce`).
"""

from ssrms_compare.report.write import write_report

__all__ = ["write_report"]
