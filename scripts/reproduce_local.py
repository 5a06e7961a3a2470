"""Chapter 6: Tables 6-3 to 6-5 from `ikopt campaign configs/chapter6.yaml` (every local method on
the 60 problems, with each method's gap to IBGKP on the rectilinear tasks), and the sensitivity
studies of Tables 6-6 (update interval) and 6-7 (horizon) on one 0.70 m line, thesis beside
ikopt, into REPRODUCTION.md.

Usage: python scripts/reproduce_local.py [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

import numpy as np
from _report import ROOT, commit, machine, write_section

from ikopt.cli import main as ikopt_main
from ikopt.config import load_problem
from ikopt.local import LSV, EngineSettings, run_batch
from ikopt.local.predictive import PredictionSettings, PredictiveSecondary
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings

THESIS_63 = {  # length: LSV, LSE, LMKE, PMKE, PMCI (mean KE integral [J s]) and % singular
    0.1: ((0.00797, 0.0069, 0.0061, 0.0058, 0.0098), (0, 0, 0, 0, 0)),
    0.4: ((0.0950, 0.1061, 0.088913, 0.0688, 0.1198), (13.33, 40, 0, 0, 6.67)),
    0.7: ((0.3680, None, 0.3327, 0.2933, 0.3610), (20, 100, 26.67, 0, 33.33)),
}
THESIS_64 = {
    0.1: ((0.0664, 0.0586, 0.0437, 0.0413, 0.0667), (0, 60, 0, 0, 0)),
    0.25: ((0.3991, None, 0.3092, 0.3197, 0.4120), (20, 100, 40, 0, 20)),
    0.4: ((None, None, None, 0.4422, None), (100, 100, 100, 80, 100)),
}
THESIS_65 = {
    "rectilinear": ((None, 9.71, -9.19, -21.89, 2.26), (11.11, 60, 8.89, 0, 13.33)),
    "circular": ((None, -11.80, -26.37, -22.78, 2.84), (40, 86.6, 46.67, 26.67, 40.00)),
}
ORDER = ("lsv", "lse", "lmke", "pmke", "pmci")
SENSITIVITY_PROBLEM = "problems/chapter6/c4_line_7_8pi_070.yaml"


def fmt(v, pct=False):
    if v is None:
        return "-"
    return f"{v:+.2f}%" if pct else f"{v:.4f}"


def sensitivity(rows_spec, problem, global_ke):
    out = []
    for label, kw in rows_spec:
        sec = PredictiveSecondary(problem.robot, [problem.task], PredictionSettings(**kw), 0.001)
        run = run_batch(problem.robot, LSV(), [problem.task], problem.initial.configuration[None],
                        EngineSettings(indices=False), secondary=sec)  # fmt: skip
        ke = float(run.integrals["kinetic_energy_integral"][0])
        fired = run.fired[0]
        # a singular trajectory stops where its rule fires: its integral covers only that part,
        # so it has no gap to the global optimum
        gap = None if fired is not None else 100 * (ke / global_ke - 1)
        out.append((label, ke, gap, 1e3 * float(np.median(sec.update_times)),
                    None if fired is None else f"{fired[0].value} at {fired[1]:.3f} s"))  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp()) / "chapter6"
    rc = ikopt_main(["campaign", str(ROOT / "configs/chapter6.yaml"), "--out", str(out)])
    if rc != 0:
        raise SystemExit(rc)
    doc = json.loads((out / "campaign.json").read_text())
    tables_md = (out / "tables.md").read_text()
    methods = list(doc["methods"])
    lines = [
        "### Local methods: the chapter 6 campaign (Tables 6-3 to 6-5, issue 7)",
        "",
        f"Command: `python scripts/reproduce_local.py --write` (runs `ikopt campaign "
        f"configs/chapter6.yaml`) — commit {commit()}, {machine()}; "
        f"{doc['timings_s']['total']:.0f} s for {len(doc['records']) // len(methods)} problems x "
        f"{len(methods)} methods plus IBGKP on every rectilinear task.",
        "",
        "Thesis (as printed; ERRATA.md: LSV 0.10 m is 0.00797):",
        "",
    ]
    for head, table, pct in (("length [m]", THESIS_63, False), ("diameter [m]", THESIS_64, False),
                             ("trajectories", THESIS_65, True)):  # fmt: skip
        lines += [f"| {head} | LSV | LSE | LMKE | PMKE | PMCI |", "| --- |" + " ---: |" * 5]
        for key, (vals, sing) in table.items():
            label = f"{key:g}" if isinstance(key, float) else key
            lines.append(f"| {label} | " + " | ".join(fmt(v, pct) for v in vals) + " |")
            lines.append("| % singular | " + " | ".join(f"{s:g}%" for s in sing) + " |")
        lines.append("")
    lines += ["ikopt (`pmke` and `pmci` at Table 6-2's parameters; `pmke_tuned`: h = 4, "
              "hard tracking):", "", tables_md, "",
              "![chapter 6 campaign](docs/figures/campaign_chapter6.png)", ""]  # fmt: skip

    # -- sensitivity (Tables 6-6, 6-7) on one 0.70 m line -------------------------------------
    problem = load_problem(ROOT / SENSITIVITY_PROBLEM)
    glob = IbgkpPlanner(dataclasses.replace(IbgkpSettings(), processes=1), seed=0).solve(problem)
    g = glob.evaluation.kinetic_energy_integral
    t66 = sensitivity(
        [(f"I = {i:g} s", dict(interval=i)) for i in (0.025, 0.05, 0.075)], problem, g
    )
    t67 = sensitivity([(f"h = {h}", dict(horizon=h, step=0.05)) for h in (2, 3, 4, 5)], problem, g)
    lines += [
        f"**Sensitivity** on `{SENSITIVITY_PROBLEM}` (the thesis does not say which 0.70 m line it "
        f"used); global optimum (IBGKP, same fixed start) {g:.4f} J s.",
        "",
        "Table 6-6, update interval (h = 2, dT = 0.1 s). Thesis: global 0.1852; I = 0.025 / 0.050 / "
        "0.075 s: 0.1974 (+6.59%), 0.1982 (+7.02%), 0.2023 (+9.23%).",
        "",
        "| setting | KE integral [J s] (to the stop if singular) | gap to global | median update [ms] | rule fired (singular) |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    lines += [f"| {a} | {b:.4f} | {fmt(c, True)} | {d:.3f} | {e or '-'} |" for a, b, c, d, e in t66]
    lines += [
        "",
        "Table 6-7, horizon (dT = 0.05 s, I = 0.05 s). Thesis: h = 2 / 3 / 4 / 5: 0.2108, 0.1994, "
        "0.1953, 0.1928.",
        "",
        "| setting | KE integral [J s] (to the stop if singular) | gap to global | median update [ms] | rule fired (singular) |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    lines += [f"| {a} | {b:.4f} | {fmt(c, True)} | {d:.3f} | {e or '-'} |" for a, b, c, d, e in t67]
    t_beyond = sensitivity(
        [
            ("h = 4, dT = 0.1 s, soft", dict(horizon=4)),
            ("h = 4, dT = 0.1 s, hard tracking", dict(horizon=4, hard_tracking=True)),
            ("h = 10, dT = 0.1 s, soft", dict(horizon=10)),
            ("h = 10, dT = 0.1 s, hard tracking", dict(horizon=10, hard_tracking=True)),
        ],
        problem,
        g,
    )
    lines += [
        "",
        "Beyond the thesis, longer windows on the same line (I = 0.05 s):",
        "",
        "| setting | KE integral [J s] (to the stop if singular) | gap to global | median update [ms] | rule fired (singular) |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    lines += [
        f"| {a} | {b:.4f} | {fmt(c, True)} | {d:.3f} | {e or '-'} |" for a, b, c, d, e in t_beyond
    ]
    pooled = {row["shape"]: row for row in doc["pooled"]}
    rect = pooled.get("rectilinear", {})
    gaps = {row["method"]: row for row in (doc["gaps"] or [])}
    records = doc["records"]

    def singular_by_size(method):
        sizes = sorted({r["size"] for r in records if r["shape"] == "rectilinear"})
        parts = []
        for size in sizes:
            sel = [r for r in records if r["method"] == method and r["shape"] == "rectilinear"
                   and r["size"] == size]  # fmt: skip
            parts.append(f"{sum(r['singular'] for r in sel)}/{len(sel)} at {size:g} m")
        return ", ".join(parts)

    def change(method):
        return fmt(rect.get(method, {}).get("change_pct"), True)

    ranking = sorted(
        (
            m
            for m in methods
            if m != doc["baseline"] and rect.get(m, {}).get("change_pct") is not None
        ),
        key=lambda m: rect[m]["change_pct"],
    )
    lines += [
        "",
        "Findings (computed from the run above):",
        "",
        "* Rectilinear paths, change of the mean kinetic-energy integral against LSV: "
        + ", ".join(f"{m} {change(m)}" for m in ranking)
        + " (thesis: PMKE -21.89%, LMKE -9.19%, LSE +9.71%, PMCI +2.26%).",
        f"* Singular rectilinear lines: PMKE {singular_by_size('pmke')}; tuned PMKE "
        f"{singular_by_size('pmke_tuned')}; LSV {singular_by_size('lsv')} (thesis: PMKE none).",
        "* Mean gap to the global optimum on the rectilinear set (non-singular lines): "
        + ", ".join(f"{m} {fmt(row.get('all'), True)}" for m, row in gaps.items())
        + " (issue 7's aim for PMKE: under 15%).",
        "* Absolute values differ from the thesis's (Table 3-1's printed parameters do not "
        "reproduce them, ERRATA.md); ikopt's LSE solves the KKT system of eq. 5-4 with a "
        "rank-aware null space (ERRATA.md), not a rank-deficient pseudoinverse.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        figure = ROOT / "docs/figures/campaign_chapter6.png"
        if (out / "campaign.png").exists():
            figure.write_bytes((out / "campaign.png").read_bytes())
        write_section(ROOT / "REPRODUCTION.md", "reproduce_local", text)


if __name__ == "__main__":
    main()
