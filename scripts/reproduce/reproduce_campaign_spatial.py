"""The chapter-6 campaign on spatial arms: every local method, pmke_global included, on the Panda's
pose line and pose circle from fixed starts, each task also solved by IBGKP from the same fixed
start for the gap to the global optimum and with the singularity rule as a constraint (the
feasibility check), from `ikopt campaign configs/spatial/campaign_spatial.yaml`; the per-problem
records and the campaign's tables go into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_campaign_spatial [--write]
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
from pathlib import Path

from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIG = "configs/spatial/campaign_spatial.yaml"


def record_rows(path: Path) -> list[str]:
    """One markdown row per (problem, method) record of records.csv."""
    rows = [
        "| problem | method | KE integral [J s] | global reference [J s] | gap | "
        "stopped (rule) | feasible | max tracking error | median update [ms] |",
        "| --- | --- | ---: | ---: | ---: | --- | --- | ---: | ---: |",
    ]
    with path.open() as f:
        for r in sorted(csv.DictReader(f), key=lambda r: (r["problem"], r["method"])):
            gap = f"{100 * float(r['gap']):+.2f}%" if r["gap"] else "-"
            stop = r["rule"] if r["singular"] == "True" else "no"
            upd = f"{1e3 * float(r['update_median_s']):.2f}" if r["update_median_s"] else "-"
            rows.append(
                f"| {r['problem']} | {r['method']} | {float(r['kinetic_energy_integral']):.4f} | "
                f"{float(r['global_objective']):.4f} | {gap} | {stop} | {r['feasible']} | "
                f"{float(r['max_tracking_error']):.1e} | {upd} |"
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp()) / "campaign"
    run_ikopt(["campaign", str(ROOT / CONFIG), "--out", str(out)])
    doc = json.loads((out / "campaign.json").read_text())
    g = doc["global_settings"]
    lines = [
        "### Local methods on spatial arms: the campaign on the Panda pose line and circle",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_campaign_spatial --write` (runs `ikopt campaign "
        f"{CONFIG}`) — commit {commit()}, {machine()}; {doc['timings_s']['total']:.0f} s "
        f"({doc['timings_s']['tasks']} tasks on {doc['timings_s']['executor']['kind']}).",
        "",
        "Local methods at dt = 0.001 s with feedback 50 1/s from each problem's fixed start "
        "(problems/spatial/panda_pose_line_fixed.yaml, panda_pose_circle_fixed.yaml: the pose "
        "line and circle with the start configuration fixed; the earlier campaign ran the "
        "free-start files, whose IBGKP also chose the start); IBGKP from the same fixed start "
        f"at levels {g['levels']} intervals ({g['n_runs']} runs), which keeps the URDF limits, "
        "once as the global reference and once with the 100 W power rule as a constraint "
        "(feasible: converged with every constraint kept; the reference is the lower of the "
        "two). A gap below zero is not a better optimum: the IBGKP grid is coarser "
        "(first-order scheme) and keeps the URDF limits, which the local methods are not held "
        "to; the campaign compares kinetic energy only. pmke_global predicts over the whole "
        "remaining path (h = 20: dT = 0.05 s on the 1 s line, 0.1 s on the 2 s circle); "
        "pmke_global_h10 and pmke_global_h5 are the same with h = 10 and 5, for the update's "
        "cost on the Panda (BENCHMARKS.md, bench_pmke). The median update column is from the "
        "campaign's own run, with the other tasks on the second core.",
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
