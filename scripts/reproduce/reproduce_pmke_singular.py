"""Chapter 6: why PMKE at Table 6-2's parameters goes singular on some 0.70 m
lines (one line traced update by update and step by step, then the whole chapter-6 set under
small changes of the method's details), and PMCI with the thesis's KI coefficients beside the
ones ikopt's workspace study derives (`ikopt campaign configs/pmci_coefficients.yaml`), into
REPRODUCTION.md beside Tables 6-3 and 6-5.

Usage: python -m scripts.reproduce.reproduce_pmke_singular [--write]
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np

from ikopt.config import load_problem
from ikopt.local import LSV, EngineSettings, run_batch
from ikopt.local.engine import SINGULARITY_RULES
from ikopt.local.predictive import PredictionSettings, PredictiveSecondary
from scripts.report import ROOT, commit, machine, run_ikopt, write_section

TRACED = "problems/chapter6/c3_line_pi_070.yaml"
POWER_LIMIT = SINGULARITY_RULES[0].threshold  # [W], the thesis's singularity rule
VARIANTS = (  # label, PredictionSettings overrides (Table 6-2: h = 2, dT = 0.1 s, I = 0.05 s)
    ("Table 6-2 (SQP cap 20 iterations)", {}),
    ("SQP cap 100 iterations", {"max_iter": 100}),
    ("I = 0.025 s", {"interval": 0.025}),
    ("I = 0.01 s", {"interval": 0.01}),
    ("hard tracking", {"hard_tracking": True}),
    ("h = 4, dT = 0.05 s (same window, finer samples)", {"horizon": 4, "step": 0.05}),
    ("freeze (the thesis's end)", {"freeze": True}),
    ("no guess guard (the SQP's point always used)", {"guard": False}),
)


PMKE_READING = (
    "Reading (the tables above):",
    "",
    "* **What happens.** Nearly every singular line is a 0.70 m line in direction pi, which runs "
    "through the base axis (the one exception, in direction 9/8 pi, passes it at 0.18 m, as the "
    "7/8 pi lines do). To keep the hand on such a line the arm folds (joint 2 towards pi) and "
    "its manipulability "
    "falls. The prediction sees the path only at two samples 0.1 s (about 0.14 m of path) apart "
    "and, on the traced line, predicts a change of branch between them: at t0 = 0.60 s the "
    "prediction used takes joint 2 past pi and joint 1 by about -2.2 rad within 0.1 s. That "
    "prediction is the SQP's guess (the previous spline's samples projected onto the path by "
    "Gauss-Newton), used because the SQP's own point cost more (an SQP without "
    "convexification can stop at a saddle point of the non-convex cost). Between updates LSV follows the spline open-loop for "
    "50 steps with the gain 1/dt in the null space (eq. 6-2): the spline leaves the path, so "
    "the demand grows from the executed speed at the update to about 200 rad/s 40 ms later, "
    "and at the folded configuration its null-space part drives the joints through the 100 W "
    "rule.",
    "* **Defect or the method's behaviour?** Every step of that chain is the method as the "
    "thesis writes it (appendix A.3: spline from q, qd, qdd through the two predictions to rest, "
    "vel = (q_spline(t + dt) - q) / dt, updates every 50 steps), except two choices of ikopt's "
    "own: the SQP's iteration cap (20) and the guess guard (the thesis's optimiser, "
    "optimizationtask1, is not printed). Neither is the cause: with a cap of "
    "100, failed updates drop from 29 to 2 of 1200 but two lines stay singular; without the "
    "guard six lines go singular instead of four. "
    "Which lines go singular changes with every detail tried (SQP cap, update interval, hard "
    "tracking, finer samples), between 0 and 6 of the 15, nearly always the pi lines; only "
    "updating five times as often (I = 0.01 s) leaves no 0.70 m line singular. So the singular "
    "lines are the method's own sensitivity near the base, not an ikopt defect, and the "
    "defaults stay at Table 6-2's values. The thesis's 'none singular' is not reproduced; its "
    "printed arm parameters do not reproduce its dynamics either (ERRATA.md), and on these "
    "lines the outcome turns on details smaller than that.",
)

PMCI_READING = (
    "Reading: with the thesis's coefficients PMCI is +27.8 % against LSV on the lines and "
    "+48.1 % on the circles (thesis: +2.26 %, +2.84 %); with ikopt's, +25.7 % and +1.0 %, and "
    "fewer singular trajectories. ikopt's set weighs dynamic manipulability about nine times "
    "more against the condition number (a / b = 2191 against 251), so its prediction cost "
    "varies mainly with w_d, the index most correlated with kinetic energy (the largest standardised canonical coefficient, Table 5-8), and "
    "its SQP fails less often (table above). Both are well above LSV on the short lines "
    "(+127 % / +177 % at 0.10 m): PMCI minimises a configuration-only index and drives the arm "
    "towards the index's minimum whatever joint speed that costs — the thesis's own "
    "explanation of PMCI's results. Neither set makes PMCI an energy-saving method "
    "here; the thesis's conclusion that kinematic indices are not a reliable predictor of "
    "kinetic energy holds with either.",
)


class RecordingSecondary(PredictiveSecondary):
    """PMKE's secondary task that also records every update (time [s], SQP iterations, whether
    the prediction was used, whether the SQP's point was replaced by its guess) and every step's
    null-space demand (q_pred(t + dt) - q(t)) / dt [rad/s]."""

    def __init__(self, *args, guard: bool = True, **kwargs) -> None:
        """``guard=False``: the SQP's point is always used (no replacement by its guess)."""
        super().__init__(*args, **kwargs)
        # the interpreted solve: the same predictions as the compiled one bit for bit
        # (tests/test_prediction_solver.py), and it reports the SQP iterations the trace shows
        self.nlp.compiled = None
        if not guard:
            self.nlp.guards_ascent = lambda: False
        self.events: list[dict] = []
        self.demand: list[np.ndarray] = []

    def replan(self, b, t, q, qd, qdd) -> None:
        failures, ascents, count = self.failures, self.nlp.ascents, len(self.iterations)
        super().replan(b, t, q, qd, qdd)
        if len(self.iterations) == count:
            return  # no prediction (too little time left)
        self.events.append({
            "problem": b, "t": float(t), "q": q.copy(), "iterations": self.iterations[-1],
            "failed": self.failures > failures, "ascent": self.nlp.ascents > ascents,
            "Q": None if self.guess[b] is None else self.guess[b].copy(),
        })  # fmt: skip

    def __call__(self, k, t, q, qd, terms):
        out = super().__call__(k, t, q, qd, terms)
        self.demand.append(out.copy())
        return out


