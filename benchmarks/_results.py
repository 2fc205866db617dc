"""The ``--json`` output of the benchmarks: per-row medians, the machine, the date, the load.

A benchmark adds one row per printed line (:meth:`Results.add`) and writes them with
:meth:`Results.write`; ``scripts/docs_numbers.py`` makes the README's and docs' timing blocks
from the files (``paper_figs/bench_baselines.json``, ``paper_figs/bench_peers.json``).
"""

from __future__ import annotations

import datetime
import json
import os
from pathlib import Path
from typing import Any

from ssrms_compare.experiment.machine import machine_info, package_versions


class Results:
    """Rows of one benchmark run.

    Args:
        benchmark: The script's name (``bench_baselines``).
        settings: The run's arguments (repeats, methods...).
    """

    def __init__(self, benchmark: str, settings: dict[str, Any]) -> None:
        self.benchmark = benchmark
        self.settings = settings
        self.rows: list[dict[str, Any]] = []
        self._load_start = os.getloadavg()

    def add(self, section: str, label: str, **values: Any) -> None:
        """One row: its section (``ssrms_tracking``...), its label and its medians."""
        row: dict[str, Any] = {"section": section, "label": label}
        for key, value in values.items():
            if isinstance(value, float):
                value = round(value, 3)
            row[key] = value
        self.rows.append(row)

    def write(self, path: str | Path) -> None:
        """The rows with the machine, the date (UTC) and the load average, as JSON."""
        info = machine_info()
        data = {
            "benchmark": self.benchmark,
            "date_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "machine": {"cpu": info["cpu"], "cores": info["cores"], "python": info["python"]},
            "versions": package_versions(),
            "load_average": {
                "start": [round(x, 2) for x in self._load_start],
                "end": [round(x, 2) for x in os.getloadavg()],
            },
            "settings": self.settings,
            "rows": self.rows,
        }
        Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {path}")
