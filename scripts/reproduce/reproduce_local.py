"""Chapter 6: Tables 6-3 to 6-5 from `ikopt campaign configs/chapter6.yaml` (every local method on
the 60 problems, with each method's gap to IBGKP from the same start and the feasibility of every
task under the singularity rule), the sensitivity studies of Tables 6-6 (update interval) and 6-7
(horizon) on one 0.70 m line, thesis beside ikopt, and the near-global predictive method:
why the horizon alone does not close the gap (the prediction against the global optimum on the
sensitivity line) and the ablation of its levers (`ikopt campaign
configs/chapter6_ablation.yaml`, gaps against the main campaign's references), into
REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_local [--write]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from ikopt.config import load_problem
from ikopt.local import LSV, EngineSettings, run_batch
from ikopt.local.predictive import PredictionNlp, PredictionSettings, PredictiveSecondary
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings
from ikopt.transcription.spline import cubic_spline
from scripts.report import ROOT, commit, machine, run_ikopt, write_section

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
LEVERS = (  # (lever, ablation row without it, row with it)
    ("multi-start first prediction (h = 10, whole path)", "pmke_h10_hard", "global_h10_hard"),
    ("multi-start first prediction (h = 20, whole path)", "pmke_h20", "pmke_global"),
    (
        "whole path instead of a 0.4 s window (with the multi-start)",
        "global_h4_hard",
        "global_h10_hard",
    ),
    (
        "updates after t = 0 instead of following the first plan",
        "global_h10_hard_frozen",
        "global_h10_hard",
    ),
    ("h = 20, dT = 0.05 s instead of h = 10, dT = 0.1 s", "global_h10_hard", "global_h20_hard"),
    ("no update in the last 0.1 s", "global_h20_hard", "global_h20_hard_min5"),
    (
        "no Gauss-Newton projection of the warm start",
        "global_h20_hard_min5",
        "global_h20_hard_min5_p0",
    ),
    ("soft instead of hard tracking", "global_h20_hard_min5_p0", "pmke_global"),
)
SENSITIVITY_PROBLEM = "problems/chapter6/c4_line_7_8pi_070.yaml"
ABLATION = "configs/chapter6_ablation.yaml"
ABLATION_NOTES = {  # what each ablation row changes (configs/chapter6_ablation.yaml)
    "pmke_h10_hard": "PMKE, whole path: h = 10, dT = 0.1 s, hard tracking, no multi-start",
    "pmke_h20": "PMKE, whole path: h = 20, dT = 0.05 s, soft, min step 5 ms, no multi-start",
    "global_h4_hard": "multi-start, short window: h = 4, dT = 0.1 s (0.4 s), hard",
    "global_h10_hard": "multi-start, whole path: h = 10, dT = 0.1 s, hard",
    "global_h10_hard_frozen": "the same, no update after t = 0 (freeze)",
    "global_h20_hard": "multi-start, whole path: h = 20, dT = 0.05 s, hard, min step 2 ms",
    "global_h20_hard_min5": "+ no update in the last 0.1 s (min step 5 ms)",
    "global_h20_hard_min5_p0": "+ warm start without Gauss-Newton projection",
    "pmke_global": "+ soft tracking (Q = 1e4 J/m^2): **the chosen variant**",
    "global_h16": "pmke_global with h = 16 (dT = 62.5 ms)",
    "global_h10": "pmke_global with h = 10 (dT = 0.1 s)",
    "global_h5": "pmke_global with h = 5 (dT = 0.2 s)",
    "global_3_iterations": "pmke_global with 3 SQP iterations per update",
    "global_64_candidates": "pmke_global with 64 rollouts at t = 0",
    "global_1_solve": "pmke_global with 1 Ipopt solve at t = 0",
}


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


def read_records(path: Path) -> list[dict]:
    """records.csv of a campaign, numbers parsed (empty cells -> None)."""
    rows = []
    with path.open(encoding="utf-8", newline="") as stream:
        for row in csv.DictReader(stream):
            r = dict(row)
            for key in ("kinetic_energy_integral", "global_objective", "update_median_s",
                        "first_prediction_median_s"):  # fmt: skip
                r[key] = float(row[key]) if row.get(key) else None
            r["singular"] = row["singular"] == "True"
            r["feasible"] = row.get("feasible") == "True"
            rows.append(r)
    return rows


def ablation_rows(records: list[dict], references: dict[str, dict]) -> list[tuple]:
    """Per ablation method: mean gap [%] over the non-singular lines and circles against the
    main campaign's references, singular lines / circles among the feasible tasks, median update
    and median first prediction [ms]."""
    out = []
    methods = list(dict.fromkeys(r["method"] for r in records))
    for m in methods:
        rows = [r for r in records if r["method"] == m]
        cells = [m]
        for shape in ("rectilinear", "circular"):
            sel = [r for r in rows if r["shape"] == shape]
            gaps = [r["kinetic_energy_integral"] / references[r["problem"]]["global_objective"] - 1
                    for r in sel if not r["singular"]]  # fmt: skip
            feasible = [r for r in sel if references[r["problem"]]["feasible"]]
            cells += [100 * float(np.mean(gaps)) if gaps else None,
                      f"{sum(r['singular'] for r in feasible)}/{len(feasible)}"]  # fmt: skip
        upd = rows[0]["update_median_s"]
        first = rows[0]["first_prediction_median_s"]
        cells += [None if upd is None else 1e3 * upd, None if first is None else 1e3 * first]
        out.append(tuple(cells))
    return out


def prediction_diagnosis(problem, global_result) -> dict:
    """Why the horizon alone is not it, on one line: PMKE's whole-path prediction at t = 0
    (h = 10, dT = 0.1 s, hard tracking, the SQP from PMKE's own first guess) against the IBGKP
    optimum sampled on the same 10 nodes: the prediction NLP's objective (coarse-difference
    kinetic-energy sum [J s]) at both, the NLP re-solved from the IBGKP samples, both final
    configurations [rad], and the executed trajectory's kinetic-energy integral [J s]."""
    h, dT = 10, 0.1
    s = PredictionSettings(horizon=h, step=dT, hard_tracking=True)
    q0, task = problem.initial.configuration, problem.task
    nlp = PredictionNlp(problem.robot, task, s)
    x_ref = task.reference(dT * np.arange(1, h + 1)).value
    par = np.concatenate([q0, x_ref.reshape(-1), [dT]])
    sec = PredictiveSecondary(problem.robot, [task], s, 0.001)
    Q_pmke, _, _ = nlp.solve(q0, x_ref, dT, sec.onto_path(q0, np.repeat(q0[None], h, 0), x_ref))
    g = global_result.trajectory
    Q_glob = cubic_spline(g.t, g.q, dT * np.arange(1, h + 1), False)
    Q_from_glob, _, _ = nlp.solve(q0, x_ref, dT, Q_glob)
    run = run_batch(problem.robot, LSV(), [task], q0[None], EngineSettings(indices=False),
                    secondary=sec)  # fmt: skip
    return {
        "pmke_objective": float(nlp.objective(Q_pmke.reshape(-1), par)),
        "global_sampled_objective": float(nlp.objective(Q_glob.reshape(-1), par)),
        "from_global_objective": float(nlp.objective(Q_from_glob.reshape(-1), par)),
        "pmke_end": Q_pmke[-1], "global_end": g.q[-1],
        "executed": float(run.integrals["kinetic_energy_integral"][0]),
        "global": float(global_result.evaluation.kinetic_energy_integral),
    }  # fmt: skip


