"""Energy against cycle-time front outputs: front.csv, front.json and front.png, written
atomically (with the plans' records of the study's store kept under tasks/)."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

from ikopt.execution import RecordStore
from ikopt.files import staged_folder
from ikopt.report.figures import save
from ikopt.report.pareto import UNITS
from ikopt.report.writer import jsonable, versions
from ikopt.studies.timing_front import TimingFront, front_figure


def units_of(objectives) -> tuple[str, ...]:
    """Each objective's integral unit ([J s] for the kinetic energy, [J] for the motor costs)."""
    return tuple(UNITS.get(o.name, getattr(o, "unit", "")) for o in objectives)


def write_timing_front(out_dir: Path, front: TimingFront, config, figures: bool,
                       store: RecordStore | None = None, overwrite: bool = False) -> Path:  # fmt: skip
    """front.csv (one row per objective and duration), front.json and front.png into
    ``out_dir``, staged and swapped in whole; the records of ``store`` under ``tasks/``."""
    out_dir = Path(out_dir)
    objectives = config.context.objectives
    units = units_of(objectives)
    rows = front.table_rows(objectives)
    with staged_folder(out_dir, "timing_front", overwrite) as staging:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        (staging / "front.csv").write_text(buf.getvalue(), encoding="utf-8")
        problem = config.context.problem.describe()
        problem.pop("cost", None)
        doc = {
            "config": config.source,
            "problem": problem,
            "planner_settings": dataclasses.asdict(config.context.settings),
            "objectives": [o.name for o in objectives],
            "units": dict(zip((o.name for o in objectives), units, strict=True)),
            "free_timing": config.context.timing.describe(),
            "minimum_duration_s": front.minimum_duration,
            "minimum_duration_source": front.minimum_source,
            "durations_s": front.durations,
            "feasibility_tolerance": config.context.tolerance,
            "rows": rows,
            "points": front.points,
            "seed_motions": front.seed_motions,
            "search": front.search,
            "timings": front.timings,
            "versions": versions(),
        }
        (staging / "front.json").write_text(json.dumps(jsonable(doc), indent=2), encoding="utf-8")
        if figures:
            fig = front_figure(front, objectives, units,
                               title=f"{config.context.problem.name}: energy against cycle time")  # fmt: skip
            save(fig, staging / "front.png")
        if store is not None:
            store.link_into(staging)
    return out_dir
