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
    """One row per duration: both objectives' unoptimised, fixed-law and free-timing values, the
    timing's share of the saving, and the worst limit excess of the row's plans."""
    names = doc["objectives"]
    units = doc["units"]
    head = ["T [s]"]
    for n in names:
        u = units[n]
        head += [f"{n}: seed [{u}]", f"fixed law [{u}]", f"free timing [{u}]",
                 "timing's part of the saving"]  # fmt: skip
    head += ["worst limit excess", "free timing continuous"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = doc["rows"]
    for T in doc["durations_s"]:
        cells = [f"{T:.4f}"]
        worst, continuous = 0.0, []
        for n in names:
            r = next(r for r in rows if r["objective"] == n and r["index"] == names.index(n)
                     and abs(r["duration_s"] - T) < 1e-12)  # fmt: skip
            saving = None if r["free"] is None else r["seed"] - r["free"]
            cells += [number(r["seed"]), number(r["fixed"]), number(r["free"]),
                      percent(r["timing_saving"], saving)]  # fmt: skip
            worst = max(worst, r["worst_violation"])
            continuous.append("yes" if r["free_continuous"] else "no")
        cells += [f"{worst:.1e}", " / ".join(continuous)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def curve(doc: dict, name: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
    rows = [r for r in doc["rows"] if r["objective"] == name and r[kind] is not None]
    return np.array([r["duration_s"] for r in rows]), np.array([r[kind] for r in rows])


def share(doc: dict, name: str) -> list[float]:
    """The timing's part [%] of the saving over the seed motion at every T where both plans
    are feasible."""
    out = []
    for r in doc["rows"]:
        if r["objective"] == name and r["timing_saving"] is not None:
            out.append(100 * r["timing_saving"] / (r["seed"] - r["free"]))
    return out


def electrical_text(doc, T_ee, E_ee, Tf_ee, Ef_ee, T_ke, E_ke) -> str:
    """What the electrical energy does over the range, from the numbers."""
    ke, ee = doc["objectives"]
    k = int(np.argmin(E_ee))
    inside = 0 < k < len(E_ee) - 1
    ratio_T = T_ee[-1] / T_ee[0]
    ke_fall, ee_fall = E_ke[0] / E_ke[-1], E_ee[0] / E_ee[-1]
    sk, se = share(doc, ke), share(doc, ee)
    where = (f"has its least value inside the range, {E_ee[k]:.4g} J at T = {T_ee[k]:.4g} s "
             "(free timing): below it the accelerating torques' copper losses grow, above it "
             "holding the arm against gravity and the friction of a longer motion do"
             if inside else
             f"falls over this range too ({E_ee[0]:.4g} J at {T_ee[0]:.4g} s to {E_ee[-1]:.4g} "
             f"J at {T_ee[-1]:.4g} s with free timing) but not as 1/T: by {ee_fall:.2g} times "
             f"over a {ratio_T:.2g} times longer T, against the kinetic energy's {ke_fall:.2g}, "
             "as copper losses R i^2 go with the squared torques (1/T^4 for the accelerating "
             "part, integrated over T: 1/T^3) while holding the arm against gravity and the "
             "friction cost more the longer the motion lasts, so a finite cycle time "
             "minimises it (not reached in this range; a larger `max_factor` looks further)")  # fmt: skip
    return (
        f"* **The electrical energy** (copper losses and friction priced, braking not "
        f"recovered) {where}. It also prices how the motion starts and stops, so freeing the "
        f"timing is worth more to it: the timing's part of the saving over the unoptimised "
        f"motion is {min(se):.0f}-{max(se):.0f} % for the electrical energy against "
        f"{min(sk):.0f}-{max(sk):.0f} % for the kinetic energy where both plans are feasible. "
        "That is why it is the headline: it is what the drives draw, it can choose a cycle "
        "time, and the timing decides much of it."
    )


def findings(doc: dict) -> str:
    """What the front says, computed from it."""
    ke, ee = doc["objectives"]
    T_ke, E_ke = curve(doc, ke, "free")
    T_ee, E_ee = curve(doc, ee, "free")
    Tf_ee, Ef_ee = curve(doc, ee, "fixed")
    Tf_ke, _ = curve(doc, ke, "fixed")
    monotone = bool(np.all(np.diff(E_ke) < 0))
    k = int(np.argmin(E_ee))
    rows = {(r["objective"], round(r["duration_s"], 12)): r for r in doc["rows"]}
    at = rows[(ee, round(float(T_ee[k]), 12))]
    red = at["redundancy_saving"]
    tim = at["timing_saving"]
    parts = [
        f"* **Kinetic energy with free timing** falls at every longer T "
        f"({'monotone over all' if monotone else 'NOT monotone over the'} {len(E_ke)} feasible "
        f"points: from {E_ke[0]:.4g} J s at {T_ke[0]:.4g} s to {E_ke[-1]:.4g} J s at "
        f"{T_ke[-1]:.4g} s), so its minimum is at the longest duration offered: the slower, "
        "the cheaper (the integral of a kinetic energy that scales as 1/T^2 over T scales as "
        "1/T). Nothing but the limits bounds it from below in T, so alone it only says "
        "'go slowly'; it cannot choose a cycle time.",
        electrical_text(doc, T_ee, E_ee, Tf_ee, Ef_ee, T_ke, E_ke),
        f"* **Where the saving comes from**, at T = {T_ee[k]:.4g} s (the electrical energy's "
        f"least value in the range): from the seed configuration carried along the path "
        f"({at['seed']:.4g} J), the redundancy (IBGKP on the task's own law) saves "
        f"{number(red)} J and freeing the timing {number(tim)} J more; every row of the table "
        "gives the timing's part of the saving for both costs.",
    ]
    if len(Tf_ke):
        parts.append(
            f"* The task's own law is infeasible below T = {Tf_ke[0]:.4g} s (its smooth profile's "
            f"bell-shaped speed reaches the joint velocity or torque limits first), free timing "
            f"down to T_min = {doc['minimum_duration_s']:.4g} s."
        )
    return "\n".join(parts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="update REPRODUCTION.md and the figure")
    parser.add_argument("--out", type=Path, default=ROOT / OUT, help="the study's output folder")
    args = parser.parse_args()
    run_ikopt(["front", str(ROOT / CONFIG), "--out", str(args.out), "--resume"])
    doc = json.loads((args.out / "front.json").read_text())
    settings = doc["planner_settings"]
    timings = doc["timings"]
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
commit {commit()} on {machine()}; {timings['tasks']} plans, {timings['computed']} computed in
this run ({timings['wall_s']:.0f} s), {timings['reused']} kept from an earlier, interrupted one.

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
"""
    print(text)
    if args.write:
        figure = ROOT / FIGURE
        figure.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(args.out / "front.png", figure)
        write_section(ROOT / "REPRODUCTION.md", "reproduce_timing_front", text)


if __name__ == "__main__":
    main()
