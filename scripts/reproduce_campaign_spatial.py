"""The chapter-6 campaign on spatial arms: every local method on the Panda's pose lines (constant
orientation, a 90-degree turn of the hand), each line also solved by IBGKP from the same fixed
start for the gap to the global optimum, from `ikopt campaign configs/spatial/campaign_spatial.yaml`;
the per-problem records and the campaign's tables go into REPRODUCTION.md.

Usage: python scripts/reproduce_campaign_spatial.py [--write]
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
from pathlib import Path

from _report import ROOT, commit, machine, write_section

from ikopt.cli import main as ikopt_main

CONFIG = "configs/spatial/campaign_spatial.yaml"


def record_rows(path: Path) -> list[str]:
    """One markdown row per (problem, method) record of records.csv."""
    rows = [
        "| problem | method | KE integral [J s] | IBGKP from the same start [J s] | gap | "
        "stopped (rule) | max tracking error |",
        "| --- | --- | ---: | ---: | ---: | --- | ---: |",
    ]
    with path.open() as f:
        for r in sorted(csv.DictReader(f), key=lambda r: (r["problem"], r["method"])):
            gap = f"{100 * float(r['gap']):+.2f}%" if r["gap"] else "-"
            stop = r["rule"] if r["singular"] == "True" else "no"
            rows.append(
                f"| {r['problem']} | {r['method']} | {float(r['kinetic_energy_integral']):.4f} | "
                f"{float(r['global_objective']):.4f} | {gap} | {stop} | "
                f"{float(r['max_tracking_error']):.1e} |"
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp()) / "campaign"
    rc = ikopt_main(["campaign", str(ROOT / CONFIG), "--out", str(out)])
    if rc != 0:
        raise SystemExit(rc)
    doc = json.loads((out / "campaign.json").read_text())
    g = doc["global_settings"]
    lines = [
        "### Local methods on spatial arms: the campaign on the Panda pose lines (issue 12)",
        "",
        f"Command: `python scripts/reproduce_campaign_spatial.py --write` (runs `ikopt campaign "
        f"{CONFIG}`) — commit {commit()}, {machine()}; {doc['timings_s']['total']:.0f} s "
        f"({doc['timings_s']['tasks']} tasks on {doc['timings_s']['executor']['kind']}).",
        "",
        "Local methods at dt = 0.001 s with feedback 50 1/s from each problem's start "
        "configuration; IBGKP from the same fixed start at levels "
        f"{g['levels']} intervals ({g['initial_configurations']} candidates, {g['n_runs']} "
        "runs), which keeps the URDF limits. A gap below zero is not a better optimum: the "
        "IBGKP grid is coarser (first-order scheme), and on panda_pose_turn every local "
        "method exceeds a URDF limit that IBGKP keeps (the 'limit violation' column of the "
        "panda_pose_turn section above); the campaign compares kinetic energy only.",
        "",
        *record_rows(out / "records.csv"),
        "",
        (out / "tables.md").read_text().strip(),
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_campaign_spatial", text)


if __name__ == "__main__":
    main()
