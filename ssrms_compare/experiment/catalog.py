"""Where experiment configs live: the ones shipped as package data, and ``./experiments``."""

from __future__ import annotations

from pathlib import Path

__all__ = ["SHIPPED_EXPERIMENTS"]

#: The experiment configs shipped with the package (``ssrms_compare/experiments/``, package data).
SHIPPED_EXPERIMENTS: Path = Path(__file__).resolve().parents[1] / "experiments"
