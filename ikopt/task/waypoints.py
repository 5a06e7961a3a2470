"""Time-stamped pose waypoints (CSV files) and their C2 interpolation.

File: a header row, then one waypoint per row, comma-separated:
``t, x, y, z, qx, qy, qz, qw`` (unit quaternions) or ``t, x, y, z, roll, pitch, yaw``
(R = Rz(yaw) Ry(pitch) Rx(roll), URDF's), in [s], [m], [-] or [rad]. Times start at 0 and
increase; at least ``MIN_WAYPOINTS`` rows. Every value must be finite, every quaternion of norm
1 within 1e-6. Errors are one line ``FILE: row K.COLUMN = VALUE: reason``.

Interpolation (the path starts and ends at rest, as the thesis's profiles do):

* position: a cubic spline with zero end velocities (``scipy.interpolate.CubicSpline``,
  clamped): C2, through every waypoint, with its analytic first and second derivatives;
* orientation: a cubic spline in the tangent space of one base orientation, mapped back by
  the exponential: R(t) = R_b exp3(r(t)), r_i = log3(R_b^T R_i), R_b the middle waypoint's
  rotation, r(t) the clamped cubic spline of the r_i. It is C2 on SO(3) (exp3 is smooth), passes
  through every waypoint exactly (R_b exp3(log3(R_b^T R_i)) = R_i), and its derivatives are
  analytic: the body angular velocity is Jr(r) r' (Jr: SO(3)'s right Jacobian), the world one
  omega = R Jr(r) r', and omega' = R (Jr(r) r'' + d/dt[Jr(r)] r') (world and body angular
  accelerations are related by R alone, since omega_b x omega_b = 0); the exact derivatives are
  CasADi's. Chosen over squad (C1 only: its angular acceleration jumps at the waypoints, which
  the acceleration-level methods and PMKE's splines would see) and over the cumulative cubic
  B-spline on SO(3) (C2, but it approximates its control points instead of passing through
  them; making it interpolate needs an iterative solve). Its limit: every orientation of the
  path must lie within pi of the base (the chart of log3), checked on a dense sample; a path
  turning by less than pi either side of its middle waypoint satisfies it.
"""

from __future__ import annotations

import contextlib
import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ikopt.errors import ConfigError
from ikopt.files import read_bounded
from ikopt.task import rotation
from ikopt.task.orientation import OrientationReference, OrientationSample
from ikopt.task.profile import Profile
from ikopt.task.trajectory import TaskSample, Trajectory

if TYPE_CHECKING:  # scipy.interpolate is imported on use: start-up stays short
    from scipy.interpolate import CubicSpline

MIN_WAYPOINTS = 3
QUATERNION_COLUMNS = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
RPY_COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw")
#: The most waypoints a file may hold [rows]: the reach check of every waypoint, the splines and
#: their dense chart check stay within seconds (scripts/bench/bench_waypoints.py).
MAX_WAYPOINTS = 20_000
#: The largest waypoint file read [bytes] (a row of eight 15-digit numbers is about 140).
MAX_WAYPOINT_BYTES = 8 * 2**20
#: Margin [rad] below pi that the tangent-space spline must keep from its base.
CHART_MARGIN = 1e-3


@dataclass(frozen=True)
class Waypoints:
    """Times ``t`` (N,) [s], positions ``p`` (N, 3) [m], rotations ``R`` (N, 3, 3)."""

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    source: str = ""


