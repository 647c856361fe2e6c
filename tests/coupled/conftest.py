"""Fixtures of the coupled-module tests."""

import numpy as np
import pytest
from coupled_helpers import C_KAPPA, write_curvature_run


@pytest.fixture
def curvature_run(tmp_path):
    """Synthetic 3-cell curvature run, kappa = C E^2 (1 + 0.3 E/E_max), 15 states to 22.4 kV/mm."""
    E = np.linspace(0.0, 2.24e7, 15)
    return write_curvature_run(tmp_path / "curv", E, C_KAPPA * E**2 * (1 + 0.3 * E / E[-1]))
