"""Run one example for the documentation's gallery and keep what it shows.

    python docs/_hooks/run_example.py examples/NAME.py OUT_DIR

runs the example's ``main()`` (as tests/test_examples.py does), keeps what it printed
(``OUT_DIR/output.txt``) and draws its figures from what ``main()`` returned, with ikopt's own
report functions: a :class:`ikopt.Result` gives the result folder's energy, joint (and motor)
figures, a Pareto front its front, a campaign its figure; any matplotlib figure the example
left open is kept too. ``OUT_DIR/meta.json`` lists the figures with their captions and the run
time [s].
"""

from __future__ import annotations

import contextlib
import io
import json
import runpy
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def _result_figures(label: str, result) -> list:
    from ikopt.report import figures

    problem = result.problem
    title = f"{problem.name} - {result.planner}" + (f" ({label})" if label else "")
    out = [
        (figures.energy_figure(result.evaluation, title), f"{title}: energy and power"),
        (
            figures.joint_figure(problem, result.evaluation, title),
            f"{title}: the arm and its joints",
        ),
    ]
    if problem.robot.actuators is not None:
        out.append((figures.motor_figure(problem, result.evaluation, title), f"{title}: motors"))
    return out


def _figures(value) -> list:
    """``(figure, caption)`` of what an example's ``main()`` returned."""
    from ikopt import Result

    if isinstance(value, Result) and value.problem is not None:
        return _result_figures("", value)
    if isinstance(value, dict) and value and all(isinstance(v, Result) for v in value.values()):
        return [f for label, r in value.items() for f in _result_figures(str(label), r)]
    kind = type(value).__name__
    if kind == "ParetoFront":
        from ikopt.studies.pareto import front_figure

        fig = front_figure(value, ("f1", "f2"), ("", ""))
        # the front does not know its costs' names: label the axes by the example's order
        fig.axes[0].set_xlabel("f1, the example's first objective")
        fig.axes[0].set_ylabel("f2, the example's second objective")
        return [(fig, "the Pareto front")]
    if kind == "CampaignResult":
        from ikopt.report.campaign import campaign_figure

        return [(campaign_figure(value), "the campaign: every method on every task")]
    return []


def main(example: Path, out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    stdout = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(stdout):
        module = runpy.run_path(str(example), run_name="example")
        value = module["main"]()
    seconds = time.perf_counter() - start
    shown = _figures(value)
    shown += [(plt.figure(n), "") for n in plt.get_fignums() if plt.figure(n) not in
              {f for f, _ in shown}]  # fmt: skip
    names = []
    for k, (fig, caption) in enumerate(shown, start=1):
        name = f"figure_{k}.png"
        fig.savefig(out_dir / name, dpi=80)
        plt.close(fig)
        names.append({"file": name, "caption": caption})
    (out_dir / "output.txt").write_text(stdout.getvalue(), encoding="utf-8")
    meta = {"figures": names, "seconds": round(seconds, 1)}
    (out_dir / "meta.json").write_text(json.dumps(meta), encoding="utf-8")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
