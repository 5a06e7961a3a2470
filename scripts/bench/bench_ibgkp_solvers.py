"""IBGKP on the Panda pose line: four ways to make its solves cheaper, each A against B in one
process.

1. ``--functions``: Ipopt's callbacks of one final-level solve (100 intervals, one GKP start):
   the objective and constraint values from the interpreted SX node values or from the
   compiled ones (``IpoptOptions.compiled_values``), and the compiled per-node functions at
   ``-O0`` (the default), ``-O1`` and ``-O2 -ffp-contract=off`` (``IKOPT_CFLAGS``); with the
   compile time, Ipopt's wall time per callback and whether the optimum is the same;
2. ``--fatrop``: the same final-level NLP in stage form (state x_k = (q_k, q_k-1, q_k-2),
   control u_k = q_k+1, the shift x_k+1 = (u_k, q_k, q_k-1) as equality constraints, each
   node's cost, tracking and path rows on its stage) solved by FATROP (``structure_detection:
   auto``) and by Ipopt on that same stage NLP, both with CasADi's SX derivatives of it,
   against ikopt's transcription solved by Ipopt from the same start;
3. ``--compile``: the final level's transcription built with an empty cache per compiler flag
   (Panda pose line and case 1a), and ``--plans``: whole plans in one process with the f and g
   callbacks on SX values, on compiled values, and at -O2 (cache filled);
4. ``--parallel``: whole plans with one process, with the multi-start in 2 processes (the
   default on 2 cores), and with the refinement's solves in 2 processes too
   (``parallel_refinement``; each level's solves forked when they would take over
   ``PARALLEL_THRESHOLD`` serially, as the multi-start's),
   planned in turn (cache filled); planner and per-level times, the optima compared bit for
   bit.

    python -m scripts.bench.bench_ibgkp_solvers --functions --fatrop --compile --plans \
        --parallel --rounds 2 --write
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import itertools
import os
import sys
import tempfile
import time

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ikopt.config import load_run
from ikopt.model import cache
from ikopt.planners import make_planner
from ikopt.transcription.nlp import IpoptOptions, Transcription
from scripts.bench.bench_ibgkp_profile import gkp_start
from scripts.report import ROOT, commit, machine, write_section

CONFIG = ROOT / "configs/spatial/panda_pose_line.yaml"
INTERVALS = 100
CALLBACKS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
IPOPT = {"print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-10,
         "acceptable_tol": 1e-7, "max_iter": 500, "mu_strategy": "adaptive"}  # fmt: skip


def _load() -> float:
    return os.getloadavg()[0]


def _callbacks(stats: dict) -> dict[str, float]:
    return {k: stats.get(f"t_wall_{k}", 0.0) for k in CALLBACKS}


def functions_table(rounds: int) -> str:
    problem = load_run(CONFIG).problem
    Q0 = gkp_start(problem, INTERVALS)
    variants = {  # name: (IKOPT_CFLAGS, compiled_values)
        "-O0, SX values in f and g (before)": ("-O0", False),
        "-O0, compiled values (default)": ("-O0", True),
        "-O1, compiled values": ("-O1", True),
        "-O2 -ffp-contract=off, compiled values": ("-O2 -ffp-contract=off", True),
    }
    saved = os.environ.get("IKOPT_CFLAGS")
    built = {}
    try:
        for name, (flags, values) in variants.items():
            os.environ["IKOPT_CFLAGS"] = flags
            t0 = time.perf_counter()
            trans = Transcription(problem, INTERVALS, options=IpoptOptions(compiled_values=values))
            built[name] = (trans, time.perf_counter() - t0)
            print(name, trans.derivatives_source, f"{built[name][1]:.1f} s", flush=True)
    finally:
        if saved is None:
            os.environ.pop("IKOPT_CFLAGS", None)
        else:
            os.environ["IKOPT_CFLAGS"] = saved
    solves = {name: [] for name in variants}
    for _ in range(rounds):  # interleaved
        for name, (trans, _) in built.items():
            out = trans.solve(Q0)
            solves[name].append((out.time, out, _callbacks(trans.last_stats)))
    ref_name = next(iter(variants))
    ref = min(solves[ref_name], key=lambda s: s[0])
    lines = [
        "| node functions | build [s] | solve [s] | ratio to before | iterations | objective "
        "| relative difference | max abs(dq) [rad] | " + " | ".join(CALLBACKS) + " | outside "
        "callbacks |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | " + " | ".join(
            "---:" for _ in CALLBACKS) + " | ---: |",
    ]  # fmt: skip
    for name, (trans, build) in built.items():
        t, out, cb = min(solves[name], key=lambda s: s[0])
        rel = abs(out.objective - ref[1].objective) / abs(ref[1].objective)
        dq = float(np.max(np.abs(out.Q - ref[1].Q)))
        lines.append(
            f"| {name} ({trans.derivatives_source}) | {build:.1f} | {t:.3f} | "
            f"{ref[0] / t:.2f}x | {out.iterations} | {out.objective:.10g} | {rel:.1e} | "
            f"{dq:.1e} | "
            + " | ".join(f"{cb[k]:.3f}" for k in CALLBACKS)
            + f" | {t - sum(cb.values()):.3f} |"
        )
    return "\n".join(lines)


def _node_value(node_fn: ca.Function) -> ca.Function:
    """c(z, x_ref): the node function's outputs stacked, of its inputs but the last stacked."""
    sizes = [node_fn.size1_in(i) for i in range(node_fn.n_in() - 1)]
    z = ca.SX.sym("z", sum(sizes))
    xr = ca.SX.sym("x_ref", node_fn.size1_in(node_fn.n_in() - 1))
    cuts = np.cumsum([0, *sizes])
    outs = node_fn(*[z[int(a) : int(b)] for a, b in itertools.pairwise(cuts)], xr)
    outs = outs if isinstance(outs, (list, tuple)) else [outs]
    return ca.Function("node_value", [z, xr], [ca.vertcat(*[ca.vec(o) for o in outs])])


