import numpy as np
import pytest

import railslip.presets  # noqa: F401  (registers the scenario presets)
from railslip.presets import paper_section7
from railslip.simulation import simulate


@pytest.fixture(scope="session")
def section7_results():
    """The four Section 7 runs at the default step, with full time series."""
    return {(c, d): simulate(paper_section7(c, d))
            for c in ("pi", "asmc") for d in ("beam", "bristle")}


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
