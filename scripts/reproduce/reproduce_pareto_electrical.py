"""The epsilon-constraint front of the electrical energy drawn by the motors [J]
against the kinetic-energy integral [J s] on the validation line with the illustrative actuators
of problems/electrical/, from `ikopt pareto configs/pareto_electrical_ke.yaml`; the figure goes to
docs/figures/ and the table into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_pareto_electrical [--write]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIG = "configs/pareto_electrical_ke.yaml"
FIGURE = "docs/figures/pareto_electrical_ke.png"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp()) / "pareto"
    run_ikopt(["pareto", str(ROOT / CONFIG), "--out", str(out)])
    doc = json.loads((out / "pareto.json").read_text())
    figure = ROOT / FIGURE
    figure.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(out / "pareto.png", figure)
    pts = doc["points"]
    a1, a2 = doc["anchors"]
    lines = [
        "### Pareto front: electrical energy against kinetic energy",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_pareto_electrical --write` (runs "
        f"`ikopt pareto {CONFIG}`) — commit {commit()}, {machine()}; "
        f"{doc['timings_s']['total']:.0f} s.",
        "",
        f"![Pareto front]({FIGURE})",
        "",
        "The epsilon-constraint method on the validation line with the illustrative actuators of "
        "problems/electrical/validation_line.yaml (braking power not recovered, r = 0); "
        "settings in the config (IBGKP per solve). E is the exact evaluation of each plan "
        "(central differences, trapezoid rule); the NLPs minimise or bound it with the braking "
        "clip lifted by slacks (exact at the solution) and the Coulomb sign smoothed (width in "
        "the config), whose gap to the exact E is at most the smoothing bound, so an "
        "epsilon_f2 point's exact E sits at or a little below its bound. "
        f"{len(pts)} solves: 2 anchors and the epsilon levels; "
        f"{sum(p['nondominated'] for p in pts)} non-dominated, "
        f"{sum(not p['feasible'] for p in pts)} infeasible or failed. Hypervolume "
        f"{doc['hypervolume']:.6g} against the reference point "
        f"({doc['reference_point'][0]:.5g}, {doc['reference_point'][1]:.5g}).",
        "",
        "| anchor | KE integral [J s] | E, no regeneration [J] |",
        "| --- | ---: | ---: |",
        f"| min KE | {a1['f1']:.5f} | {a1['f2']:.5f} |",
        f"| min E | {a2['f1']:.5f} | {a2['f2']:.5f} |",
        "",
        "| sweep | level | bound | KE integral [J s] | E, no regeneration [J] | "
        "non-dominated | status |",
        "| --- | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for p in pts:
        if p["sweep"].startswith("anchor"):
            continue
        lines.append(
            f"| {p['sweep']} | {p['level']} | {p['parameter']:.5g} | {p['f1']:.5f} | "
            f"{p['f2']:.5f} | {'yes' if p['nondominated'] else 'no'} | {p['status']} |"
        )
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_pareto_electrical", text)


if __name__ == "__main__":
    main()
