"""Plans executed in MuJoCo (``ikopt simulate``): every shipped spatial config solved by its
IBGKP settings and its best optimum replayed at 1 kHz under each controller (feedforward, PD
scaled by M(q), computed torque): task tracking (max and final) and the energy the simulated
motion draws against the plan's; the textbook fixed-gain PD (Kp 400 N m/rad, Kd 40 N m s/rad)
beside the scaled PD on the Panda pose line (figure docs/figures/simulate_pd.png); the Panda
box problem with contacts on (IBGKP and plain LSV, MuJoCo's first contact against coal's first
penetration); and the model-error study on the Panda pose line: IBGKP's best and LSV's plan
replayed on the same 200 perturbed plants (masses and inertias ±10 %, joint friction ±50 %,
uniform), the distribution of the kinetic-energy integral and whether IBGKP's saving survives
on each plant (figure docs/figures/simulate_model_error.png). --write puts the tables into
REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_simulate [--write] [--samples 200] [--processes 2]
       [--out results/simulate] [--configs panda_pose_line ur5_torch ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from ikopt.config.loader import load_problem
from ikopt.execution import local_executor
from ikopt.results import export
from ikopt.scene.exact import ExactChecker
from ikopt.simulation.contacts import ContactModel
from ikopt.simulation.controllers import FixedGainPD
from ikopt.simulation.replay import PlantError, replay
from ikopt.simulation.study import distribution, model_error_study
from scripts.report import ROOT, commit, machine, run_ikopt, write_section

CONFIGS = ("panda_pose_line", "panda_pose_line_free", "panda_pose_circle", "panda_pose_turn",
           "ur5_torch", "xarm7_waypoints", "panda_box")  # fmt: skip
CONTROLLERS = ("feedforward", "pd", "computed_torque")
RATE = 1000.0  # [Hz]
LSV = {"kind": "local", "method": "lsv", "dt": 0.01, "feedback_gain": 50.0}  # [s], [1/s]
FIG_PD = ROOT / "docs" / "figures" / "simulate_pd.png"
FIG_ERROR = ROOT / "docs" / "figures" / "simulate_model_error.png"


def solve(config: str, out: Path) -> Path:
    folder = out / config
    if not (folder / "result.json").is_file():
        run_ikopt(["run", str(ROOT / "configs" / "spatial" / f"{config}.yaml"), "--out",
                   str(folder), "--no-figures", "--no-view"])  # fmt: skip
    return folder


def solve_lsv(problem: str, out: Path, name: str, **extra) -> Path:
    folder = out / name
    if not (folder / "result.json").is_file():
        cfg = out / f"{name}.yaml"
        doc = {"problem": str(ROOT / "problems" / "spatial" / f"{problem}.yaml"),
               "planner": {**LSV, **extra}, "output": {"figures": False}, "seed": 0}  # fmt: skip
        cfg.write_text(yaml.safe_dump(doc), encoding="utf-8")
        from ikopt.cli import main

        main(["run", str(cfg), "--out", str(folder), "--no-view"])  # 3 when it collides
    return folder


def loaded(folder: Path):
    """(problem, best optimum at 1 kHz) of a result folder. The problem is built from
    problems/spatial/ (the folder's name, without _lsv) rather than rebuilt from the folder:
    the rebuild refuses xarm7_waypoints, whose result.json records the waypoint file's path as
    written in the config (configs/spatial/../../problems/...) while the rebuilt problem
    describes it normalised."""
    name = folder.name.removesuffix("_lsv")
    problem = load_problem(ROOT / "problems" / "spatial" / f"{name}.yaml")
    return problem, export.export_result(folder, RATE, 1, problem=problem)


def _pm(x) -> str:
    return "-" if x is None else f"{100 * x:+.4f} %"


def controllers_table(folders: dict[str, Path]) -> str:
    rows = ["| problem | controller | position max / final [m] | orientation max / final [rad] "
            "| KE integral simulated / planned [J s] | KE difference | positive work "
            "difference | replay wall [s] |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for name, folder in folders.items():
        problem, plan = loaded(folder)
        for c in CONTROLLERS:
            start = time.perf_counter()
            sim = replay(problem, plan, c)
            wall = time.perf_counter() - start
            m = sim.metrics
            pos, ori = m["task_position_m"], m.get("task_orientation_rad")
            ke, pw = m["kinetic_energy_integral_Js"], m["positive_work_J"]
            ori_text = "-" if ori is None else f"{ori['max']:.2g} / {ori['final']:.2g}"
            rows.append(
                f"| {name} | {c} | {pos['max']:.2g} / {pos['final']:.2g} | {ori_text} | "
                f"{ke['simulated']:.6g} / {ke['planned']:.6g} | {_pm(ke['relative_difference'])} "
                f"| {_pm(pw['relative_difference'])} | {wall:.2f} |"
            )  # fmt: skip
    return "\n".join(rows)


def pd_side_by_side(folder: Path) -> tuple[str, list]:
    problem, plan = loaded(folder)
    robot = problem.robot
    m77 = robot.mass_matrix(plan.q[0])[-1, -1]
    sims = [("textbook PD (Kp 400, Kd 40)", replay(problem, plan, FixedGainPD(400.0, 40.0))),
            ("PD scaled by M(q) (default gains)", replay(problem, plan, "pd")),
            ("computed torque", replay(problem, plan, "computed_torque"))]  # fmt: skip
    rows = ["| controller | h Kd / M_77 at q(0) | diverged at [s] | position max [m] | "
            "joint max [rad] |", "| --- | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for label, sim in sims:
        kd = sim.controller.get("kd_nms_per_rad")
        ratio = f"{1e-3 * kd / m77:.2f}" if kd is not None else \
            f"{sim.controller['h_kd']:.3f} (scaled)"  # fmt: skip
        at = "-" if sim.diverged_at is None else f"{sim.diverged_at:.3f}"
        rows.append(f"| {label} | {ratio} | {at} | {sim.metrics['task_position_m']['max']:.2g} "
                    f"| {sim.metrics['joint_rad']['max']:.2g} |")  # fmt: skip
    return "\n".join(rows), sims


def pd_figure(sims) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, sim in sims:
        err = np.abs(sim.joint_error).max(axis=1)
        ax.semilogy(sim.t, np.maximum(err, 1e-12), label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("largest joint error [rad]")
    ax.set_title("Panda pose line replayed at 1 kHz")
    ax.legend(fontsize=8)
    fig.tight_layout()
    FIG_PD.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG_PD, dpi=110)
    plt.close(fig)


def contacts_table(ibgkp: Path, lsv: Path) -> str:
    rows = [
        "| plan | robot geometry | MuJoCo: first contact [s] (link) | contact samples | "
        "coal: first penetration [s] | coal: min clearance [m] |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for label, folder in (
        ("IBGKP (clearance constraint)", ibgkp),
        ("plain LSV (no avoidance, collision rule off)", lsv),
    ):
        problem, plan = loaded(folder)
        scene = problem.constraint("clearance").scene
        for geometry in ("meshes", "primitives"):
            sim = replay(problem, plan, "pd", scene_mjcf=ContactModel.of(problem, geometry))
            checker = ExactChecker(problem.robot, scene, geometry)
            d = np.array([checker.distances(q).min() for q in plan.q])
            hit = np.nonzero(d <= 0)[0]
            coal_first = "none" if not len(hit) else f"{plan.t[hit[0]]:.3f}"
            first = (
                "none" if not sim.contacts else f"{sim.contacts[0][0]:.3f} ({sim.contacts[0][1]})"
            )
            name = "URDF collision meshes" if geometry == "meshes" else "fitted capsules"
            rows.append(
                f"| {label} | {name} | {first} | {len(sim.contacts)} | {coal_first} | "
                f"{d.min():+.4f} |"
            )
    return "\n".join(rows)


def model_error(ibgkp: Path, lsv: Path, samples: int, processes: int):
    error = PlantError(masses=0.1, friction=0.5)
    out = {}
    with local_executor(processes) as executor:
        for label, folder in (("IBGKP best", ibgkp), ("LSV", lsv)):
            problem, plan = loaded(folder)
            nominal = replay(problem, plan, "pd").metrics
            start = time.perf_counter()
            rows = model_error_study(problem, plan, "pd", error, samples, 0, executor)
            out[label] = (rows, nominal, time.perf_counter() - start)
    return out


def model_error_table(study) -> str:
    rows = ["| plan | nominal plant KE integral [J s] | perturbed: median (min, max) [J s] | "
            "positive work median (min, max) [J] | position error max: median (max) [m] | "
            "diverged | wall [s] |", "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for label, (rows_, nominal, wall) in study.items():
        ke = distribution(rows_, "kinetic_energy_integral_Js")
        pw = distribution(rows_, "positive_work_J")
        pos = distribution(rows_, "task_position_m")
        div = sum(1 for r in rows_ if r["diverged_at_s"] is not None)
        rows.append(
            f"| {label} | {nominal['kinetic_energy_integral_Js']['simulated']:.6g} | "
            f"{ke['median']:.6g} [{ke['min']:.6g}, {ke['max']:.6g}] | {pw['median']:.5g} "
            f"[{pw['min']:.5g}, {pw['max']:.5g}] | {pos['median']:.2g} [{pos['max']:.2g}] | "
            f"{div} | {wall:.1f} |"
        )  # fmt: skip
    (a, _, _), (b, _, _) = study["IBGKP best"], study["LSV"]
    ka = np.array([r["kinetic_energy_integral_Js"] for r in a])
    kb = np.array([r["kinetic_energy_integral_Js"] for r in b])
    saving = 1 - ka / kb
    rows.append("")
    rows.append(
        f"IBGKP's saving over LSV, plant by plant (the same {len(ka)} plants for both, drawn "
        f"from the same keys): {int(np.sum(ka < kb))} of {len(ka)} plants keep it; the saving "
        f"is {100 * np.min(saving):.2f} % to {100 * np.max(saving):.2f} % (median "
        f"{100 * np.median(saving):.2f} %)."
    )
    return "\n".join(rows)


def model_error_figure(study) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    values = {k: np.array([r["kinetic_energy_integral_Js"] for r in v[0]])
              for k, v in study.items()}  # fmt: skip
    lo = min(v.min() for v in values.values())
    hi = max(v.max() for v in values.values())
    bins = np.linspace(lo, hi, 40)
    for label, v in values.items():
        ax.hist(v, bins=bins, alpha=0.6, label=f"{label} ({len(v)} plants)")
        ax.axvline(study[label][1]["kinetic_energy_integral_Js"]["planned"], ls="--",
                   color="k", lw=0.8)  # fmt: skip
    ax.set_xlabel("kinetic-energy integral drawn [J s] (dashed: planned)")
    ax.set_ylabel("plants")
    ax.set_title("Panda pose line: masses ±10 %, friction ±50 %, scaled PD at 1 kHz")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(FIG_ERROR, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write REPRODUCTION.md's section")
    parser.add_argument("--samples", type=int, default=200, help="perturbed plants")
    parser.add_argument("--processes", type=int, default=2, help="local processes")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "simulate")
    parser.add_argument("--configs", nargs="*", default=list(CONFIGS))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    folders = {c: solve(c, args.out) for c in args.configs}
    table = controllers_table(folders)
    print(table)
    pd_rows, sims = pd_side_by_side(folders["panda_pose_line"])
    pd_figure(sims)
    print(pd_rows)
    lsv_box = solve_lsv("panda_box", args.out, "panda_box_lsv", collision_rule=False)
    contacts = contacts_table(folders["panda_box"], lsv_box)
    print(contacts)
    lsv_line = solve_lsv("panda_pose_line", args.out, "panda_pose_line_lsv")
    study = model_error(folders["panda_pose_line"], lsv_line, args.samples, args.processes)
    model_error_figure(study)
    errors = model_error_table(study)
    print(errors)
    total = time.perf_counter() - start
    body = f"""### Plans executed in MuJoCo

Command: `python -m scripts.reproduce.reproduce_simulate --write --samples {args.samples} --processes {args.processes}` — commit {commit()}, {machine()}; {total:.0f} s in all (the solves are reused from the output folder when it holds them). Each shipped spatial config (configs/spatial/, its own IBGKP settings) solved, and its best optimum exported at 1 kHz and replayed on the MuJoCo model written from the problem's Pinocchio model (ikopt/simulation/mjcf.py: the same bodies, inertias, joint axes, viscous friction and gravity; RK4 at 1 ms, the torque held over each step; contacts off). Controllers: the planned torques alone (feedforward), plus a PD scaled by M(q) (omega = 2 pi rate / 100 = 62.8 rad/s, critically damped), or the computed torque with the same gains. Position and orientation: the task's tracking errors of the simulated motion (max over the motion / at its end). Energy differences: simulated minus planned, relative to planned, over the same samples (the plant's kinetic energy is MuJoCo's own).

{table}

The textbook joint PD and the scaled one side by side on the Panda pose line (IBGKP's best; h = 1 ms). A fixed Kd divided by the wrist's small inertia M_77 gives h Kd / M_77 above 2: the discrete loop is unstable whatever the plan. Scaling the gains by M(q) makes every joint's error obey the same e'' = -Kp e - Kd e' (h Kd = 0.126 at any rate).

{pd_rows}

![Joint error of the textbook and the scaled PD](docs/figures/simulate_pd.png)

Contacts (configs/spatial/panda_box.yaml; `ikopt simulate --contacts`): the scene's box and the robot's collision geometry as MuJoCo geoms, either the URDF's collision meshes (the default; MuJoCo collides their convex hulls) or the scene's fitted capsules, contacts reported by MuJoCo's own collision detection, and coal (ikopt's exact check) on the same geometry at the same 1 ms samples of the plan. Plain LSV (dt 10 ms, feedback 50 1/s, the collision rule off so it runs to the end) drives panda_link5 into the box; MuJoCo's contact forces then push the arm off the plan. The capsules bound the meshes, so they touch earlier.

{contacts}

Model error on the Panda pose line: IBGKP's best and LSV's plan (dt 10 ms, feedback 50 1/s), each replayed under the scaled PD on {args.samples} perturbed plants (every body's mass and rotational inertia scaled by one factor in [0.9, 1.1], every joint's viscous friction by one in [0.5, 1.5], uniform; the same plants for both plans), run through ikopt's executors ({args.processes} local processes; `ikopt simulate RESULT --model-error masses=0.1,friction=0.5 --samples {args.samples}` runs one plan's study).

{errors}

![Energy drawn on the perturbed plants](docs/figures/simulate_model_error.png)
"""
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_simulate", body)
        print("REPRODUCTION.md: section reproduce_simulate written")


if __name__ == "__main__":
    main()
