"""Cubic-spline interpolation of joint positions between grids (IBGKP's coarse-to-fine guesses).

The interpolating cubic spline with not-a-knot ends (third derivative continuous at the second
and the second-to-last knot) or periodic ends (first and second derivatives equal at both ends,
the last value equal to the first), written in numpy: the spline's second derivatives M at the
knots solve the continuity conditions

    h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 ((y_{i+1} - y_i) / h_i
                                                           - (y_i - y_{i-1}) / h_{i-1}),

closed by h_1 M_0 - (h_0 + h_1) M_1 + h_0 M_2 = 0 (and its mirror at the end) for not-a-knot, or
by wrapping the first equation round the seam for periodic. It is the same spline as scipy's
``CubicSpline(bc_type="not-a-knot" | "periodic")`` (tests/test_spline.py checks both to 1e-12);
it is written here because importing ``scipy.interpolate`` costs about 0.3 s, a third of a whole
IBGKP run on the planar arm.
"""

from __future__ import annotations

import numpy as np

#: Most knots solved densely here: the dense solve grows as the cube of the knots (1000 knots
#: took 0.8 s on a loaded 2-core machine); longer grids go to scipy's banded solve.
DENSE_KNOTS = 256


def _second_derivatives(t: np.ndarray, Y: np.ndarray, periodic: bool) -> np.ndarray:
    """M (n, d) at the knots t (n,) of the spline through Y (n, d)."""
    n = len(t)
    h = np.diff(t)
    slope = np.diff(Y, axis=0) / h[:, None]
    A = np.zeros((n, n))
    rhs = np.zeros_like(Y)
    for i in range(1, n - 1):
        A[i, i - 1 : i + 2] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        rhs[i] = 6 * (slope[i] - slope[i - 1])
    if periodic:
        # unknowns M_0 .. M_{n-2}; M_{n-1} = M_0: the seam's equation in row 0, the copy in n-1
        A[n - 2, n - 1] = 0.0
        A[n - 2, 0] += h[n - 2]
        A[0, [n - 2, 0, 1]] = h[n - 2], 2 * (h[n - 2] + h[0]), h[0]
        rhs[0] = 6 * (slope[0] - slope[n - 2])
        A[n - 1, [0, n - 1]] = 1.0, -1.0
    else:
        A[0, :3] = h[1], -(h[0] + h[1]), h[0]
        A[n - 1, n - 3 :] = h[n - 2], -(h[n - 3] + h[n - 2]), h[n - 3]
    return np.linalg.solve(A, rhs)


def cubic_spline(t_from: np.ndarray, Y: np.ndarray, t_to: np.ndarray, periodic: bool) -> np.ndarray:
    """The interpolating cubic spline of Y (n, d) at knots t_from (n,) [s], increasing,
    evaluated at t_to (m,) (within [t_from[0], t_from[-1]]): (m, d). Not-a-knot ends, or
    periodic ones (``periodic``: Y[-1] must equal Y[0]). Fewer than 4 knots (3 periodic): the
    polynomial through them (scipy's convention); more than :data:`DENSE_KNOTS`: scipy's
    banded solve (the dense system here grows as the square of the knots)."""
    t = np.asarray(t_from, dtype=float)
    Y = np.asarray(Y, dtype=float)
    x = np.asarray(t_to, dtype=float)
    n = len(t)
    if n < (3 if periodic else 4) or n > DENSE_KNOTS:
        from scipy.interpolate import CubicSpline  # short and long grids: scipy's own handling

        return CubicSpline(t, Y, axis=0, bc_type="periodic" if periodic else "not-a-knot")(x)
    M = _second_derivatives(t, Y, periodic)
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, n - 2)
    h = (t[1:] - t[:-1])[i][:, None]
    s = (x - t[i])[:, None]
    y0, y1, m0, m1 = Y[i], Y[i + 1], M[i], M[i + 1]
    b = (y1 - y0) / h - h * (2 * m0 + m1) / 6
    return y0 + b * s + m0 / 2 * s**2 + (m1 - m0) / (6 * h) * s**3


def interpolate(Q: np.ndarray, t_from: np.ndarray, t_to: np.ndarray, cyclic: bool) -> np.ndarray:
    """Cubic-spline interpolation of joint positions (nodes, nq) onto a new grid (not-a-knot
    ends, periodic for cyclic problems: :func:`cubic_spline`)."""
    if cyclic:
        Q = Q.copy()
        Q[-1] = Q[0]
    return cubic_spline(t_from, Q, t_to, periodic=cyclic)
