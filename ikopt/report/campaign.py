"""Campaign outputs: records.csv, tables.md (Tables 6-3 to 6-5 and the global gaps),
campaign.json and campaign.png, written atomically."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

import numpy as np

from ikopt.execution import RecordStore
from ikopt.files import staged_folder
from ikopt.report.figures import save
from ikopt.report.writer import jsonable, versions
from ikopt.studies.campaign import (
    CampaignResult,
    feasibility_table,
    gap_table,
    pooled_table,
    subset_table,
)


def _cell(v, pct=False) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return f"{v:+.2f}%" if pct else f"{v:.4f}"


def markdown_tables(result: CampaignResult) -> str:
    m = result.methods
    out = []
    titles = {"rectilinear": "Rectilinear trajectories (Table 6-3)",
              "circular": "Circular trajectories (Table 6-4)"}  # fmt: skip
    for shape in ("rectilinear", "circular"):
        table = subset_table(result, shape)
        if not table:
            continue
        label = "length" if shape == "rectilinear" else "diameter"
        out += [f"**{titles[shape]}**: mean kinetic-energy integral [J s] over non-singular "
                f"trajectories (change against {result.baseline}), and % singular", "",
                f"| {label} [m] | " + " | ".join(m) + " |",
                "| --- |" + " ---: |" * len(m)]  # fmt: skip
        for row in table:
            cells = []
            for k in m:
                c = row[k]
                txt = _cell(c["mean"])
                if k != result.baseline and c["change_pct"] is not None:
                    txt += f" ({_cell(c['change_pct'], True)})"
                cells.append(txt)
            out.append(f"| {row['size_m']:g} | " + " | ".join(cells) + " |")
            out.append(
                "| % singular | " + " | ".join(f"{row[k]['singular_pct']:.2f}%" for k in m) + " |"
            )
        out.append("")
    pooled = pooled_table(result)
    out += [f"**All trajectories (Table 6-5)**: pooled change against {result.baseline} and "
            "mean % singular", "", "| trajectories | " + " | ".join(m) + " |",
            "| --- |" + " ---: |" * len(m)]  # fmt: skip
    for row in pooled:
        out.append(f"| {row['shape']} | " + " | ".join(
            "-" if k == result.baseline else _cell(row[k]["change_pct"], True) for k in m) + " |")  # fmt: skip
        out.append(
            "| % singular | " + " | ".join(f"{row[k]['singular_pct']:.2f}%" for k in m) + " |"
        )
    out.append("")
    if result.global_records:
        out += gap_markdown(result)
    if result.feasibility_records:
        out += feasibility_markdown(result)
    return "\n".join(out)


def gap_markdown(result: CampaignResult) -> list[str]:
    """The gap tables (one per shape): each method's mean KE / KE_global - 1 per size."""
    out = []
    shapes = [s for s in ("rectilinear", "circular")
              if any(r.shape == s and r.global_objective is not None for r in result.records)]  # fmt: skip
    for shape in shapes:
        gaps = gap_table(result, shape)
        sizes = [k for k in gaps[0] if k not in ("method", "all", "non_singular")]
        kind = "lines" if shape == "rectilinear" else "circles"
        out += [f"**Gap to the global optimum** (IBGKP, same fixed initial configuration) on the "
                f"{shape} tasks: mean of KE / KE_global - 1 over non-singular trajectories", "",
                "| method | " + " | ".join(f"{s} m" for s in sizes)
                + f" | all {kind} | non-singular |",
                "| --- |" + " ---: |" * (len(sizes) + 2)]  # fmt: skip
        for row in gaps:
            out.append(f"| {row['method']} | " + " | ".join(_cell(row[s], True) for s in sizes)
                       + f" | {_cell(row['all'], True)} | {row['non_singular']} |")  # fmt: skip
        out.append("")
    return out


def feasibility_markdown(result: CampaignResult) -> list[str]:
    """The feasibility table: per method and shape, singular trajectories on the tasks IBGKP
    keeps the power rule on (those count against the method) and on all tasks."""
    rows = feasibility_table(result)
    shapes = [k for k in rows[0] if k != "method"]
    limit = next(iter(result.feasibility_records.values()))["power_limit_W"]
    out = [f"**Feasibility under the singularity rule** (IBGKP from the same start with "
           f"|tau_i qd_i| <= {limit:g} W as a constraint): singular trajectories on the feasible "
           "tasks (they count against the method) / feasible tasks, and singular on all tasks", "",
           "| method | " + " | ".join(f"{s}: singular on feasible | {s}: singular, all"
                                      for s in shapes) + " |",
           "| --- |" + " ---: | ---: |" * len(shapes)]  # fmt: skip
    for row in rows:
        cells = []
        for s in shapes:
            c = row[s]
            cells += [f"{c['singular_feasible']}/{c['feasible']}", f"{c['singular']}/{c['tasks']}"]
        out.append(f"| {row['method']} | " + " | ".join(cells) + " |")
    out.append("")
    return out


