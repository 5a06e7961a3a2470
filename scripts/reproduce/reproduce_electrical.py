"""Electrical energy of IBGKP's plans: on the validation line and the Panda pose line
from a fixed start (with the illustrative actuators of problems/electrical/), IBGKP minimising
the kinetic-energy integral, the electrical energy without regeneration (braking power clipped
at zero) and with full regeneration; every plan measured by all three (exact, non-smooth
evaluation), with its copper losses, positive work, potential-energy change, peak current and
voltage, the gap to an independent 10x finer integration (tests/electrical_reference.py) and
the smoothing error against its bound; and the
difference scheme study ("scheme"): on the validation line at dt = 0.01, 0.005, 0.0025 s, the gap
to the fine integration of the backward scheme (eq. 3-20) and of the central one the motor costs
use, with the spurious inertial work (1/2) sum dqd^T M dqd of the backward differences; and the
formulation study ("formulation"): the Panda's electrical NLP per transcription of the braking
clip (smoothed with a width, lifted as it stands, lifted after its linear part); and the fair
full-regeneration comparison ("panda_ends"): the three plans on the Panda line with the end
fixed too, at the min-KE plan's end (problems/electrical/panda_pose_line_fixed_ends.yaml).
Prints Markdown sections; --write puts them into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_electrical [--write]
    [--parts validation panda panda_ends scheme formulation] (--panda is --parts panda)
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np
import pinocchio as pin

from ikopt.config import load_problem
from ikopt.costs import ElectricalEnergy, KineticEnergy
from ikopt.evaluation import JointTrajectory, electrical_summary, evaluate
from ikopt.planners import IbgkpPlanner, IbgkpSettings
from ikopt.planners.ibgkp import EndGuess, interpolate
from ikopt.problem import FinalCondition
from ikopt.transcription.nlp import IpoptOptions, Transcription
from scripts.report import ROOT, commit, machine, write_section
from tests.electrical_reference import fine_electrical_energy

#: the Panda's final grid step [s]
PANDA_DT = 0.005
#: line -> (problem file, IBGKP settings)
LINES = {
    "validation": (
        "problems/electrical/validation_line.yaml",
        IbgkpSettings(first_dt=0.08, final_dt=0.01, initial_configurations=66, n_runs=48),
    ),
    "panda": (
        # the fixed start (the problem's start configuration): a free start lets the plan begin
        # with the arm high and recover its potential energy (REPRODUCTION.md)
        "problems/electrical/panda_pose_line_fixed.yaml",
        IbgkpSettings(first_dt=0.08, final_dt=PANDA_DT, initial_configurations=1, n_runs=8),
    ),
}


def plans(problem, smoothing):
    """label -> the cost IBGKP minimises."""
    return {
        "min kinetic energy": KineticEnergy(),
        "min electrical energy, no regeneration": ElectricalEnergy(smoothing, regeneration=0.0),
        "min electrical energy, full regeneration": ElectricalEnergy(smoothing, regeneration=1.0),
    }


def potential_change(robot, q) -> float:
    """Potential energy at the end minus at the start [J] (Pinocchio)."""
    data = robot.model.createData()
    end, start = (pin.computePotentialEnergy(robot.model, data, q[k]) for k in (-1, 0))
    return float(end - start)


def measure(problem, result, cost) -> dict:
    ev = result.evaluation
    s, w = ev.series, ev.weights
    elec = electrical_summary(s, w)
    e0, e1 = ElectricalEnergy(regeneration=0.0), ElectricalEnergy(regeneration=1.0)
    row = {
        "ke": ev.kinetic_energy_integral,
        "e0": e0.integral(s, w),
        "e1": e1.integral(s, w),
        "copper": elec["copper_losses_J"],
        "work": elec["positive_work_J"],
        "current": elec["peak_current_A"],
        "voltage": elec["peak_voltage_V"],
        "status": result.status.value,
        "violation": ev.summary()["max_limit_violation"],
        "dpe": potential_change(problem.robot, ev.trajectory.q),
    }
    r = 0.0 if cost.name == "kinetic_energy" else cost.regeneration
    fine = fine_electrical_energy(problem.robot, ev.trajectory.t, ev.trajectory.q, 10, r)
    row["fine_gap"] = (e0 if r == 0.0 else e1).integral(s, w) / fine - 1.0
    if cost.name == "electrical_energy":
        exact = cost.integral(s, w)
        row["smooth_err"] = abs(cost.smoothed_integral(s, w) - exact)
        row["bound"] = cost.smoothing_bound(s, w)
    return row


def run_line(name: str, progress) -> tuple[str, list[str], str]:
    path, settings = LINES[name]
    head, lines, note, _ = run_plans(load_problem(ROOT / path), path, settings, name, progress)
    return head, lines, note


def solve_timed(settings, problem):
    """IBGKP's result on ``problem`` (seed 0) and its wall time [s]."""
    t0 = time.perf_counter()
    res = IbgkpPlanner(settings, seed=0).solve(problem)
    return res, time.perf_counter() - t0