def read_waypoints(path: str | Path) -> Waypoints:
    """Read and check a waypoint CSV file (module docstring): at most :data:`MAX_WAYPOINTS`
    rows (and :data:`MAX_WAYPOINT_BYTES`), refused before they are parsed; parsed in one
    vectorised pass (a file with a bad cell is parsed again row by row to name it)."""
    path = Path(path)
    where = str(path)
    text = read_bounded(
        path, MAX_WAYPOINT_BYTES,
        too_large=f"larger than a waypoint file may be (at most {MAX_WAYPOINT_BYTES // 2**20} MiB; "
        f"at most {MAX_WAYPOINTS:,} waypoints)",
        not_text="not UTF-8 text",
    )  # fmt: skip
    lines = [line for line in text.splitlines() if line.strip(" \t,")]
    if not lines:
        raise ConfigError(where, "<header>", "", "the file is empty")
    header_cells = [c.strip() for c in next(csv.reader(lines[:1]))]
    header = tuple(c.lower() for c in header_cells)
    if header not in (QUATERNION_COLUMNS, RPY_COLUMNS):
        raise ConfigError(
            where, "<header>", ", ".join(header_cells),
            f"expected columns {', '.join(QUATERNION_COLUMNS)} or {', '.join(RPY_COLUMNS)}",
        )  # fmt: skip
    data = lines[1:]
    if len(data) < MIN_WAYPOINTS:
        raise ConfigError(
            where, "<rows>", len(data),
            f"the cubic splines need at least {MIN_WAYPOINTS} waypoints",
        )  # fmt: skip
    if len(data) > MAX_WAYPOINTS:
        raise ConfigError(
            where, "<rows>", len(data),
            f"more waypoints than a path may have (at most {MAX_WAYPOINTS:,}; resample it)",
        )  # fmt: skip
    values = _parse(data, header, where)
    t = values[:, 0]
    if t[0] != 0.0:
        raise ConfigError(where, "row 1.t", float(t[0]), "times start at 0")
    for k in np.flatnonzero(np.diff(t) <= 0):
        raise ConfigError(
            where, f"row {k + 2}.t", float(t[k + 1]),
            f"times must increase (row {k + 1} has t = {t[k]:g})",
        )  # fmt: skip
    if header == QUATERNION_COLUMNS:
        R, bad = rotation.quaternion_matrices(values[:, 4:8])
        if bad is not None:
            norm = float(np.linalg.norm(values[bad, 4:8]))
            raise ConfigError(
                where, f"row {bad + 1}.quaternion", values[bad, 4:].tolist(),
                f"not a unit quaternion (norm {norm:.6g})",
            )  # fmt: skip
    else:
        R = rotation.rpy_matrices(values[:, 4:7])
    return Waypoints(t=t, p=values[:, 1:4].copy(), R=R, source=where)


def _parse(data: list[str], header: tuple[str, ...], where: str) -> np.ndarray:
    """The rows as an (N, columns) array of finite numbers: one vectorised parse, and, when it
    fails or finds a number that is not finite, the row-by-row reading that names the cell."""
    with contextlib.suppress(ValueError):
        values = np.loadtxt(data, delimiter=",", ndmin=2, dtype=float, comments=None)
        if values.shape == (len(data), len(header)) and np.all(np.isfinite(values)):
            return values
    values = np.empty((len(data), len(header)))
    for k, row in enumerate(csv.reader(data), start=1):
        row = [c.strip() for c in row]
        if len(row) != len(header):
            raise ConfigError(where, f"row {k}", row, f"expected {len(header)} values")
        for j, cell in enumerate(row):
            try:
                values[k - 1, j] = float(cell)
            except ValueError:
                raise ConfigError(where, f"row {k}.{header[j]}", cell, "not a number") from None
            if not np.isfinite(values[k - 1, j]):
                raise ConfigError(where, f"row {k}.{header[j]}", cell, "not a finite number")
    return values


def _clamped(t: np.ndarray, y: np.ndarray) -> CubicSpline:
    """The cubic spline through (t, y) with zero end velocities."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(t, y, axis=0, bc_type=((1, np.zeros(y.shape[1])), (1, np.zeros(y.shape[1]))))


def _sx_piecewise(spline: CubicSpline, t, derivative: int = 0):
    """The spline's ``derivative`` as a CasADi column of symbolic time ``t`` (within its range)."""
    breaks = spline.x
    pp = spline.derivative(derivative) if derivative else spline
    c = pp.c  # (order, pieces, dim)
    out = 0
    for i in range(len(breaks) - 1):
        u = t - breaks[i]
        poly = sum(ca.DM(c[k, i]) * u ** (c.shape[0] - 1 - k) for k in range(c.shape[0]))
        last = i == len(breaks) - 2
        inside = ca.logic_and(t >= breaks[i], t <= breaks[i + 1] if last else t < breaks[i + 1])
        out = out + ca.if_else(inside, poly, ca.DM.zeros(c.shape[2]))
    return out


@dataclass(frozen=True)
class _Duration(Profile):
    """The waypoints' time span as a profile (length: the polyline's length [m])."""

    length: float
    duration: float

    def __call__(self, t):  # not used: the spline gives positions directly
        raise NotImplementedError

    def symbolic(self, t):
        raise NotImplementedError


