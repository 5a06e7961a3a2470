"""A welding torch on the UR5, built in Python: a tool frame tilted 45 degrees from the flange
with its tip 0.15 m out, and a 5-D task (tip position and torch axis; the spin about the axis
is free) along a 0.2 m line. LMKE with error feedback tracks it; the evaluation reports the
position [m] and axis [rad] errors.

Run: python ur5_torch.py  (a copy: ikopt examples copy ur5_torch)
"""

import numpy as np
import pinocchio as pin

import ikopt


def main() -> ikopt.Result:
    robot = ikopt.load_robot("ur5")
    tilt = pin.rpy.rpyToMatrix(np.pi / 4, 0.0, 0.0)  # 45 degrees about the flange's x
    robot.add_tool_frame("torch_tip", "tool0", pin.SE3(tilt, tilt @ np.array([0.0, 0.0, 0.15])))
    q0 = np.array([0.0, -1.7, 1.9, -1.8, -1.5708, 0.3])  # [rad]
    start = robot.frame_placement(q0, "torch_tip")
    path = ikopt.Line(start.translation, np.array([0.0, 1.0, 0.0]),
                      ikopt.SmoothProfile(length=0.2, duration=1.0))  # [m], [s]  # fmt: skip
    task = ikopt.PositionAxisTask(path, ikopt.ConstantOrientation(start.rotation),
                                  axis=(0.0, 0.0, 1.0), frame="torch_tip")  # fmt: skip
    problem = ikopt.Problem("ur5_torch", robot, task, [ikopt.KineticEnergy()],
                            seed_configuration=q0)  # fmt: skip
    result = ikopt.plan(problem, "local", method="lmke", feedback_gain=50.0)
    s = result.evaluation.summary()
    print(f"lmke: {result.status.value}, KE integral {s['kinetic_energy_integral_Js']:.4f} J s, "
          f"tracking {s['max_tracking_error_m']:.1e} m, "
          f"{s['max_tracking_error_orientation_rad']:.1e} rad")  # fmt: skip
    return result


if __name__ == "__main__":
    main()