def run_plans(base, path: str, settings, name: str, progress):
    """IBGKP on ``base`` (from ``path``) once per plan: the table's rows, the note under it and
    each plan's (result, wall time [s]) by label."""
    ((_, own),) = base.costs
    lines, ms, runs = [], [], {}
    for label, cost in plans(base, own.smoothing).items():
        problem = dataclasses.replace(base, costs=((1.0, cost),))
        res, wall = runs[label] = solve_timed(settings, problem)
        m = measure(problem, res, cost)
        smooth = (
            f"{m['smooth_err']:.2e} / {m['bound']:.2e}" if "bound" in m else "-"
        )  # fmt: skip
        lines.append(
            f"| {label} | {m['ke']:.4f} | {m['e0']:.4f} | {m['e1']:.4f} | {m['copper']:.4f} | "
            f"{m['work']:.4f} | {m['dpe']:+.4f} | {m['current']:.3f} | {m['voltage']:.2f} | "
            f"{100 * m['fine_gap']:+.2f} % | {smooth} | {m['status']} | {m['violation']:.1e} | "
            f"{wall:.0f} |"
        )
        ms.append(m)
        progress(f"{name}: {label} done in {wall:.0f} s")
    ke, e0, e1 = ms
    note = (
        "Joules the electrical plans save against the min-KE plan, each under its own measure: "
        f"no regeneration {ke['e0']:.4f} -> {e0['e0']:.4f} J ({100 * (e0['e0'] / ke['e0'] - 1):+.1f} "
        f"%), full regeneration {ke['e1']:.4f} -> {e1['e1']:.4f} J "
        f"({100 * (e1['e1'] / ke['e1'] - 1):+.1f} %); their KE integrals "
        f"{100 * (e0['ke'] / ke['ke'] - 1):+.1f} % and {100 * (e1['ke'] / ke['ke'] - 1):+.1f} %."
    )
    if any(abs(m["dpe"]) > 1e-3 * abs(m["e1"]) for m in ms):
        eta = float(np.max(base.robot.actuators.efficiency))
        ke_back, e1_back = (m["e1"] + max(-m["dpe"], 0.0) / eta for m in (ke, e1))
        note += (
            f" The plans change the arm's potential energy by {ke['dpe']:+.4f}, "
            f"{e0['dpe']:+.4f} and {e1['dpe']:+.4f} J: with full regeneration, E plus the "
            f"least energy to lift the arm back (-change / eta, eta = {eta:g}, copper losses "
            f"not counted) is {ke_back:.4f} J for the min-KE plan and {e1_back:.4f} J for the "
            "full-regeneration plan."
        )
    s = settings
    head = (
        f"`{path}`, IBGKP first dt {s.first_dt} s, final dt {s.final_dt} s, "
        f"{start(base, s)}, {s.n_runs} runs, seed 0; Coulomb smoothing width "
        f"{own.smoothing.velocity} rad/s."
    )
    return head, lines, note, runs


