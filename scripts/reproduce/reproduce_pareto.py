"""Figure 4-31: the epsilon-constraint Pareto front of kinetic energy against torque effort on
the validation line with Table 4-2's joint and velocity limits, with the weighted-sum points,
from `ikopt pareto configs/pareto_ke_torque.yaml`; the figure goes to docs/figures/ and the
table into REPRODUCTION.md. With --spatial, the front on the Panda's 6-D pose line with the URDF
limits (configs/spatial/pareto_panda_pose.yaml).

Usage: python -m scripts.reproduce.reproduce_pareto [--spatial] [--points N] [--write]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from scripts.report import ROOT, commit, machine, run_ikopt, write_section

PLANAR = {
    "config": "configs/pareto_ke_torque.yaml",
    "figure": "pareto_ke_torque.png",
    "section": "reproduce_pareto",
    "title": "### Pareto front: kinetic energy against torque effort (Figure 4-31)",
    "flag": "",
    "points": 10,
    "thesis": ("(0.0528, 0.1820)", "(0.0786, 0.0932)"),
}
SPATIAL = {
    "config": "configs/spatial/pareto_panda_pose.yaml",
    "figure": "pareto_panda_pose.png",
    "section": "reproduce_pareto_spatial",
    "title": "### Pareto front on a spatial arm: the Panda pose line",
    "flag": " --spatial",
    "points": 4,
    "thesis": None,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, help="epsilon levels per direction (10; 4 spatial)")
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--spatial", action="store_true", help="the Panda pose line instead")
    args = parser.parse_args()
    case = SPATIAL if args.spatial else PLANAR
    args.points = args.points or case["points"]
    out = Path(tempfile.mkdtemp()) / "pareto"
    config = case["config"]
    run_ikopt(["pareto", str(ROOT / config), "--out", str(out), "--points", str(args.points)])
    doc = json.loads((out / "pareto.json").read_text())
    figure = ROOT / "docs" / "figures" / case["figure"]
    figure.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(out / "pareto.png", figure)
    pts = doc["points"]
    eps = [p for p in pts if p["sweep"].startswith("epsilon")]
    ws = [p for p in pts if p["sweep"] == "weighted"]
    a1, a2 = doc["anchors"]
    thesis = case["thesis"] or ("-", "-")
    lines = [
        case["title"],
        "",
        f"Command: `python -m scripts.reproduce.reproduce_pareto{case['flag']} --points {args.points} "
        "--write` (runs "
        f"`ikopt pareto {config} --points {args.points}`) — commit {commit()}, {machine()}; "
        f"{doc['timings_s']['total']:.0f} s.",
        "",
        f"![Pareto front](docs/figures/{case['figure']})",
        "",
        f"{len(pts)} solves: 2 anchors, {len(eps)} epsilon levels ({args.points} per direction), "
        f"{len(ws)} weighted sums; {sum(p['nondominated'] for p in pts)} non-dominated, "
        f"{sum(not p['feasible'] for p in pts)} infeasible or failed. Hypervolume "
        f"{doc['hypervolume']:.6g} against the reference point "
        f"({doc['reference_point'][0]:.5g}, {doc['reference_point'][1]:.5g}).",
        "",
        "| anchor | KE integral [J s] | torque integral [N²m²s] | thesis (Tables 4-5/4-6, 1b/2b) |",
        "| --- | ---: | ---: | --- |",
        f"| min KE | {a1['f1']:.5f} | {a1['f2']:.5f} | {thesis[0]} |",
        f"| min torque | {a2['f1']:.5f} | {a2['f2']:.5f} | {thesis[1]} |",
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
    if case["thesis"]:
        lines += PLANAR_NOTE
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", case["section"], text)


PLANAR_NOTE = [
    "",
    "The thesis prints no numbers for Figure 4-31; its anchors would be the 1b and 2b runs "
    "(shown beside ikopt's, whose absolute values differ for the reason in the global "
    "section). On ikopt's arm the front on this line is convex enough for the weighted sum "
    "to reach points along it too; the epsilon-constraint method spaces them evenly in the "
    "objective values. `tests/test_pareto.py` shows on a problem with a known non-convex "
    "front that the weighted sum then finds only the anchors while the epsilon-constraint "
    "sweep traces the interior.",
]


if __name__ == "__main__":
    main()
