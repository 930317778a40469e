"""The algorithm registry: one builder per algorithm, the only place a run learns what an algorithm is.

A builder says everything the rest of pogrl needs: the config model of its run-config section, its
family (on- or off-policy), the policy spec actors check weights against, how to build its agent,
its constraints with their messages, and its per-task presets (named config fragments that a
run's config.yaml lists under `presets`). Config validation, the learner shell, the experiment
schema, the presets and the CLI's `--algo` all read it.

The built-in algorithms are named here by module path and imported on first use, so that naming
them (`pogrl --help`) needs no torch. Others register themselves: a module that calls `register`,
named in a run config's `plugins` (every process of the run imports it), or an entry point in the
group `pogrl.algorithms` whose object is an `AlgorithmBuilder`.
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from pogrl.policy.history import HistoryLayout
    from pogrl.proto import PolicySpec

Family = Literal["on-policy", "off-policy"]
ENTRY_POINT_GROUP = "pogrl.algorithms"

_BUILTIN: dict[str, str] = {  # name -> module holding BUILDER
    "ppo": "pogrl.learner.ppo.builder",
    "ppo-lstm": "pogrl.learner.ppo_lstm.builder",
    "copos": "pogrl.learner.copos.builder",
    "trpo": "pogrl.learner.trpo.builder",
    "sac": "pogrl.learner.sac.builder",
    "distill": "pogrl.learner.distill.builder",
}


@dataclass(frozen=True)
class Preset:
    """A named config fragment the algorithm applies to some tasks, where the user does not set it."""

    tasks: frozenset[str]  # the task ids it applies to
    fields: Mapping[str, Any]  # fields of the algorithm's section
    why: str = ""


@dataclass(frozen=True)
class RunFacts:
    """What a constraint may look at: the task's action space and the run's own settings."""

    discrete: bool | None  # the task's actions are discrete (None: not known yet, before its env is built)
    obs: str  # full, partial or guided
    max_policy_lag: int | None  # as configured (None: unset)
    learners: int = 1  # data-parallel learner ranks (pogrl.learner.group)


@dataclass(frozen=True)
class Constraint:
    """A condition a run must meet to use the algorithm, and the message when it does not."""

    holds: Callable[[RunFacts], bool]
    message: str


@dataclass(frozen=True)
class AgentContext:
    """What building an agent may use besides its own config section."""

    layout: HistoryLayout
    action_low: Any  # numpy bounds of a continuous action space, None for discrete actions
    action_high: Any
    seed: int
    steps: int  # the run's sample budget


def single_learner(name: str, why: str) -> Constraint:
    """The constraint of an algorithm that cannot run as a data-parallel learner group."""
    return Constraint(lambda facts: facts.learners == 1, f"learners must be 1 for {name}: {why}")


def _unchanged(section: Any, steps: int) -> Any:
    return section


def _no_teacher(section: Any, layout: HistoryLayout) -> PolicySpec | None:
    return None


@dataclass(frozen=True)
class AlgorithmBuilder:
    """Everything pogrl needs to know of one algorithm.

    `config` is a frozen dataclass or pydantic model: the run config's section `section`
    validates with it and config.yaml holds it resolved. `build` returns, for the on-policy family,
    an `OnPolicyAlgorithm` or a `SequenceAlgorithm` (recurrent), and for the off-policy family an
    `OffPolicyAgent` (pogrl.learner.base).
    """

    name: str  # the run config's `algo`
    section: str  # the run config's section of its settings
    config: type
    family: Family
    policy_spec: Callable[[Any, HistoryLayout], PolicySpec]  # (section, layout) -> what actors rebuild
    build: Callable[[Any, AgentContext], Any]
    summary: str = ""  # one line for `--help` and the docs
    recurrent: bool = False  # the policy reads one frame and keeps a state (the history length is 1)
    constraints: tuple[Constraint, ...] = ()
    presets: Mapping[str, Preset] = field(default_factory=dict)  # preset name -> fragment
    resolve: Callable[[Any, int], Any] = _unchanged  # (section, steps) -> the section with run-dependent fields set
    data_parallel: bool = False  # runs as a learner group (learners > 1): its agent calls a `grad_hook`
    preload: tuple[str, ...] = ()  # modules `build` imports: a launcher's warm interpreter imports them ahead
    # (section, layout) -> the spec of a teacher whose weights travel beside the policy's (`teacher.*` tensors)
    teacher_spec: Callable[[Any, HistoryLayout], PolicySpec | None] = _no_teacher

    def batch_steps(self, section: Any) -> int | None:
        """Samples per on-policy batch (None off-policy): the per-version cap of an actor."""
        return int(section.batch_steps) if self.family == "on-policy" else None

    def lstm_hidden(self, section: Any) -> int:
        """The recurrent state's width (0 for a feed-forward policy)."""
        return int(section.lstm_hidden) if self.recurrent else 0

    def violations(self, facts: RunFacts) -> list[str]:
        return [c.message for c in self.constraints if not c.holds(facts)]


_registered: dict[str, AlgorithmBuilder] = {}
_entry_points_read = False


class UnknownAlgorithmError(ValueError):
    pass


def register(builder: AlgorithmBuilder, replace: bool = False) -> AlgorithmBuilder:
    """Make `builder` known by its name; ValueError if the name is taken (unless `replace`)."""
    if not replace and (builder.name in _BUILTIN or builder.name in _registered):
        raise ValueError(f"an algorithm named {builder.name!r} is already registered")
    _registered[builder.name] = builder
    return builder


def unregister(name: str) -> None:
    """Forget a registered (not a built-in) algorithm."""
    _registered.pop(name, None)


def _read_entry_points() -> None:
    global _entry_points_read
    if _entry_points_read:
        return
    _entry_points_read = True
    for point in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        builder = point.load()
        if isinstance(builder, AlgorithmBuilder) and builder.name not in _BUILTIN:
            _registered.setdefault(builder.name, builder)


def names() -> list[str]:
    """Every algorithm name: the built-ins first, then the registered ones (torch-free)."""
    _read_entry_points()
    return [*_BUILTIN, *sorted(n for n in _registered if n not in _BUILTIN)]


def builtin_names() -> list[str]:
    return list(_BUILTIN)


def get(name: str) -> AlgorithmBuilder:
    """The builder of `name`; UnknownAlgorithmError naming the known ones."""
    if name in _BUILTIN:
        builder = importlib.import_module(_BUILTIN[name]).BUILDER
        assert isinstance(builder, AlgorithmBuilder)
        return builder
    _read_entry_points()
    if name in _registered:
        return _registered[name]
    raise UnknownAlgorithmError(f"unknown algorithm {name!r}; known: {', '.join(names())}")


def load_plugins(modules: list[str]) -> None:
    """Import each module of a run's `plugins` (they register their algorithms); ValueError naming the
    module that cannot be imported."""
    for module in modules:
        try:
            importlib.import_module(module)
        except Exception as error:  # a plugin's own failure, reported as a config error
            raise ValueError(f"plugins: cannot import {module!r} ({type(error).__name__}: {error})") from error