def start(problem, settings) -> str:
    """How the plans start (the fixed configuration, or the count of initial configurations)
    and, when it is fixed, end."""
    if problem.initial.configuration is not None and problem.initial.kind.value == "fixed":
        q0 = ", ".join(f"{v:g}" for v in problem.initial.configuration)
        out = f"fixed start q0 = ({q0}) rad"
    else:
        out = f"{settings.initial_configurations} initial configurations"
    if problem.fixed_end:
        q_end = ", ".join(f"{v:.6f}" for v in problem.final.configuration)
        out += f", fixed end q(T) = ({q_end}) rad"
    return out


#: the Panda line with both ends fixed (its end: the min-KE plan's, recomputed by the part)
PANDA_ENDS = "problems/electrical/panda_pose_line_fixed_ends.yaml"


def min_ke_end(progress) -> np.ndarray:
    """The end configuration q_N [rad] of IBGKP's min-KE plan on the Panda line from its fixed
    start, free end (the Panda part's problem and settings)."""
    path, settings = LINES["panda"]
    base = load_problem(ROOT / path)
    res = IbgkpPlanner(settings, seed=0).solve(
        dataclasses.replace(base, costs=((1.0, KineticEnergy()),))
    )
    progress(f"panda_ends: the min-KE plan's end ({res.status.value})")
    return res.trajectory.q[-1]


def run_panda_ends(progress) -> tuple[str, list[str], str]:
    """The fair full-regeneration comparison: the three plans on the Panda line with the start
    and the end fixed, the end at the min-KE plan's end (computed here; the YAML's copy is
    reported against it)."""
    _, settings = LINES["panda"]
    q_end = min_ke_end(progress)
    given = load_problem(ROOT / PANDA_ENDS)
    base = dataclasses.replace(given, final=FinalCondition(q_end))
    copy = float(np.max(np.abs(given.final.configuration - q_end)))
    head, lines, note, runs = run_plans(base, PANDA_ENDS, settings, "panda_ends", progress)
    note += "\n\n" + guess_study(base, settings, runs, progress)
    head += (
        " The end is the min-KE plan's end from the same start, free end (IBGKP, the settings "
        f"above), computed by this run; the YAML's copy is {copy:.1e} rad from it. "
        f"First-level guesses: end_guess {settings.end_guess.value}."
    )
    return head, lines, note


def guess_study(base, settings, runs: dict, progress) -> str:
    """Each plan's IBGKP run per ``end_guess`` (how the first level's guesses reach the fixed
    end): best objective, multi-start convergence, mean Ipopt iterations per first-level solve,
    distinct first-level optima, wall time; the table's own runs (``runs``, by label) stand for
    ``settings.end_guess``."""
    ((_, own),) = base.costs
    rows = []
    for label, cost in plans(base, own.smoothing).items():
        problem = dataclasses.replace(base, costs=((1.0, cost),))
        for guess in EndGuess:
            res, wall = (
                runs[label] if guess is settings.end_guess
                else solve_timed(dataclasses.replace(settings, end_guess=guess), problem)
            )  # fmt: skip
            d = res.details
            rows.append(
                f"| {label} | {guess.value} | {d['optima'][0]['objective']:.6f} | "
                f"{res.status.value} | {d['multi_start_converged']}/{d['multi_start_runs']} | "
                f"{np.mean(d['multi_start_iterations']):.1f} | "
                f"{d['first_level_distinct_optima']} | {wall:.0f} |"
            )
            progress(f"panda_ends: {label}, end_guess {guess.value} done in {wall:.0f} s")
    return "\n".join([
        "First-level guesses (IBGKP's `end_guess`; the table above used "
        f"{settings.end_guess.value}): each plan with the guesses bent onto the end (blend), "
        "left as they are with the last node at the end (clip), and half each (both); "
        "objective: the NLP's on the final grid [J s] or [J]; iterations: mean Ipopt "
        "iterations per first-level solve.",
        "",
        "| plan (IBGKP minimises) | end_guess | objective | status | converged | iterations | "
        "distinct first-level optima | wall time [s] |",
        "| --- | --- | ---: | --- | ---: | ---: | ---: | ---: |",
        *rows,
    ])  # fmt: skip