def recorded_run(problems, settings: PredictionSettings, rules=SINGULARITY_RULES, guard=True):
    """LSV with the recording predictive secondary on a batch of fixed-start ``problems`` (one
    robot) under the stop ``rules``. Returns the run and the secondary."""
    robot, tasks = problems[0].robot, [p.task for p in problems]
    q0 = np.array([p.initial.configuration for p in problems])
    sec = RecordingSecondary(robot, tasks, settings, 0.001, guard=guard)
    engine = EngineSettings(indices=False, rules=rules)
    return run_batch(robot, LSV(), tasks, q0, engine, secondary=sec), sec


def trace(path: Path) -> list[str]:
    """Update-by-update and step-by-step rows of one PMKE run (rules off, so the run goes on
    past the 100 W instant)."""
    problem = load_problem(path)
    robot, task = problem.robot, problem.task
    run, sec = recorded_run([problem], PredictionSettings(), rules=())
    t, q, qd = run.t, run.q[0], run.qd[0]
    power = np.abs(run.tau[0] * qd).max(axis=1)
    first = int(np.argmax(power > POWER_LIMIT)) if (power > POWER_LIMIT).any() else None
    t_stop = None if first is None else float(t[first])
    ref = task.reference(t).value  # the hand's reference path [m]: closest to the base when?
    near = int(np.argmin(np.linalg.norm(ref[:, :2], axis=1)))
    lines = [
        f"Traced: `{TRACED}` (configuration 3, the 0.70 m line in direction pi, which runs "
        f"through the base axis: the reference is {np.linalg.norm(ref[near, :2]):.1e} m from it "
        f"at t = {t[near]:.3f} s). PMKE at Table 6-2's parameters, stop rules off so "
        f"the run continues: the first joint power above {POWER_LIMIT:g} W is at "
        f"t = {t_stop:.3f} s, the peak {power.max():.0f} W at t = {t[power.argmax()]:.3f} s.",
        "",
        "Updates before the singular instant (q and the used prediction q(t0 + dT), "
        "q(t0 + 2 dT) [rad]; 'guess used': the SQP's point cost more than its guess, so the guess "
        "— the previous spline at the new sample times, projected onto the path by Gauss-Newton — "
        "was used):",
        "",
        "| t0 [s] | q(t0) | prediction used | SQP iterations | outcome |",
        "| ---: | --- | --- | ---: | --- |",
    ]
    for e in sec.events:
        if e["t"] < 0.45 or (t_stop is not None and e["t"] > t_stop):
            continue
        outcome = "failed (previous spline kept)" if e["failed"] else (
            "guess used" if e["ascent"] else "SQP point used")  # fmt: skip
        Q = "-" if e["Q"] is None else "; ".join(_vec(x) for x in e["Q"])
        lines.append(f"| {e['t']:.2f} | {_vec(e['q'])} | {Q} | {e['iterations']} | {outcome} |")
    lines += [
        "",
        "Steps around it (every 10 ms): the executed joint speeds, the null-space demand of the "
        "spline (q_pred(t + dt) - q(t)) / dt that LSV projects (eq. 6-2), the manipulability "
        "sqrt(det J J^T) [m^2] and the largest joint power [W]:",
        "",
        "| t [s] | q [rad] | qd [rad/s] | demand [rad/s] | sqrt(det J J^T) | max tau_i qd_i [W] |",
        "| ---: | --- | --- | --- | ---: | ---: |",
    ]
    stop = t_stop if t_stop is not None else t[-1]
    for j in range(len(t)):
        if t[j] < 0.58 - 1e-9 or t[j] > stop + 0.015 or j % 10:
            continue
        J = task.jacobian(robot, q[j])
        w = float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))
        lines.append(f"| {t[j]:.3f} | {_vec(q[j])} | {_vec(qd[j], 1)} | "
                     f"{_vec(sec.demand[j][0], 1)} | {w:.4f} | {power[j]:.1f} |")  # fmt: skip
    return lines


