"""Run directories on disk, the contract of ``docs/results_format.md``.

``format`` fixes the version and the columns of every file; ``atomic`` writes text, CSV and
JSON atomically; ``read`` is the one reader (:class:`~ssrms_compare.rundir.read.RunData`,
:func:`~ssrms_compare.rundir.read.load_run`) the report, the ``table`` command and the studies
use; ``write`` writes a run directory from the runner's results; ``staging`` builds it
beside its place and says what may be replaced and what debris of killed runs is removed.
"""
