"""Shared fixtures: the golden cases of the original system, shipped with the tests."""

from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def golden():
    """34 motor commands and the 93-D vectors the original system produced (DMP variant B)."""
    with np.load(DATA / "golden_env_cases.npz") as cases:
        return cases["motor"], cases["sensory"]