def stage_nlp(trans: Transcription):
    """The transcription's NLP in FATROP's stage form. Stage k's state x_k holds q_k, q_k-1,
    ..., back to the oldest node its differences reach (at most ``a`` nodes back), its control
    u_k = q_k+1; the shift x_k+1 = (u_k, x_k without its oldest block) is stage k's equality
    constraint, followed by node k's tracking and path rows. Returns the SX NLP, its bounds,
    the equality flags and, for each variable, the index of the position (node * nq + joint)
    it holds."""
    nq, N = trans.problem.robot.nq, trans.nodes
    if trans.n_slack or trans.n_extra or trans.cyclic or trans.free_nodes != N:
        raise SystemExit("the stage form here covers free-start, unlifted, fixed-law NLPs")
    A = sp.csr_matrix(trans.node_map())
    nz = A.shape[0] // N
    value = _node_value(trans.node_fn)
    R = value.size1_out(0)
    kf, kg = (sp.csr_matrix(m) for m in trans.combination(R))
    window = []
    for k in range(N):
        nodes = A[k * nz : (k + 1) * nz].indices // nq
        window.append((k - nodes.min(), nodes.max() - k))
    a = max(w[0] for w in window)
    if max(w[1] for w in window) > 1 or window[-1][1]:
        raise SystemExit("a node reaches more than one node ahead")
    row_node = row_nodes(kg, R)
    X = [ca.SX.sym(f"x{k}", nq * (min(k, a) + 1)) for k in range(N)]
    U = [ca.SX.sym(f"u{k}", nq) for k in range(N - 1)] + [ca.SX.sym("u_last", 0)]
    P = ca.SX.sym("X_ref", value.size1_in(1), N)
    index, w, g, lbg, ubg, eq, f = [], [], [], [], [], [], 0
    for k in range(N):
        w += [X[k], U[k]]
        index += [(k - m) * nq + j for m in range(min(k, a) + 1) for j in range(nq)]
        index += [(k + 1) * nq + j for j in range(U[k].numel())]

        def q(j, k=k):
            m = k - j
            return X[k][m * nq : (m + 1) * nq] if m >= 0 else U[k][:nq]

        rows = A[k * nz : (k + 1) * nz]
        nodes = np.unique(rows.indices // nq)
        cols = np.concatenate([j * nq + np.arange(nq) for j in nodes])
        z = ca.mtimes(ca.DM(rows[:, cols].toarray()), ca.vertcat(*[q(j) for j in nodes]))
        c = value(z, P[:, k])
        f += ca.mtimes(ca.DM(kf[:, k * R : (k + 1) * R].toarray()), c)
        if k < N - 1:
            nxt = ca.vertcat(U[k], X[k][: min(k + 1, a) * nq])
            g.append(X[k + 1] - nxt)
            lbg += [0.0] * nxt.numel()
            ubg += [0.0] * nxt.numel()
            eq += [True] * nxt.numel()
        mine = np.nonzero(row_node == k)[0]
        if len(mine):
            g.append(ca.mtimes(ca.DM(kg[mine][:, k * R : (k + 1) * R].toarray()), c))
            lbg += list(trans.lbg[mine])
            ubg += list(trans.ubg[mine])
            eq += list(trans.lbg[mine] == trans.ubg[mine])
    W = ca.vertcat(*w)
    lbx, ubx = stage_box(trans, X, U)
    nlp = {"x": W, "p": ca.vec(P), "f": f, "g": ca.vertcat(*g)}
    bounds = {"lbx": lbx, "ubx": ubx, "lbg": np.array(lbg), "ubg": np.array(ubg)}
    return nlp, bounds, eq, np.array(index), a


def row_nodes(kg, R: int) -> np.ndarray:
    """The node each constraint row of K_g belongs to (SystemExit if a row couples nodes)."""
    rows = [np.unique(kg.indices[kg.indptr[i] : kg.indptr[i + 1]] // R)
            for i in range(kg.shape[0])]  # fmt: skip
    if any(len(r) != 1 for r in rows):
        raise SystemExit("a constraint row couples nodes")
    return np.array([r[0] for r in rows])


def stage_box(trans, X, U) -> tuple[np.ndarray, np.ndarray]:
    """The variable bounds of the stage form: the box on each node's own q_k (the first block
    of x_k), the rest free."""
    nq = trans.problem.robot.nq
    size = sum(x.numel() for x in X) + sum(u.numel() for u in U)
    lbx, ubx = np.full(size, -np.inf), np.full(size, np.inf)
    off = 0
    for k in range(len(X)):
        lbx[off : off + nq] = trans.lbx[k * nq : (k + 1) * nq]
        ubx[off : off + nq] = trans.ubx[k * nq : (k + 1) * nq]
        off += X[k].numel() + U[k].numel()
    return lbx, ubx


def fatrop_table(rounds: int) -> str:
    problem = load_run(CONFIG).problem
    Q0 = gkp_start(problem, INTERVALS)
    trans = Transcription(problem, INTERVALS)
    t0 = time.perf_counter()
    nlp, bounds, eq, index, a = stage_nlp(trans)
    t_form = time.perf_counter() - t0
    builds = {}
    t0 = time.perf_counter()
    ipopt = ca.nlpsol("stage_ipopt", "ipopt", nlp, {"print_time": False, "ipopt": IPOPT})
    builds["ipopt"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    fatrop = ca.nlpsol("stage_fatrop", "fatrop", nlp, {
        "print_time": False, "structure_detection": "auto", "equality": eq,
        "fatrop": {"print_level": 0, "tol": 1e-10, "max_iter": 500}})  # fmt: skip
    builds["fatrop"] = time.perf_counter() - t0
    p = trans.x_ref.reshape(-1, order="F")
    x0 = np.clip(Q0.reshape(-1)[index], bounds["lbx"], bounds["ubx"])
    runs = {"ikopt": [], "ipopt": [], "fatrop": []}
    for _ in range(rounds):
        out = trans.solve(Q0)
        runs["ikopt"].append((out.time, out.iterations, out.objective, out.Q, out.status,
                              _callbacks(trans.last_stats)))  # fmt: skip
        for name, S in (("ipopt", ipopt), ("fatrop", fatrop)):
            t0 = time.perf_counter()
            sol = S(x0=x0, p=p, **bounds)
            t = time.perf_counter() - t0
            st = S.stats()
            Q = np.zeros(trans.nodes * problem.robot.nq)
            Q[index] = np.asarray(sol["x"]).ravel()  # each node's q from its own stage (last)
            status = (
                st.get("return_status")
                if name == "ipopt"
                else ("success" if st.get("success") else f"failed ({st.get('return_status')})")
            )
            runs[name].append((t, st.get("iter_count"), float(sol["f"]),
                               Q.reshape(trans.nodes, -1), status, _callbacks(st)))  # fmt: skip
    best = {k: min(v, key=lambda r: r[0]) for k, v in runs.items()}
    return fatrop_lines(best, nlp, eq, a, t_form, builds, trans)


def fatrop_lines(best, nlp, eq, a, t_form, builds, trans) -> str:
    """The FATROP table: each solver's best round against ikopt's own transcription."""
    ref = best["ikopt"]
    lines = [
        f"Stage form: {nlp['x'].numel()} variables, {nlp['g'].numel()} constraints "
        f"({len(eq) - sum(eq)} inequalities), the state reaching {a} nodes back; built in "
        f"{t_form:.1f} s, solvers {builds['ipopt']:.1f} s (Ipopt) and {builds['fatrop']:.1f} s "
        f"(FATROP). ikopt's transcription: {trans.n_variables} variables, its per-node "
        f"derivatives {trans.derivatives_source}.",
        "",
        "| NLP, solver | solve [s] | iterations | objective | relative difference to ikopt "
        "| max abs(dq) [rad] | status | callbacks [s] | outside callbacks [s] | outside "
        "callbacks per iteration [ms] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
    ]
    names = {"ikopt": "ikopt transcription, Ipopt", "ipopt": "stage form, Ipopt",
             "fatrop": "stage form, FATROP"}  # fmt: skip
    for k, (t, it, obj, Q, status, cb) in best.items():
        rel = abs(obj - ref[2]) / abs(ref[2])
        inside = sum(cb.values())
        lines.append(
            f"| {names[k]} | {t:.3f} | {it} | {obj:.10g} | {rel:.1e} | "
            f"{np.max(np.abs(Q - ref[3])):.1e} | {status} | {inside:.3f} | {t - inside:.3f} | "
            f"{1e3 * (t - inside) / max(it, 1):.1f} |"
        )
    return "\n".join(lines)


def _plan(cfg, parallel: bool, processes: int):
    settings = dataclasses.replace(cfg.settings, processes=processes,
                                   parallel_refinement=parallel)  # fmt: skip
    return make_planner(cfg.planner, settings, seed=cfg.seed).solve(cfg.problem)


def parallel_table(rounds: int) -> str:
    cfg = load_run(CONFIG)
    variants = {
        "one process": (False, 1),
        "multi-start in 2 processes": (False, 2),
        "multi-start and refinement in 2 processes": (True, 2),
    }
    _plan(cfg, False, 1)  # fill the cache
    runs = {k: [] for k in variants}
    for _ in range(rounds):
        for name, (parallel, processes) in variants.items():
            res = _plan(cfg, parallel, processes)
            runs[name].append(res)
            print(name, f"{res.timings['total']:.2f} s", flush=True)
    ref = runs["one process"][0]
    levels = len(ref.details["levels_intervals"])
    lines = [
        "| solves | planner [s] | ratio to one process | candidates [s] | "
        + " | ".join(f"level {i} [s]" for i in range(levels))
        + " | optima | same objectives and nodes as one process |",
        "| --- | ---: | ---: | ---: | "
        + " | ".join("---:" for _ in range(levels))
        + " | ---: | --- |",
    ]
    base = min(r.timings["total"] for r in runs["one process"])
    for name, results in runs.items():
        res = min(results, key=lambda r: r.timings["total"])
        same = same_plans(results, ref)
        t = res.timings
        lines.append(
            f"| {name} | {t['total']:.2f} | {base / t['total']:.2f}x | {t['candidates']:.2f} | "
            + " | ".join(f"{t[f'level_{i}']:.2f}" for i in range(levels))
            + f" | {len(res.optima)} | {'yes' if same else 'NO'} |"
        )
    return "\n".join(lines)


FLAGS = ("-O0", "-O1", "-O2 -ffp-contract=off")
CASE_1A = ROOT / "configs/global/case_1a.yaml"


@contextlib.contextmanager
def _environment(**values: str | None):
    """The environment variables set (None: unset) inside the block."""
    saved = {k: os.environ.get(k) for k in values}
    for k, v in values.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def compile_table(rounds: int) -> str:
    """Building the final level's transcription with an empty cache (a temporary folder) per
    compiler flag: the per-node functions built, their C code generated and compiled."""
    lines = [
        "| problem | " + " | ".join(f"empty-cache build {f} [s]" for f in FLAGS) + " |",
        "| --- | " + " | ".join("---:" for _ in FLAGS) + " |",
    ]
    for name, path in (("Panda pose line", CONFIG), ("case 1a", CASE_1A)):
        cfg = load_run(path)
        final = cfg.settings.level_intervals(cfg.problem.task.duration)[-1]
        row = []
        for flags in FLAGS:
            with (
                tempfile.TemporaryDirectory() as tmp,
                _environment(IKOPT_CACHE_DIR=tmp, IKOPT_CFLAGS=flags),
            ):
                cache.clear_memory()
                t0 = time.perf_counter()
                Transcription(cfg.problem, final)
                row.append(time.perf_counter() - t0)
            cache.clear_memory()
            print(name, flags, f"{row[-1]:.1f} s", flush=True)
        lines.append(f"| {name} | " + " | ".join(f"{t:.1f}" for t in row) + " |")
    return "\n".join(lines)


def plans_table(rounds: int) -> str:
    """Whole plans in one process (cache filled): the f and g callbacks on SX values (before),
    on compiled values (the default), and the per-node functions at -O2 -ffp-contract=off."""
    from ikopt.planners import ibgkp

    variants = {  # name: (IKOPT_CFLAGS, compiled_values)
        "-O0, SX values in f and g (before)": (None, False),
        "-O0, compiled values (default)": (None, True),
        "-O2 -ffp-contract=off, compiled values": ("-O2 -ffp-contract=off", True),
    }
    lines = [
        "| problem | node functions | planner [s] | ratio to before | final level [s] | "
        "best objective | optima | same objectives and nodes as before |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    original = ibgkp.IpoptOptions
    for problem_name, path in (("Panda pose line", CONFIG), ("case 1a", CASE_1A)):
        cfg = load_run(path)
        settings = dataclasses.replace(cfg.settings, processes=1)
        runs = {k: [] for k in variants}
        for _ in range(rounds + 1):  # the first round fills the cache, not counted
            for name, (flags, values) in variants.items():
                ibgkp.IpoptOptions = functools.partial(original, compiled_values=values)
                try:
                    with _environment(IKOPT_CFLAGS=flags):
                        planner = make_planner(cfg.planner, settings, seed=cfg.seed)
                        runs[name].append(planner.solve(cfg.problem))
                finally:
                    ibgkp.IpoptOptions = original
        ref = runs[next(iter(variants))][1]
        base = min(r.timings["total"] for r in runs[next(iter(variants))][1:])
        last = f"level_{len(ref.details['levels_intervals']) - 1}"
        for name, results in runs.items():
            results = results[1:]
            res = min(results, key=lambda r: r.timings["total"])
            same = same_plans(results, ref)
            t = res.timings
            lines.append(
                f"| {problem_name} | {name} | {t['total']:.2f} | {base / t['total']:.2f}x | "
                f"{t[last]:.2f} | {res.details['optima'][0]['objective']:.10g} | "
                f"{len(res.optima)} | {'yes' if same else 'NO'} |"
            )
            print(lines[-1], flush=True)
    return "\n".join(lines)



def same_plans(results, ref) -> bool:
    """Whether every result has ref's optima: the same objectives and nodes bit for bit."""
    return all(
        [o["objective"] for o in r.details["optima"]]
        == [o["objective"] for o in ref.details["optima"]]
        and all(np.array_equal(a.q, b.q) for a, b in zip(r.optima, ref.optima, strict=True))
        for r in results
    )


PARTS = (
    ("functions", "Ipopt's callbacks, one final-level solve (100 intervals) from one GKP start, "
                  "best of the interleaved rounds; the relative difference and dq against the "
                  "first row:"),
    ("fatrop", "The same final-level NLP solved by FATROP on its stage form, from the same GKP "
               "start (best of the interleaved rounds):"),
    ("compile", "Building the final level's transcription with an empty cache, per compiler "
                "flag of the per-node functions (their C code generated and compiled):"),
    ("plans", "Whole plans in one process, cache filled, the variants in turn (a first round "
              "fills the cache), best of the rounds:"),
    ("parallel", "Whole plans (cache filled), the variants in turn, best of the rounds:"),
)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--functions", action="store_true", help="compiled values and flags")
    ap.add_argument("--fatrop", action="store_true", help="FATROP on the stage form")
    ap.add_argument("--compile", action="store_true", help="empty-cache builds per flag")
    ap.add_argument("--plans", action="store_true", help="whole plans, compiled values, -O2")
    ap.add_argument("--parallel", action="store_true", help="the refinement in processes")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    ap.add_argument("--write", action="store_true", help="write BENCHMARKS.md's section")
    args = ap.parse_args()
    tables = {"functions": functions_table, "fatrop": fatrop_table, "compile": compile_table,
              "plans": plans_table, "parallel": parallel_table}  # fmt: skip
    loads = [_load()]
    parts = []
    for flag, intro in PARTS:
        if getattr(args, flag):
            parts += ["", intro, "", tables[flag](args.rounds)]
            loads.append(_load())
            print(parts[-1], flush=True)
    head = [
        "### IBGKP's solves: compiled values, FATROP, parallel refinement",
        "",
        f"Command: `python -m scripts.bench.bench_ibgkp_solvers {' '.join(sys.argv[1:])}` — "
        f"commit {commit()}, {machine()}. Panda pose line; one process (its pools forked from "
        f"it), A and B interleaved. 1-minute load average {min(loads):.1f} to {max(loads):.1f} "
        "on the 2 cores during the run (the machine shared with other work): the seconds are "
        "a loaded machine's, the ratios within one table the measure.",
    ]
    body = "\n".join(head + parts)
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_ibgkp_solvers", body)


if __name__ == "__main__":
    main()
