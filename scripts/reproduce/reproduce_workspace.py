"""Chapter 5, fixed base: `ikopt workspace configs/workspace.yaml` (5 configurations x LSV,
LMKE, LSE = 15 workspaces x 512 lines), timed; Tables 5-2 to 5-8 and eq. 5-15 beside the
thesis's values, and the contour maps of Figures 5-2 to 5-9, into REPRODUCTION.md (section
``reproduce_workspace``), docs/figures/workspace/ and a benchmark row into BENCHMARKS.md
(section ``bench_workspace``).

Usage: python -m scripts.reproduce.reproduce_workspace [--lines 512] [--write]
(--lines 64 for a quick check; --write replaces the two sections and copies the figures)
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIG = "configs/workspace.yaml"
INDICES = ("manipulability", "dynamic_manipulability", "condition_number", "spectral_radius",
           "worst_case_velocity")  # the thesis's column order  # fmt: skip
SHORT = {"manipulability": "Man.", "dynamic_manipulability": "Dyn. Man.",
         "condition_number": "Cond. Number", "spectral_radius": "Inertia spectral radius",
         "worst_case_velocity": "Worst case velocity"}  # fmt: skip
# Tables 5-2 to 5-4 [%], configurations 1..5, columns as INDICES (thesis prints magnitudes;
# Table 5-2's "53.73v" read as 53.73).
THESIS_PEARSON = {
    "lse": [(54.51, 53.85, 45.10, 53.73, 53.42), (53.63, 58.36, 45.81, 50.76, 51.83),
            (53.36, 58.79, 45.42, 50.84, 51.62), (52.16, 56.33, 49.79, 52.08, 51.04),
            (55.18, 54.54, 45.91, 54.40, 54.12)],
    "lsv": [(34.06, 70.37, 71.57, 55.18, 30.05), (32.25, 73.00, 63.10, 47.05, 31.81),
            (36.17, 75.77, 50.19, 50.27, 38.64), (50.80, 71.15, 62.24, 61.07, 51.05),
            (34.05, 70.36, 71.55, 55.15, 30.04)],
    "lmke": [(21.37, 68.44, 72.24, 41.03, 18.13), (20.32, 70.49, 72.49, 37.38, 16.91),
             (24.65, 72.10, 69.32, 39.43, 21.86), (25.39, 71.63, 68.43, 40.68, 23.00),
             (21.43, 68.36, 72.23, 41.19, 18.17)],
}  # fmt: skip
THESIS_PAIR = {"lsv": (73.55, 73.97, 75.93, 73.38, 73.54),
               "lmke": (73.05, 74.45, 74.50, 73.75, 73.02)}  # Table 5-5 [%]  # fmt: skip
THESIS_ALL = {"lsv": (75.83, 77.84, 77.36, 77.70, 75.83),
              "lmke": (78.54, 80.12, 80.08, 79.48, 78.49)}  # Table 5-6 [%]  # fmt: skip
# Tables 5-7 (LSV; its text is garbled: rows read in print order, the Man. row's column order
# is uncertain) and 5-8 (LMKE), rows as printed.
THESIS_COEF = {
    "lsv": {"manipulability": (-9.3401, -45.8844, -9.2247, 3.1711, -17.7220),
            "dynamic_manipulability": (82.7259, 100.5888, 106.7686, 52.3402, 82.9785),
            "condition_number": (0.0408, 0.0676, -0.0026, 0.0608, 0.0405),
            "spectral_radius": (-6.8033, -7.7683, 2.8284, 5.0497, -6.8595),
            "worst_case_velocity": (-0.0816, -1.2814, 0.4824, 15.0330, -0.1262)},
    "lmke": {"dynamic_manipulability": (-20.2199, -2.4697, -9.6742, -17.5337, -20.0768),
             "manipulability": (46.2659, 42.1089, 57.8107, 58.1065, 46.0321),
             "condition_number": (0.1474, 0.1694, 0.1265, 0.1223, 0.1489),
             "worst_case_velocity": (-6.1832, -8.4395, -6.8359, -6.6226, -6.2377),
             "spectral_radius": (5.6048, 1.2729, 2.0837, 5.0609, 5.6025)},
}  # fmt: skip
THESIS_KI = (31.0116, 0.1234)
#: Thesis figure -> (workspace, quantity) of the figures copied into docs/figures/workspace/.
FIGURES = {
    "5-2": ("c1_lsv", "total_energy"), "5-3": ("c1_lmke", "total_energy"),
    "5-4": ("c2_lsv", "total_energy"), "5-5": ("c2_lmke", "total_energy"),
    "5-6": ("c1_lse", "total_energy"), "5-7": ("c3_lsv", "total_energy"),
    "5-8": ("c1_lsv", "manipulability"), "5-9": ("c1_lsv", "kinetic_energy"),
    "extra: c5 LSV": ("c5_lsv", "total_energy"), "extra: c5 LMKE": ("c5_lmke", "total_energy"),
}  # fmt: skip


def pct(v) -> str:
    return "-" if v is None else f"{100 * v:.2f}%"


def num(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def tables(doc: dict) -> list[str]:
    stats = {(s["configuration"], s["method"]): s for s in doc["statistics"]}
    configs = list(dict.fromkeys(s["configuration"] for s in doc["statistics"]))
    out = [
        "Each cell: thesis / ikopt. The thesis prints correlations as magnitudes; ikopt's are "
        "signed (manipulability and the worst-case velocity index fall where kinetic energy "
        "rises). Correlations are over every logged node (every "
        f"{doc['settings']['log_every']} ms) of every line of the workspace.",
        "",
    ]
    for m, table in (("lse", "5-2"), ("lsv", "5-3"), ("lmke", "5-4")):
        out += [f"**Table {table}**: correlation of kinetic energy with each index, {m.upper()}",
                "", "| configuration | " + " | ".join(SHORT[n] for n in INDICES) + " |",
                "| --- |" + " ---: |" * len(INDICES)]  # fmt: skip
        for i, c in enumerate(configs):
            s = stats.get((c, m))
            thesis = THESIS_PEARSON[m][i] if i < 5 else (None,) * 5
            cells = [f"{t:.2f}% / {pct(s['pearson'].get(n)) if s else '-'}"
                     for t, n in zip(thesis, INDICES)]  # fmt: skip
            out.append(f"| {c} | " + " | ".join(cells) + " |")
        out.append("")
    for label, title, thesis in (("pair", "Table 5-5: canonical correlation of kinetic energy "
                                  "with dynamic manipulability and condition number", THESIS_PAIR),
                                 ("all", "Table 5-6: canonical correlation of kinetic energy with "
                                  "all five indices", THESIS_ALL)):  # fmt: skip
        out += [f"**{title}**", "", "| method | " + " | ".join(configs) + " |",
                "| --- |" + " ---: |" * len(configs)]  # fmt: skip
        for m in ("lsv", "lmke", "lse"):
            cells = []
            for i, c in enumerate(configs):
                s = stats.get((c, m))
                ours = pct(s["canonical"][label]["correlation"]) if s else "-"
                t = f"{thesis[m][i]:.2f}%" if m in thesis and i < 5 else "-"
                cells.append(f"{t} / {ours}")
            out.append(f"| {m.upper()} | " + " | ".join(cells) + " |")
        out.append("")
    for m, table in (("lsv", "5-7"), ("lmke", "5-8")):
        out += [f"**Table {table}**: canonical coefficients, all five indices, {m.upper()} (raw "
                "units, unit-variance canonical variate; thesis rows as printed)", "",
                "| index | " + " | ".join(configs) + " |", "| --- |" + " ---: |" * len(configs)]  # fmt: skip
        for n, values in THESIS_COEF[m].items():
            cells = []
            for i, c in enumerate(configs):
                s = stats.get((c, m))
                ours = num(s["canonical"]["all"]["raw"][n]) if s else "-"
                cells.append(f"{values[i]:g} / {ours}")
            out.append(f"| {SHORT[n]} | " + " | ".join(cells) + " |")
        out.append("")
    ki = doc["ki"]
    out += [f"**Eq. 5-15**: KI = a w_d + b k, the mean over configurations of "
            f"{str(ki.get('method', '')).upper()}'s raw canonical coefficients of the pair. Thesis: "
            f"a = {THESIS_KI[0]}, b = {THESIS_KI[1]}; ikopt: a = {num(ki['dynamic_manipulability'])}, "
            f"b = {num(ki['condition_number'])} (written to `ki.yaml`, read by PMCI's `ki_file`).",
            ""]  # fmt: skip
    return out


def _range(values) -> str:
    values = [100 * v for v in values if v is not None]
    return f"{min(values):.1f}-{max(values):.1f}%" if values else "-"


def ranges(doc):
    """The correlation ranges and rankings the notes quote."""
    stats = {(s["configuration"], s["method"]): s for s in doc["statistics"]}
    configs = list(dict.fromkeys(s["configuration"] for s in doc["statistics"]))

    def col(m, f):
        return [f(stats[(c, m)]) for c in configs if (c, m) in stats]

    pair = {m: _range(col(m, lambda s: s["canonical"]["pair"]["correlation"])) for m in THESIS_PAIR}
    alls = {m: _range(col(m, lambda s: s["canonical"]["all"]["correlation"])) for m in THESIS_ALL}
    wd = {
        m: _range(col(m, lambda s: s["pearson"]["dynamic_manipulability"])) for m in THESIS_PEARSON
    }
    lse = _range([v for s in col("lse", lambda s: list(s["pearson"].values())) for v in s])
    ws = {(w["configuration"], w["method"]): w for w in doc["workspaces"]}
    smallest = [c for c in configs if min(("lsv", "lmke", "lse"),
                key=lambda m: ws[(c, m)]["reached_area_m2"]) == "lse"]  # fmt: skip
    rules = sorted({k[5:] for w in doc["workspaces"] for k in w if k.startswith("rule_") and w[k]})
    pair_top, wd_first, same_sign = {}, {}, {}
    for m in ("lsv", "lmke"):
        rows = col(m, lambda s: s)
        top = [set(sorted(r["pearson"], key=lambda n: -abs(r["pearson"][n]))[:2]) for r in rows]
        pair_top[m] = sum(t == {"dynamic_manipulability", "condition_number"} for t in top)
        z = [r["canonical"]["all"]["standardized"] for r in rows]
        wd_first[m] = sum(max(c, key=lambda n: abs(c[n])) == "dynamic_manipulability" for c in z)
        raw = [r["canonical"]["all"]["raw"] for r in rows]
        same_sign[m] = [n for n in INDICES if len({v[n] > 0 for v in raw}) == 1]
    return alls, configs, lse, pair, pair_top, rules, same_sign, smallest, wd, wd_first


def notes(doc: dict) -> list[str]:
    """What reproduces and what does not, with the ranges computed from this run."""
    alls, configs, lse, pair, pair_top, rules, same_sign, smallest, wd, wd_first = ranges(doc)
    n = len(configs)
    return [
        "Reading the tables:",
        "",
        f"- Close to the thesis: LMKE's canonical correlation of the pair is {pair['lmke']} "
        f"(thesis 73.0-74.5%) and its Pearson correlation with dynamic manipulability "
        f"{wd['lmke']} (thesis 68.4-72.1%). Dynamic manipulability and the condition number are "
        f"the two indices most correlated with kinetic energy in {pair_top['lmke']} of {n} "
        f"configurations for LMKE and {pair_top['lsv']} of {n} for LSV; dynamic manipulability "
        f"has the largest standardised canonical coefficient in {wd_first['lmke']} (LMKE) and "
        f"{wd_first['lsv']} (LSV) of {n}. Coefficients with one sign in every configuration: "
        f"LMKE {', '.join(SHORT[i] for i in same_sign['lmke']) or 'none'}; LSV "
        f"{', '.join(SHORT[i] for i in same_sign['lsv']) or 'none'} (§5.4.2.2: LMKE's are "
        "stable, LSV's are not).",
        f"- Lower than the thesis: LMKE with all five indices {alls['lmke']} (thesis "
        f"78.5-80.1%); LSV's Pearson correlation with dynamic manipulability {wd['lsv']} "
        f"(thesis 70.4-75.8%) and its canonical correlations, {pair['lsv']} for the pair and "
        f"{alls['lsv']} for all five (thesis 73.4-75.9% and 75.8-77.8%).",
        f"- Not reproduced: LSE. The thesis prints 45-59% for every index; here the signed "
        f"correlations span {lse}. ikopt's LSE is eq. 5-4 with ERRATA.md's sign correction, "
        "solved through its KKT system; which detail of the thesis's implementation gives its "
        "values cannot be told from the text.",
        "- Configurations 1 and 5 are mirror images about the x axis (joints 1, 2 negated, joint "
        "3 = 0), and so is the set of directions: their workspaces and statistics coincide exactly "
        "(the thesis's columns 1 and 5 nearly do).",
        f"- Every line ended on the rule(s) {', '.join(rules)}; the tracking-error rule never "
        "fired (the thesis says the same for the fixed base). LSE reaches the smallest area in "
        f"{len(smallest)} of {len(configs)} configurations (§5.4.2.1: LSE has the smallest "
        "workspace).",
        "- The thesis prints correlation magnitudes; signs here show manipulability and the "
        "worst-case velocity index falling where kinetic energy rises. Table 5-7's text is "
        "garbled (the Man. row's column order is a guess); in Table 5-8 the Dyn. Man. and Man. "
        "rows look swapped against the text, which calls dynamic manipulability the highest "
        "scoring variable for LMKE (ikopt's largest LMKE coefficient is dynamic manipulability's).",
        "- Raw canonical coefficients are scaled to a unit-variance canonical variate "
        "(MATLAB canoncorr's convention), so their size follows each index's spread over the "
        "reached nodes: eq. 5-15's a and b change with the sample, and KI's overall scale is not "
        "an energy. Nodes are every 10 ms here (the thesis used every 1 ms step).",
        "",
    ]


def run_study(args):
    """The workspace study (ikopt workspace) and its sizes and times."""
    out = Path(tempfile.mkdtemp()) / "workspace"
    command = ["workspace", str(ROOT / CONFIG), "--out", str(out), "--lines", str(args.lines)]
    start = time.perf_counter()
    run_ikopt(command)
    wall = time.perf_counter() - start
    doc = json.loads((out / "workspace.json").read_text())
    n_ws = len(doc["workspaces"])
    n_lines = n_ws * args.lines
    run_s = doc["timings_s"]["run"]
    cpu = sum(w["cpu_s"] for w in doc["workspaces"])
    cli = f"ikopt workspace {CONFIG}" + ("" if args.lines == 512 else f" --lines {args.lines}")
    return cli, cpu, doc, n_lines, n_ws, out, run_s, wall


def table_and_figures(doc, out, args):
    """The per-workspace table and the figures."""
    rows = ["| workspace | lines | " + " | ".join(
        k for k in doc["workspaces"][0] if k.startswith("rule_")) + " | mean reach [m] | "
        "max reach [m] | reached area [m^2] |"]  # fmt: skip
    rule_keys = [k for k in doc["workspaces"][0] if k.startswith("rule_")]
    rows.append("| --- |" + " ---: |" * (len(rule_keys) + 4))
    for w in doc["workspaces"]:
        rows.append(f"| {w['workspace']} | {w['lines']} | " + " | ".join(str(w[k]) for k in rule_keys)
                    + f" | {w['mean_reach_m']:.3f} | {w['max_reach_m']:.3f} | {w['reached_area_m2']:.3f} |")  # fmt: skip
    figs = []
    fig_dir = ROOT / "docs/figures/workspace"
    for label, (ws, quantity) in FIGURES.items():
        src = out / "figures" / f"{ws}_{quantity}.png"
        if not src.exists():
            continue
        name = f"{ws}_{quantity}.png"
        if args.write:
            fig_dir.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, fig_dir / name)
        title = f"Figure {label}" if not label.startswith("extra") else label.split(": ")[1]
        figs.append(
            f"![{title}: {quantity.replace('_', ' ')}, {ws}](docs/figures/workspace/{name})"
        )
    return figs, rows


def section_lines(figs, doc, rows, args, wall, n_ws, n_lines, run_s, cpu, cli):
    """The section's text and the benchmark lines."""
    body = [
        "### Workspace analysis, fixed base (chapter 5, Tables 5-2 to 5-8, Figures 5-2 to 5-9)",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_workspace{'' if args.lines == 512 else f' --lines {args.lines}'} "
        f"--write` (runs `{cli}`) — commit {commit()}, {machine()}; {wall:.0f} s for {n_ws} "
        f"workspaces x {args.lines} lines. Lines from x0 = (0.4678, 0) at 0.05 m/s, "
        f"{doc['settings']['spacing_rad']:.5g} rad apart, dt = 0.001 s, until a joint speed "
        "exceeds 2 rad/s or the end-effector error 0.03 m (or 20 s).",
        "",
        *rows,
        "",
        *tables(doc),
        *notes(doc),
        "Contour maps (colours capped at the 99th percentile; red: reach boundary = the line end "
        "points; black: the start configuration, base at the origin):",
        "",
        *figs,
        "",
    ]
    bench = [
        "### Workspace study, fixed base",
        "",
        f"Command: `{cli}` (via `python -m scripts.reproduce.reproduce_workspace"
        f"{'' if args.lines == 512 else f' --lines {args.lines}'} --write`) — commit {commit()}, "
        f"{machine()}. Target: the full study (15 x 512 lines) under 15 minutes.",
        "",
        "| workspaces | lines each | batches | processes | wall time [s] | engine wall [s] | "
        "engine CPU, all batches [s] | lines/s | target [s] |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        f"| {n_ws} | {args.lines} | {doc['timings_s'].get('batches', '-')} | "
        f"{doc['timings_s'].get('processes', '-')} | {wall:.1f} | {run_s:.1f} | {cpu:.1f} | "
        f"{n_lines / wall:.1f} | {'900' if args.lines == 512 else '-'} |",
        "",
        "Wall time includes the statistics and the 45 contour maps (drawn in the main process); "
        "engine CPU is the sum of the batches' process times (independent of other load on the "
        "machine).",
    ]
    return bench, body


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=512, help="directions D per workspace")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    cli, cpu, doc, n_lines, n_ws, out, run_s, wall = run_study(args)
    figs, rows = table_and_figures(doc, out, args)
    bench, body = section_lines(figs, doc, rows, args, wall, n_ws, n_lines, run_s, cpu, cli)
    text = "\n".join(body)
    print(text)
    print("\n".join(bench))
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_workspace", text)
        write_section(ROOT / "BENCHMARKS.md", "bench_workspace", "\n".join(bench))


if __name__ == "__main__":
    main()
