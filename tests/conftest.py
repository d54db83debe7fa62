"""Shared fixtures: the golden cases of the original system, shipped with the tests.

A test run started as a background job of a non-interactive shell (`bash .ci/run &`) begins with
SIGINT ignored, and every process it starts inherits that, so the fault tests' real Ctrl-Cs
would never arrive: the test process catches SIGINT again, which gives its children the default.
"""

import signal
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def golden():
    """34 motor commands and the 93-D vectors the original system produced (DMP variant B)."""
    with np.load(DATA / "golden_env_cases.npz") as cases:
        return cases["motor"], cases["sensory"]
