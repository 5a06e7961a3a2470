"""Bounding capsules fitted to a URDF's collision meshes, one per collision object, cached.

Each capsule's axis is the vertices' principal direction through their centroid, its radius the
largest distance of a vertex from that line, and each end pulled in as far as every vertex stays
within the radius of the segment: the capsule contains every vertex, hence (being convex) the
mesh's convex hull.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ikopt.scene.link_primitive import LinkPrimitive


def bounding_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(a, b, radius) [m] of a capsule containing ``points`` (K, 3)."""
    P = np.asarray(points, dtype=float)
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    u = vt[0]
    s = (P - c) @ u
    rho = np.linalg.norm((P - c) - np.outer(s, u), axis=1)
    r = float(rho.max()) * (1 + 1e-9) + 1e-12
    reach = np.sqrt(np.maximum(r**2 - rho**2, 0.0))
    hi = float(np.max(s - reach))
    lo = float(np.min(s + reach))
    if lo > hi:
        lo = hi = 0.5 * (lo + hi)
    return c + lo * u, c + hi * u, r


@functools.lru_cache(maxsize=8)
def _fitted(path: str) -> tuple[tuple[str, str, tuple, tuple, float], ...]:
    import pinocchio as pin

    from ikopt.scene.exact import _package_dirs

    model = pin.buildModelFromUrdf(path)
    gmodel = pin.buildGeomFromUrdf(
        model, path, pin.COLLISION, package_dirs=_package_dirs(Path(path))
    )
    out = []
    for obj in gmodel.geometryObjects:
        g = obj.geometry
        if hasattr(g, "vertices"):
            V = np.asarray(g.vertices())
        elif hasattr(g, "halfSide"):
            h = np.asarray(g.halfSide)
            V = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        else:
            continue
        frame = model.frames[obj.parentFrame]
        M = frame.placement.inverse() * obj.placement  # mesh in its frame
        V = V @ M.rotation.T + M.translation
        a, b, r = bounding_capsule(V)
        out.append((obj.name, frame.name, tuple(a), tuple(b), r))
    return tuple(out)


def fitted_primitives(urdf: str | Path, robot=None) -> tuple[LinkPrimitive, ...]:
    """One bounding capsule per collision object of ``urdf`` (on its frame); with ``robot``,
    only those whose frame the robot's model has."""
    out = []
    for name, frame, a, b, r in _fitted(str(Path(urdf).resolve())):
        if robot is not None and not robot.model.existFrame(frame):
            continue
        out.append(LinkPrimitive(frame, a, r, b=b, name=name))
    return tuple(out)
