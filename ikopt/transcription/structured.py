"""Exact NLP derivatives assembled from per-node derivatives (the transcription's structure).

Every quantity of the transcribed NLP is a per-node function c(z_k, x_ref_k) of the node
variables z_k (q_k and the backward and central velocities and accelerations), and z = A x is linear in the decision vector x (the finite
differences of :mod:`ikopt.transcription.differences`). The objective and the constraints are
fixed linear combinations K of the stacked node outputs: [f; g] = K vec(c_1 ... c_N). Hence

* the Jacobian of [f; g] is K blockdiag(dc/dz_k) A,
* the Hessian of the Lagrangian lam_f f + lam_g^T g is A^T blockdiag(H_k) A, where H_k is the
  Hessian of mu_k^T c(z_k) with the node multipliers vec(mu) = K^T [lam_f; lam_g].

The per-node Jacobian and Hessian are SX functions of one node (built once, a few thousand
instructions), mapped over the grid; the assembly is one constant sparse matrix-vector product
per derivative (:func:`assembly`). CasADi's own derivatives of the mapped graph pay every
colouring direction over the whole grid (not expanded) or build the Hessian of the whole
expanded graph symbolically (expanded); both are measured in BENCHMARKS.md.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

#: The names of the per-node functions, in :class:`NodeDerivatives`'s field order.
NODE_FUNCTIONS = ("node_value", "node_jacobian", "node_hessian", "node_objective_gradient")


@dataclass(frozen=True)
class NodeDerivatives:
    """Per-node SX functions of z (the node function's inputs but the last, stacked: q [rad],
    velocities [rad/s], accelerations [rad/s^2]) and x_ref: ``value`` -> c (R), ``jacobian`` ->
    dc/dz (R x nz), ``hessian`` (with node multipliers mu (R)) -> d^2 (mu^T c) / dz^2 (nz x nz);
    ``objective_gradient`` -> the Jacobian of the objective's rows ``objective_rows`` of c alone
    (rows x nz)."""

    value: ca.Function
    jacobian: ca.Function
    hessian: ca.Function
    objective_gradient: ca.Function
    objective_rows: tuple[int, ...]


def node_derivatives(node_fn: ca.Function, objective_rows: tuple[int, ...]) -> NodeDerivatives:
    """The per-node value, Jacobian and Hessian of ``node_fn`` ``(z parts ..., x_ref) -> outs``
    (its outputs stacked into one column c; rows ``objective_rows`` are the objective's
    integrands)."""
    sizes = [node_fn.size1_in(i) for i in range(node_fn.n_in() - 1)]
    z = ca.SX.sym("z", sum(sizes))
    xr = ca.SX.sym("x_ref", node_fn.size1_in(node_fn.n_in() - 1))
    cuts = np.cumsum([0, *sizes])
    outs = node_fn(*[z[int(a) : int(b)] for a, b in itertools.pairwise(cuts)], xr)
    outs = outs if isinstance(outs, (list, tuple)) else [outs]
    c = ca.vertcat(*[ca.vec(o) for o in outs])
    mu = ca.SX.sym("mu", c.numel())
    J = ca.jacobian(c, z)
    H, _ = ca.hessian(ca.dot(mu, c), z)
    opts = {"cse": True}
    return NodeDerivatives(
        value=ca.Function("node_value", [z, xr], [c], ["z", "x_ref"], ["c"], opts),
        jacobian=ca.Function("node_jacobian", [z, xr], [J], ["z", "x_ref"], ["J"], opts),
        hessian=ca.Function("node_hessian", [z, xr, mu], [H], ["z", "x_ref", "mu"], ["H"], opts),
        objective_gradient=ca.Function(
            "node_objective_gradient",
            [z, xr],
            [ca.jacobian(c[list(objective_rows)], z)],
            ["z", "x_ref"],
            ["J"],
            opts,
        ),
        objective_rows=tuple(objective_rows),
    )


def _pattern(sparsity: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = sparsity.get_triplet()
    return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)


def assembly(
    node_sparsity: ca.Sparsity, nodes: int, A: sp.csr_matrix, left: sp.csr_matrix, upper: bool
) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray, tuple[int, int]]:
    """The constant map T from the nonzeros of the mapped node blocks (each of
    ``node_sparsity``, placed on the block diagonal in node order) to the nonzeros of
    ``left @ blockdiag @ A`` (``upper``: of the upper triangle of A^T blockdiag A, ``left``
    unused). Returns T, the result's row and column indices (its nonzeros in T's row order) and
    its shape."""
    br, bc = _pattern(node_sparsity)
    nr, nc = node_sparsity.size1(), node_sparsity.size2()
    k = np.repeat(np.arange(nodes), len(br))
    rows = np.tile(br, nodes) + k * nr  # block-diagonal row of each mapped nonzero
    cols = np.tile(bc, nodes) + k * nc
    e = np.arange(len(rows))
    A = sp.csr_matrix(A)
    if upper:
        L, Rm = A.T.tocsr(), A  # H = A^T B A
        shape = (A.shape[1], A.shape[1])
    else:
        L, Rm = sp.csr_matrix(left), A  # J = K B A
        shape = (left.shape[0], A.shape[1])
    Lc = sp.csc_matrix(L)
    # entries (out_row, out_col, value, e): L[:, row] x A[col, :] for every mapped nonzero e
    l_len = np.diff(Lc.indptr)[rows]
    r_len = np.diff(Rm.indptr)[cols]
    out_r, out_c, val, src = [], [], [], []
    for li in range(int(l_len.max(initial=0))):
        for ri in range(int(r_len.max(initial=0))):
            ok = (l_len > li) & (r_len > ri)
            if not ok.any():
                continue
            lp = Lc.indptr[rows[ok]] + li
            rp = Rm.indptr[cols[ok]] + ri
            out_r.append(Lc.indices[lp])
            out_c.append(Rm.indices[rp])
            val.append(Lc.data[lp] * Rm.data[rp])
            src.append(e[ok])
    out_r, out_c = np.concatenate(out_r), np.concatenate(out_c)
    val, src = np.concatenate(val), np.concatenate(src)
    keep = val != 0
    if upper:
        keep &= out_r <= out_c
    out_r, out_c, val, src = out_r[keep], out_c[keep], val[keep], src[keep]
    # the result's nonzeros in column-major order (CasADi's)
    lin = out_c * shape[0] + out_r
    uniq, pos = np.unique(lin, return_inverse=True)
    T = sp.csr_matrix((val, (pos, src)), shape=(len(uniq), len(rows)))
    return T, uniq % shape[0], uniq // shape[0], shape


def casadi_sparse(T: sp.spmatrix) -> ca.DM:
    """A scipy sparse matrix as a sparse CasADi DM."""
    T = sp.csc_matrix(T)
    T.sort_indices()
    spy = ca.Sparsity(T.shape[0], T.shape[1], T.indptr.tolist(), T.indices.tolist())
    return ca.DM(spy, T.data.tolist())


def place(values: ca.MX, rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]) -> ca.MX:
    """An MX matrix of ``shape`` with nonzeros ``values`` at (rows, cols) (column-major)."""
    spy = ca.Sparsity.triplet(shape[0], shape[1], rows.tolist(), cols.tolist())
    return ca.MX(spy, values)
