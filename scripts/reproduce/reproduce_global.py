"""Solve the thesis's 15 global cases (Table 4-1) and the Panda case with IBGKP and write their
table beside Tables 4-4 to 4-8 into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_global [--seed 0] [--write] [--skip-panda]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ikopt.config import load_run
from ikopt.planners import make_planner
from scripts.report import ROOT, commit, machine, write_section

# Tables 4-5 to 4-8: (kinetic-energy integral [J s], squared-torque-norm integral [N^2 m^2 s])
THESIS = {
    "1a": (0.0528, 0.1827), "1b": (0.0528, 0.1820), "1c": (0.0550, 0.1564), "1d": (0.0529, 0.1843),
    "2a": (0.0842, 0.0398), "2b": (0.0786, 0.0932), "2c": (0.0854, 0.0864), "2d": (0.0849, 0.0843),
    "3a": (0.0569, 0.6890), "3b": (0.0569, 0.6890), "3c": (0.0555, 0.7019), "3d": (0.0557, 0.6976),
    "1e": (0.0554, 1.898), "2e": (0.1031, 1.246), "3e": (0.0683, 2.459),
}  # fmt: skip
TABLE_4_4 = (0.0528, 0.0563, 0.0671)  # IBGKP optima on the validation line [J s]
CASES = [f"{c}{r}" for c in "123" for r in "abcde"]


def active_limits(problem, ev, tol: float = 1e-6) -> str:
    """Which declared limits the solution touches (within ``tol`` of the bound)."""
    traj, out = ev.trajectory, []
    box = problem.position_bounds()
    if box is not None and (np.any(traj.q <= box[0] + tol) or np.any(traj.q >= box[1] - tol)):
        out.append("joint")
    torque = ev.tau_friction if problem.uses_friction else ev.tau
    for name, series in (
        ("velocity", traj.qd),
        ("torque", torque),
        ("power", ev.power),
    ):
        constraint = problem.constraint(f"joint_{name}")
        if constraint is not None and np.any(np.abs(series) >= constraint.limit - tol):
            out.append(name)
    return ", ".join(out) or "none"


def run(config: str, seed: int):
    cfg = load_run(ROOT / config, seed=seed)
    start = time.perf_counter()
    result = make_planner(cfg.planner, cfg.settings, seed=cfg.seed).solve(cfg.problem)
    return cfg, result, time.perf_counter() - start


def run_cases(args):
    """IBGKP on each validation case: rows and results by case."""
    rows, details = [], {}
    for case in CASES:
        cfg, res, wall = run(f"configs/global/case_{case}.yaml", args.seed)
        ev = res.evaluation
        torque = ev.torque_friction_integral if case[0] == "3" else ev.torque_integral
        best = res.details["optima"][0]
        viol = max(ev.violations.values(), default=0.0)
        rows.append((case, ev.kinetic_energy_integral, torque, len(res.details["optima"]),
                     res.status.value, best["max_constraint_violation"],
                     best["max_node_tracking_error_m"], viol, active_limits(cfg.problem, ev), wall))  # fmt: skip
        details[case] = res
        print(f"{case}: {res.status.value} {res.message} in {wall:.2f} s")
    return details, rows


def validation_lines(args, details, rows):
    """Tables 4-3 and 4-4 beside ikopt's."""
    lines = [
        "### Global planner: Table 4-1's 15 cases",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_global --seed {args.seed} --write` — commit "
        f"{commit()}, {machine()}. IBGKP with the thesis's settings (66 start configurations, "
        "n_parameters^2 candidates, best 48 to the multi-start, levels of 13, 25, 50 and 100 "
        "intervals = dt 0.077, 0.04, 0.02, 0.01 s; 303 variables at the final level, 300 for the "
        "cyclic cases). Torque column: squared-torque-norm integral, with viscous friction for "
        "case 3 (the optimised cost there).",
        "",
        "| case | thesis KE integral [J s] | ikopt KE integral [J s] | thesis torque integral "
        "[N²m²s] | ikopt torque integral [N²m²s] | distinct optima | status | constraint "
        "violation | node tracking error [m] | limit violation (numeric check) | active limits | "
        "wall time [s] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | --- | ---: |",
    ]
    for case, ke, tq, nopt, status, cv, track, viol, active, wall in rows:
        tke, ttq = THESIS[case]
        lines.append(
            f"| {case} | {tke:.4f} | {ke:.4f} | {ttq:.4f} | {tq:.4f} | {nopt} | {status} | "
            f"{cv:.1e} | {track:.1e} | {viol:.1e} | {active} | {wall:.2f} |"
        )
    optima = [o["objective"] for o in details["1a"].details["optima"]]
    lines += [
        "",
        "Validation line (case 1a): distinct optima of the kinetic-energy integral [J s], "
        "best first (Table 4-4's IBGKP column beside ikopt's):",
        "",
        "| optimum | thesis (Table 4-4) | ikopt | ikopt / ikopt best | thesis / thesis best |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for k in range(max(len(optima), len(TABLE_4_4))):
        th = f"{TABLE_4_4[k]:.4f}" if k < len(TABLE_4_4) else "-"
        thr = f"{TABLE_4_4[k] / TABLE_4_4[0]:.3f}" if k < len(TABLE_4_4) else "-"
        ik = f"{optima[k]:.4f}" if k < len(optima) else "-"
        ikr = f"{optima[k] / optima[0]:.3f}" if k < len(optima) else "-"
        lines.append(f"| {k + 1} | {th} | {ik} | {ikr} | {thr} |")
    return lines


def panda_lines(lines, args):
    """The Panda runs (unless --skip-panda) and their lines."""
    if not args.skip_panda:
        _, res, wall = run("configs/global/panda_line.yaml", args.seed)
        ev = res.evaluation
        best = res.details["optima"][0]
        lines += [
            "",
            "Panda (`configs/global/panda_line.yaml`): 0.3 m line in 3-D, position task, URDF "
            "joint, velocity and torque limits (gravity on), kinetic-energy cost.",
            "",
            "| KE integral [J s] | torque integral [N²m²s] | distinct optima | status | "
            "constraint violation | node tracking error [m] | limit violation | wall time [s] |",
            "| ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |",
            f"| {ev.kinetic_energy_integral:.4f} | {ev.torque_integral:.1f} | "
            f"{len(res.details['optima'])} | {res.status.value} | "
            f"{best['max_constraint_violation']:.1e} | {best['max_node_tracking_error_m']:.1e} | "
            f"{max(ev.violations.values(), default=0.0):.1e} | {wall:.1f} |",
        ]
        print(f"panda: {res.status.value} {res.message} in {wall:.1f} s")
    lines += [
        "",
        "What differs from the thesis, and why:",
        "",
        "* Absolute values: ERRATA.md notes that Table 3-1's printed parameters do not reproduce "
        "the thesis's absolute costs; ikopt uses them as printed (relative joint angles, inertia "
        "about the centre of mass) and does not tune them. ikopt's optima are lower than the "
        "thesis's in every case; the structure is what compares.",
        "* Structure: on the validation line ikopt finds several distinct optima, as the thesis "
        "does (their cost ratios to the best stand side by side above; ikopt's are closer "
        "together). With Table 4-2's joint limits only one branch of the self-motion manifold "
        "can track the line, so the constrained cases keep one optimum (ERRATA.md).",
        "* Active limits: ikopt's arm needs less energy than the thesis's, so limits that bind "
        "in the thesis (the 0.7 W power limit of 1d, the 3.8 rad/s velocity limit of 1b) can be "
        "slack here; the 'active limits' column says which ones the solution touches, and where "
        "none binds the constrained case equals the unconstrained one, as 3b does in the "
        "thesis.",
        "* Grid: the thesis's first level of 0.08 s does not divide T = 1 s; ikopt uses 13 "
        "intervals (dt = 0.0769 s), so the first level has 42 variables and 1764 candidates "
        "instead of 39 and 1521.",
        "* Quadrature and differences follow eq. 3-20/3-32 as read in README.md (backward "
        "differences, rectangle sums); the thesis does not print its objective code (A.1).",
    ]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--skip-panda", action="store_true")
    args = parser.parse_args()
    details, rows = run_cases(args)
    lines = validation_lines(args, details, rows)
    lines = panda_lines(lines, args)
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_global", text)


if __name__ == "__main__":
    main()
