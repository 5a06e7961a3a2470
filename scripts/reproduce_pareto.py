"""Figure 4-31: the epsilon-constraint Pareto front of kinetic energy against torque effort on
the validation line with Table 4-2's joint and velocity limits, with the weighted-sum points,
from `ikopt pareto configs/pareto_ke_torque.yaml`; the figure goes to docs/figures/ and the
table into REPRODUCTION.md.

Usage: python scripts/reproduce_pareto.py [--points 10] [--write]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from _report import ROOT, commit, machine, write_section

from ikopt.cli import main as ikopt_main


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp()) / "pareto"
    config = "configs/pareto_ke_torque.yaml"
    rc = ikopt_main(["pareto", str(ROOT / config), "--out", str(out), "--points", str(args.points)])
    if rc != 0:
        raise SystemExit(rc)
    doc = json.loads((out / "pareto.json").read_text())
    figure = ROOT / "docs" / "figures" / "pareto_ke_torque.png"
    figure.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(out / "pareto.png", figure)
    pts = doc["points"]
    eps = [p for p in pts if p["sweep"].startswith("epsilon")]
    ws = [p for p in pts if p["sweep"] == "weighted"]
    a1, a2 = doc["anchors"]
    lines = [
        "### Pareto front: kinetic energy against torque effort (Figure 4-31, issue 6)",
        "",
        f"Command: `python scripts/reproduce_pareto.py --points {args.points} --write` (runs "
        f"`ikopt pareto {config} --points {args.points}`) — commit {commit()}, {machine()}; "
        f"{doc['timings_s']['total']:.0f} s.",
        "",
        "![Pareto front](docs/figures/pareto_ke_torque.png)",
        "",
        f"{len(pts)} solves: 2 anchors, {len(eps)} epsilon levels ({args.points} per direction), "
        f"{len(ws)} weighted sums; {sum(p['nondominated'] for p in pts)} non-dominated, "
        f"{sum(not p['feasible'] for p in pts)} infeasible or failed. Hypervolume "
        f"{doc['hypervolume']:.6g} against the reference point "
        f"({doc['reference_point'][0]:.5g}, {doc['reference_point'][1]:.5g}).",
        "",
        "| anchor | KE integral [J s] | torque integral [N²m²s] | thesis (Tables 4-5/4-6, 1b/2b) |",
        "| --- | ---: | ---: | --- |",
        f"| min KE | {a1['f1']:.5f} | {a1['f2']:.5f} | (0.0528, 0.1820) |",
        f"| min torque | {a2['f1']:.5f} | {a2['f2']:.5f} | (0.0786, 0.0932) |",
        "",
        "| sweep | level | bound or weight | KE integral [J s] | torque integral [N²m²s] | "
        "non-dominated | status |",
        "| --- | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for p in eps + ws:
        lines.append(
            f"| {p['sweep']} | {p['level']} | {p['parameter']:.5g} | {p['f1']:.5f} | "
            f"{p['f2']:.5f} | {'yes' if p['nondominated'] else 'no'} | {p['status']} |"
        )
    lines += [
        "",
        "The thesis prints no numbers for Figure 4-31; its anchors would be the 1b and 2b runs "
        "(shown beside ikopt's, whose absolute values differ for the reason in the global "
        "section). On ikopt's arm the front on this line is convex enough for the weighted sum "
        "to reach points along it too; the epsilon-constraint method spaces them evenly in the "
        "objective values. `tests/test_pareto.py` shows on a problem with a known non-convex "
        "front that the weighted sum then finds only the anchors while the epsilon-constraint "
        "sweep traces the interior.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_pareto", text)


if __name__ == "__main__":
    main()
