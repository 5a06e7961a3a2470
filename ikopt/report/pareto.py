"""Pareto study outputs: points.csv, pareto.json and pareto.png, written atomically (with the
point records of the study's store kept under tasks/)."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

from ikopt.execution import RecordStore
from ikopt.files import staged_folder
from ikopt.report.figures import save
from ikopt.report.writer import jsonable, versions
from ikopt.studies.pareto import ParetoFront, front_figure

UNITS = {"kinetic_energy": "J s", "torque": "N^2 m^2 s", "torque_friction": "N^2 m^2 s"}


def write_pareto(
    out_dir: Path,
    front: ParetoFront,
    config,
    timings: dict,
    figures: bool,
    store: RecordStore | None = None,
    overwrite: bool = False,
) -> Path:
    """points.csv, pareto.json (timings [s], the executor and the point counts) and pareto.png
    into ``out_dir``, written in a staging folder and swapped in whole; the point records of
    ``store`` are kept in it, under ``tasks/``."""
    out_dir = Path(out_dir)
    names = tuple(o.name for o in config.objectives)
    # the integral's unit: the table's for the thesis's costs, else the cost's own ([J] for the
    # motor costs)
    units = tuple(UNITS.get(o.name, getattr(o, "unit", "")) for o in config.objectives)
    with staged_folder(out_dir, "pareto", overwrite) as staging:
        rows = [p.row() for p in front.points]
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        (staging / "points.csv").write_text(buf.getvalue(), encoding="utf-8")
        problem = config.problem.describe()
        problem.pop("cost", None)  # the study's objectives replace the problem's cost
        doc = {
            "config": config.source,
            "problem": problem,
            "planner_settings": dataclasses.asdict(config.settings),
            "processes": config.processes,
            "objectives": {
                "f1": names[0],
                "f2": names[1],
                "units": list(units),
            },
            "points_per_direction": config.points,
            "method": config.method,
            "seed": config.seed,
            "reference_point": front.reference,
            "hypervolume": front.hypervolume,
            "levels": front.levels,
            "anchors": [p.row() for p in front.anchors],
            "nondominated": [p.row() for p in front.front],
            "points": rows,
            "timings_s": timings,
            "versions": versions(),
        }
        (staging / "pareto.json").write_text(json.dumps(jsonable(doc), indent=2), encoding="utf-8")
        if figures:
            fig = front_figure(front, names, units, title=f"{config.problem.name}: Pareto front")
            save(fig, staging / "pareto.png")
        if store is not None:
            store.link_into(staging)
    return out_dir