HEADER = (
    "| plan (IBGKP minimises) | KE integral [J s] | E, no regeneration [J] | "
    "E, full regeneration [J] | copper losses [J] | positive work [J] | potential-energy "
    "change [J] | peak current [A] | peak voltage [V] | E grid vs 10x finer | smoothing error "
    "/ bound [J] | status | limit violation | wall time [s] |\n"
    "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: "
    "| ---: |"
)


def spurious_work(robot, q, qd) -> float:
    """(1/2) sum_k dqd_k^T (M(q_k) + G^2 J_m) dqd_k [J]: the inertial work the backward scheme
    adds (its sum_k qd_k^T M qdd_k dt is the kinetic energy's change plus this)."""
    data, reflected = robot.model.createData(), np.diag(robot.actuators.reflected_inertia)
    total = 0.0
    for k in range(1, len(q)):
        M = pin.crba(robot.model, data, q[k])
        M = np.triu(M) + np.triu(M, 1).T + reflected
        dv = qd[k] - qd[k - 1]
        total += 0.5 * float(dv @ M @ dv)
    return total


SCHEME_DTS = (0.01, 0.005, 0.0025)


def scheme_study(progress) -> str:
    """The validation line's min-KE plan and full-regeneration plans (IBGKP minimising E on the
    backward scheme and on the central one) at three dt: E on each scheme against the fine
    integration, and the backward scheme's spurious inertial work."""
    path, base_settings = LINES["validation"]
    base = load_problem(ROOT / path)
    ((_, own),) = base.costs
    central = ElectricalEnergy(own.smoothing, regeneration=1.0)
    backward = central.with_scheme("backward")
    rows = []
    for dt in SCHEME_DTS:
        settings = dataclasses.replace(base_settings, final_dt=dt)
        for label, cost in (("min kinetic energy", KineticEnergy()),
                            ("min E (backward scheme)", backward),
                            ("min E (central scheme)", central)):  # fmt: skip
            problem = dataclasses.replace(base, costs=((1.0, cost),))
            res, wall = solve_timed(settings, problem)
            ev = res.evaluation
            tr = ev.trajectory
            fine = fine_electrical_energy(problem.robot, tr.t, tr.q, 10, 1.0)
            eb = backward.integral(ev.series, ev.weights)
            ec = central.integral(ev.series, ev.weights)
            spur = spurious_work(problem.robot, tr.q, tr.qd)
            rows.append(
                f"| {dt} | {label} | {fine:.5f} | {eb:.5f} | {100 * (eb / fine - 1):+.2f} % | "
                f"{eb - fine:+.5f} | {spur:.5f} | {ec:.5f} | {100 * (ec / fine - 1):+.3f} % | "
                f"{res.status.value} | {wall:.0f} |"
            )
            progress(f"scheme: dt {dt} {label} done in {wall:.0f} s")
    s = base_settings
    return "\n".join([
        "Difference scheme study (the cause of the grid-vs-fine gap): "
        f"`{path}`, full regeneration (r = 1), IBGKP first dt {s.first_dt} s, "
        f"{s.initial_configurations} initial configurations, {s.n_runs} runs, seed 0, final dt "
        "as listed. 'fine' is the 10x finer integration of the spline through the plan's nodes; "
        "'spurious' is (1/2) sum_k dqd_k^T (M(q_k) + G^2 J_m) dqd_k with the backward "
        "velocities (eq. 3-20): the backward scheme's inertial work sum_k qd_k^T M qdd_k dt is "
        "the kinetic energy's change plus this term, a numerical dissipation ~ (dt/2) int "
        "qdd^T M qdd dt.",
        "",
        "| dt [s] | plan (IBGKP minimises) | E fine [J] | E backward [J] | backward vs fine | "
        "backward - fine [J] | spurious [J] | E central [J] | central vs fine | status | "
        "wall time [s] |",
        "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
        *rows,
    ])  # fmt: skip


