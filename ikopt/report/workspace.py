"""Workspace study outputs, written atomically into one folder:

* ``lines.csv``: every line of every workspace (rule, length [m], end point [m], total energy
  [J], kinetic-energy integral [J s], ...);
* ``workspaces.csv``: per workspace, lines per rule, mean and max reach [m], reached area [m^2];
* ``correlation.csv``, ``canonical.csv`` and ``tables.md``: Tables 5-2 to 5-8 (Pearson r of
  kinetic energy with each index; canonical correlations and coefficients);
* ``ki.yaml``: eq. 5-15's KI formula for PMCI (``ki_file`` of the local planner);
* ``workspace.json``: settings, all of the above, timings, versions;
* ``figures/<workspace>_<quantity>.png``: contour maps over the reached region of total energy,
  kinetic energy and manipulability (Figures 5-2 to 5-9), the reach boundary and the start arm
  (planar tasks); ``figures/<workspace>_sphere.png``: reach and total energy over the direction
  sphere (spatial tasks);
* ``tasks/``: every batch's record (:mod:`ikopt.execution.store`), what ``--resume`` reads;
* with ``save_points``, ``points/<workspace>.npz``: every logged node.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

import numpy as np

from ikopt.execution import RecordStore
from ikopt.files import staged_folder
from ikopt.report.writer import jsonable, versions
from ikopt.studies.correlation import SUBSETS, WorkspaceStatistics, ki_formula
from ikopt.studies.workspace import (
    WorkspaceResult,
    WorkspaceRun,
    reached_area,
    reached_volume,
    rule_counts,
)

#: Contour-map quantities: series name -> (title, colour-bar label).
MAPS = {
    "total_energy": ("Total energy", "total energy (eq. 5-5) [J]"),
    "kinetic_energy": ("Kinetic energy", "kinetic energy [J]"),
    "manipulability": ("Manipulability", "manipulability [m$^2$]"),
}
SHORT = {
    "manipulability": "Man.",
    "dynamic_manipulability": "Dyn. Man.",
    "condition_number": "Cond. Number",
    "spectral_radius": "Inertia spectral radius",
    "worst_case_velocity": "Worst case velocity",
}
#: Points per contour map at most (every line is thinned uniformly along its length).
MAX_MAP_POINTS = 60_000


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()


def _pct(v) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{100 * v:.2f}%"


def _num(v) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.4g}"


def workspace_rows(result: WorkspaceResult) -> list[dict]:
    rows = []
    for w in result.workspaces:
        lengths = np.array([r.length for r in w.lines])
        counts = rule_counts(w)
        rows.append({
            "workspace": w.label, "configuration": w.configuration, "method": w.method,
            "lines": len(w.lines), **{f"rule_{k}": v for k, v in sorted(counts.items())},
            "mean_reach_m": float(lengths.mean()), "max_reach_m": float(lengths.max()),
            **({"reached_volume_m3": reached_volume(w)} if _spatial(w)
               else {"reached_area_m2": reached_area(w)}),
            "logged_nodes": len(w.points["t"]),
            "cpu_s": w.cpu_s,
        })  # fmt: skip
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return [{k: r.get(k, 0) for k in keys} for r in rows]


def _spatial(run: WorkspaceRun) -> bool:
    return len(run.lines[0].end) == 3 if run.lines else False


def markdown_tables(stats: list[WorkspaceStatistics], ki: dict) -> str:
    methods = list(dict.fromkeys(s.method for s in stats))
    configs = list(dict.fromkeys(s.configuration for s in stats))
    by = {(s.configuration, s.method): s for s in stats}
    names = list(SHORT)
    out = []
    for m in methods:
        out += [f"**Pearson correlation of kinetic energy with each index, {m.upper()}** "
                "(Tables 5-2 to 5-4; signed)", "",
                "| configuration | " + " | ".join(SHORT[n] for n in names) + " | nodes |",
                "| --- |" + " ---: |" * (len(names) + 1)]  # fmt: skip
        for c in configs:
            s = by.get((c, m))
            if s is None:
                continue
            out.append(f"| {c} | " + " | ".join(_pct(s.pearson.get(n)) for n in names)
                       + f" | {s.samples} |")  # fmt: skip
        out.append("")
    for label, title in (("pair", "dynamic manipulability and condition number (Table 5-5)"),
                         ("all", "all five indices (Table 5-6)")):  # fmt: skip
        out += [f"**Canonical correlation of kinetic energy with {title}**", "",
                "| method | " + " | ".join(configs) + " |", "| --- |" + " ---: |" * len(configs)]  # fmt: skip
        for m in methods:
            cells = [_pct(by[(c, m)].canonical[label].correlation) if (c, m) in by
                     and label in by[(c, m)].canonical else "-" for c in configs]  # fmt: skip
            out.append(f"| {m.upper()} | " + " | ".join(cells) + " |")
        out.append("")
    for m in methods:
        for label in ("all", "pair"):
            subset = SUBSETS[label]
            out += [f"**Canonical coefficients, {m.upper()}, {'all five indices' if label == 'all' else 'pair'}** "
                    "(raw units, unit-variance canonical variate; Tables 5-7, 5-8; z-score "
                    "coefficients in canonical.csv)", "",
                    "| index | " + " | ".join(configs) + " |", "| --- |" + " ---: |" * len(configs)]  # fmt: skip
            for i, n in enumerate(subset):
                cells = []
                for c in configs:
                    fit = by[(c, m)].canonical.get(label) if (c, m) in by else None
                    cells.append("-" if fit is None else _num(fit.raw[i]))
                out.append(f"| {SHORT[n]} | " + " | ".join(cells) + " |")
            out.append("")
    out += [f"**KI (eq. 5-15)**: mean over {ki.get('configurations', 0)} configurations of "
            f"{str(ki.get('method', '')).upper()}'s raw pair coefficients: KI = "
            f"{_num(ki['dynamic_manipulability'])} * w_d + {_num(ki['condition_number'])} * k "
            "(thesis: 31.0116 * w_d + 0.1234 * k)", ""]  # fmt: skip
    return "\n".join(out)


def ki_yaml(ki: dict, source: str) -> str:
    return (
        "# Configuration index of eq. 5-15, KI = a * w_d + b * k, from `ikopt workspace`:\n"
        f"# the mean over {ki.get('configurations', 0)} configurations of {ki.get('method', '')}'s\n"
        "# canonical coefficients (raw units, unit-variance canonical variate) of kinetic energy\n"
        "# on dynamic manipulability (eq. 3-18) and condition number. For PMCI: planner key\n"
        "# `ki_file: <this file>`.\n"
        f"dynamic_manipulability: {ki['dynamic_manipulability']!r}   # a\n"
        f"condition_number: {ki['condition_number']!r}   # b\n"
        f'description: "workspace study {source}, method {ki.get("method", "")}"\n'
    )


def _triangulation(run: WorkspaceRun, keep: np.ndarray, directions: int):
    """Delaunay triangles over the kept nodes, masked to those within one line or between two
    neighbouring lines (so unreached gaps between lines stay empty)."""
    import matplotlib.tri as mtri

    x = run.points["x"][keep]
    line = run.points["line"][keep]
    tri = mtri.Triangulation(x[:, 0], x[:, 1])
    lines = line[tri.triangles]
    lo, hi = lines.min(axis=1), lines.max(axis=1)
    mid = np.median(lines, axis=1)
    span = hi - lo
    ok = (span <= 1) | (span == directions - 1)
    ok &= (mid == lo) | (mid == hi)  # at most two distinct lines
    tri.set_mask(~ok)
    return tri


def _thinning(run: WorkspaceRun, limit: int, t_step: float) -> np.ndarray:
    """Keep every stride-th logged node of every line, so that at most about ``limit`` remain
    (``t_step`` [s] is the logging interval)."""
    t = run.points["t"]
    stride = max(1, int(np.ceil(len(t) / limit)))
    return np.round(t / t_step).astype(int) % stride == 0


def contour_map(
    run: WorkspaceRun, quantity: str, robot, directions: int, start: np.ndarray, t_step: float
):
    """Contour map of ``quantity`` over the reached region (nodes logged every ``t_step`` [s]),
    the reach boundary and the start arm (base at the origin)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    title, label = MAPS[quantity]
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    sel = _thinning(run, MAX_MAP_POINTS, t_step) & np.isfinite(run.points[quantity])
    if sel.sum() >= 3:
        tri = _triangulation(run, sel, directions)
        v = run.points[quantity][sel]
        hi = float(np.percentile(v, 99))
        lo = float(np.min(v))
        levels = np.linspace(lo, hi if hi > lo else lo + 1e-12, 21)
        cs = ax.tricontourf(tri, np.minimum(v, hi), levels=levels, cmap="viridis", extend="max")
        fig.colorbar(cs, ax=ax, label=label + " (colours capped at the 99th percentile)")
    boundary = run.boundary()
    closed = np.vstack([boundary, boundary[:1]])
    ax.plot(closed[:, 0], closed[:, 1], "-", color="tab:red", lw=0.8, label="reach boundary")
    arm = robot.drawing_points(run.q0)[:, :2]
    ax.plot(arm[:, 0], arm[:, 1], "-o", color="k", lw=2.5, ms=4, label="start configuration")
    ax.plot(*start[:2], "*", color="white", mec="k", ms=11, label="start point x0")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title}, configuration {run.configuration}, {run.method.upper()}")
    ax.legend(loc="lower left", fontsize=7)
    ax.grid(alpha=0.3)
    # a fixed layout: tight_layout measured every tick label again, 40% of a map's time
    fig.subplots_adjust(left=0.11, right=0.93, bottom=0.09, top=0.94)
    return fig


