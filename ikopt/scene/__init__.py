"""Obstacles, the robot's collision primitives and the scene that holds them
(:class:`Scene`), their signed distances in CasADi (:mod:`ikopt.scene.distance`, with the
smoothing and error bounds stated there) and the exact coal check (:mod:`ikopt.scene.exact`)."""

from ikopt.scene.box import Box
from ikopt.scene.capsule import Capsule
from ikopt.scene.half_space import HalfSpace
from ikopt.scene.link_primitive import LinkPrimitive
from ikopt.scene.scene import TOLERANCE, Scene
from ikopt.scene.sphere import Sphere

__all__ = ["TOLERANCE", "Box", "Capsule", "HalfSpace", "LinkPrimitive", "Scene", "Sphere"]
