"""The energy against cycle-time front on the Panda pose line with the illustrative actuators
(configs/timing_front_panda.yaml, `ikopt front`): the kinetic-energy integral [J s] and the
electrical energy [J] against the duration T, each with the task's own time law (redundancy
only) and with free timing; the figure goes to docs/figures/ and the table into REPRODUCTION.md.

The study's records are kept in its output folder (default results/timing_front_panda), so a
rerun continues an interrupted one (`ikopt front --resume`) and computes only what is missing.

Usage: python -m scripts.reproduce.reproduce_timing_front [--write] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np

from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIG = "configs/timing_front_panda.yaml"
FIGURE = "docs/figures/timing_front_panda.png"
OUT = "results/timing_front_panda"


def number(value, digits: int = 4) -> str:
    return "infeasible" if value is None else f"{value:.{digits}g}"


def percent(part, whole) -> str:
    return "-" if part is None or whole in (None, 0) else f"{100 * part / whole:.1f} %"


def table(doc: dict) -> str:
    """One row per duration: the seed motion's limit excess, then per objective the seed's,
    the fixed law's and free timing's values, the redundancy's saving (seed to fixed law, where
    the seed keeps the limits) and the timing's (fixed law to free timing), the worst limit
    excess of the row's plans and whether the free-timing plans are continuous."""
    names = doc["objectives"]
    units = doc["units"]
    tol = doc["feasibility_tolerance"]
    head = ["T [s]", "seed's limit excess"]
    for n in names:
        u = units[n]
        head += [f"{n}: seed [{u}]", f"fixed law [{u}]", f"free timing [{u}]",
                 "redundancy saves", "timing saves"]  # fmt: skip
    head += ["plans' worst limit excess", "free timing continuous"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for k, T in enumerate(doc["durations_s"]):
        seed_excess = doc["seed_motions"][k]["max_limit_violation"]
        cells = [f"{T:.4f}", f"{seed_excess:.2g}"]
        worst, continuous = 0.0, []
        for i in range(len(names)):
            r = next(r for r in doc["rows"] if r["index"] == i and abs(r["duration_s"] - T) < 1e-12)
            redundancy = None if seed_excess > tol else r["redundancy_saving"]
            cells += [number(r["seed"]), number(r["fixed"]), number(r["free"]),
                      percent(redundancy, r["seed"]), percent(r["timing_saving"], r["fixed"])]  # fmt: skip
            worst = max(worst, r["worst_violation"])
            continuous.append("yes" if r["free_continuous"] else "no")
        cells += [f"{worst:.1e}", " / ".join(continuous)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def savings(doc: dict, name: str) -> tuple[list[float], list[float]]:
    """The redundancy's saving [%] (seed to fixed law, where the seed keeps the limits) and the
    timing's (fixed law to free timing) at every T where both plans are feasible."""
    tol = doc["feasibility_tolerance"]
    red, tim = [], []
    for k, T in enumerate(doc["durations_s"]):
        r = next(r for r in doc["rows"] if r["objective"] == name
                 and abs(r["duration_s"] - T) < 1e-12)  # fmt: skip
        if r["timing_saving"] is None:
            continue
        tim.append(100 * r["timing_saving"] / r["fixed"])
        if doc["seed_motions"][k]["max_limit_violation"] <= tol:
            red.append(100 * r["redundancy_saving"] / r["seed"])
    return red, tim


def curve(doc: dict, name: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
    rows = [r for r in doc["rows"] if r["objective"] == name and r[kind] is not None]
    return np.array([r["duration_s"] for r in rows]), np.array([r[kind] for r in rows])


def span(values: list[float]) -> str:
    """The range of percentages, one number when it rounds to one."""
    if not values:
        return "-"
    lo, hi = f"{min(values):.0f}", f"{max(values):.0f}"
    return f"{lo} %" if lo == hi else f"{lo}-{hi} %"


def electrical_text(doc, T_ee, E_ee, T_ke, E_ke) -> str:
    """What the electrical energy does over the range, from the numbers."""
    ke, ee = doc["objectives"]
    k = int(np.argmin(E_ee))
    inside = 0 < k < len(E_ee) - 1
    ratio_T = T_ee[-1] / T_ee[0]
    ke_fall, ee_fall = E_ke[0] / E_ke[-1], E_ee[0] / E_ee[-1]
    (rk, tk), (re, te) = savings(doc, ke), savings(doc, ee)
    where = (f"has its least value inside the range, {E_ee[k]:.4g} J at T = {T_ee[k]:.4g} s "
             "(free timing): below it the accelerating torques' copper losses grow, above it "
             "holding the arm against gravity and the friction of a longer motion do"
             if inside else
             f"falls over this range too ({E_ee[0]:.4g} J at {T_ee[0]:.4g} s to {E_ee[-1]:.4g} "
             f"J at {T_ee[-1]:.4g} s with free timing), faster than 1/T: by {ee_fall:.2g} times "
             f"over a {ratio_T:.2g} times longer T, against the kinetic energy's {ke_fall:.2g}, "
             "as the copper losses R i^2 go with the squared torques (1/T^4 for the "
             "accelerating part, integrated over T: 1/T^3). It cannot fall for ever: holding "
             "the arm against gravity draws copper losses at every instant and the friction "
             "works along the whole motion, so that part grows with T and a finite cycle time "
             "minimises the sum (beyond this range here: a larger `max_factor` looks further)")  # fmt: skip
    return (
        f"* **The electrical energy** (copper losses and friction priced, braking not "
        f"recovered) {where}.\n"
        f"* **Where the saving comes from.** On this line the redundancy barely changes the "
        f"kinetic energy: IBGKP on the task's own law saves {span(rk)} over the unoptimised "
        f"seed motion (where the seed keeps the limits), and freeing the timing saves "
        f"{span(tk)} of the fixed law's optimum. For the electrical energy both matter: the "
        f"redundancy saves {span(re)} (the arm's posture decides the gravity torques, hence "
        f"the holding currents) and the timing {span(te)} more. That, with the finite optimum "
        "cycle time it implies and the fact that it is what the drives draw, is why the "
        "electrical energy is the headline: the kinetic energy alone only ever says 'slower', "
        "and on this line leaves the redundancy almost nothing to do."
    )


def findings(doc: dict) -> str:
    """What the front says, computed from it."""
    ke, ee = doc["objectives"]
    T_ke, E_ke = curve(doc, ke, "free")
    T_ee, E_ee = curve(doc, ee, "free")
    Tf_ke, _ = curve(doc, ke, "fixed")
    monotone = bool(np.all(np.diff(E_ke) < 0))
    parts = [
        f"* **Kinetic energy with free timing** falls at every longer T "
        f"({'monotone over all' if monotone else 'NOT monotone over the'} {len(E_ke)} feasible "
        f"points: from {E_ke[0]:.4g} J s at {T_ke[0]:.4g} s to {E_ke[-1]:.4g} J s at "
        f"{T_ke[-1]:.4g} s), so its minimum is at the longest duration offered: the slower, "
        "the cheaper (the integral of a kinetic energy that scales as 1/T^2 over T scales as "
        "1/T). Nothing but the limits bounds it from below in T, so alone it only says "
        "'go slowly'; it cannot choose a cycle time.",
        electrical_text(doc, T_ee, E_ee, T_ke, E_ke),
    ]
    if len(Tf_ke):
        parts.append(
            f"* The task's own law is infeasible below T = {Tf_ke[0]:.4g} s (its smooth profile's "
            f"bell-shaped speed reaches the joint velocity or torque limits first), free timing "
            f"down to T_min = {doc['minimum_duration_s']:.4g} s."
        )
    return "\n".join(parts)


def minimum_time_check(doc: dict) -> str:
    """The front's T_min against ikopt.minimum_time (free and frozen redundancy, 40 intervals)
    from IBGKP's kinetic-energy plan on the task's own law at the middle duration."""
    import dataclasses

    import ikopt
    from ikopt.config.timing_front import load_timing_front
    from ikopt.planners.ibgkp import IbgkpPlanner
    from ikopt.studies.timing_front import with_cost, with_duration

    context = load_timing_front(ROOT / CONFIG).context
    T = doc["durations_s"][len(doc["durations_s"]) // 2 - 1]
    problem = with_cost(with_duration(context.problem, T), context.objectives[0])
    settings = dataclasses.replace(context.settings, processes=1)
    start = IbgkpPlanner(settings, seed=context.seed).solve(problem)
    rows = []
    for redundancy in ("frozen", "free"):
        mt = ikopt.minimum_time(problem, start.trajectory, redundancy, intervals=40)
        rows.append(f"| {redundancy} | {mt.duration:.4f} | {mt.status} | "
                    f"{max(mt.evaluation.violations.values(), default=0.0):.1e} | "
                    f"{mt.evaluation.tracking_error.max():.1e} |")  # fmt: skip
        if redundancy == "free":
            free = mt.duration
    T_min = doc["minimum_duration_s"]
    search = [r["duration_s"] for r in doc["search"]]
    step = abs(search[-1] - search[-2]) if len(search) > 1 else float("nan")
    return "\n".join([
        f"**The lower end against the minimum time.** `ikopt.minimum_time` on the same problem "
        f"(40 intervals), from IBGKP's kinetic-energy plan on the task's own law at T = {T:.4g} "
        f"s: with the redundancy free it finds {free:.4f} s, so the bisection's T_min = "
        f"{T_min:.4g} s is {100 * (T_min / free - 1):.1f} % above the minimum time (the "
        f"bisection's last step was {step:.2g} s; the front's points were computed from the "
        "bisection's T_min). The frozen joint path's minimum time is the TOPP-RA problem's; its "
        "limit excess is the evaluation's of the spline through the frozen path at the "
        "optimised nodes.",
        "",
        "| redundancy | minimum time [s] | status | worst limit excess | max node tracking |",
        "|---|---|---|---|---|",
        *rows,
    ])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="update REPRODUCTION.md and the figure")
    parser.add_argument("--out", type=Path, default=ROOT / OUT, help="the study's output folder")
    args = parser.parse_args()
    run_ikopt(["front", str(ROOT / CONFIG), "--out", str(args.out), "--resume"])
    doc = json.loads((args.out / "front.json").read_text())
    settings = doc["planner_settings"]
    timings = doc["timings"]
    plan_time = sum(p["wall_s"] for p in doc["points"].values())
    text = f"""### Energy against cycle time

The least energy of the Panda pose line (0.3 m, the hand's orientation held, one degree of
redundancy; URDF joint, velocity and torque limits) with the illustrative motors and harmonic
drives of problems/electrical/panda_pose_line.yaml (Franka publishes no motor data), for every
cycle time T from the shortest feasible T_min to {doc['durations_s'][-1] / doc['minimum_duration_s']:g}
T_min: the epsilon-constraint front with T as the constraint (T given, or bounded: where the
front falls with T the least energy within T_max is the one at T_max). Each point is an IBGKP
plan on the task's own time law (the smooth profile over T: only the redundancy optimised) and
one with free timing (the redundancy and where on the path each node is, T fixed; at rest at
both ends), for the kinetic-energy integral and for the electrical energy. Generated by
`python -m scripts.reproduce.reproduce_timing_front --write` (runs `ikopt front {CONFIG}`) at
commit {commit()} on {machine()}; {timings['tasks']} plans ({timings['computed']} computed by this
run, {timings['reused']} read from the records of an earlier run of the same study), which took
{plan_time:.0f} s in all (the sum of each plan's own wall time; {len(doc['search'])} more for the
search of T_min).

T_min = {doc['minimum_duration_s']:.4g} s: the {doc['minimum_duration_source']}; it is an upper
bound of the minimum time (a shorter plan IBGKP does not find counts as infeasible). IBGKP at a
reduced effort for the machine's load: levels {settings['levels']} intervals whatever T,
{settings['initial_configurations']} start configurations, {settings['n_runs']} runs. "Seed": the
problem's seed configuration carried along the path by Gauss-Newton projection on the task's own
law (no optimisation), the reference for the savings. Every value is Pinocchio's evaluation of
the plan; a point counts when its solver converged, every joint position, velocity and torque
limit holds to {doc['feasibility_tolerance']:g} and every node tracks the path to
{doc['feasibility_tolerance']:g} (the worst limit excess of each row is in the table).
"Continuous": the evaluation's check between the nodes (a free timing's abrupt stop in its last
step can fail it; the point still counts).

![Energy against cycle time]({FIGURE})

{table(doc)}

{findings(doc)}

{minimum_time_check(doc)}
"""
    print(text)
    if args.write:
        figure = ROOT / FIGURE
        figure.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(args.out / "front.png", figure)
        write_section(ROOT / "REPRODUCTION.md", "reproduce_timing_front", text)


if __name__ == "__main__":
    main()
