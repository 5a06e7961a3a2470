"""The joules a plan draws: IBGKP minimising the kinetic-energy integral and minimising the
electrical energy of the motors, on the validation line with a motor and gearhead on every joint
(ILLUSTRATIVE numbers, as problems/electrical/validation_line.yaml), built in Python, the current
limited to the motors' rating.

Run: python planar_electrical.py [OUT_DIR]  (a copy: ikopt examples copy planar_electrical)
"""

import sys

import numpy as np

import ikopt

#: an illustrative 20 W brushed DC motor behind a 50:1 gearhead (not a datasheet)
MOTOR = ikopt.Actuator(
    gear_ratio=50.0,  # [-]
    torque_constant=0.025,  # [N m/A]
    resistance=1.5,  # [ohm]
    rotor_inertia=1.1e-6,  # [kg m^2], reflected as 50^2 J_m
    viscous_friction=0.001,  # [N m s/rad], joint side
    coulomb_friction=0.005,  # [N m], joint side
    efficiency=0.8,  # [-]
    regeneration=0.0,  # [-] braking energy not recovered
    max_current=0.35,  # [A]
    source="illustrative",
)


def build_problem(cost: ikopt.Cost) -> ikopt.Problem:
    robot = ikopt.load_robot("planar3r")  # Table 3-1 arm, horizontal plane
    robot.actuators = ikopt.ActuatorSet.uniform(robot.nv, MOTOR)
    start, end = np.array([0.4678, 0.0]), np.array([0.0983, 0.1526])  # [m]
    path = ikopt.Line(
        start=start,
        direction=(end - start) / np.linalg.norm(end - start),
        profile=ikopt.SmoothProfile(length=float(np.linalg.norm(end - start)), duration=1.0),
    )
    return ikopt.Problem(
        name=f"validation_line_{cost.name}",
        robot=robot,
        task=ikopt.PositionTask(path, axes=(0, 1)),
        costs=[cost],
        constraints=[ikopt.MotorCurrentLimit(robot.actuators.max_current)],  # [A]
    )


def main(out_dir: str | None = None) -> dict[str, ikopt.Result]:
    """Both plans' results, by the cost each minimised."""
    plans = {}
    for cost in (ikopt.KineticEnergy(), ikopt.ElectricalEnergy()):
        plans[cost.name] = ikopt.plan(build_problem(cost), "ibgkp", final_dt=0.04, n_runs=8)
        if out_dir:
            plans[cost.name].save(f"{out_dir}/{cost.name}")
    for name, result in plans.items():
        e = result.evaluation.summary()["electrical"]  # [J], [A], [V]
        print(f"min {name}: draws {e['electrical_energy_J']:.4f} J "
              f"(copper losses {e['copper_losses_J']:.4f} J), "
              f"peak {e['peak_current_A']:.3f} A, {e['peak_voltage_V']:.2f} V")  # fmt: skip
    return plans


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
