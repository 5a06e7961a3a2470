"""ikopt.transcription.spline against scipy's CubicSpline (an independent implementation)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from ikopt.transcription.spline import cubic_spline


@pytest.mark.parametrize("n", [4, 5, 14, 26, 101])
@pytest.mark.parametrize("uniform", [True, False])
def test_not_a_knot_equals_scipy(n, uniform):
    """Values on a finer grid equal scipy's not-a-knot spline to 1e-12 (uniform or not)."""
    rng = np.random.default_rng(n)
    t = np.linspace(0.0, 1.0, n) if uniform else np.sort(np.r_[0.0, rng.uniform(0, 1, n - 2), 1])
    Y = rng.standard_normal((n, 3))
    x = np.linspace(0.0, 1.0, 4 * n + 3)
    ref = CubicSpline(t, Y, axis=0, bc_type="not-a-knot")(x)
    np.testing.assert_allclose(cubic_spline(t, Y, x, periodic=False), ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [4, 8, 26, 101])
def test_periodic_equals_scipy(n):
    """A closed curve (last value = first): scipy's periodic spline to 1e-12."""
    rng = np.random.default_rng(100 + n)
    t = np.linspace(0.0, 2.0, n)
    Y = rng.standard_normal((n, 2))
    Y[-1] = Y[0]
    x = np.linspace(0.0, 2.0, 5 * n)
    ref = CubicSpline(t, Y, axis=0, bc_type="periodic")(x)
    np.testing.assert_allclose(cubic_spline(t, Y, x, periodic=True), ref, rtol=0, atol=1e-12)


def test_passes_through_the_knots_and_is_exact_on_cubics():
    """At the knots the spline is the data; a cubic polynomial is reproduced (not-a-knot)."""
    t = np.linspace(0.0, 1.0, 9)
    Y = (1 + 2 * t - 3 * t**2 + 0.5 * t**3)[:, None]
    x = np.linspace(0.0, 1.0, 57)
    np.testing.assert_allclose(cubic_spline(t, Y, t, False), Y, rtol=0, atol=1e-13)
    expected = (1 + 2 * x - 3 * x**2 + 0.5 * x**3)[:, None]
    np.testing.assert_allclose(cubic_spline(t, Y, x, False), expected, rtol=0, atol=1e-12)


def test_short_grids_fall_back_to_the_polynomial():
    """Three knots: the parabola through them (scipy's not-a-knot convention)."""
    t = np.array([0.0, 0.5, 1.0])
    Y = (t**2)[:, None]
    x = np.linspace(0, 1, 7)
    np.testing.assert_allclose(cubic_spline(t, Y, x, False), (x**2)[:, None], atol=1e-12)