def sphere_map(run: WorkspaceRun):
    """Reach [m] and total energy (eq. 5-5) [J] of every line over the direction sphere
    (Mollweide projection of azimuth and elevation), one marker per direction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    az = np.array([r.angle for r in run.lines])
    el = np.array([r.elevation for r in run.lines], dtype=float)
    lon = np.mod(az + np.pi, 2 * np.pi) - np.pi  # (-pi, pi], +x at the centre
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.8), subplot_kw={"projection": "mollweide"})
    size = max(4.0, min(40.0, 12000.0 / max(len(run.lines), 1)))
    for ax, (name, label) in zip(axes, (("length", "reach [m]"),
                                        ("total_energy", "total energy (eq. 5-5) [J]"))):  # fmt: skip
        v = np.array([getattr(r, name) for r in run.lines])
        hi = float(np.percentile(v, 99)) if len(v) else 1.0
        sc = ax.scatter(lon, el, c=np.minimum(v, hi), s=size, cmap="viridis", vmax=hi)
        fig.colorbar(sc, ax=ax, shrink=0.7, label=label)
        ax.set_title(f"{label.split(' [')[0]} over the line direction", fontsize=9)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"configuration {run.configuration}, {run.method.upper()}: {len(run.lines)} "
                 "directions (azimuth from +x, elevation from the x-y plane)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    return fig


def _draw_figure(context, item) -> None:
    """Draw and save one figure: ``item`` = (workspace index, quantity or None for the sphere
    map); ``context`` = (figures folder, result, cfg)."""
    from ikopt.report.figures import save

    folder, result, cfg = context
    w = result.workspaces[item[0]]
    if item[1] is None:
        save(sphere_map(w), folder / f"{w.label}_sphere.png")
        return
    fig = contour_map(w, item[1], cfg.robot, result.directions, w.start, cfg.dt * cfg.log_every)
    save(fig, folder / f"{w.label}_{item[1]}.png")


def write_figures(staging: Path, result: WorkspaceResult, cfg, processes: int = 1) -> None:
    """Planar tasks: contour maps of :data:`MAPS`; spatial tasks: the sphere maps; drawn in
    ``processes`` forked processes (each figure is independent: 45 maps of a planar study)."""
    from ikopt.execution.processes import ProcessExecutor

    folder = staging / "figures"
    folder.mkdir()
    items = {}
    for i, w in enumerate(result.workspaces):
        if _spatial(w):
            items[f"{w.label}_sphere"] = (i, None)
            continue
        for quantity in MAPS:
            if quantity in w.points:
                items[f"{w.label}_{quantity}"] = (i, quantity)
    for _ in ProcessExecutor(processes).run(_draw_figure, (folder, result, cfg), items):
        pass


def write_workspace(
    out_dir: Path,
    result: WorkspaceResult,
    stats: list[WorkspaceStatistics],
    cfg,
    timings: dict,
    figures: bool,
    store: RecordStore | None = None,
    overwrite: bool = False,
    processes: int = 1,
) -> Path:
    """Write every output of the study into ``out_dir`` (replaced in one rename; the task
    records of ``store`` are kept in it); the figures drawn in ``processes`` processes."""
    out_dir = Path(out_dir)
    with staged_folder(out_dir, "workspace", overwrite) as staging:
        lines = []
        for w in result.workspaces:
            for r in w.lines:
                row = dataclasses.asdict(r)
                end = row.pop("end")
                row.update({f"end_{'xyz'[i]}": v for i, v in enumerate(end)})
                lines.append(row)
        (staging / "lines.csv").write_text(_csv(lines), encoding="utf-8")
        summary = workspace_rows(result)
        (staging / "workspaces.csv").write_text(_csv(summary), encoding="utf-8")
        corr = [{"configuration": s.configuration, "method": s.method, "index": n, "pearson": r,
                 "nodes": s.samples} for s in stats for n, r in s.pearson.items()]  # fmt: skip
        (staging / "correlation.csv").write_text(_csv(corr), encoding="utf-8")
        canon = []
        for s in stats:
            for label, fit in s.canonical.items():
                for i, n in enumerate(fit.names):
                    canon.append({
                        "configuration": s.configuration, "method": s.method, "subset": label,
                        "correlation": fit.correlation, "index": n,
                        "standardized": fit.standardized[i], "raw": fit.raw[i],
                        "regression": fit.regression[i], "intercept": fit.intercept,
                        "nodes": fit.samples,
                    })  # fmt: skip
        (staging / "canonical.csv").write_text(_csv(canon), encoding="utf-8")
        ki = ki_formula(stats, cfg.ki_method)
        (staging / "tables.md").write_text(markdown_tables(stats, ki), encoding="utf-8")
        if np.isfinite(ki["dynamic_manipulability"]) and np.isfinite(ki["condition_number"]):
            (staging / "ki.yaml").write_text(ki_yaml(ki, cfg.source), encoding="utf-8")
        doc = {
            "config": cfg.source,
            "description": cfg.description,
            "robot": cfg.robot.name,
            "start_m": cfg.start,
            "starts_m": cfg.starts,
            "configurations_rad": cfg.configurations,
            "methods": list(cfg.methods),
            "settings": {
                "directions": cfg.directions,
                "direction_set": "fibonacci_sphere" if result.lines is not None
                and result.lines.spatial else "circle",
                "spacing_rad": 2 * np.pi / cfg.directions,
                "speed_m_s": cfg.speed, "dt_s": cfg.dt, "max_duration_s": cfg.max_duration,
                "joint_speed_limit_rad_s": cfg.joint_speed_limit,
                "tracking_error_limit_m": cfg.tracking_error_limit, "log_every": cfg.log_every,
                "lines_per_batch": cfg.lines_per_batch, "damping": cfg.damping,
                "feedback_gain": cfg.feedback_gain,
            },
            "workspaces": summary,
            "statistics": [{"configuration": s.configuration, "method": s.method,
                            "pearson": s.pearson, "nodes": s.samples,
                            "canonical": {k: f.as_dict() for k, f in s.canonical.items()}}
                           for s in stats],
            "ki": ki,
            "timings_s": timings,
            "versions": versions(),
        }  # fmt: skip
        (staging / "workspace.json").write_text(
            json.dumps(jsonable(doc), indent=2), encoding="utf-8"
        )
        if cfg.save_points:
            (staging / "points").mkdir()
            for w in result.workspaces:
                np.savez_compressed(staging / "points" / f"{w.label}.npz", **w.points)
        if figures:
            write_figures(staging, result, cfg, processes)
        if store is not None:
            store.link_into(staging)
    return out_dir
