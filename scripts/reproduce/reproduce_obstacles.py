"""Obstacle avoidance on both obstacle cases, the planar 3R arm past a post
(problems/planar_obstacle.yaml) and the Panda pose line past a box (problems/spatial/
panda_box.yaml), with every planner: IBGKP with and without the obstacle, LSV, LMKE and PMKE
without it and with their avoidance (LSV/LMKE: the null-space push of ikopt.local.avoidance;
PMKE: the clearance rows in its prediction NLP). A table per case: worst clearance at the nodes
(the NLP's CasADi rows) and coal's exact one at 10x resampling (the planar case's declared
capsules; the Panda's URDF collision meshes), kinetic-energy integral, energy price of
avoidance (against the same planner without it), largest tracking error and wall time; and a
stroboscopic figure of the planar case with the post (docs/figures/obstacle_planar.png).
--write puts the tables into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_obstacles [--write] [--cases planar panda]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

import ikopt
from ikopt.config import load_run
from ikopt.planners import make_planner
from ikopt.problem import Problem
from ikopt.report.figures import obstacle_figure, save
from ikopt.scene.exact import trajectory_clearance
from scripts.report import ROOT, commit, machine, write_section

CASES = {
    "planar": {
        "config": "configs/planar_obstacle_ibgkp.yaml",
        "ibgkp": {},  # the shipped config: first dt 0.08 s, final 0.01 s, 66 starts, 48 runs
        "feedback_gain": 10.0,  # [1/s]
        "avoidance": {"avoidance_gain": 5.0, "avoidance_distance": 0.03},  # [1/s], [m]
    },
    "panda": {
        "config": "configs/spatial/panda_box.yaml",
        "ibgkp": {},  # the shipped config: levels 7-50, 16 starts, 8 runs
        "feedback_gain": 50.0,
        "avoidance": {"avoidance_gain": 2.0, "avoidance_distance": 0.15},
        "note": "On the Panda, LSV/LMKE with avoidance end singular: the pose task leaves a "
        "one-dimensional null space whose motion changes the nearest row by about 0.02 m per "
        "rad (measured on LSV while the push acts), against an approach of about 0.2 m/s, so "
        "the push needs several rad/s and the power rule (100 W) fires. PMKE's predictions keep "
        "the margin at their samples (every 0.1 s) but the run between them reaches a negative "
        "row (the ball chains of the fitted capsules, conservative by up to the scene's 0.02 m "
        "tolerance, the capsules themselves bounding the meshes) while coal on the meshes still "
        "reports the clearance in the table; the collision rule stops it. IBGKP, free to choose "
        "the start on the self-motion manifold, avoids the box.",
    },
}
FIGURE = ROOT / "docs" / "figures" / "obstacle_planar.png"
VIEW = (
    ROOT / "docs" / "figures" / "view_panda_box.png"
)  # scripts/generate/render_view.py (section text)


def without_obstacles(p: Problem) -> Problem:
    """The same problem without its clearance constraint (the obstacle-free planners)."""
    kept = tuple(c for c in p.constraints if c.name != "clearance")
    return dataclasses.replace(p, constraints=kept, check_reach=False)


def measure(problem, scene, res, wall: float) -> dict:
    """Clearances [m] (rows at the nodes, coal at 10x), KE integral [J s], tracking [m], [rad]."""
    traj = res.trajectory
    rows = scene.distances(problem.robot, traj.q).min()
    exact = trajectory_clearance(problem, scene, traj.t, traj.q, factor=10)
    s = res.evaluation.summary()
    return {"status": res.status.value, "message": res.message, "nodes": float(rows),
            "exact": exact.minimum, "exact_at": exact.t, "exact_pair": exact.robot_geometry,
            "geometry": exact.geometry, "ke": s["kinetic_energy_integral_Js"],
            "t_end": float(traj.t[-1]), "position": s["max_tracking_error_m"],
            "orientation": s.get("max_tracking_error_orientation_rad"), "wall": wall,
            "q": traj.q}  # fmt: skip


def reproduce(name: str) -> tuple[str, dict]:
    """The Markdown section of one case and the measured runs."""
    case = CASES[name]
    cfg = load_run(ROOT / case["config"])
    problem = cfg.problem
    scene = problem.constraint("clearance").scene
    free = without_obstacles(problem)
    settings = dataclasses.replace(cfg.settings, **case["ibgkp"])
    runs: dict[str, dict] = {}

    def record(label, p, solve):
        start = time.perf_counter()
        res = solve(p)
        runs[label] = measure(p, scene, res, time.perf_counter() - start)
        r = runs[label]
        print(f"{name} {label}: {r['status']}, nodes {r['nodes']:.4f} m, coal {r['exact']:.4f} m,"
              f" KE {r['ke']:.5f} J s, {r['wall']:.1f} s", flush=True)  # fmt: skip

    for label, p in (("IBGKP without the obstacle", free), ("IBGKP with the obstacle", problem)):
        record(label, p, make_planner(cfg.planner, settings, seed=cfg.seed).solve)
    K = {"feedback_gain": case["feedback_gain"], "indices": False}
    avoid = case["avoidance"]
    local = (
        ("LSV", free, {"method": "lsv"}),
        ("LSV with avoidance", problem, {"method": "lsv", **avoid}),
        ("LMKE", free, {"method": "lmke"}),
        ("LMKE with avoidance", problem, {"method": "lmke", **avoid}),
        ("PMKE", free, {"method": "pmke"}),
        ("PMKE with the clearance constraint", problem, {"method": "pmke"}),
    )
    for label, p, extra in local:
        record(label, p, lambda p, extra=extra: ikopt.plan(p, "local", **K, **extra))
    return section(name, problem, scene, settings, runs), runs


PRICE_OF = {
    "IBGKP with the obstacle": "IBGKP without the obstacle",
    "LSV with avoidance": "LSV",
    "LMKE with avoidance": "LMKE",
    "PMKE with the clearance constraint": "PMKE",
}


def section(name, problem, scene, settings, runs) -> str:
    rows = []
    for label, r in runs.items():
        base = runs.get(PRICE_OF.get(label, ""))
        T = problem.task.duration
        if base is None:
            price = "-"
        elif r["t_end"] < T - 1e-9:  # a stopped run's integral covers part of the path only
            price = "- (stopped)"
        else:
            price = f"{r['ke'] - base['ke']:+.5f} ({(r['ke'] - base['ke']) / base['ke']:+.1%})"
        orient = "" if r["orientation"] is None else f" / {r['orientation']:.1e}"
        stopped = "" if r["status"] != "failed" and r["status"] != "singular" else (
            f" ({r['message']})")  # fmt: skip
        rows.append(
            f"| {label} | {r['status']}{stopped} | {r['t_end']:.3f} | {r['nodes']:+.4f} | "
            f"{r['exact']:+.4f} ({r['exact_pair']}, t = {r['exact_at']:.3f} s) | {r['ke']:.5f} | "
            f"{price} | {r['position']:.1e}{orient} | {r['wall']:.1f} |"
        )
    case = CASES[name]
    avoid = case["avoidance"]
    source = Path(problem.source).resolve().relative_to(ROOT)
    geometry = next(iter(runs.values()))["geometry"]
    lines = [
        f"### Obstacles: {problem.name} with every planner",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_obstacles --write --cases {name}` — commit "
        f"{commit()}, {machine()}. `{source}`: margin {scene.margin} m. IBGKP: "
        f"{case['config']} with {settings.initial_configurations} starts and {settings.n_runs} "
        f"runs (levels {getattr(settings, 'levels', None) or 'from first/final dt'}), seed 0; "
        f"local methods at dt = 0.001 s with feedback K = {case['feedback_gain']:g} 1/s from "
        "the problem's start configuration; avoidance gain "
        f"{avoid['avoidance_gain']:g} 1/s, activation distance {avoid['avoidance_distance']:g} m "
        "(LSV, LMKE: the null-space velocity damper of ikopt.local.avoidance); PMKE: Table 6-2's "
        "settings, with the scene's rows as inequality constraints of every prediction. The "
        "rows without avoidance solve the problem without its clearance constraint (no "
        "collision rule: they run to the end); the others stop on the collision rule when a "
        "row goes negative. Clearance [m]: the smallest of the scene's CasADi rows at the nodes "
        "(conservative within the scene's tolerance), and coal's exact minimum on the "
        f"{geometry} with the trajectory resampled 10x (cubic spline through the nodes). Price "
        "of avoidance: KE integral [J s] minus the same planner's without the obstacle. "
        "Status: the planner's; a local method whose clearance is least at t = 0 starts below "
        "the margin from the problem's start configuration and is reported infeasible for "
        "that alone. Tracking error: the largest over the nodes [m] (/ orientation [rad]). "
        "Wall times "
        "measured with other jobs on the machine: compare within a run only.",
        "",
        *([case["note"], ""] if "note" in case else []),
        "| planner | status | reached t [s] | clearance, nodes [m] | clearance, coal 10x [m] "
        "| KE integral [J s] | price of avoidance [J s] | tracking error | wall time [s] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        *rows,
    ]
    return "\n".join(lines)


def figure(runs: dict) -> None:
    """The planar case's stroboscopic plot with the post (docs/figures/obstacle_planar.png)."""
    cfg = load_run(ROOT / CASES["planar"]["config"])
    problem = cfg.problem
    shown = ("IBGKP without the obstacle", "IBGKP with the obstacle", "LSV",
             "LSV with avoidance", "LMKE with avoidance", "PMKE with the clearance constraint")  # fmt: skip
    fig = obstacle_figure(problem, {k: runs[k]["q"] for k in shown if k in runs})
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    save(fig, FIGURE)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    args = parser.parse_args()
    for name in args.cases:
        body, runs = reproduce(name)
        print(body, flush=True)
        if name == "planar":
            figure(runs)
            body += (f"\n\n![planar obstacle case](docs/figures/{FIGURE.name})\n\n"
                     "Stroboscopic plots (12 poses, light to dark in time) of the planar case: "
                     "the post (filled) and its margin (dashed).")  # fmt: skip
        else:
            body += (f"\n\n![Panda past the box](docs/figures/{VIEW.name})\n\n"
                     "The constrained IBGKP optimum at t = 0.5 s in its 3-D view (the box drawn "
                     "semi-transparent), rendered by `ikopt run configs/spatial/panda_box.yaml "
                     "--out results/spatial/panda_box && python -m scripts.generate.render_view "
                     "results/spatial/panda_box --out docs/figures/view_panda_box.png`.")  # fmt: skip
        if args.write:
            write_section(ROOT / "REPRODUCTION.md", f"reproduce_obstacles_{name}", body)


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    main()