def _vec(v, digits: int = 3) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def group_of(name: str) -> str:
    """'0.1 m lines', ..., 'circles' from a chapter-6 problem name."""
    size = float(name.rsplit("_", 1)[1]) / 100
    return f"{size:g} m circles" if "circle" in name else f"{size:g} m lines"


def variants(problems) -> list[str]:
    """PMKE on every chapter-6 problem under each variant: singular counts per group, failed
    and replaced predictions, the singular 0.70 m lines."""
    groups = sorted({group_of(p.name) for p in problems}, key=lambda g: ("circle" in g, g))
    lines = [
        "| variant | "
        + " | ".join(f"singular {g}" for g in groups)
        + " | failed updates | guess used | singular 0.70 m lines |",
        "| --- |" + " ---: |" * (len(groups) + 2) + " --- |",
    ]
    for label, overrides in VARIANTS:
        overrides = dict(overrides)
        guard = overrides.pop("guard", True)
        run, sec = recorded_run(problems, PredictionSettings(**overrides), guard=guard)
        count, total = defaultdict(int), defaultdict(int)
        for b, p in enumerate(problems):
            total[group_of(p.name)] += 1
            count[group_of(p.name)] += bool(run.singular[b])
        bad = [p.name for b, p in enumerate(problems)
               if run.singular[b] and group_of(p.name) == "0.7 m lines"]  # fmt: skip
        failed = sum(e["failed"] for e in sec.events)
        ascents = sum(e["ascent"] for e in sec.events)
        lines.append(
            f"| {label} | "
            + " | ".join(f"{count[g]}/{total[g]}" for g in groups)
            + f" | {failed} of {len(sec.events)} | {ascents} | {', '.join(bad) or '-'} |"
        )
    return lines


def pmci_updates(problems) -> list[str]:
    """PMCI's prediction updates on the chapter-6 set with each KI coefficient set."""
    lines = ["| KI coefficients (a, b) | failed updates | median update [ms] | singular |",
             "| --- | ---: | ---: | ---: |"]  # fmt: skip
    for label, ki in (("thesis", (31.0116, 0.1234)), ("ikopt", (105.1, 0.04797))):
        run, sec = recorded_run(problems, PredictionSettings(horizon=1, cost="indices", ki=ki))
        failed = sum(e["failed"] for e in sec.events)
        lines.append(f"| {label} {ki} | {failed} of {len(sec.events)} | "
                     f"{1e3 * np.median(sec.update_times):.3f} | "
                     f"{int(run.singular.sum())}/{len(problems)} |")  # fmt: skip
    return lines


def pmci_tables(out: Path) -> tuple[list[str], dict]:
    """`ikopt campaign configs/pmci_coefficients.yaml`: its tables and per-method counts."""
    run_ikopt(["campaign", str(ROOT / "configs/pmci_coefficients.yaml"), "--out", str(out)])
    doc = json.loads((out / "campaign.json").read_text())
    with (out / "records.csv").open() as f:
        records = list(csv.DictReader(f))
    return [(out / "tables.md").read_text()], {"doc": doc, "records": records}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    problems = [load_problem(f) for f in sorted((ROOT / "problems/chapter6").glob("*.yaml"))]
    lines = [
        "### Why PMKE at Table 6-2's parameters goes singular on some 0.70 m lines",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_pmke_singular --write` — commit {commit()}, "
        f"{machine()}.",
        "",
        *trace(ROOT / TRACED),
        "",
        "The same method on all 60 chapter-6 problems under small changes of its details "
        "(every other setting at Table 6-2's values; 'failed updates': the SQP stopped at its "
        "iteration cap and the previous spline was kept):",
        "",
        *variants(problems),
        "",
        *PMKE_READING,
    ]
    tmp = Path(tempfile.mkdtemp())
    pmci_md, pmci = pmci_tables(tmp / "pmci")
    lines += [
        "",
        "### PMCI with the thesis's and ikopt's KI coefficients (beside Table 6-5)",
        "",
        "`ikopt campaign configs/pmci_coefficients.yaml` (same command): PMCI at Table 6-2's "
        "parameters (h = 1, dT = 0.1 s, I = 0.05 s) with KI = 31.0116 w_d + 0.1234 k (the "
        "thesis, eq. 5-15) and with KI = 105.1 w_d + 0.04797 k (ikopt's workspace study, "
        "'Eq. 5-15' above), LSV as the baseline, IBGKP from the same start on the lines; "
        f"{pmci['doc']['timings_s']['total']:.0f} s.",
        "",
        *pmci_md,
        "",
        "Their prediction updates on the same 60 problems (one batch each):",
        "",
        *pmci_updates(problems),
        "",
        *PMCI_READING,
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_pmke_singular", text)


if __name__ == "__main__":
    main()