class SmoothClip(ElectricalEnergy):
    """The clip as it was transcribed before the lift (for the study only): w max(P, 0) ~
    w (P + sqrt(P^2 + eps^2)) / 2 in the integrand, ``width`` eps [W], no slack."""

    def __init__(self, smoothing, regeneration, width: float) -> None:
        super().__init__(smoothing, regeneration)
        self.width = width

    def clip_parts(self, actuators, state):
        import casadi

        linear, w, p = super().clip_parts(actuators, state)
        smooth = (p + casadi.sqrt(p * p + self.width**2)) / 2
        return linear + casadi.DM(w) * smooth, None, None


class LiftedPositivePart(ElectricalEnergy):
    """The clip lifted as it stands (for the study only): w s / dt with s >= P dt, s >= 0 (the
    transcription lifts w max(-p, 0) after w p: here p = -P and the linear part + w P)."""

    def clip_parts(self, actuators, state):
        import casadi

        linear, w, p = super().clip_parts(actuators, state)
        return linear + casadi.DM(w) * p, w, -p


FORMULATION_DT = 0.01


def formulation_study(progress) -> str:
    """The Panda's electrical NLP at one grid from the min-KE optimum, per formulation of the
    braking clip: Ipopt's status, iterations and time, and the exact E of the result against
    the 10x finer integration."""
    path, _ = LINES["panda"]
    base = load_problem(ROOT / path)
    ((_, own),) = base.costs
    n = round(base.task.duration / FORMULATION_DT)
    settings = IbgkpSettings(first_dt=0.08, final_dt=FORMULATION_DT, initial_configurations=1,
                             n_runs=8)  # fmt: skip
    ke = (
        IbgkpPlanner(settings, seed=0)
        .solve(dataclasses.replace(base, costs=((1.0, KineticEnergy()),)))
        .trajectory
    )
    rows = []
    for r in (0.0, 1.0):
        variants = {
            "smooth, eps = 0.01 W": SmoothClip(own.smoothing, r, 0.01),
            "smooth, eps = 0.1 W": SmoothClip(own.smoothing, r, 0.1),
            "lifted max(P, 0): s >= P dt": LiftedPositivePart(own.smoothing, r),
            "lifted w P + w max(-P, 0): s >= -P dt (kept)": ElectricalEnergy(own.smoothing, r),
        }
        exact = ElectricalEnergy(regeneration=r)
        for label, cost in variants.items():
            problem = dataclasses.replace(base, costs=((1.0, cost),))
            trans = Transcription(
                problem, n, options=IpoptOptions(tol=settings.tol, max_iter=settings.max_iter)
            )
            out = trans.solve(interpolate(ke.q, ke.t, trans.t, False))
            traj = JointTrajectory.from_positions(trans.t, out.Q, True)
            ev = evaluate(dataclasses.replace(base, costs=((1.0, exact),)), traj)
            e = exact.integral(ev.series, ev.weights)
            fine = fine_electrical_energy(base.robot, trans.t, out.Q, 10, r)
            rows.append(
                f"| {r:g} | {label} | {out.status} | {out.iterations} | {out.time:.1f} | "
                f"{e:.4f} | {100 * (e / fine - 1):+.2f} % | {out.violation:.1e} |"
            )
            progress(f"formulation: r = {r} {label} done in {out.time:.0f} s")
    return "\n".join([
        "Formulation study (why the clip is lifted): "
        f"`{path}`, one Ipopt solve (tol {settings.tol:g}, at most {settings.max_iter} "
        f"iterations, as IBGKP's) on the {FORMULATION_DT} s grid from IBGKP's min-KE optimum "
        "there, per transcription of the braking clip; Coulomb width "
        f"{own.smoothing.velocity} rad/s. E is the exact energy of the result, 'vs fine' its "
        "gap to the 10x finer integration.",
        "",
        "| r | clip in the NLP | Ipopt status | iterations | time [s] | E [J] | vs fine | "
        "violation |",
        "| ---: | --- | --- | ---: | ---: | ---: | ---: | ---: |",
        *rows,
    ])  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write into REPRODUCTION.md")
    parts_all = [*LINES, "panda_ends", "scheme", "formulation"]
    parser.add_argument("--parts", nargs="+", default=parts_all, choices=parts_all)
    parser.add_argument("--panda", action="store_true", help="the Panda pose line only")
    args = parser.parse_args()
    if args.panda:
        args.parts = ["panda"]
    parts = header()
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_electrical", "\n".join(parts))
    print("\n".join(parts))
    progress = lambda msg: print(msg, file=sys.stderr)  # noqa: E731
    for name in args.parts:  # one section per part, so that each can be rerun alone
        stamp = (
            f"Command: `python -m scripts.reproduce.reproduce_electrical --write --parts {name}` — commit "
            f"{commit()}, {machine()}."
        )
        if name == "scheme":
            body = stamp + "\n\n" + scheme_study(progress)
        elif name == "formulation":
            body = stamp + "\n\n" + formulation_study(progress)
        else:
            head, rows, note = (
                run_panda_ends(progress) if name == "panda_ends" else run_line(name, progress)
            )
            title = {"validation": "Validation line", "panda": "Panda pose line"}.get(
                name, "Panda pose line, both ends fixed"
            )
            body = "\n".join([stamp, "", f"{title}: {head}", "", HEADER, *rows, "", note])
        print(body)
        if args.write:
            write_section(ROOT / "REPRODUCTION.md", f"reproduce_electrical_{name}", body)