def campaign_figure(result: CampaignResult, title: str = ""):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [(s, size) for s in ("rectilinear", "circular")
              for size in sorted({r.size for r in result.records if r.shape == s})]  # fmt: skip
    fig, ax = plt.subplots(figsize=(10, 4.5))
    width = 0.8 / len(result.methods)
    for j, m in enumerate(result.methods):
        vals = []
        for shape, size in groups:
            v = [r.kinetic_energy_integral for r in result.records
                 if r.method == m and r.shape == shape and r.size == size and not r.singular]  # fmt: skip
            vals.append(np.mean(v) if v else np.nan)
        ax.bar(np.arange(len(groups)) + j * width, vals, width, label=m)
    if result.global_records:
        g = [np.mean([r.global_objective for r in result.records if r.method == result.baseline
                      and r.shape == s and r.size == size and r.global_objective is not None]
                     or [np.nan]) for s, size in groups]  # fmt: skip
        ax.plot(
            np.arange(len(groups)) + 0.4 - width / 2, g, "k_", ms=30, mew=2, label="global (IBGKP)"
        )
    ax.set_xticks(np.arange(len(groups)) + 0.4 - width / 2)
    ax.set_xticklabels(
        [f"{'line' if s == 'rectilinear' else 'circle'} {size:g} m" for s, size in groups]
    )
    ax.set_ylabel("mean kinetic-energy integral [J s]")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8, ncol=3)
    ax.set_title(title or "local methods, non-singular trajectories")
    fig.tight_layout()
    return fig


def write_campaign(
    out_dir: Path,
    result: CampaignResult,
    cfg,
    timings: dict,
    figures: bool,
    store: RecordStore | None = None,
    overwrite: bool = False,
) -> Path:
    """Write the campaign's files into ``out_dir`` (replaced in one rename; the task records
    of ``store`` are kept in it, under ``tasks/``)."""
    out_dir = Path(out_dir)
    with staged_folder(out_dir, "campaign", overwrite) as staging:
        rows = [{**dataclasses.asdict(r), "gap": r.gap} for r in result.records]
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        (staging / "records.csv").write_text(buf.getvalue(), encoding="utf-8")
        md = markdown_tables(result)
        (staging / "tables.md").write_text(md, encoding="utf-8")
        for shape in ("rectilinear", "circular"):
            table = subset_table(result, shape)
            if not table:
                continue
            buf = io.StringIO()
            w = csv.writer(buf)
            w.writerow(["size_m"] + [f"{m}_{k}" for m in result.methods
                                     for k in ("mean", "change_pct", "singular_pct")])  # fmt: skip
            for row in table:
                w.writerow([row["size_m"]] + [row[m][k] for m in result.methods
                                              for k in ("mean", "change_pct", "singular_pct")])  # fmt: skip
            (staging / f"table_{shape}.csv").write_text(buf.getvalue(), encoding="utf-8")
        doc = {
            "config": cfg.source,
            "methods": {k: dataclasses.asdict(v) for k, v in cfg.methods.items()},
            "baseline": cfg.baseline,
            "global_settings": None
            if cfg.global_settings is None
            else dataclasses.asdict(cfg.global_settings),
            "tables": {s: subset_table(result, s) for s in ("rectilinear", "circular")},
            "pooled": pooled_table(result),
            "gaps": gap_table(result) if result.global_records else None,
            "gaps_circular": gap_table(result, "circular") if result.global_records else None,
            "global": result.global_records,
            "feasibility": result.feasibility_records,
            "feasibility_table": feasibility_table(result) if result.feasibility_records else None,
            "power_limit_W": cfg.power_limit,
            "records": rows,
            "timings_s": timings,
            "versions": versions(),
        }
        (staging / "campaign.json").write_text(
            json.dumps(jsonable(doc), indent=2), encoding="utf-8"
        )
        if figures:
            save(campaign_figure(result), staging / "campaign.png")
        if store is not None:
            store.link_into(staging)
    return out_dir
