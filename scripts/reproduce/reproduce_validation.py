"""Table 4-4: the variational (Nedungadi) optima of the validation line beside IBGKP's, with the
mean joint difference between each pair, thesis beside ikopt; IBGKP at the thesis's final
dt = 0.01 s and at 0.005 s. With --spatial, the same comparison on the Panda's 6-D pose line
(limits off: configs/spatial/variational_panda_pose.yaml, configs/spatial/panda_pose_line_free.yaml).

Usage: python -m scripts.reproduce.reproduce_validation [--spatial] [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from ikopt.config import load_run
from ikopt.planners.ibgkp import IbgkpPlanner
from ikopt.planners.variational import VariationalPlanner
from scripts.report import ROOT, commit, machine, write_section

THESIS = ((0.0532, 0.0528, 5.8e-3), (0.0567, 0.0563, 2.2e-3), (0.0673, 0.0671, 3.8e-3))
PLANAR = {
    "variational": "configs/variational_validation.yaml",
    "ibgkp": "configs/validation_ibgkp.yaml",
    "section": "reproduce_validation",
    "title": "### Validation: variational method against IBGKP (Table 4-4)",
    "flag": "",
    "thesis": THESIS,
}
SPATIAL = {
    "variational": "configs/spatial/variational_panda_pose.yaml",
    "ibgkp": "configs/spatial/panda_pose_line_free.yaml",
    "section": "reproduce_validation_spatial",
    "title": "### Validation on a spatial arm: variational method against IBGKP on the Panda pose "
    "line",
    "flag": " --spatial",
    "thesis": (),
}


def pair(robot, var_result, ib_result):
    """Each variational minimum with the IBGKP optimum closest in mean absolute joint angle
    (revolute joints modulo 2 pi)."""
    rows = []
    minima = [
        (o, traj)
        for o, traj in zip(var_result.details["optima"], var_result.optima)
        if o["minimum"]
    ]
    for o, traj in minima:
        idx = np.round(ib_result.optima[0].t / (traj.t[1] - traj.t[0])).astype(int)
        q_var = traj.q[idx]
        diffs = [
            float(np.mean(np.abs(robot.angle_difference(q_var, opt.q)))) for opt in ib_result.optima
        ]
        k = int(np.argmin(diffs))
        rows.append((o["objective"], ib_result.details["optima"][k]["objective"], diffs[k], k + 1))
    return rows


def solve_both(args):
    """The variational planner and IBGKP at two final steps on the case."""
    case = SPATIAL if args.spatial else PLANAR
    vcfg = load_run(ROOT / case["variational"])
    start = time.perf_counter()
    var = VariationalPlanner(vcfg.settings, seed=0).solve(vcfg.problem)
    t_var = time.perf_counter() - start
    results = {}
    for name, final_dt in (("0.01", 0.01), ("0.005", 0.005)):
        cfg = load_run(ROOT / case["ibgkp"])
        settings = dataclasses.replace(cfg.settings, final_dt=final_dt)
        start = time.perf_counter()
        res = IbgkpPlanner(settings, seed=0).solve(cfg.problem)
        results[name] = (res, time.perf_counter() - start)
    return case, results, t_var, var, vcfg


def comparison_lines(var, case, vcfg, t_var, results):
    """The section's head and each IBGKP run beside the variational one."""
    d = var.details
    robot = vcfg.problem.robot
    lines = [
        case["title"],
        "",
        f"Command: `python -m scripts.reproduce.reproduce_validation{case['flag']} --write` — commit "
        f"{commit()}, {machine()}.",
        "",
        f"The variational scan (`{case['variational']}`, {t_var:.1f} s) traced "
        f"{d['manifold_components']} self-motion curve(s) of the start point "
        f"({d['manifold_points']} points) and found {d['solutions']} "
        f"solutions of the boundary value problem, {d['minima']} of them minima (positive "
        "reduced Hessian) and the rest saddles:",
        "",
        "| solution | KE integral [J s] | classification | min reduced-Hessian eigenvalue |",
        "| ---: | ---: | --- | ---: |",
    ]
    lines += [
        f"| {o['rank']} | {o['objective']:.6f} | {o['classification']} | "
        f"{o['min_reduced_hessian_eigenvalue']:.2e} |"
        for o in d["optima"]
    ]
    for name, (res, wall) in results.items():
        rows = pair(robot, var, res)
        lines += [
            "",
            f"Pairs with IBGKP at final dt = {name} s ({len(res.details['optima'])} distinct "
            f"optima, {wall:.2f} s; mean absolute joint difference over nodes and joints):",
            "",
            "| optimum | thesis Nedungadi | thesis IBGKP | thesis joint diff [rad] | ikopt "
            "Nedungadi | ikopt IBGKP | cost difference | ikopt joint diff [rad] | IBGKP rank |",
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        ]
        for k, (cv, ci, dq, rank) in enumerate(rows):
            th = case["thesis"][k] if k < len(case["thesis"]) else None
            tcol = f"{th[0]:.4f} | {th[1]:.4f} | {th[2]:.1e}" if th else "- | - | -"
            lines.append(
                f"| {k + 1} | {tcol} | {cv:.5f} | {ci:.5f} | {100 * (ci / cv - 1):+.2f}% | "
                f"{dq:.1e} | {rank} |"
            )
    return d, lines, robot


def finding_lines(var, d, robot, lines, case, results):
    """The optima paired and the findings computed from them."""
    pairs = {name: pair(robot, var, res) for name, (res, _) in results.items()}
    worst = {name: max(r[2] for r in rows) for name, rows in pairs.items()}
    gap = {name: 100 * (rows[0][1] / rows[0][0] - 1) for name, rows in pairs.items()}
    found = "The thesis found three optima; ikopt's" if case["thesis"] else "The"
    lines += [
        "",
        f"{found} scan finds {d['minima']} minima (and "
        f"{d['solutions'] - d['minima']} saddles), and IBGKP "
        f"{len(results['0.01'][0].details['optima'])} distinct optima. The backward-difference "
        "transcription (eq. 3-20) is first-order accurate: the best pair's costs differ by "
        f"{gap['0.01']:+.2f} % at dt = 0.01 s and {gap['0.005']:+.2f} % at 0.005 s, and the "
        f"largest mean joint difference of a pair is {worst['0.01']:.1e} rad at dt = 0.01 s "
        f"and {worst['0.005']:.1e} rad at dt = 0.005 s.",
    ]
    if case["thesis"]:
        lines[-1] += (
            " The validation test uses 0.005 s. The thesis's IBGKP costs sit slightly below its "
            "Nedungadi ones, ikopt's above: with exact derivatives and tight tolerances the "
            "discrete optimum is the continuous one plus the scheme's error. Absolute costs "
            "differ from the thesis's for the reason in the global section (Table 3-1's printed "
            "parameters)."
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--spatial", action="store_true", help="the Panda pose line instead")
    args = parser.parse_args()
    case, results, t_var, var, vcfg = solve_both(args)
    d, lines, robot = comparison_lines(var, case, vcfg, t_var, results)
    lines = finding_lines(var, d, robot, lines, case, results)
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", case["section"], text)


if __name__ == "__main__":
    main()
