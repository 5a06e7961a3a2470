"""PMKE/PMCI/pmke_global prediction latency: median and 99th-percentile time per update (the whole
update: warm-start guess, SQP solve, spline fit) on planar3r and the Panda, its ratio to one LSV
step (LSV's whole trajectory over its 1000 steps, measured in the same repeat), pmke_global's
first prediction (the multi-start at t = 0, before the arm moves), and the wall time of a whole
1 s trajectory at dt = 0.001 s. Every repeat runs the trajectory with the compiled prediction
solve (ikopt.local.prediction_solver, when available) and, interleaved, with the interpreted
solver, the variants in turn within each repeat; the per-part medians (Gauss-Newton guess, solve) come from timers around those calls in
the same runs. For pmke_global on the Panda (h = 20), the solve's parts (Lagrangian Hessian,
objective/constraint Jacobian, objective, QP) are each compiled alone with the same flags and
timed through a function buffer, times their calls per update (the interpreted solver's
counts), with the per-sample Hessian (pmke_global's) and CasADi's Hessian of the whole NLP
(a row of its own above: "whole-graph Hessian").

Usage: python -m scripts.bench.bench_pmke [--repeats 5] [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import casadi as ca
import numpy as np

from ikopt.local import LSV, EngineSettings, run_batch
from ikopt.local.predictive import PredictiveSecondary
from ikopt.local.predictive_variants import GlobalPredictiveSecondary
from ikopt.model import load_builtin
from ikopt.planners.local import LocalSettings
from ikopt.task import Line, PositionTask, SmoothProfile
from scripts.report import ROOT, commit, machine, write_section

CASES = {
    "planar3r": (
        np.array([-0.2014, 0.6027588142, -0.6478515673]),
        np.array([-0.9239, 0.3827]),
        0.4,
    ),
    "panda": (np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]), np.array([0.0, 1.0, 0.0]), 0.1),
}
GLOBAL = "pmke_global (h = 20 over the whole path, soft)"
#: pmke_global with CasADi's Hessian of the whole NLP (the solve before the per-sample one)
GRAPH = "pmke_global (h = 20), whole-graph Hessian"
VARIANTS = {  # label: the local planner's settings (the planner builds the same secondary)
    "PMKE (Table 6-2: h = 2, dT = 0.1 s, I = 0.05 s)": dict(method="pmke"),
    "PMKE tuned (h = 4, hard tracking)": dict(method="pmke", horizon=4, hard_tracking=True),
    "PMKE hard tracking, h = 10": dict(method="pmke", horizon=10, hard_tracking=True),
    "PMCI (h = 1)": dict(method="pmci"),
    GLOBAL: dict(method="pmke_global"),
    GRAPH: dict(method="pmke_global"),
    "pmke_global, h = 10": dict(method="pmke_global", horizon=10),
    "pmke_global, h = 5": dict(method="pmke_global", horizon=5),
}


def target_of(robot_name: str, label: str) -> str:
    """The latency target of a row (the thesis's or the project's)."""
    if label.startswith("pmke_global"):
        return "<= 1 ms" if robot_name == "planar3r" else "<= 2 ms"
    if label.startswith("PMKE (Table"):
        return "<= 1 ms (thesis 44.9 ms)" if robot_name == "planar3r" else "<= 0.5 ms"
    return "-"


def secondary(robot, task, settings: LocalSettings, hessian: str | None = None):
    """The predictive secondary task the local planner builds for ``settings`` (with the
    prediction's ``hessian`` replaced when given)."""
    start, pred = settings.global_start(), settings.prediction()
    if hessian is not None:
        pred = dataclasses.replace(pred, hessian=hessian)
    if start is None:
        return PredictiveSecondary(robot, [task], pred, 0.001)
    return GlobalPredictiveSecondary(robot, [task], pred, 0.001, start)


def buffer_time(fn: ca.Function, args, calls: int = 500) -> float:
    """CPU time per call [ms] of ``fn`` compiled with the prediction solve's flags, called
    through a function buffer (no conversion per call) with ``args``."""
    from ikopt.local import prediction_solver
    from ikopt.model import cache

    native = cache.compiled(fn, prediction_solver.FLAGS)
    buf, evaluate = native.buffer()
    keep = []
    for i, a in enumerate(args):
        keep.append(np.ascontiguousarray(np.asarray(a, dtype=float).ravel()))
        buf.set_arg(i, memoryview(keep[-1]))
    for i in range(native.n_out()):
        keep.append(np.zeros(native.nnz_out(i)))
        buf.set_res(i, memoryview(keep[-1]))
    evaluate()
    t0 = time.thread_time()
    for _ in range(calls):
        evaluate()
    return 1e3 * (time.thread_time() - t0) / calls


def solve_parts(nlp, updates) -> list[tuple[str, float, float]]:
    """(part, CPU time per call [ms], calls per update) of the compiled solve of ``nlp`` (its
    solver's Hessian, jac_fg and fg functions, and qrqp on the solver's QP), at the first
    recorded update's guess; the calls are the interpreted solver's medians over ``updates``
    ((q0, x_ref, dT, guess) each), plus the compiled solve's own checks (one jac_fg at the
    returned point, one fg at the guess)."""
    counts = {k: [] for k in ("nlp_hess_l", "nlp_jac_fg", "nlp_fg", "QP")}
    for q0, x_ref, dT, guess in updates:
        nlp.solve_interpreted(q0, x_ref, dT, guess)
        stats = nlp.solver.stats()
        for k in counts:
            counts[k].append(stats[f"n_call_{k}"])
    calls = {k: float(np.median(v)) for k, v in counts.items()}
    q0, x_ref, dT, guess = updates[0]
    x, p = guess.reshape(-1), np.concatenate([q0, x_ref.reshape(-1), [dT]])
    lam_g = np.zeros(nlp.lbg.shape[0])
    hess, jac = nlp.solver.get_function("nlp_hess_l"), nlp.solver.get_function("nlp_jac_fg")
    H = hess(x, p, 1.0, lam_g)
    _, grad, g, J = jac(x, p)
    qp = ca.conic("prediction_qp", "qrqp", {"h": H.sparsity(), "a": J.sparsity()},
                  {"print_iter": False, "print_header": False, "error_on_fail": False})  # fmt: skip
    sym = [ca.MX.sym("h", H.sparsity()), ca.MX.sym("g", x.size), ca.MX.sym("a", J.sparsity())]
    sym += [ca.MX.sym(k, n) for k, n in (("lba", g.numel()), ("uba", g.numel()),
                                          ("lbx", x.size), ("ubx", x.size))]  # fmt: skip
    sol = qp(h=sym[0], g=sym[1], a=sym[2], lba=sym[3], uba=sym[4], lbx=sym[5], ubx=sym[6])
    qp_fn = ca.Function("prediction_qp_solve", sym, [sol["x"], sol["lam_a"], sol["lam_x"]])
    g = np.asarray(g).ravel()
    qp_args = [H.nonzeros(), grad, J.nonzeros(), nlp.lbg - g, nlp.ubg - g, nlp.lbx - x,
               nlp.ubx - x]  # fmt: skip
    return [
        ("Lagrangian Hessian", buffer_time(hess, [x, p, 1.0, lam_g], 200), calls["nlp_hess_l"]),
        ("QP (qrqp)", buffer_time(qp_fn, qp_args, 200), calls["QP"]),
        ("f, grad f, g, jac g", buffer_time(jac, [x, p]), calls["nlp_jac_fg"] + 1),
        ("f, g (line search, guess's cost)", buffer_time(nlp.solver.get_function("nlp_fg"), [x, p]),
         calls["nlp_fg"] + 1),
    ]  # fmt: skip


MODES = ("compiled", "interpreted")


def timed(sec: PredictiveSecondary, into: dict) -> None:
    """Wrap the secondary's guess and solve calls with timers appending to ``into``, and each
    update (its guess and solve, as ``update_times``) with the thread's CPU clock."""
    onto, solve = sec.onto_path, sec.nlp.solve
    cpu = {}

    def cpu_onto(*args):
        cpu["start"] = time.thread_time()
        return timed_onto(*args)

    def cpu_solve(*args):
        out = timed_solve(*args)
        into["cpu"].append(time.thread_time() - cpu["start"])
        return out

    def timed_onto(*args):
        t0 = time.perf_counter()
        out = onto(*args)
        into["guess"].append(time.perf_counter() - t0)
        return out

    def timed_solve(*args):
        into["inputs"].append(tuple(np.copy(a) for a in args))  # (q0, x_ref, dT, guess)
        t0 = time.perf_counter()
        out = solve(*args)
        into["solve"].append(time.perf_counter() - t0)
        return out

    sec.onto_path, sec.nlp.solve = cpu_onto, cpu_solve


def measure(args):
    """Each method's update latency on each robot, compiled and interpreted, and the solve by
    parts."""
    rows, parts, inputs = [], [], {}
    for robot_name, (q0, direction, length) in CASES.items():
        robot = load_builtin(robot_name)
        axes = robot.task_space.rows
        start = robot.frame_placement(q0).translation[list(axes)]
        line = Line(start, direction / np.linalg.norm(direction), SmoothProfile(length, 1.0))
        task = PositionTask(line, axes=axes)
        got = {
            (label, mode): {"updates": [], "walls": [], "guess": [], "solve": [], "cpu": [],
                            "firsts": [], "inputs": []}
            for label in VARIANTS for mode in MODES
        }  # fmt: skip
        lsv_walls, fired = {label: [] for label in VARIANTS}, {}
        for _ in range(args.repeats):  # the variants in turn within each repeat (paired)
            for label, kw in VARIANTS.items():
                for mode in MODES:
                    sec = secondary(robot, task, LocalSettings(**kw),
                                    "graph" if label == GRAPH else None)  # fmt: skip
                    if mode == "interpreted":
                        sec.nlp.compiled = None
                    elif sec.nlp.compiled is None:
                        continue  # not compiled (PMCI, or no compiler)
                    g = got[(label, mode)]
                    timed(sec, g)
                    t0 = time.perf_counter()
                    run = run_batch(robot, LSV(), [task], q0[None], EngineSettings(indices=False),
                                    secondary=sec)  # fmt: skip
                    g["walls"].append(time.perf_counter() - t0)
                    g["updates"] += sec.update_times
                    g["firsts"] += getattr(sec, "first_times", [])
                    fired[label] = run.fired[0]
                    if robot_name == "panda" and label in (GLOBAL, GRAPH) and not inputs.get(label):
                        inputs[label] = (sec.nlp, list(g["inputs"]))
                t0 = time.perf_counter()
                run_batch(robot, LSV(), [task], q0[None], EngineSettings(indices=False))
                lsv_walls[label].append(time.perf_counter() - t0)
        steps = round(task.duration / 0.001)
        for label in VARIANTS:
            lsv_step = np.median(lsv_walls[label]) / steps  # [s] one LSV step of the same run
            end = fired[label]
            for mode in MODES:
                g = got[(label, mode)]
                u = np.array(g["updates"])
                if not len(u):
                    continue
                rows.append((robot_name, label, mode, len(u) // args.repeats, 1e3 * np.median(u),
                             1e3 * np.percentile(u, 99), np.median(g["walls"]),
                             np.median(lsv_walls[label]), "completed" if end is None
                             else f"{end[0].value} rule at {end[1]:.3f} s",
                             np.median(u) / lsv_step,
                             1e3 * np.median(g["firsts"]) if g["firsts"] else None))  # fmt: skip
                parts.append((robot_name, label, mode, 1e3 * np.median(g["guess"]),
                              1e3 * np.median(g["solve"]), 1e3 * np.median(u),
                              1e3 * np.median(g["cpu"])))  # fmt: skip
                print(*rows[-1], sep=" | ", flush=True)
    return inputs, parts, rows


def parts_lines(prediction_solver, parts, inputs, lines):
    """The Panda pmke_global solve by part, and the head of the latency targets."""
    solve_ms = {(r, label): sv for r, label, mode, _, sv, _, _ in parts if mode == "compiled"}
    lines += ["", "The Panda's pmke_global solve (h = 20) by part: each part compiled alone "
              f"({prediction_solver.FLAGS}) and timed through a function buffer at the first "
              "update's guess (CPU time per call), times its calls per update (median of the "
              "interpreted solver's counts over the run's updates, plus the compiled solve's "
              "checks: one f, grad f, g, jac g at the returned point and one f at the guess); "
              "the sum beside the same run's median compiled solve (the rest: sqpmethod's own "
              "steps and the limit check):", "",
              "| Hessian | part | per call [ms] | calls per update | per update [ms] |",
              "| --- | --- | ---: | ---: | ---: |"]  # fmt: skip
    for label, (nlp, updates) in inputs.items():
        kind = "whole graph" if label == GRAPH else "per sample"
        total = 0.0
        for part, per_call, calls in solve_parts(nlp, updates):
            total += per_call * calls
            lines.append(f"| {kind} | {part} | {per_call:.4f} | {calls:g} | "
                         f"{per_call * calls:.3f} |")  # fmt: skip
        lines.append(f"| {kind} | sum of the parts (measured compiled solve, median: "
                     f"{solve_ms[('panda', label)]:.3f}) | | | {total:.3f} |")  # fmt: skip
    lines += ["", "The latency targets for pmke_global (median update, this run; its p99 is "
              "the t = 0 multi-start, counted as an update; the machine is shared, so the ratio "
              "to the same run's LSV step and to Table 6-2's PMKE update is the stable "
              "measure):", ""]  # fmt: skip
    return lines


def latency_tables(prediction_solver, parts, args, inputs, rows):
    """The latency tables and the solve by parts."""
    lines = [
        "### PMKE / PMCI / pmke_global prediction latency",
        "",
        f"Command: `python -m scripts.bench.bench_pmke --repeats {args.repeats} --write` — commit "
        f"{commit()}, {machine()}. Time per update = warm-start guess + SQP (CasADi `sqpmethod`, "
        "`qrqp`, exact Hessian) + spline fit; planar3r on the 0.40 m line from configuration 4, "
        "the Panda on a 0.1 m line; 1 s trajectories at dt = 0.001 s, medians over repeats. "
        f"Solve: {prediction_solver.describe()}; 'interpreted' is CasADi's sqpmethod object "
        "called from Python (the path without a compiler), interleaved in the same run (every "
        "repeat runs each variant in turn, compiled then interpreted).",
        "",
        "| robot | method | solve | updates per trajectory | median update [ms] | "
        "p99 update [ms] | median update / LSV step | first prediction [ms] | "
        "whole trajectory [s] | LSV alone [s] | trajectory | target (median update) |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for robot_name, label, mode, n, med, p99, wall, lsv, end, ratio, first in rows:
        first_cell = "-" if first is None else f"{first:.0f}"
        lines.append(
            f"| {robot_name} | {label} | {mode} | {n} | {med:.3f} | {p99:.3f} | {ratio:.1f} | "
            f"{first_cell} | {wall:.3f} | {lsv:.3f} | {end} | {target_of(robot_name, label)} |"
        )
    lines += [
        "",
        "Per part of an update, medians [ms] (guess: the Gauss-Newton steps onto the path with "
        "Pinocchio; solve: the SQP and its checks; the rest of the update is the seed from the "
        "last spline and the bookkeeping; CPU: the thread's CPU time from the guess to the end of "
        "the solve, which leaves out the time the process waited for a core):",
        "",
        "| robot | method | solve | guess [ms] | solve [ms] | whole update [ms] | "
        "guess + solve, CPU [ms] |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    lines += [f"| {r} | {label} | {mode} | {g:.3f} | {sv:.3f} | {u:.3f} | {c:.3f} |"
              for r, label, mode, g, sv, u, c in parts]  # fmt: skip
    lines = parts_lines(prediction_solver, parts, inputs, lines)
    return lines


def target_lines(lines, rows):
    """The latency targets for pmke_global against this run."""
    pmke = {(r[0], r[2]): r[4] for r in rows if r[1].startswith("PMKE (Table 6-2")}
    for robot_name, label, mode, _, med, _, _, _, _, ratio, first in rows:
        if not label.startswith("pmke_global"):
            continue
        limit = 1.0 if robot_name == "planar3r" else 2.0
        verdict = "met" if med <= limit else "not met"
        lines.append(f"* {robot_name}, {label}, {mode} solve: {med:.3f} ms = {ratio:.1f} LSV "
                     f"steps = {med / pmke[(robot_name, mode)]:.2f} x Table 6-2 PMKE's update "
                     "(target "
                     f"<= {limit:g} ms: {verdict}); the t = 0 multi-start {first:.0f} ms, once, "
                     "before the arm moves.")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    from ikopt.local import prediction_solver

    inputs, parts, rows = measure(args)
    lines = latency_tables(prediction_solver, parts, args, inputs, rows)
    target_lines(lines, rows)
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_pmke", text)


if __name__ == "__main__":
    main()
