"""Planners: each takes a :class:`~ikopt.problem.Problem` and returns a :class:`Result`.

``PLANNERS`` maps each planner's kind to its class (and so to its ``settings_class``);
:func:`plan` is the one-call entry point.
"""

from __future__ import annotations

from typing import Any

from ikopt.errors import IkoptError
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.floating_ibgkp import FloatingIbgkpPlanner, FloatingIbgkpSettings
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings
from ikopt.planners.local import LocalPlanner, LocalSettings, MethodKind
from ikopt.planners.local_methods import LOCAL_METHODS, MethodSettings, register_local_method
from ikopt.planners.nlp import NlpPlanner, NlpSettings
from ikopt.planners.replay import ReplayPlanner, ReplaySettings
from ikopt.planners.variational import VariationalPlanner, VariationalSettings
from ikopt.problem.problem import Problem

PLANNERS: dict[str, type[Planner]] = {}


def register_planner(cls: type[Planner]) -> type[Planner]:
    """Make planner class ``cls`` (a :class:`Planner` subclass with its ``kind`` and
    ``settings_class``) available by its ``kind`` to :func:`plan`, :func:`make_planner`, run
    YAML files (``planner: {kind: ...}``) and ``ikopt run``; usable as a class decorator."""
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        raise IkoptError(f"register_planner: {cls!r}: expected a Planner subclass")
    if not cls.kind:
        raise IkoptError(f"register_planner: {cls.__name__}.kind: a planner needs its kind")
    PLANNERS[cls.kind] = cls
    return cls


for _cls in (ReplayPlanner, LocalPlanner, IbgkpPlanner, VariationalPlanner, NlpPlanner,
             FloatingIbgkpPlanner):
    register_planner(_cls)


#: Planner kinds that plan a floating-base problem with another class: ``ibgkp`` on a spacecraft
#: is the floating global planner (:class:`FloatingIbgkpPlanner`, also kind ``ibgkp_floating``).
FLOATING_KINDS: dict[str, type[Planner]] = {"ibgkp": FloatingIbgkpPlanner}


def planner_class(kind: str, problem=None) -> type[Planner]:
    """The planner class of ``kind`` for ``problem`` (given: a floating-base problem maps
    ``ibgkp`` to :class:`FloatingIbgkpPlanner`)."""
    if not isinstance(kind, str) or kind not in PLANNERS:
        raise IkoptError(f"planner = {kind!r}: unknown planner (known: {', '.join(PLANNERS)})")
    if problem is not None and problem.robot.floating_base and kind in FLOATING_KINDS:
        return FLOATING_KINDS[kind]
    return PLANNERS[kind]


def make_planner(kind: str, settings: Any = None, seed: int = 0, executor=None) -> Planner:
    """The planner of ``kind`` with its ``settings`` (its settings class's defaults if None);
    ``executor`` (an :class:`~ikopt.execution.Executor`) runs IBGKP's multi-start. ``ibgkp``
    with :class:`FloatingIbgkpSettings` is the floating global planner."""
    cls = planner_class(kind)
    floating = FLOATING_KINDS.get(kind)
    if floating is not None and isinstance(settings, floating.settings_class):
        cls = floating
    if executor is None:
        return cls(settings, seed=seed)
    if not cls.distributed:
        known = ", ".join(k for k, c in PLANNERS.items() if c.distributed)
        raise IkoptError(f"planner = {kind!r}: has no multi-start to run on an executor ({known})")
    return cls(settings, seed=seed, executor=executor)


def plan(
    problem: Problem,
    planner: str | Planner = "ibgkp",
    seed: int = 0,
    progress=None,
    **settings: Any,
) -> Result:
    """Plan ``problem`` with ``planner`` and return its :class:`Result`.

    Args:
        problem: robot + task + costs + constraints + boundary conditions.
        planner: a planner kind (``"ibgkp"``, ``"local"``, ``"variational"``, ``"replay"``,
            ``"nlp"``) or a
            :class:`Planner` instance (then ``settings`` must be empty).
        seed: random seed of the planner (IBGKP's candidates and multi-start).
        progress: optional callable ``progress(done, total)``.
        **settings: fields of the planner's settings dataclass, e.g. ``final_dt=0.01`` [s] for
            IBGKP or ``method="lmke"`` for the local planner (strings are converted to the
            field's enum). Unknown or invalid fields raise :class:`~ikopt.errors.ConfigError`.

    Returns:
        The :class:`Result`: its ``status`` (a failure is a result, not an exception), best
        trajectory, evaluation, and planner details (``result.save(folder)`` writes it).

    Raises:
        ProblemError: the planner cannot take this problem (the same line as from YAML).

    Example::

        import ikopt
        problem = ikopt.load_problem("problems/validation_line.yaml")
        result = ikopt.plan(problem, "local", method="lmke")
        print(result.status, result.evaluation.kinetic_energy_integral)
    """
    if isinstance(planner, Planner):
        if settings:
            raise IkoptError("plan: settings given with a planner instance: give one or the other")
        return planner.solve(problem, progress)
    if not isinstance(planner, str) or planner not in PLANNERS:
        raise IkoptError(
            f"plan: planner = {planner!r}: unknown planner (known: {', '.join(PLANNERS)})"
        )
    cls = planner_class(planner, problem)  # ibgkp on a floating base: FloatingIbgkpPlanner
    return make_planner(planner, make_settings(cls.settings_class, settings), seed).solve(
        problem, progress
    )


def make_settings(cls: type, values: dict[str, Any]):
    """``cls(**values)`` with enum fields also accepted by value; unknown keys fail by name."""
    import dataclasses
    import enum
    import typing

    from ikopt.settings import SettingsError

    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    out = {}
    for key, value in values.items():
        if key not in fields:
            raise SettingsError(
                cls.__name__, key, value, f"unknown setting (known: {', '.join(fields)})"
            )
        tp = hints[key]
        if isinstance(tp, type) and issubclass(tp, enum.Enum) and not isinstance(value, tp):
            try:
                value = tp(value)
            except ValueError:
                choices = ", ".join(str(e.value) for e in tp)
                raise SettingsError(
                    cls.__name__, key, value, f"expected one of {choices}"
                ) from None
        out[key] = value
    return cls(**out)


__all__ = [
    "LOCAL_METHODS",
    "PLANNERS",
    "FloatingIbgkpPlanner",
    "FloatingIbgkpSettings",
    "IbgkpPlanner",
    "IbgkpSettings",
    "LocalPlanner",
    "LocalSettings",
    "MethodKind",
    "MethodSettings",
    "NlpPlanner",
    "NlpSettings",
    "Planner",
    "ReplayPlanner",
    "ReplaySettings",
    "Result",
    "Status",
    "VariationalPlanner",
    "VariationalSettings",
    "make_planner",
    "make_settings",
    "plan",
    "planner_class",
    "register_local_method",
    "register_planner",
]