@dataclass(frozen=True)
class SplinePath(Trajectory):
    """The C2 position spline of waypoints (module docstring)."""

    waypoints: Waypoints
    spline: CubicSpline = field(init=False, repr=False)

    def __post_init__(self) -> None:
        w = self.waypoints
        object.__setattr__(self, "spline", _clamped(w.t, w.p))
        length = float(np.sum(np.linalg.norm(np.diff(w.p, axis=0), axis=1)))
        object.__setattr__(self, "profile", _Duration(length, float(w.t[-1])))
        object.__setattr__(self, "start", w.p[0].copy())

    @property
    def closed(self) -> bool:  # type: ignore[override]
        return bool(np.allclose(self.waypoints.p[0], self.waypoints.p[-1], atol=1e-12))

    def sample(self, t) -> TaskSample:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        s = self.spline
        return TaskSample(t=t, x=s(t), xd=s(t, 1), xdd=s(t, 2))

    def symbolic(self, t):
        s = self.spline
        return _sx_piecewise(s, t), _sx_piecewise(s, t, 1), _sx_piecewise(s, t, 2)

    def describe(self) -> dict:
        return {**super().describe(), "waypoints": len(self.waypoints.t),
                "file": self.waypoints.source}  # fmt: skip


def _sx_right_jacobian(w):
    """SO(3)'s right Jacobian of a symbolic rotation vector (smooth at zero)."""
    th2 = ca.dot(w, w)
    small = th2 < 1e-8
    t = ca.sqrt(ca.fmax(th2, 1e-8))
    b = ca.if_else(small, 0.5 - th2 / 24.0, (1.0 - ca.cos(t)) / t**2)
    c = ca.if_else(small, 1.0 / 6.0 - th2 / 120.0, (t - ca.sin(t)) / t**3)
    K = ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )
    return ca.SX.eye(3) - b * K + c * (K @ K)


def _chart_terms(base: np.ndarray):
    """The named function (r, r', r'') -> (R, omega, omega') of R = base exp3(r)."""
    r, rd, rdd = (ca.SX.sym(n, 3) for n in ("r", "rd", "rdd"))
    R = ca.DM(base) @ rotation.sx_exp3(r)
    Jr = _sx_right_jacobian(r)
    wb = Jr @ rd
    wb_dot = Jr @ rdd + ca.jtimes(wb, r, rd)
    return ca.Function(
        "waypoint_orientation", [r, rd, rdd], [rotation.sx_flat(R), R @ wb, R @ wb_dot],
        ["r", "rd", "rdd"], ["R", "omega", "omega_dot"],
    )  # fmt: skip


@dataclass(frozen=True)
class SplineOrientation(OrientationReference):
    """The C2 orientation spline of waypoints on the chart of the middle waypoint's rotation."""

    waypoints: Waypoints
    start: np.ndarray = field(init=False)
    base: np.ndarray = field(init=False, repr=False)
    spline: CubicSpline = field(init=False, repr=False)
    terms: ca.Function = field(init=False, repr=False)

    def __post_init__(self) -> None:
        w = self.waypoints
        base = w.R[len(w.t) // 2]
        r = rotation.log3(np.swapaxes(base, -1, -2)[None] @ w.R)
        object.__setattr__(self, "start", w.R[0].copy())
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "spline", _clamped(w.t, r))
        object.__setattr__(self, "terms", _chart_terms(base))
        dense = self.spline(np.linspace(0.0, w.t[-1], 50 * len(w.t) + 1))
        worst = float(np.max(np.linalg.norm(dense, axis=1)))
        if worst > np.pi - CHART_MARGIN:
            raise ConfigError(
                w.source, "<orientation>", round(worst, 4),
                "the orientations turn by pi or more from the middle waypoint's: the spline's "
                "chart cannot hold them (split the path)",
            )  # fmt: skip

    @property
    def closed(self) -> bool:
        R = self.waypoints.R
        return bool(np.allclose(R[0], R[-1], atol=1e-12))

    def sample(self, t) -> OrientationSample:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.waypoints.t[-1])
        s = self.spline
        R, w, wd = self.terms.map(len(t))(s(t).T, s(t, 1).T, s(t, 2).T)
        return OrientationSample(
            t, np.asarray(R).T.reshape(len(t), 3, 3), np.asarray(w).T, np.asarray(wd).T
        )

    def symbolic(self, t):
        s = self.spline
        R, w, wd = self.terms(_sx_piecewise(s, t), _sx_piecewise(s, t, 1), _sx_piecewise(s, t, 2))
        return rotation.sx_unflat(R), w, wd

    def describe(self) -> dict:
        return {**super().describe(), "waypoints": len(self.waypoints.t)}
