"""SO(3) numerics (ikopt.task.rotation) against Pinocchio and finite differences."""

from __future__ import annotations

from fractions import Fraction
from math import factorial

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ikopt.task import rotation
from tests.helpers import assert_close


def _rotations(seed: int = 0) -> np.ndarray:
    """Random rotations of every size: tiny, across the Taylor switch, large, near pi."""
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(60, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate(
        [[0.0, 1e-12, 1e-8, 1e-6], np.geomspace(1e-3, 3.0, 48), np.pi - np.geomspace(1e-2, 1e-5, 8)]
    )
    return np.array([pin.exp3(a * w) for a, w in zip(angles, axes)])


def test_log3_equals_pinocchio():
    R = _rotations()
    expected = np.array([pin.log3(r) for r in R])
    assert_close(rotation.log3(R), expected, 1e-10, "batched log3")
    assert_close(rotation.log3(R[5]), expected[5], 0.0, "one rotation")


def test_symbolic_log3_equals_pinocchio():
    X = ca.SX.sym("R", 3, 3)
    f = ca.Function("log3", [X], [rotation.sx_log3(X)])
    for R in _rotations(1)[:-8]:  # the symbolic log is for angles below pi
        assert_close(np.asarray(f(R)).ravel(), pin.log3(R), 1e-12, "sx_log3")


@pytest.mark.parametrize("angle", [0.0, 1e-7, 4.47e-2, 4.48e-2, 0.3, 2.5])
def test_symbolic_log3_derivative_matches_finite_differences(angle):
    """d/de log3(R exp3(e xi)) at e = 0 by CasADi's exact derivative and by central
    differences of Pinocchio's log3, on both sides of the Taylor switch (x = 1e-3 at
    theta = 4.4725e-2); finite at the identity."""
    rng = np.random.default_rng(3)
    w = rng.normal(size=3)
    R0 = pin.exp3(angle * w / np.linalg.norm(w))
    xi = ca.SX.sym("xi", 3)
    R = ca.DM(R0) @ rotation.sx_exp3(xi)
    J = ca.Function("dlog", [xi], [ca.jacobian(rotation.sx_log3(R), xi)])(np.zeros(3))
    J = np.asarray(J)
    assert np.all(np.isfinite(J))
    h = 1e-6
    fd = np.column_stack(
        [(pin.log3(R0 @ pin.exp3(h * e)) - pin.log3(R0 @ pin.exp3(-h * e))) / (2 * h)
         for e in np.eye(3)]
    )  # fmt: skip
    assert_close(J, fd, 1e-6, f"derivative of log3 at angle {angle}")


def test_theta_over_sin_series_is_the_taylor_expansion():
    """The coefficients of g(x) = theta / sin(theta), x = 1 - cos(theta), from truncated power
    series in exact arithmetic: theta^2(x) by inverting x = 1 - cos(theta), then 1 / sinc."""
    N = len(rotation.G_SERIES)

    def mul(a, b):
        c = [Fraction(0)] * N
        for i, ai in enumerate(a):
            for j, bj in enumerate(b):
                if i + j < N:
                    c[i + j] += ai * bj
        return c

    def compose(a, u):
        out, p = [Fraction(0)] * N, [Fraction(1)] + [Fraction(0)] * (N - 1)
        for k in range(N):
            out = [o + a[k] * pk for o, pk in zip(out, p)]
            p = mul(p, u)
        return out

    x_of_u = [Fraction(0)] + [Fraction((-1) ** (k + 1), factorial(2 * k)) for k in range(1, N)]
    u = [Fraction(0), Fraction(2)] + [Fraction(0)] * (N - 2)
    for _ in range(N):  # fixed point: u <- u - 2 (x(u) - x)
        x = compose(x_of_u, u)
        u = [ui - 2 * (xi - (1 if i == 1 else 0)) for i, (ui, xi) in enumerate(zip(u, x))]
    sinc = [Fraction((-1) ** k, factorial(2 * k + 1)) for k in range(N)]
    inv = [Fraction(1)] + [Fraction(0)] * (N - 1)
    for n in range(1, N):
        inv[n] = -sum(sinc[k] * inv[n - k] for k in range(1, n + 1))
    series = compose(inv, u)
    assert_close(rotation.G_SERIES, [float(c) for c in series], 1e-15, "g(x) series")


def test_theta_over_sin_is_continuous_at_the_switch():
    x = rotation.TAYLOR_BELOW
    below, above = rotation.theta_over_sin(np.array([x * (1 - 1e-12), x]))
    closed = np.arccos(1 - x) / np.sqrt(2 * x - x**2)
    assert abs(below - closed) < 1e-14 and abs(above - closed) < 1e-14


def test_exp3_and_right_jacobian():
    rng = np.random.default_rng(4)
    for w in [np.zeros(3), 1e-7 * rng.normal(size=3), *rng.normal(size=(5, 3))]:
        assert_close(rotation.exp3(w), pin.exp3(w), 1e-14, "exp3")
        assert_close(rotation.right_jacobian(w), pin.Jexp3(w), 1e-12, "right Jacobian")


def test_orientation_inputs():
    rng = np.random.default_rng(5)
    rpy = rng.uniform(-1, 1, 3)
    R = rotation.rpy_matrix(rpy)
    assert_close(R, pin.rpy.rpyToMatrix(*rpy), 1e-15, "rpy")
    q = rotation.matrix_quaternion(R)
    assert_close(rotation.quaternion_matrix(q), R, 1e-14, "quaternion round trip")
    with pytest.raises(ValueError, match="not a unit quaternion"):
        rotation.quaternion_matrix([0.0, 0.0, 0.0, 2.0])


# -- gaps found by mutation testing (docs/mutation-testing.md) ----------------------------------
RJ_ANGLES = (0.0, 3e-6, 9e-6, 0.3, 0.9, 2.5)  # [rad]: zero, the series branch, the closed form


def _axis_vectors(angles, seed: int = 8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(len(angles), 3))
    return np.asarray(angles)[:, None] * axes / np.linalg.norm(axes, axis=1, keepdims=True)


@pytest.mark.parametrize("angle", RJ_ANGLES)
def test_right_jacobian_equals_pinocchio_at_every_angle(angle):
    """Jr(w) is Pinocchio's Jexp3 (1e-12) from zero through the series branch (< 1e-5 rad) to
    large angles."""
    w = _axis_vectors([angle])[0]
    assert_close(rotation.right_jacobian(w), pin.Jexp3(w), 1e-12, f"Jr at {angle} rad")


def test_right_jacobian_series_branch_is_the_taylor_expansion():
    """Below 1e-5 rad, Jr = I - b K + c K^2 with b, c the Taylor series of (1 - cos t)/t^2 and
    (t - sin t)/t^3 to the next order (1e-15: the branch's coefficients are right)."""
    w = _axis_vectors([9e-6])[0]
    t2 = float(w @ w)
    b = 0.5 - t2 / 24 + t2**2 / 720
    c = 1 / 6 - t2 / 120 + t2**2 / 5040
    K = rotation.skew(w)
    assert_close(rotation.right_jacobian(w), np.eye(3) - b * K + c * K @ K, 1e-15, "Jr series")


def test_right_jacobian_and_vee_are_batched_over_leading_axes():
    """A (2, 3, 3) batch of rotation vectors: Jr and vee of each equal the one-at-a-time values
    (1e-15)."""
    W = _axis_vectors(RJ_ANGLES).reshape(2, 3, 3)
    J = rotation.right_jacobian(W)
    A = np.random.default_rng(2).normal(size=(2, 3, 3, 3))
    V = rotation.vee(A)
    assert J.shape == (2, 3, 3, 3) and V.shape == (2, 3, 3)
    for i in range(2):
        for j in range(3):
            assert_close(J[i, j], rotation.right_jacobian(W[i, j]), 1e-15, "batched Jr")
            a = A[i, j]
            assert_close(V[i, j], [a[2, 1] - a[1, 2], a[0, 2] - a[2, 0], a[1, 0] - a[0, 1]],
                         1e-15, "batched vee")  # fmt: skip


@pytest.mark.parametrize("angle", RJ_ANGLES)
def test_symbolic_exp3_equals_pinocchio(angle):
    """sx_exp3 is Pinocchio's exp3 (1e-15) at zero, on the series branch (< 1e-5 rad) and on the
    closed form."""
    w = _axis_vectors([angle], seed=9)[0]
    W = ca.SX.sym("w", 3)
    f = ca.Function("exp3", [W], [rotation.sx_exp3(W)])
    assert_close(np.asarray(f(w)), pin.exp3(w), 1e-15, f"sx_exp3 at {angle} rad")


@pytest.mark.parametrize("x", [2.0, 2.0 + 4e-16])
def test_symbolic_theta_over_sin_is_finite_at_pi(x):
    """At theta = pi (x = 1 - cos theta = 2, and a rounding past it) g is finite: the closed
    form's argument is clipped below 2."""
    X = ca.SX.sym("x")
    g = float(ca.Function("g", [X], [rotation.sx_theta_over_sin(X)])(x))
    assert np.isfinite(g) and g > 1e5


@pytest.mark.parametrize("bad", [[0.0, 0.0, 1.0], [0.0, 0.0, np.nan, 1.0]])
def test_quaternion_of_the_wrong_shape_or_not_finite_is_refused_by_name(bad):
    with pytest.raises(ValueError, match=r"^expected 4 finite numbers \(qx, qy, qz, qw\)$"):
        rotation.quaternion_matrix(bad)


@pytest.mark.parametrize("bad", [[0.0, 1.0], [0.0, np.inf, 1.0]])
def test_rpy_of_the_wrong_shape_or_not_finite_is_refused_by_name(bad):
    with pytest.raises(ValueError, match=r"^expected 3 finite angles \(roll, pitch, yaw\)$"):
        rotation.rpy_matrix(bad)


def test_rpy_accepts_integer_angles():
    """Integer roll, pitch, yaw [rad] give the rotation of the same floats (1e-15)."""
    assert_close(rotation.rpy_matrix([1, 0, -1]), pin.rpy.rpyToMatrix(1.0, 0.0, -1.0), 1e-15,
                 "integer rpy")  # fmt: skip


def test_quaternion_within_tolerance_of_unit_norm_is_normalised():
    """A quaternion of norm 1 + 5e-7 (within the 1e-6 tolerance) gives the rotation of its
    normalised self: orthonormal to 1e-14; a norm exactly the tolerance from 1 is accepted."""
    unit = np.array([0.0, 0.0, 0.6, 0.8])
    R = rotation.quaternion_matrix(unit * (1 + 5e-7))
    assert_close(R.T @ R, np.eye(3), 1e-14, "orthonormal")
    assert_close(R, pin.Quaternion(0.8, 0.0, 0.0, 0.6).toRotationMatrix(), 1e-14, "rotation")
    rotation.quaternion_matrix([0.0, 0.0, 0.0, 1.5], tol=0.5)


def test_matrix_quaternion_has_a_nonnegative_scalar_part():
    """40 random rotations (Pinocchio's own quaternion has w < 0 for about a third): the
    quaternion has w >= 0 and gives back the rotation (1e-14)."""
    rng = np.random.default_rng(6)
    negative = 0
    for w in 2.0 * rng.normal(size=(40, 3)):
        R = pin.exp3(w)
        negative += pin.Quaternion(R).coeffs()[3] < 0
        q = rotation.matrix_quaternion(R)
        assert q[3] >= 0
        x, y, z, s = q
        assert_close(pin.Quaternion(s, x, y, z).toRotationMatrix(), R, 1e-14, "round trip")
    assert negative > 0


@pytest.mark.parametrize("angle", [0.0, 3e-7, 9e-7, 2e-6, 0.5, 1.3])
def test_exp3_equals_pinocchio_at_zero_and_on_the_series_branch(angle):
    """exp3 is Pinocchio's exp3 (1e-15) at zero, on its series branch (< 1e-6 rad) and beyond,
    one vector and a (2, 2, 3) batch of it."""
    w = _axis_vectors([angle], seed=11)[0]
    assert_close(rotation.exp3(w), pin.exp3(w), 1e-15, f"exp3 at {angle} rad")
    batch = rotation.exp3(np.tile(w, (2, 2, 1)))
    assert batch.shape == (2, 2, 3, 3)
    assert_close(batch[1, 0], pin.exp3(w), 1e-15, "batched exp3")


def _half_turns(count: int, seed: int = 1) -> np.ndarray:
    """Rotations by exactly pi, R = 2 n n^T - I, about random unit axes n."""
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(count, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return 2 * n[:, :, None] * n[:, None, :] - np.eye(3)


def test_batched_log3_at_half_turns_equals_pinocchio():
    """Half turns whose trace rounds below -1 (x = (3 - tr R)/2 past 2) and near-pi rotations
    in a (2, 6, 3, 3) batch: every rotation vector equals Pinocchio's log3 (1e-12 rad)."""
    R = _half_turns(6)
    R[::2] *= 1.0 + 1e-15  # rounding as a product of rotations leaves it: trace -1 - 1e-15
    x = (3.0 - np.trace(R, axis1=1, axis2=2)) / 2.0
    assert np.any(x > 2.0)  # the rounding the clip of x is there for
    near = np.array([pin.exp3(w) for w in _axis_vectors([np.pi - 1e-3, np.pi - 0.05, 1.0,
                                                          0.2, np.pi - 1e-6, 3.0], seed=4)])  # fmt: skip
    batch = np.concatenate([R, near]).reshape(2, 6, 3, 3)
    W = rotation.log3(batch)
    assert W.shape == (2, 6, 3)
    for i in range(2):
        for j in range(6):
            expected = pin.log3(batch[i, j])
            got = W[i, j]
            if np.linalg.norm(expected) > np.pi - 1e-9:  # a half turn: w and -w are both right
                got = got if got @ expected > 0 else -got
            assert_close(got, expected, 1e-12, f"log3 [{i}, {j}]")


def test_log3_of_an_integer_matrix():
    """An integer rotation matrix (a quarter turn about z) has the rotation vector (0, 0, pi/2)
    (1e-15 rad)."""
    R = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert_close(rotation.log3(R), [0.0, 0.0, np.pi / 2], 1e-15, "log3 of ints")


@pytest.mark.parametrize("x", [2.0, 2.0 + 4e-16])
def test_theta_over_sin_is_finite_at_pi(x):
    """g(x) at theta = pi (x = 2, and a rounding past it) is finite and large (the closed
    form's argument is kept below 2)."""
    g = float(rotation.theta_over_sin(np.array(x)))
    assert np.isfinite(g) and g > 1e6
