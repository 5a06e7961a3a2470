"""Kinematic indices of §5.3.3 for a batch of configurations (from J and M).

* manipulability w = sqrt(det(J J^T)) = prod sigma_i (eq. 3-13) [m^m];
* dynamic manipulability w_d = sqrt(det(J+^T M^T M J+)) (eq. 3-18, the thesis's form, which grows
  near singularities) [-, SI values];
* condition number k = sigma_max / sigma_min of J (eq. 5-11/5-12) [-];
* worst-case velocity index mu = 1 / max_i ||row_i(J+)||_2 (eq. 5-14, rows of J+) [m/rad];
* spectral radius of M, rho = lambda_max(M) (eq. 5-8) [kg m^2].
"""

from __future__ import annotations

import numpy as np

INDEX_NAMES = (
    "manipulability",
    "dynamic_manipulability",
    "condition_number",
    "worst_case_velocity",
    "spectral_radius",
)


def kinematic_indices(J: np.ndarray, M: np.ndarray) -> dict[str, np.ndarray]:
    """The five indices for J (B, m, n) and M (B, n, n); each value has shape (B,)."""
    sigma = np.linalg.svd(J, compute_uv=False)
    Jp = np.linalg.pinv(J)
    MJp = M @ Jp
    gram = np.swapaxes(MJp, 1, 2) @ MJp
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = sigma[:, 0] / sigma[:, -1]
        worst = 1.0 / np.max(np.linalg.norm(Jp, axis=2), axis=1)
    return {
        "manipulability": np.prod(sigma, axis=1),
        "dynamic_manipulability": np.sqrt(np.clip(np.linalg.det(gram), 0.0, None)),
        "condition_number": cond,
        "worst_case_velocity": worst,
        "spectral_radius": np.linalg.eigvalsh(M)[:, -1],
    }
