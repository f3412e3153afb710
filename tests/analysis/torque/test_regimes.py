"""The Mohr-Coulomb line of a weight sweep: its intercept read as a weight at the line's friction,
against lines of known slope and intercept."""

import numpy as np
import pytest

from couette_dem.analysis.torque import regimes
from couette_dem.geometry.constants import GRAVITY


def _rows(masses, slope, intercept, se, rng):
    rows = []
    for m in masses:
        f = slope * m * GRAVITY + intercept + se * rng.standard_normal()
        rows.append(
            {
                "point": f"mass{m}",
                "plate_mass": m,
                "static_torque_mean": f,
                "static_torque_mean_low": f - 1.96 * se,
                "static_torque_mean_high": f + 1.96 * se,
            }
        )
    return rows


@pytest.mark.parametrize("intercept", [0.0, 0.006])
def test_the_intercept_as_a_weight_covers_the_truth(intercept):
    """intercept / slope is the weight whose friction the intercept is: over 200 noisy lines its
    95 % interval (delta method) covers the truth about 95 % of the time."""
    rng = np.random.default_rng(7)
    slope, se, covered = 0.014, 0.0005, 0
    for _ in range(200):
        fit = regimes.mohr_coulomb(_rows([0.5, 0.8, 1.1, 1.4], slope, intercept, se, rng))
        assert fit["intercept_weight"] == pytest.approx(fit["intercept"] / fit["slope"])
        covered += fit["intercept_weight_low"] <= intercept / slope <= fit["intercept_weight_high"]
    assert 0.90 <= covered / 200 <= 0.99, covered