def campaign_section():
    """The chapter 6 campaign run, its command line and the thesis's Tables 6-3 to 6-5 beside
    ikopt's."""
    out = Path(tempfile.mkdtemp()) / "chapter6"
    start = time.perf_counter()
    run_ikopt(["campaign", str(ROOT / "configs/chapter6.yaml"), "--out", str(out)])
    campaign_wall = time.perf_counter() - start
    doc = json.loads((out / "campaign.json").read_text())
    tables_md = (out / "tables.md").read_text()
    methods = list(doc["methods"])
    lines = [
        "### Local methods: the chapter 6 campaign (Tables 6-3 to 6-5)",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_local --write` (runs `ikopt campaign "
        f"configs/chapter6.yaml`) — commit {commit()}, {machine()}; "
        f"{doc['timings_s']['total']:.0f} s for {len(doc['records']) // len(methods)} problems x "
        f"{len(methods)} methods plus two IBGKP solves per task (the global reference and the "
        f"feasibility check), {doc['timings_s']['tasks']} tasks on "
        f"{doc['timings_s']['executor']['kind']} ({campaign_wall:.0f} s with start-up).",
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
              "hard tracking; `pmke_global`: the near-global variant, below). The global "
              "reference of a task is the lower of its two IBGKP solutions from the same start "
              "(unconstrained, and under the power rule when that one is feasible: a trajectory "
              "that keeps the rule is one of the unconstrained problem too). A task is feasible "
              "when IBGKP with |tau_i qd_i| <= 100 W at every node and joint as a constraint "
              "converges with every constraint kept; only singular trajectories on feasible "
              "tasks count against a method.", "", tables_md, "",
              "![chapter 6 campaign](docs/figures/campaign_chapter6.png)", ""]  # fmt: skip
    return doc, lines, methods, out