def header() -> list[str]:
    """The section's title, command and explanation."""
    return [
        "### Electrical energy of the optima: actuator models",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_electrical --write` — commit {commit()}, "
        f"{machine()}.",
        "",
        "Every number is the exact (non-smooth) evaluation of the plan on its grid. The NLP "
        "minimised the electrical energy with the Coulomb friction's sign smoothed "
        "(`sign(qd) ~ tanh(qd/delta)`), whose gap to the exact energy is the 'smoothing error' "
        "beside its stated bound (ikopt/costs/electrical_energy.py), and the clip of braking "
        "power lifted, not smoothed: w max(P, 0) = w P + w max(-P, 0) with a slack s >= 0, "
        "s >= -P dt per node and joint (ikopt/transcription/nlp.py), exact at the solution. "
        "E is the energy drawn from the supply, sum over motors of P/eta while motoring and "
        "r eta P while braking (P = V i, the terminal power: mechanical power plus copper "
        "losses); 'no regeneration' clips braking power at zero (r = 0), 'full' returns it "
        "(r = 1). The motor costs (E, copper losses, positive work) integrate on central "
        "differences with the trapezoid rule (ikopt/transcription/differences.py), in the NLP "
        "and in the evaluation alike; the kinetic-energy integral keeps the backward scheme of "
        "eq. 3-20. 'E grid vs 10x finer' compares the plan's E with rnea and the motor "
        "equations on a C2 spline through its nodes sampled 10x finer "
        "(tests/electrical_reference.py). Before commit 4bea313 the motor costs used the "
        "backward scheme, and the gap on IBGKP's optima at 0.01 s was +1.5 to +7.9 %: the "
        "scheme study below measures why (the backward velocity lags the position by dt/2 and "
        "the acceleration by dt, and in the power tau qd that lag adds (1/2) sum dqd^T M dqd of "
        "spurious inertial work, halving with dt; central differences put q, qd and qdd at the "
        "same instant and the inertial work telescopes). The end nodes' velocities are the "
        "means over their half cells, so that the telescoping includes the ends: with qd_0 = 0 "
        "at a rest start the first step's kinetic energy was free, and the full-regeneration "
        "NLP on the Panda used that (a jump to full speed in one step, -46 % against the fine "
        "integration). 'Potential-energy change' is V(q_N) - V(q_0) (Pinocchio): energy the "
        "plan stores (> 0) or takes out of the arm's height (< 0). Peak current and voltage "
        "are at the central scheme's nodes, where the energy integrates and the current and "
        "voltage limits hold. The actuator numbers are illustrative (problems/electrical/*.yaml say so per "
        "value). The Panda line is the 6-D pose line (problems/spatial/panda_pose_line.yaml "
        "with the actuators of problems/electrical/panda_line.yaml) from the fixed start "
        "configuration (problems/electrical/panda_pose_line_fixed.yaml; why fixed: below).",
        "",
    ]


if __name__ == "__main__":
    main()
