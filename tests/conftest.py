import numpy as np
import pytest


@pytest.fixture
def rng():
    """Deterministic random generator for tests."""
    return np.random.default_rng(20261212)