def sensitivity_section(lines):
    """Tables 6-6 (update interval) and 6-7 (horizon) on the sensitivity line, and longer
    windows."""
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
    return glob, lines, problem


def near_global_section(problem, glob, lines):
    """Why the horizon alone does not close the gap: the prediction at t = 0 against the global
    optimum."""
    diag = prediction_diagnosis(problem, glob)
    lines += [
        "",
        "#### Near-global predictive minimisation",
        "",
        f"Why the horizon alone is not it, on `{SENSITIVITY_PROBLEM}`: PMKE's prediction at t = 0 "
        "over the whole path (h = 10, dT = 0.1 s, hard tracking, from PMKE's own first guess, "
        "a pseudoinverse rollout) against the IBGKP optimum sampled on the same 10 nodes:",
        "",
        "| quantity | value |",
        "| --- | ---: |",
        f"| prediction NLP objective at PMKE's prediction [J s] | {diag['pmke_objective']:.4f} |",
        f"| prediction NLP objective at the IBGKP optimum's samples [J s] | "
        f"{diag['global_sampled_objective']:.4f} |",
        f"| the NLP re-solved from those samples [J s] | {diag['from_global_objective']:.4f} |",
        f"| IBGKP optimum (dt = 0.01 s) [J s] | {diag['global']:.4f} |",
        f"| executed PMKE h = 10 (dt = 0.001 s) [J s] | {diag['executed']:.4f} |",
        f"| final configuration, PMKE's prediction [rad] | "
        f"{np.array2string(diag['pmke_end'], precision=2)} |",
        f"| final configuration, IBGKP optimum [rad] | "
        f"{np.array2string(diag['global_end'], precision=2)} |",
        "",
        "The coarse 10-node kinetic-energy sum is close to the fine one at the global optimum "
        f"({100 * (diag['global_sampled_objective'] / diag['global'] - 1):+.1f}%), so the "
        "prediction's discretisation is not what costs; the NLP started from the optimum's "
        "samples stays there, and PMKE's prediction is a different local minimum "
        f"({100 * (diag['pmke_objective'] / diag['from_global_objective'] - 1):+.1f}% above), "
        "with the joints ending elsewhere on the self-motion manifold: another homotopy class, "
        "which no warm-started update reaches. `pmke_global` (ikopt.local.predictive_variants) "
        "therefore makes its first prediction, at t = 0 before the arm moves, a multi-start "
        "over the whole path: 1024 weighted-pseudoinverse rollouts (IBGKP's GKP candidates) "
        "scored by the prediction NLP's objective, the 8 best solved by Ipopt, the lowest kept; "
        "every later update is PMKE's warm-started SQP over the remaining path (a window "
        "shrinking to end at T).",
        "",
    ]
    return lines


