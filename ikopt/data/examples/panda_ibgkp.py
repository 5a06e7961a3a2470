"""IBGKP on the Franka Panda (example-robot-data): a 0.1 m position line, coarse grid.

Run: python panda_ibgkp.py  (a copy: ikopt examples copy panda_ibgkp)
"""

import numpy as np

import ikopt


def main() -> ikopt.Result:
    robot = ikopt.load_robot("panda")
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])  # [rad], inside the joint limits
    start = robot.frame_placement(q0).translation  # [m]
    path = ikopt.Line(start=start, direction=np.array([0.0, 1.0, 0.0]),
                      profile=ikopt.SmoothProfile(length=0.1, duration=1.0))  # fmt: skip
    problem = ikopt.Problem(
        name="panda_line",
        robot=robot,
        task=ikopt.PositionTask(path),  # x, y, z of the hand frame [m]
        costs=[ikopt.KineticEnergy()],
        constraints=[
            ikopt.JointPositionLimit(robot.limits.lower, robot.limits.upper),
            ikopt.JointVelocityLimit(robot.limits.velocity),
        ],
        initial=ikopt.InitialCondition(ikopt.InitialKind.FIXED, q0),
    )
    result = ikopt.plan(problem, "ibgkp", levels=(10, 20), n_runs=1, initial_configurations=1,
                        candidates=4, max_optima=1, refine_from_first=False)  # fmt: skip
    print(f"{result.status.value}: KE integral {result.evaluation.kinetic_energy_integral:.5f} J s, "
          f"tracking {result.evaluation.tracking_error.max():.1e} m")  # fmt: skip
    return result


if __name__ == "__main__":
    main()
