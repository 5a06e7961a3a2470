"""Beyond the thesis: an arm on a free-floating spacecraft (the Panda on panda_spacecraft): every
method on the four shipped space problems (a line and a circle of the hand in the inertial
frame, with and without reaction wheels), the base attitude free or held/limited (LSV, LMKE,
LSE, PMKE and PMCI; the global planner free and limited on every problem). Energy is the
whole system's kinetic-energy integral [J s] (evaluated by Pinocchio on each plan), the attitude
disturbance the base's largest rotation from its start [rad]; the global optimum's gap to each
local method of the same attitude class. Writes the ``space`` section of REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_space [--write] [--intervals N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import ikopt
from ikopt.planners import FloatingIbgkpPlanner, FloatingIbgkpSettings, LocalPlanner, LocalSettings
from scripts.report import ROOT, commit, machine, write_section

PROBLEMS = ("spacecraft_line", "spacecraft_line_wheels", "spacecraft_circle",
            "spacecraft_circle_wheels")  # fmt: skip
LOCAL = ("lsv", "lmke", "lse", "pmke", "pmci")
LIMIT = 1e-3  # [rad] the attitude limit of the global planner's limited runs


def row(name, label, attitude, r):
    ev = r.evaluation.summary()
    return {"problem": name, "method": label, "attitude": attitude, "status": r.status.value,
            "energy": float(r.evaluation.cost_integrals["kinetic_energy"]),
            "deviation": float(r.details["max_attitude_deviation_rad"]),
            "tracking": float(ev["max_tracking_norm"])}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--write", action="store_true", help="write REPRODUCTION.md's section")
    ap.add_argument("--intervals", type=int, default=20, help="the global planner's grid N")
    args = ap.parse_args()
    start = time.perf_counter()
    rows = []
    for name in PROBLEMS:
        p = ikopt.load_problem(ROOT / "problems" / "space" / f"{name}.yaml")
        for hold in (False, True):
            for m in LOCAL:
                r = LocalPlanner(LocalSettings(method=m, hold_attitude=hold, dt=0.001)).plan(p)
                rows.append(row(name, f"local {m}", "held" if hold else "free", r))
                print(rows[-1], flush=True)
        for limit in (np.inf, LIMIT):  # without wheels the arm alone holds the limit
            s = FloatingIbgkpSettings(intervals=args.intervals, max_attitude_deviation=limit)
            r = FloatingIbgkpPlanner(s).solve(p)
            label = "free" if limit == np.inf else f"<= {limit:g} rad"
            rows.append(row(name, "ibgkp_floating", label, r))
            print(rows[-1], flush=True)
    wall = time.perf_counter() - start
    lines = [
        f"Command: `python -m scripts.reproduce.reproduce_space --write` — commit {commit()}, "
        f"{machine()}; {wall:.0f} s wall.",
        "",
        "The Panda on a 200 kg free-floating base (panda_spacecraft: a uniform 1.0 x 1.0 x 1.2 m "
        "box, illustrative), zero momentum, from rest. Local methods at dt = 0.001 s on the "
        "generalised Jacobian, the attitude free (J* alone) or held (eq. 5-16; with wheels "
        "eq. 5-17); ibgkp_floating on N = "
        f"{args.intervals} intervals (momentum conserved at every node, the base pose "
        "integrated on SE(3)), attitude free or limited. Energy: the whole system's kinetic-"
        "energy integral (Pinocchio, on each plan's own grid); gap: (local - global) / global "
        "against the global optimum of the same problem and attitude class: a free-attitude "
        "local method against the free global optimum, a held-attitude one against the "
        f"global optimum with the attitude within {LIMIT:g} rad (a held attitude keeps that "
        "limit). PMKE and PMCI with their defaults (Table 6-2: PMKE h = 2, PMCI h = 1, "
        "dT = 0.1 s, I = 0.05 s, the thesis's KI coefficients).",
        "",
        "| problem | method | attitude | status | energy [J s] | gap | max attitude deviation "
        "[rad] | max tracking error [m] |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    best = {(r["problem"], r["attitude"] == "free"): r["energy"] for r in rows
            if r["method"] == "ibgkp_floating" and r["status"] == "success"}  # fmt: skip
    for r in rows:
        ref = best.get((r["problem"], r["attitude"] == "free"))
        gap = "" if r["method"] == "ibgkp_floating" or ref is None else \
            f"{(r['energy'] - ref) / ref:+.1%}"
        lines.append(f"| {r['problem']} | {r['method']} | {r['attitude']} | {r['status']} | "
                     f"{r['energy']:.5f} | {gap} | {r['deviation']:.3g} | {r['tracking']:.2g} |")
    body = "\n".join(lines)
    print(body)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "space", body)


if __name__ == "__main__":
    main()
