"""Chapter 5, free-floating arm (§5.5): the straight-path workspace of planar3r_floating
from configuration 4 with the base attitude held (`ikopt workspace
configs/workspace_floating.yaml`: LSE and LSV on eq. 5-16, LMKE with the reaction wheel on eq.
5-17), manipulability contours (Figures 5-10 to 5-12), the reach of the three methods, and a
sample LMKE trajectory's stroboscopic plot, joint and wheel speeds and manipulability (Figures
5-13 to 5-15), into docs/figures/floating/ and REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_floating [--write] [--lines D]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import shutil
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ikopt.config.loader import load_workspace
from ikopt.local.floating import run_floating_batch
from ikopt.model.floating import constrained_jacobian, floating_split
from ikopt.report.figures import save
from ikopt.report.floating import (
    manipulability_figure,
    reach_figure,
    speeds_figure,
    stroboscopic_figure,
)
from ikopt.studies.workspace import engine_settings
from ikopt.task import ConstantSpeedProfile, Line, PositionTask
from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIG = ROOT / "configs/workspace_floating.yaml"
FIGURES = ROOT / "docs/figures/floating"
THESIS_FIGURES = {"lse_attitude": "5-10", "lsv_attitude": "5-11", "lmke_wheel": "5-12"}


def read_lines(path: Path) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            out.setdefault(row["method"], []).append(row)
    for rows in out.values():
        rows.sort(key=lambda r: float(r["angle"]))
    return out


def workspace_study(args):
    """The floating-base workspace study (ikopt workspace), its reach figure and what it wrote."""
    FIGURES.mkdir(parents=True, exist_ok=True)
    out = Path(tempfile.mkdtemp()) / "workspace_floating"
    cmd = ["workspace", str(CONFIG), "--out", str(out)]
    if args.lines:
        cmd += ["--lines", str(args.lines)]
    t0 = time.perf_counter()
    run_ikopt(cmd)
    wall = time.perf_counter() - t0
    cfg = load_workspace(CONFIG, lines=args.lines)
    robot, q0 = cfg.robot, cfg.configurations["4"]
    timings = json.loads((out / "workspace.json").read_text()).get("timings_s", {})
    lines = read_lines(out / "lines.csv")
    with open(out / "workspaces.csv", newline="", encoding="utf-8") as fh:
        summary = {row["method"]: row for row in csv.DictReader(fh)}
    for method, fig in THESIS_FIGURES.items():
        src = out / "figures" / f"c4_{method}_manipulability.png"
        shutil.copyfile(src, FIGURES / f"fig{fig.replace('-', '_')}_{method}_manipulability.png")
    boundaries = {m: np.array([[float(r["end_x"]), float(r["end_y"])] for r in rows])
                  for m, rows in lines.items()}  # fmt: skip
    save(reach_figure(boundaries, robot, q0, cfg.start, "straight-path reach, configuration 4"),
         FIGURES / "reach.png")  # fmt: skip
    return boundaries, cfg, lines, q0, robot, summary, timings, wall


def sample_direction(lines, cfg, robot, q0):
    """The direction where LMKE with the wheel reaches farthest beyond LSV, each method along it
    and its figures."""
    lsv_len = np.array([float(r["length"]) for r in lines["lsv_attitude"]])
    lmke_len = np.array([float(r["length"]) for r in lines["lmke_wheel"]])
    pick = int(np.argmax(lmke_len - lsv_len))
    angle = float(lines["lmke_wheel"][pick]["angle"])
    u = np.array([np.cos(angle), np.sin(angle)])
    line = Line(start=cfg.start, direction=u,
                profile=ConstantSpeedProfile(cfg.speed, cfg.max_duration))  # fmt: skip
    task = PositionTask(line, axes=robot.task_space.rows)
    settings = dataclasses.replace(engine_settings(cfg), log_every=5)  # the study's stop rules
    runs = {m: run_floating_batch(robot, m, [task], q0[None], settings) for m in cfg.methods}
    sample = runs["lmke_wheel"]
    valid = np.isfinite(sample.q[0]).all(axis=1)
    reference = task.reference(sample.t[valid]).value
    title = f"LMKE with reaction wheel, direction {angle / np.pi:.4g} pi"
    save(stroboscopic_figure(robot, sample, 0, reference, 12, title),
         FIGURES / "fig5_13_stroboscopic.png")  # fmt: skip
    save(speeds_figure(robot, sample, 0, title), FIGURES / "fig5_14_speeds.png")
    save(manipulability_figure(runs, 0, f"manipulability along direction {angle / np.pi:.4g} pi"),
         FIGURES / "fig5_15_manipulability.png")  # fmt: skip
    return angle, runs, sample, task, valid


def sample_quantities(sample, task, q0, robot, boundaries, runs, valid):
    """The quantities the text reports along the sampled direction (by name)."""
    s = floating_split(robot)
    wheel = s.actuated[s.momentum_only[0]]
    arm = s.actuated[s.arm]

    def stop(run):
        f = run.fired[0]
        return "none" if f is None else f"{f[0].value} at {f[1]:.2f} s"

    def yaw_max(run):
        return float(np.nanmax(np.abs(run.q[0, :, s.base[-1]])))

    q_lsv, q_lse = runs["lsv_attitude"].q[0], runs["lse_attitude"].q[0]
    both = np.isfinite(q_lsv).all(axis=1) & np.isfinite(q_lse).all(axis=1)
    lse_lsv = float(np.max(np.abs(q_lsv[both] - q_lse[both])))
    boundary_gap = float(np.max(np.linalg.norm(boundaries["lse_attitude"]
                                               - boundaries["lsv_attitude"], axis=1)))  # fmt: skip
    ws_wheel = np.abs(sample.qd[0, valid, wheel])
    ws_arm = np.abs(sample.qd[0, valid][:, arm]).max(axis=1)
    wheel_use = None  # wheel speed [rad/s]: max well before LSV's stop; median and max after
    t_lsv_stop = runs["lsv_attitude"].fired[0][1] if runs["lsv_attitude"].fired[0] else None
    t_sample = sample.t[valid]
    if t_lsv_stop is not None and (t_sample > t_lsv_stop).any():
        early, late = t_sample < 0.75 * t_lsv_stop, t_sample > t_lsv_stop
        wheel_use = (float(ws_wheel[early].max()), float(np.median(ws_wheel[late])),
                     float(ws_wheel[late].max()))  # fmt: skip
    man = sample.series["manipulability"][0, valid]
    man_lsv = runs["lsv_attitude"].series["manipulability"][0]
    man_lsv = man_lsv[np.isfinite(man_lsv)]
    A16 = constrained_jacobian(robot, task, q0, wheel=False)
    A17 = constrained_jacobian(robot, task, q0, wheel=True)
    return SimpleNamespace(A16=A16, A17=A17, boundary_gap=boundary_gap, lse_lsv=lse_lsv, man=man,
                           man_lsv=man_lsv, stop=stop, wheel_use=wheel_use, ws_arm=ws_arm,
                           ws_wheel=ws_wheel, yaw_max=yaw_max)  # fmt: skip


def reach_lines(wall, cfg, timings, summary, A16, A17):
    """The section's head and the reach table."""
    body = [
        "### Free-floating arm: generalised Jacobian and reaction wheel (§5.5, Figures 5-10 to "
        "5-15)",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_floating --write` (runs `ikopt workspace "
        f"configs/workspace_floating.yaml`) — commit {commit()}, {machine()}; workspace study "
        f"{wall:.0f} s wall ({timings.get('total', wall):.0f} s in the study) for "
        f"{len(cfg.methods)} methods x {cfg.directions} lines (dt {cfg.dt} s, "
        f"{cfg.speed} m/s, stop at arm joint speed > {cfg.joint_speed_limit} rad/s or error > "
        f"{cfg.tracking_error_limit} m).",
        "",
        "planar3r_floating (Table 3-2, ERRATA.md), zero momentum, base at the origin with zero "
        "attitude, arm in configuration 4. The generalised Jacobian J* = J_m - J_b H_b^-1 H_bm "
        "(eq. 3-26) and the base attitude row come from the Pinocchio model's joint-space "
        "inertia and frame Jacobians (not derived by hand); the base attitude is held by the "
        "attitude row in every method. At the start, eq. 5-16 is "
        f"{A16.shape[0]} x {A16.shape[1]} (rank {np.linalg.matrix_rank(A16)}), eq. 5-17 "
        f"{A17.shape[0]} x {A17.shape[1]} (rank {np.linalg.matrix_rank(A17)}): the wheel "
        "restores one degree of redundancy, which LMKE spends on the whole system's kinetic "
        "energy (weighted by the generalised inertia H*).",
        "",
        "| method | Jacobian | lines | mean reach [m] | max reach [m] | reached area [m^2] | "
        "thesis figure |",
        "| --- | --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for m in cfg.methods:
        row = summary[m]
        jac = "eq. 5-17 (with wheel)" if m == "lmke_wheel" else "eq. 5-16 (wheel locked)"
        body.append(
            f"| {m} | {jac} | {row['lines']} | {float(row['mean_reach_m']):.3f} | "
            f"{float(row['max_reach_m']):.3f} | {float(row['reached_area_m2']):.4f} | "
            f"Figure {THESIS_FIGURES[m]} |"
        )
    return body


def comparison_lines(angle, cfg, summary, stop, runs, yaw_max, body):
    """The reached areas, each method's stop along the direction and the thesis beside them."""
    area = {m: float(summary[m]["reached_area_m2"]) for m in cfg.methods}
    body += [
        "",
        "Manipulability (of J*, over the joints each method drives) over the reached region:",
        "",
        "| LSE (Figure 5-10) | LSV (Figure 5-11) | LMKE with wheel (Figure 5-12) |",
        "| --- | --- | --- |",
        "| ![](docs/figures/floating/fig5_10_lse_attitude_manipulability.png) | "
        "![](docs/figures/floating/fig5_11_lsv_attitude_manipulability.png) | "
        "![](docs/figures/floating/fig5_12_lmke_wheel_manipulability.png) |",
        "",
        "![reach](docs/figures/floating/reach.png)",
        "",
        f"Sample trajectory (Figures 5-13 to 5-15): the direction where the wheel adds the most "
        f"reach in this run, {angle / np.pi:.4g} pi rad, at {cfg.speed} m/s until a stop rule "
        "(the thesis does not say which line it drew).",
        "",
        "![stroboscopic](docs/figures/floating/fig5_13_stroboscopic.png)",
        "![speeds](docs/figures/floating/fig5_14_speeds.png)",
        "![manipulability](docs/figures/floating/fig5_15_manipulability.png)",
        "",
        "| method on the sample line | stop | KE integral [J s] | max |base yaw| [rad] |",
        "| --- | --- | ---: | ---: |",
    ]
    for m, run in runs.items():
        ke = float(run.integrals["kinetic_energy_integral"][0])
        body.append(f"| {m} | {stop(run)} | {ke:.3e} | {yaw_max(run):.1e} |")
    return area, body


def finding_lines(found, sample, cfg, runs, valid, body, area):
    """What reproduces and what differs, computed from the run."""
    body += [
        "",
        "Findings (computed from the runs above):",
        "",
        f"* LSE and LSV give the same workspace on the square attitude-constrained Jacobian, as "
        f"§5.5.3 says: their reach boundaries differ by at most {found.boundary_gap * 1e3:.2f} mm and "
        f"their joint paths on the sample line by {found.lse_lsv:.1e} rad (Euler discretisation: "
        "LSE integrates accelerations, LSV velocities). LSE holds the attitude to second order "
        "per step only (table above); LSV and LMKE hold it to round-off.",
        f"* The reaction wheel extends the straight-path workspace: reached area "
        f"{area['lmke_wheel']:.4f} m^2 with LMKE and the wheel against {area['lsv_attitude']:.4f}"
        f" m^2 (LSV) and {area['lse_attitude']:.4f} m^2 (LSE) with the wheel locked; on the "
        f"sample line LSV stops ({found.stop(runs['lsv_attitude'])}) where LMKE goes on "
        f"({found.stop(sample)}).",
    ]
    if found.wheel_use is not None:
        body.append(
            f"* LMKE leaves the wheel almost still while the arm alone can hold the base (the "
            f"wheel costs kinetic energy): on the sample line its speed stays below "
            f"{found.wheel_use[0]:.2f} rad/s up to 3/4 of the time where LSV stopped; beyond LSV's stop "
            f"the wheel takes over (median {found.wheel_use[1]:.2f} rad/s, up to {found.wheel_use[2]:.1f} "
            f"rad/s as the line nears its own stop) with the arm joints below "
            f"{float(found.ws_arm.max()):.2f} rad/s: the pattern of Figure 5-14 (the thesis's sample "
            "switches near 0.6 s on a line it does not name)."
        )
    body += [
        f"* Manipulability of J* on the sample line: LMKE {float(found.man.min()):.4f} to "
        f"{float(found.man.max()):.4f} m^2 over {float(sample.t[valid][-1]):.1f} s; LSV "
        f"{float(found.man_lsv.min()):.4f} to {float(found.man_lsv.max()):.4f} m^2 up to its stop. Values "
        "are not comparable with the thesis's contour spacing of 8e-7 (it does not say which "
        "Jacobian or units its contours use); the structure (where contours crowd, where the "
        "wheel takes over) is what to compare.",
        f"* The {cfg.joint_speed_limit} rad/s stop rule applies to the arm joints only (a choice: "
        f"ERRATA.md's limit is a joint limit, reaction wheels spin far faster); the wheel reached "
        f"{float(found.ws_wheel.max()):.1f} rad/s on the sample line.",
    ]
    return body


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write REPRODUCTION.md's section")
    parser.add_argument("--lines", type=int, default=None, help="override the 128 directions")
    args = parser.parse_args()
    boundaries, cfg, lines, q0, robot, summary, timings, wall = workspace_study(args)

    # -- the sample trajectory: the direction where the wheel adds the most reach ------------
    angle, runs, sample, task, valid = sample_direction(lines, cfg, robot, q0)

    found = sample_quantities(sample, task, q0, robot, boundaries, runs, valid)

    body = reach_lines(wall, cfg, timings, summary, found.A16, found.A17)
    area, body = comparison_lines(angle, cfg, summary, found.stop, runs, found.yaw_max, body)
    body = finding_lines(found, sample, cfg, runs, valid, body, area)
    text = "\n".join(body)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_floating", text)


if __name__ == "__main__":
    main()
