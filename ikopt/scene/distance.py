"""Signed distances [m] between points, segments and the obstacle shapes, written once on CasADi
symbols (SX or MX; DM gives numbers). Negative inside an obstacle.

How each pair is made smooth enough for Ipopt's exact derivatives (first derivatives continuous
everywhere outside the obstacle, second derivatives piecewise continuous):

* point / segment to sphere, point / segment to capsule axis: the exact Euclidean distance to the
  closest point of the segment, whose parameter is clamped to [0, 1] (``fmin``/``fmax``). By the
  envelope theorem the gradient is continuous across the clamp (the distance to a convex set is
  C1 outside it); the Hessian jumps where the closest point leaves an end. Exact, no bound needed.
* segment to half-space: two rows, one per end (a segment's distance to a half-space is the
  smaller of its ends'). Exact and linear.
* point to box: with u the point in the box frame and q = |u| - h (h the half-extents),
  d = sqrt(sum max(q_i, 0)^2 + eps^2) - eps + min(max_i q_i, 0). The squared hinges are C1, the
  square root is regularised by ``eps`` (:attr:`SMOOTHING`, [m]); outside the box
  d_true - eps <= d <= d_true, so the constraint errs on the safe side by at most eps.
* segment to box and segment to capsule (segment-segment): the robot segment of length L is
  covered by n = ceil(L / (2 tol)) + 1 evenly spaced balls of radius r + delta / 2,
  delta = L / (n - 1) <= 2 tol: every point of the capsule lies in one of them, so each ball's
  distance is a lower bound of the capsule's and the smallest is within delta / 2 <= tol of it
  (``tol`` = the scene's ``tolerance`` [m]). One constraint row per ball: no min, no kink.
"""

from __future__ import annotations

import math

import casadi as ca

#: Default regularisation eps of the box distance [m] (its error bound, on the safe side).
SMOOTHING = 1e-3


def norm(v):
    """Euclidean norm of a 3-vector (symbolic or numeric)."""
    return ca.sqrt(ca.sumsqr(v))


def closest_parameter(p, a, b):
    """The parameter t in [0, 1] of the point of segment a-b closest to p (a != b)."""
    ab = b - a
    t = ca.dot(p - a, ab) / ca.fmax(ca.sumsqr(ab), 1e-24)
    return ca.fmin(ca.fmax(t, 0), 1)


def point_segment(p, a, b, degenerate: bool = False):
    """Distance [m] from point p to segment a-b (``degenerate``: a == b, a point)."""
    if degenerate:
        return norm(p - a)
    t = closest_parameter(p, a, b)
    return norm(p - (a + t * (b - a)))


def box_point(p, centre, rotation, half, eps: float = SMOOTHING):
    """Smoothed signed distance [m] from p to the box (centre [m], rotation world-from-box,
    half-extents [m]); see the module docstring for the bound."""
    u = ca.mtimes(ca.DM(rotation).T, p - ca.DM(centre))
    q = ca.fabs(u) - ca.DM(half)
    hinge = ca.fmax(q, 0)
    outside = ca.sqrt(ca.sumsqr(hinge) + eps**2) - eps
    inside = ca.fmin(ca.mmax(q), 0)
    return outside + inside


def chain(length: float, tolerance: float) -> tuple[int, float]:
    """(n, delta / 2): the number of balls covering a segment of ``length`` [m] and how much each
    ball's radius exceeds the capsule's [m] (<= ``tolerance``)."""
    if length <= 0:
        return 1, 0.0
    n = math.ceil(length / (2 * tolerance)) + 1
    return n, 0.5 * length / (n - 1)


def chain_rows(point_distance, a, b, radius: float, n: int, extra: float) -> list:
    """One row per ball of the chain covering the capsule a-b (``n`` balls of radius
    ``radius + extra`` [m]): ``point_distance(centre) - radius - extra``."""
    if n == 1:
        return [point_distance(a) - radius - extra]
    return [point_distance(a + (k / (n - 1)) * (b - a)) - radius - extra for k in range(n)]
