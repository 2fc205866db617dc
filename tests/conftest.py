"""Shared fixtures: the robots and the reference data of ``../shared/reference``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ssrms_compare import load_ssrms

REPO = Path(__file__).resolve().parents[1]
SHARED_REFERENCE = REPO.parent / "shared" / "reference"


@pytest.fixture(scope="session")
def ssrms():
    return load_ssrms()


@pytest.fixture(scope="session")
def ssrms_table1():
    """The literal reading of Table 1 (world = frame 0, c8 = 0.6245 m)."""
    from ssrms_compare.model.robot import load_ssrms_table1

    return load_ssrms_table1()


@pytest.fixture(scope="session", params=["ssrms", "ssrms-table1"])
def ssrms_any(request, ssrms, ssrms_table1):
    """Both readings of the SSRMS arm (paper frame, literal Table 1)."""
    return ssrms if request.param == "ssrms" else ssrms_table1


@pytest.fixture(scope="session")
def panda():
    from ssrms_compare import load_panda

    return load_panda()


@pytest.fixture()
def rng():
    return np.random.default_rng(12345)


def load_reference(name: str) -> dict:
    """A file of ``../shared/reference``, or skip the test with the reason."""
    path = SHARED_REFERENCE / name
    if not path.is_file():
        pytest.skip(f"reference data {path} is absent (../shared is not beside the clone)")
    return json.loads(path.read_text())
