"""BatchFunction: a per-configuration CasADi function mapped over a batch and evaluated
through a buffer, against the function called configuration by configuration."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ikopt.model.batch import BatchFunction


def _fn() -> ca.Function:
    q, r = ca.SX.sym("q", 3), ca.SX.sym("r", 2)
    return ca.Function("f", [q, r], [ca.vertcat(ca.sin(q[0]) * r[0], q[1] * q[2] + r[1]),
                                     ca.vec(ca.jacobian(ca.sin(q) * q[2], q))])  # fmt: skip


@pytest.mark.parametrize("compiled", [False, True])
def test_batch_equals_one_by_one(compiled):
    """Outputs (B, size) row b equal the function at row b's inputs (1e-14), compiled or not."""
    f = _fn()
    rng = np.random.default_rng(0)
    Q, R = rng.standard_normal((5, 3)), rng.standard_normal((5, 2))
    a, J = BatchFunction(f, 5, compiled=compiled)(Q, R)
    for b in range(5):
        ref_a, ref_J = (np.asarray(v).ravel(order="F") for v in f(Q[b], R[b]))
        np.testing.assert_allclose(a[b], ref_a, rtol=0, atol=1e-14)
        np.testing.assert_allclose(J[b], ref_J, rtol=0, atol=1e-14)


def test_wrong_batch_size_is_refused():
    """Inputs of another batch size or row size raise instead of overrunning the buffer."""
    fn = BatchFunction(_fn(), 4)
    with pytest.raises(ValueError, match="batch of 4"):
        fn(np.zeros((3, 3)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="batch of 4"):
        fn(np.zeros((4, 2)), np.zeros((4, 2)))


def test_pickled_batch_function_evaluates_the_same():
    """A BatchFunction survives pickling (its buffer rebuilt): the same outputs (exactly)."""
    import pickle

    fn = BatchFunction(_fn(), 3)
    rng = np.random.default_rng(2)
    Q, R = rng.standard_normal((3, 3)), rng.standard_normal((3, 2))
    for a, b in zip(fn(Q, R), pickle.loads(pickle.dumps(fn))(Q, R), strict=True):
        np.testing.assert_array_equal(a, b)
