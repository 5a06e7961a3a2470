"""Beyond the thesis: the 3-D straight-path workspace of a spacecraft with an arm (`ikopt
workspace configs/space/workspace_spacecraft.yaml`: the Panda on panda_spacecraft_wheels, the
base attitude held by LSV on eq. 5-16 with the wheels locked and by LMKE on eq. 5-17 with the
wheels): per workspace and method the lines run, the rule that ended them, the mean and largest
reach and the reached volume, as the study reports them. Writes the ``space_workspace`` section
of REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_space_workspace [--write] [--lines D]
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
import time
from pathlib import Path

from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIG = ROOT / "configs" / "space" / "workspace_spacecraft.yaml"


def run_study(lines: int | None) -> tuple[list[dict], dict, float]:
    """The study run into a temporary folder: its workspaces.csv rows, workspace.json, wall [s]."""
    out = Path(tempfile.mkdtemp()) / "workspace_spacecraft"
    cmd = ["workspace", str(CONFIG), "--out", str(out), "--no-figures"]
    if lines:
        cmd += ["--lines", str(lines)]
    t0 = time.perf_counter()
    run_ikopt(cmd)
    wall = time.perf_counter() - t0
    with open(out / "workspaces.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return rows, json.loads((out / "workspace.json").read_text(encoding="utf-8")), wall


def rules(row: dict) -> str:
    """The stop rules that ended the lines, with their counts (``joint_speed 180, ...``)."""
    found = [(k.removeprefix("rule_"), int(float(v))) for k, v in row.items()
             if k.startswith("rule_") and v not in ("", None) and int(float(v)) > 0]  # fmt: skip
    return ", ".join(f"{name} {n}" for name, n in found) or "none"


def table(rows: list[dict]) -> list[str]:
    lines = [
        "| workspace | method | lines | rules that ended them | mean reach [m] | max reach [m] "
        "| reached volume [m^3] |",
        "| --- | --- | ---: | --- | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(f"| {r['workspace']} | {r['method']} | {r['lines']} | {rules(r)} | "
                     f"{float(r['mean_reach_m']):.4f} | {float(r['max_reach_m']):.4f} | "
                     f"{float(r['reached_volume_m3']):.4f} |")  # fmt: skip
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--write", action="store_true", help="write REPRODUCTION.md's section")
    ap.add_argument("--lines", type=int, default=None,
                    help="directions D (default: the config's)")  # fmt: skip
    args = ap.parse_args()
    rows, info, wall = run_study(args.lines)
    s = info["settings"]
    cmd = "python -m scripts.reproduce.reproduce_space_workspace --write"
    if args.lines:
        cmd += f" --lines {args.lines}"
    body = "\n".join([
        f"Command: `{cmd}` (runs `ikopt workspace configs/space/workspace_spacecraft.yaml`) — "
        f"commit {commit()}, {machine()}; {wall:.0f} s wall for {len(rows)} workspaces x "
        f"{s['directions']} lines.",
        "",
        f"{info['robot']} from configuration 1 (hand at "
        f"{', '.join(f'{x:.4f}' for x in info['starts_m']['1'])} m, inertial), zero momentum; "
        f"{s['directions']} directions on a Fibonacci lattice over the sphere, "
        f"{s['speed_m_s']:g} m/s, dt = {s['dt_s']:g} s, the base attitude held; a line ends when "
        f"an arm joint speed exceeds {s['joint_speed_limit_rad_s']:g} rad/s, the hand's error "
        f"{s['tracking_error_limit_m']:g} m, or at {s['max_duration_s']:g} s "
        f"({s['speed_m_s'] * s['max_duration_s']:g} m). Reach: the hand's distance along the "
        "line when it ended; reached volume: the star-shaped region the reach bounds (each "
        "direction stands for a cone of solid angle 4 pi / D).",
        "",
        *table(rows),
    ])  # fmt: skip
    print(body)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "space_workspace", body)


if __name__ == "__main__":
    main()