def ablation_section(out, lines, doc):
    """The ablation campaign of pmke_global's levers, its gaps against the main campaign's
    references."""
    abl_out = Path(tempfile.mkdtemp()) / "ablation"
    start = time.perf_counter()
    run_ikopt(["campaign", str(ROOT / ABLATION), "--out", str(abl_out), "--no-figures"])
    abl_wall = time.perf_counter() - start
    main_records = read_records(out / "records.csv")
    references = {r["problem"]: r for r in main_records if r["method"] == doc["baseline"]}
    abl = ablation_rows(read_records(abl_out / "records.csv"), references)
    n_lines = sum(1 for r in references.values() if r["shape"] == "rectilinear")
    n_circles = len(references) - n_lines
    lines += [
        f"Ablation (`{ABLATION}`, {abl_wall:.0f} s): each lever's effect on the mean gap to the "
        f"global reference over the non-singular lines ({n_lines}) and circles ({n_circles}), "
        "and the singular trajectories among the feasible tasks; median update and median first "
        "prediction (the t = 0 multi-start) from the same batch run (both cores shared with the "
        "other ablation methods: BENCHMARKS.md has the paired latency).",
        "",
        "| method | what changes | gap, lines | singular lines (feasible) | gap, circles | "
        "singular circles (feasible) | median update [ms] | first prediction [ms] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for m, gl, sl, gc, sc, upd, first in abl:
        lines.append(
            f"| {m} | {ABLATION_NOTES.get(m, '-')} | {fmt(gl, True)} | {sl} | {fmt(gc, True)} | "
            f"{sc} | {'-' if upd is None else f'{upd:.3f}'} | "
            f"{'-' if first is None else f'{first:.0f}'} |"
        )
    best = next(row for row in abl if row[0] == "pmke_global")
    by_name = {row[0]: row for row in abl}

    def effect(row):
        return (f"lines {fmt(row[1], True)} ({row[2]} singular), circles {fmt(row[3], True)} "
                f"({row[4]} singular), update {row[5]:.2f} ms")  # fmt: skip

    lines += ["", "Each lever, the ablation row without it -> with it:", ""]
    lines += [f"* {lever}: {effect(by_name[a])} -> {effect(by_name[b])}." for lever, a, b in LEVERS]
    lines += [
        "",
        "The multi-start over the whole path is what closes the gap; the finer step and the end "
        "rule (no update once the shrinking window's step would fall below 5 ms) are what keep "
        "the circles under the power rule; the projection and the soft tracking only change the "
        "update's cost. The choice is not robust to every lever: h = 16 or 3 SQP iterations per "
        "update bring singular circles back (rows above). A negative gap (some methods on the "
        "0.40 m circles) means IBGKP from that start missed a better optimum: its reference is "
        "an upper bound of the global optimum, not the optimum itself.",
    ]
    return best, lines


def findings(lines, methods, doc, best):
    """The findings computed from the campaign and the ablation."""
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
        f"{singular_by_size('pmke_tuned')}; LSV {singular_by_size('lsv')} (thesis: PMKE none; why "
        "PMKE's lines go singular, and PMCI with both KI coefficient sets: the next section, "
        "scripts/reproduce/reproduce_pmke_singular.py).",
        "* Mean gap to the global optimum on the rectilinear set (non-singular lines): "
        + ", ".join(f"{m} {fmt(row.get('all'), True)}" for m, row in gaps.items())
        + " (the aim for PMKE: under 15%).",
        f"* pmke_global (ablation run): mean gap {fmt(best[1], True)} over the lines "
        f"(target <= 3%), {fmt(best[3], True)} over the circles (target <= 5%), singular on "
        f"{best[2]} feasible lines and {best[4]} feasible circles (target: none); its t = 0 "
        f"multi-start takes {best[6]:.0f} ms (median) before the arm moves.",
        "* Absolute values differ from the thesis's (Table 3-1's printed parameters do not "
        "reproduce them, ERRATA.md); ikopt's LSE solves the KKT system of eq. 5-4 with a "
        "rank-aware null space (ERRATA.md), not a rank-deficient pseudoinverse.",
    ]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    doc, lines, methods, out = campaign_section()

    # -- sensitivity (Tables 6-6, 6-7) on one 0.70 m line -------------------------------------
    glob, lines, problem = sensitivity_section(lines)
    # -- near-global PMKE: why the horizon alone is not it, and the ablation of pmke_global -----------
    lines = near_global_section(problem, glob, lines)
    best, lines = ablation_section(out, lines, doc)
    lines = findings(lines, methods, doc, best)
    text = "\n".join(lines)
    print(text)
    if args.write:
        figure = ROOT / "docs/figures/campaign_chapter6.png"
        if (out / "campaign.png").exists():
            figure.write_bytes((out / "campaign.png").read_bytes())
        write_section(ROOT / "REPRODUCTION.md", "reproduce_local", text)


if __name__ == "__main__":
    main()
