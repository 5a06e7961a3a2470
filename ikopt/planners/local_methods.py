"""The local planner's methods: each one's own settings class and how it is built, in a registry
(:data:`LOCAL_METHODS`). Adding a local method is one file with a
:class:`~ikopt.local.methods.LocalMethod` (and its settings class) plus one
:func:`register_local_method` call; ``planner: {kind: local, method: NAME}`` then runs it.

The built-in methods: LSV, LMKE and LSE (:mod:`ikopt.local.methods`, no settings of their own),
PMKE and PMCI (LSV steered by a prediction NLP, :mod:`ikopt.local.predictive`, Table 6-2's
defaults) and pmke_global (PMKE with a multi-start first prediction,
:mod:`ikopt.local.predictive_variants`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ikopt.errors import IkoptError
from ikopt.local.methods import LMKE, LSE, LSV, Level, LocalMethod
from ikopt.local.predictive import KI_COEFFICIENTS, PredictionSettings
from ikopt.local.predictive_variants import GlobalStartSettings
from ikopt.settings import Settings, field, non_negative, positive

#: The settings of a run the builder gets besides the method's own (a ``LocalSettings``).
RunSettings = Any


@dataclass(frozen=True)
class MethodSettings(Settings):
    """Base of a local method's own settings (none for LSV, LMKE and LSE). ``label`` names the
    methods a field declared here is for, in the error when it is given to another method."""

    label = "this method"


def redefault(cls: type, name: str, default: Any, doc: str = "") -> Any:
    """Field ``name`` of the settings class ``cls`` (its unit, check, reason and doc; ``doc``:
    another doc) with another default, for a subclass that changes only the default."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    meta = {**f.metadata, "doc": doc} if doc else dict(f.metadata)
    return dataclasses.field(default=default, metadata=meta)


@dataclass(frozen=True)
class PredictiveSettings(MethodSettings):
    """PMKE and PMCI: the prediction NLP of §6.2 (Table 6-2's defaults)."""

    label = "the predictive methods"
    #: the prediction's cost: "kinetic" (PMKE) or "indices" (PMCI's KI)
    cost = "kinetic"
    #: how the SQP's Lagrangian Hessian is evaluated (:class:`PredictionSettings`)
    hessian = "graph"

    horizon: int = field(2, check=positive, reason="must be positive",
                         doc="prediction samples h (Table 6-2)")  # fmt: skip
    prediction_step: float = field(0.1, unit="[s]", check=positive, reason="must be positive",
                                   doc="dT, the prediction's step (Table 6-2)")  # fmt: skip
    update_interval: float = field(0.05, unit="[s]", check=positive, reason="must be positive",
                                   doc="I, the time between updates (Table 6-2)")  # fmt: skip
    tracking_weight: float = field(1e4, unit="[J/m^2]", check=positive, reason="must be positive",
                                   doc="Q of eq. 6-1 (the thesis gives no value)")  # fmt: skip
    hard_tracking: bool = field(False, doc="tracking as a constraint, not a penalty")
    freeze: bool = field(False, doc="the thesis's end (no update in the last window)")
    prediction_iterations: int = field(
        PredictionSettings.max_iter, check=positive, reason="must be positive",
        doc="SQP iterations per update at most",
    )  # fmt: skip
    min_prediction_step: float = field(
        0.002, unit="[s]", check=positive, reason="must be positive",
        doc="no update once the remaining time is below horizon times this, the shrinking "
        "window's smallest step; the last spline runs to the end",
    )  # fmt: skip

    def ki(self) -> tuple[float, float]:
        """(a, b) of KI = a w_d + b k (eq. 5-15)."""
        return KI_COEFFICIENTS

    def prediction(self) -> PredictionSettings:
        """The prediction settings of :mod:`ikopt.local.predictive`."""
        return PredictionSettings(
            horizon=self.horizon,
            step=self.prediction_step,
            interval=self.update_interval,
            tracking_weight=self.tracking_weight,
            hard_tracking=self.hard_tracking,
            freeze=self.freeze,
            cost=self.cost,
            ki=self.ki(),
            max_iter=self.prediction_iterations,
            min_step=self.min_prediction_step,
            hessian=self.hessian,
        )


@dataclass(frozen=True)
class PmciSettings(PredictiveSettings):
    """PMCI: the prediction minimises the configuration index KI (eq. 5-15), h = 1."""

    label = "pmci"
    cost = "indices"

    horizon: int = redefault(PredictiveSettings, "horizon", 1)
    ki_coefficients: tuple[float, float] = field(
        KI_COEFFICIENTS, doc="KI = a * dynamic manipulability + b * condition number"
    )
    ki_file: Path | None = field(None, doc="the KI file the coefficients were read from")

    def ki(self) -> tuple[float, float]:
        return self.ki_coefficients


@dataclass(frozen=True)
class PmkeGlobalSettings(PredictiveSettings):
    """pmke_global: PMKE with h = 20 over the whole remaining path and a multi-start first
    prediction (:class:`~ikopt.local.predictive_variants.GlobalStartSettings`)."""

    label = "pmke_global"
    hessian = "samples"

    horizon: int = redefault(PredictiveSettings, "horizon", 20)
    prediction_step: float = redefault(
        PredictiveSettings, "prediction_step", float("inf"),
        doc="dT (inf: the whole remaining path, dT = (T - t) / h at every update)",
    )  # fmt: skip
    min_prediction_step: float = redefault(PredictiveSettings, "min_prediction_step", 0.005)
    start_candidates: int = field(
        GlobalStartSettings.candidates, check=positive, reason="must be positive",
        doc="weighted-pseudoinverse rollouts scored for the first prediction "
        "(ikopt.local.predictive_variants)",
    )  # fmt: skip
    start_solves: int = field(GlobalStartSettings.solves, check=positive,
                              reason="must be positive",
                              doc="Ipopt solves of the best-scored rollouts")  # fmt: skip
    warm_start_projection: int = field(
        GlobalStartSettings.projection, check=non_negative, reason="cannot be negative",
        doc="Gauss-Newton iterations moving an update's warm start onto the path (0: the "
        "previous prediction's samples as they are; PMKE's: 3)",
    )  # fmt: skip

    def global_start(self) -> GlobalStartSettings:
        """The first prediction's settings."""
        return GlobalStartSettings(candidates=self.start_candidates, solves=self.start_solves,
                                   projection=self.warm_start_projection)  # fmt: skip


