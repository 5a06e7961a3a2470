"""The ``simulation/`` folder of a replay: ``simulation.json`` (the controller, the plant, the
tracking, the energy simulated against planned, the limit checks, the contacts),
``simulation.csv`` (per sample: t [s], q [rad], qd [rad/s], tau [N m] per joint, the task's
position [m] and orientation [rad] errors) and ``simulation.png`` (plan against simulation),
written into a hidden staging folder that replaces ``simulation/`` in one rename."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from ikopt.files import staged_folder
from ikopt.simulation.replay import Simulation

#: The file that marks a folder as written by ``ikopt simulate`` (only such a folder is replaced).
MARKER = "simulation.json"
FOLDER = "simulation"


def document(sim: Simulation) -> dict:
    """The content of ``simulation.json``."""
    return {
        "result": str(sim.plan.source),
        "problem": sim.problem_name,
        "optimum": sim.plan.optimum,
        "rate_hz": sim.rate,
        "controller": sim.controller,
        "plant": sim.plant,
        "samples": len(sim.t),
        "diverged": sim.diverged,
        "metrics": sim.metrics,
        "checks": [c.describe() for c in sim.checks],
        "contacts": [
            {"time_s": t, "geoms": [a, b], "distance_m": d} for t, a, b, d in sim.contacts
        ],
    }


def csv_text(sim: Simulation) -> str:
    names = sim.plan.joint_names
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    parts = list(sim.task_error)
    writer.writerow(["t", *(f"{p}_{n}" for p in ("q", "qd", "tau") for n in names), *parts])
    table = np.column_stack([sim.t, sim.q, sim.qd, sim.tau, *(sim.task_error[p] for p in parts)])
    for row in table:
        writer.writerow([repr(float(v)) for v in row])
    return stream.getvalue()


def figure(sim: Simulation, path: Path) -> None:
    """``simulation.png``: task error over time, the joints planned (dashed) and simulated, and
    the drive power planned and simulated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    k = len(sim.t)
    for name, series in sim.task_error.items():
        part, unit = name.rsplit("_", 1)
        axes[0].semilogy(sim.t, np.maximum(series, 1e-16), label=f"{part} [{unit}]")
    axes[0].set_ylabel("task error")
    axes[0].legend(loc="best", fontsize=8)
    for j in range(sim.q.shape[1]):
        line = axes[1].plot(sim.t, sim.q[:, j], lw=1.2)[0]
        axes[1].plot(sim.plan.t[:k], sim.plan.q[:k, j], "--", color=line.get_color(), lw=0.8)
    axes[1].set_ylabel("q [rad] (dashed: plan)")
    axes[2].plot(sim.plan.t[:k], (sim.plan.tau[:k] * sim.plan.qd[:k]).sum(axis=1), "--",
                 label="planned")  # fmt: skip
    axes[2].plot(sim.t, (sim.tau * sim.qd).sum(axis=1), label="simulated")
    axes[2].set_ylabel("drive power [W]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(loc="best", fontsize=8)
    title = f"{sim.problem_name}: optimum {sim.plan.optimum}, {sim.controller['kind']} at {sim.rate:g} Hz"
    if sim.diverged:
        title += f" (diverged at {sim.diverged_at:g} s)"
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_simulation(sim: Simulation, out_dir: str | Path | None = None,
                     figures: bool = True, extra: dict | None = None) -> Path:  # fmt: skip
    """Write the replay into ``out_dir`` (default: ``simulation/`` in the result folder); the
    ``extra`` files (name -> text) go with it. Returns the folder."""
    from ikopt.report.writer import jsonable

    out = Path(out_dir) if out_dir is not None else sim.plan.source / FOLDER
    # replaces only an earlier ikopt simulate output (ikopt.files.check_target)
    with staged_folder(out, "simulation", protect=(sim.plan.source / "result.json",)) as stage:
        (stage / "simulation.csv").write_text(csv_text(sim), encoding="utf-8")
        for name, text in (extra or {}).items():
            (stage / name).write_text(text, encoding="utf-8")
        if figures:
            figure(sim, stage / "simulation.png")
        (stage / MARKER).write_text(json.dumps(jsonable(document(sim)), indent=2),
                                    encoding="utf-8")  # fmt: skip
    return out


def summary_lines(sim: Simulation) -> list[str]:
    """What ``ikopt simulate`` prints."""
    m = sim.metrics
    head = (f"{sim.problem_name}: optimum {sim.plan.optimum} replayed in MuJoCo, "
            f"{sim.controller['kind']} at {sim.rate:g} Hz over {m['duration_s']:.6g} s")  # fmt: skip
    lines = [head + (f": DIVERGED at t = {sim.diverged_at:g} s" if sim.diverged else "")]
    for key, unit in (("task_position_m", "m"), ("task_orientation_rad", "rad"),
                      ("joint_rad", "rad")):  # fmt: skip
        if key in m and m[key]["max"] is not None:
            label = key.replace("task_", "task ").rsplit("_", 1)[0].replace("_", " ")
            lines.append(f"  {label:<17} tracking max {m[key]['max']:.3g} {unit}, final "
                         f"{m[key]['final']:.3g} {unit}")  # fmt: skip
    for key, label in (("kinetic_energy_integral_Js", "kinetic-energy integral"),
                       ("mechanical_work_J", "mechanical work"),
                       ("positive_work_J", "positive work"),
                       ("electrical_energy_J", "electrical energy")):  # fmt: skip
        if key in m:
            v, unit = m[key], key.rsplit("_", 1)[1].replace("Js", "J s")
            rel = v["relative_difference"]
            rel_text = "" if rel is None else f" ({100 * rel:+.3g} %)"
            lines.append(f"  {label:<23} {v['simulated']:.6g} {unit} simulated, "
                         f"{v['planned']:.6g} {unit} planned{rel_text}")  # fmt: skip
    violated = [c for c in sim.checks if c.violated and not c.quantity.startswith("tracking_")]
    if violated:
        for c in violated:
            lines.append(f"  limit VIOLATED in simulation: {c.quantity} {c.value:.6g} at "
                         f"t = {c.time:.6g} s, {c.joint} (limit {c.limit:.6g})")  # fmt: skip
    else:
        lines.append("  no joint limit violated in simulation")
    if sim.plant.get("contacts"):
        if sim.contacts:
            t, a, b, d = sim.contacts[0]
            lines.append(f"  {len(sim.contacts)} contact samples; first at t = {t:.6g} s "
                         f"({a} with {b}, distance {d:.3g} m)")  # fmt: skip
        else:
            lines.append("  no contact")
    return lines