def flat_field(name: str, doc: str = "") -> Any:
    """The dataclass field of :class:`~ikopt.planners.local.LocalSettings` that gives the
    built-in methods' own setting ``name`` beside the run's fields (``method: pmke`` with
    ``horizon: 4``), derived from the methods' settings classes (the one source): their unit,
    check and reason, the default they share (None when their defaults differ: each method's
    own) and their doc after the names of the methods that take it (``doc``: another, when the
    flat key means more than the method's field). Raises TypeError when no method declares
    ``name`` or when two declare it with different units or checks."""
    owners = {n: f for n, e in LOCAL_METHODS.items() for f in dataclasses.fields(e.settings_class)
              if f.name == name}  # fmt: skip
    if not owners:
        raise TypeError(f"flat_field: no local method's settings declare {name!r}")
    first = next(iter(owners.values()))
    rules = {(f.metadata["unit"], f.metadata["check"], f.metadata["reason"])
             for f in owners.values()}  # fmt: skip
    if len(rules) > 1:
        raise TypeError(f"flat_field: {name}: the methods declare it with other units or checks")
    defaults = {n: f.default for n, f in owners.items()}
    shared = len({repr(v) for v in defaults.values()}) == 1
    text = f"{', '.join(owners)}: {doc or first.metadata['doc']}"
    if not shared:
        text += " (default " + "; ".join(f"{n}: {v}" for n, v in defaults.items()) + ")"
    meta = {**first.metadata, "doc": text, "method_field": True}
    return dataclasses.field(default=first.default if shared else None, metadata=meta)


#: ``build(options, settings, robot, tasks, scene) -> (method, secondary)``: the
#: :class:`LocalMethod` and the engine's secondary task (None) of a run on ``tasks``.
Builder = Callable[..., tuple[LocalMethod, Any]]


@dataclass(frozen=True)
class LocalMethodEntry:
    """A registered local method: its ``settings_class`` (a :class:`MethodSettings`), its
    ``build`` (:data:`Builder`) and its ``level`` (obstacle avoidance needs a velocity-level
    method)."""

    name: str
    settings_class: type
    build: Builder
    level: Level = Level.VELOCITY

    def settings_fields(self) -> set[str]:
        return {f.name for f in dataclasses.fields(self.settings_class)}


#: Local method name -> its entry, in registration order.
LOCAL_METHODS: dict[str, LocalMethodEntry] = {}


def register_local_method(
    name: str,
    build: Builder | type[LocalMethod],
    settings_class: type = MethodSettings,
    level: Level | None = None,
) -> None:
    """Make a local method available to the local planner as ``method = NAME`` (Python and
    YAML). ``build`` is a :class:`~ikopt.local.methods.LocalMethod` subclass (built with the
    run's ``damping``) or a :data:`Builder`; ``settings_class`` its own settings (a frozen
    :class:`MethodSettings` dataclass, given as ``LocalSettings(options=...)`` or in YAML under
    ``options:``); ``level`` defaults to the method class's."""
    if not name or not isinstance(name, str):
        raise IkoptError(f"register_local_method: name = {name!r}: expected a non-empty string")
    if not (isinstance(settings_class, type) and issubclass(settings_class, MethodSettings)):
        raise IkoptError(
            f"register_local_method: {name}: settings_class = {settings_class!r}: expected a "
            "MethodSettings dataclass"
        )
    if isinstance(build, type) and issubclass(build, LocalMethod):
        level = level or build.level
        build = _plain(build)
    if not callable(build):
        raise IkoptError(f"register_local_method: {name}: build = {build!r}: expected a callable")
    LOCAL_METHODS[name] = LocalMethodEntry(name, settings_class, build, level or Level.VELOCITY)


def _plain(cls: type[LocalMethod]) -> Builder:
    """The builder of a method without a secondary task: ``cls(damping=settings.damping)``."""

    def build(options, settings, robot, tasks, scene):
        return cls(damping=settings.damping), None

    return build


def _predictive(options: PredictiveSettings, settings, robot, tasks, scene):
    """LSV with the prediction's secondary task (PMKE, PMCI)."""
    from ikopt.local.predictive import PredictiveSecondary

    secondary = PredictiveSecondary(robot, tasks, options.prediction(), settings.dt, scene)
    return LSV(damping=settings.damping), secondary


def _predictive_global(options: PmkeGlobalSettings, settings, robot, tasks, scene):
    """LSV with pmke_global's secondary task (its multi-start first prediction)."""
    from ikopt.local.predictive_variants import GlobalPredictiveSecondary

    secondary = GlobalPredictiveSecondary(
        robot, tasks, options.prediction(), settings.dt, options.global_start(), scene
    )
    return LSV(damping=settings.damping), secondary


register_local_method("lsv", LSV)
register_local_method("lmke", LMKE)
register_local_method("lse", LSE)
register_local_method("pmke", _predictive, PredictiveSettings)
register_local_method("pmci", _predictive, PmciSettings)
register_local_method("pmke_global", _predictive_global, PmkeGlobalSettings)
