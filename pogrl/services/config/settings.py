"""Run configuration: one validated, frozen model, loadable from YAML and written back resolved."""

from __future__ import annotations

import functools
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)

from pogrl.actor.observation.spec import ObservationSpec, StageSpec
from pogrl.actor.tasks import Task, make_task
from pogrl.learner import registry
from pogrl.learner.copos import COPOSConfig
from pogrl.learner.distill import DistillConfig
from pogrl.learner.loggers import LoggerName, default_loggers
from pogrl.learner.ppo import PPOConfig
from pogrl.learner.ppo_lstm import PPOLSTMConfig
from pogrl.learner.sac import SACConfig
from pogrl.learner.sharding import shard_section
from pogrl.learner.trpo import TRPOConfig
from pogrl.scheduler import Schedule, ScheduleKind, make_schedule
from pogrl.services.bus.security import BusSecurity
from pogrl.services.config.choices import GuidedMode, ObsMode
from pogrl.services.config.overrides import OverrideError, apply_assignments, parse_assignment
from pogrl.services.config.presets import with_presets
from pogrl.services.roles.api.settings import ApiSettings

_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic|ws|unixsock-stream)/.+$")
MOVED_FIELDS = {  # old top-level field -> where it is now (2026-12-21)
    "sac_iteration_updates": "sac.iteration_updates",
    "sac_max_ahead_steps": "sac.max_ahead_steps",
    "replay_checkpoint_every": "sac.replay_checkpoint_every",
}


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", use_attribute_docstrings=True)


class BusSettings(_Frozen):
    """How each process opens its Zenoh session."""

    mode: Literal["peer", "client", "router"] = "client"
    """Zenoh session mode."""
    connect: list[str] = []
    """Endpoints to connect to, e.g. tcp/127.0.0.1:7447."""
    listen: list[str] = []
    """Endpoints to listen on (routers and peers)."""
    multicast_scouting: bool = False
    """Off: every endpoint is explicit."""
    connect_timeout_s: float = Field(10.0, gt=0)
    """How long a client tries before failing."""
    security: BusSecurity = BusSecurity()
    """TLS, user/password and access control (docs/security.md)."""

    @field_validator("connect", "listen")
    @classmethod
    def _endpoints(cls, values: list[str]) -> list[str]:
        for value in values:
            if not _ENDPOINT.fullmatch(value):
                raise ValueError(f"{value!r} is not a Zenoh endpoint like tcp/127.0.0.1:7447")
        return values


class ScheduleSettings(_Frozen):
    """The shape of p_partial over the mixing phase (guided observability)."""

    kind: ScheduleKind = "linear"
    """Shape of p_partial over the mixing phase (the paper: linear)."""
    levels: int = Field(4, ge=1, le=1_000_000)
    """step: number of stairs."""
    rate: float = Field(5.0, ge=-700, le=700)
    """exponential: curvature (positive stays full-heavy for longer; not 0)."""
    table: list[tuple[int, float]] = Field([], max_length=1024)
    """table: (samples, p_partial) points, linear in between (at most 1024, as MixingState carries them)."""


class RunConfig(_Frozen):
    """One run: the task, the algorithm and its settings, the processes and the bus."""

    run_id: str = Field("run", pattern=r"^[A-Za-z0-9_.\-]{1,64}$")
    """Names every key of the run."""
    task: str = "cartpole"
    """Task id: cartpole, gym:<id>, rocksample-4-4, hopper, ... (docs/tasks.md)."""
    mask: str | None = None
    """Dims zeroed in the partial view, e.g. "1,3" or "2-6" (0-based)."""
    observation: tuple[StageSpec, ...] | None = None
    """Observation spec (stages), replaces the task's own (docs/tasks.md)."""
    task_options: dict[str, Any] = {}
    """The task's own options (e.g. RockSample max_steps), validated by the task."""
    algo: str = Field("ppo", examples=registry.builtin_names())
    """The algorithm: ppo, ppo-lstm, copos, trpo, sac, distill, or one a plugin registers; its settings are the
    section of the same name (ppo-lstm: ppo_lstm)."""
    plugins: list[str] = []
    """Modules every process of the run imports first; they register algorithms (pogrl.learner.registry)."""
    presets: list[str] | None = None
    """Named config fragments applied where the config does not set their fields: a task's (e.g.
    rocksample-throughput) or an algorithm's for the task (e.g. copos/mujoco); docs/configuration.md lists them.
    None: those of the task and algorithm; config.yaml lists the ones applied; []: none."""
    obs: ObsMode = "guided"
    """Which view is acted on and trained: full, partial, or guided (the full view fades out)."""
    steps: int = Field(100_000, ge=1)
    """Sample budget of the run."""
    n_mix: int | None = Field(None, ge=1)
    """Guided: samples until p_partial reaches 1 (None: steps / 2)."""
    schedule: ScheduleSettings = ScheduleSettings()
    """Guided: the shape of p_partial over the mixing phase."""
    guided_mode: GuidedMode = "act"
    """On-policy guided: act on the drawn view, or act full and make the batch's share of partial samples exact
    before the update (relabel, the paper's Algorithm 1)."""
    actors: int = Field(2, ge=0)
    """Actor processes (0: only external actors, e.g. a robot, attach)."""
    learners: int = Field(1, ge=1, le=64)
    """Data-parallel learner processes (torch.distributed: gloo on CPU, NCCL on CUDA): actor-i's chunks go to rank
    i % learners, each rank takes steps / learners of the budget and its share of every batch, and the ranks
    average their gradients every step (docs/scaling.md). Above 1: ppo or sac, steps a multiple of learners."""
    envs_per_actor: int = Field(4, ge=1)
    """Environments each actor steps together."""
    history_length: int = Field(4, ge=1)
    """Frames in the policy input (recurrent algorithms read one)."""
    chunk_rows: int = Field(64, ge=1)
    """New rows after which an actor sends a chunk."""
    seed: int = Field(0, ge=0)
    """The run's seed: the learner's networks and, with each actor's index, its environments and actions."""
    torch_threads: int = Field(1, ge=1)
    """Torch threads per process."""
    warm_start: bool = True
    """A local launch forks the learner and actors from one warm interpreter that has imported torch once (a
    forkserver, where the platform has one); False: each starts an interpreter of its own."""
    ppo: PPOConfig = PPOConfig()
    """PPO's settings (algo: ppo)."""
    ppo_lstm: PPOLSTMConfig = PPOLSTMConfig()
    """PPO-LSTM's settings (algo: ppo-lstm)."""
    copos: COPOSConfig = COPOSConfig()
    """COPOS's settings (algo: copos)."""
    trpo: TRPOConfig = TRPOConfig()
    """TRPO's settings (algo: trpo)."""
    sac: SACConfig = SACConfig()
    """SAC's settings (algo: sac)."""
    distill: DistillConfig = DistillConfig()
    """Teacher-student distillation's settings (algo: distill)."""
    plugin_sections: dict[str, dict[str, Any]] = {}
    """The settings of plugin algorithms, by section (given at the top level like a built-in's section)."""
    max_policy_lag: int | None = Field(None, ge=0)
    """Versions a sample's acting policy may be behind the learner's; older samples are dropped (reason
    policy_lag). None: 0 on-policy (a batch is of one version), no limit for SAC (the replay is off-policy by
    design). Above 0 only for PPO, PPO-LSTM (their ratio uses the acting log-probabilities) and SAC."""
    bus: BusSettings = BusSettings()
    """The Zenoh session every process opens."""
    api: ApiSettings = ApiSettings()
    """The status/control API (docs/api.md)."""
    mixing_interval_s: float = Field(0.5, gt=0)
    """The scheduler's steady broadcast period."""
    stats_interval_s: float = Field(1.0, gt=0)
    """How often every process publishes Stats."""
    checkpoint_every: int = Field(10, ge=1)
    """Learner iterations between checkpoints."""
    checkpoint_interval_s: float = Field(60.0, gt=0)
    """Or this long, whichever comes first (checked between iterations too); the learner also checkpoints at
    start and when it stops."""
    log: list[LoggerName] = Field(default_factory=default_loggers, min_length=1)
    """Where each iteration's metrics go: jsonl (metrics.jsonl), csv (metrics.csv), tensorboard (event files
    under RUN_DIR/tensorboard), wandb (Weights & Biases, online or offline as $WANDB_MODE says; the wandb
    extra). Default: jsonl and csv, and tensorboard where its package is installed."""

    @model_validator(mode="before")
    @classmethod
    def _plugins_and_moved_fields(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        moved = [f"{old} -> {new}" for old, new in MOVED_FIELDS.items() if old in data]
        if moved:
            raise ValueError(f"fields moved on 2026-12-21: {', '.join(moved)}")
        plugins = data.get("plugins") or []
        if isinstance(plugins, list) and all(isinstance(p, str) for p in plugins):
            registry.load_plugins(plugins)
        data = with_presets(data)
        plugged = {registry.get(name).section: registry.get(name) for name in registry.names()
                   if name not in registry.builtin_names() and registry.get(name).section not in cls.model_fields}
        held = data.get("plugin_sections") or {}
        given = {**held, **{section: data[section] for section in plugged if section in data}} if isinstance(
            held, dict) else {}
        if not given:
            return data
        sections = {section: _resolved_section(section, plugged[section].config, value) if section in plugged else value
                    for section, value in given.items()}
        rest = {k: v for k, v in data.items() if k not in given}
        return {**rest, "plugin_sections": sections}

    @model_validator(mode="after")
    def _check(self) -> RunConfig:
        if self.n_mix is not None and self.obs != "guided":
            raise ValueError("n_mix only applies with obs: guided")
        if self.algo not in registry.names():
            raise ValueError(f"algo: unknown algorithm {self.algo!r}; known: {', '.join(registry.names())}")
        try:
            _ = self.algo_settings
        except ValidationError as error:
            raise ValueError(f"{self.algorithm.section}: {format_validation_error(error)}") from error
        violations = self.algorithm.violations(self.facts(discrete=None))
        if violations:
            raise ValueError("; ".join(violations))
        if self.learners > 1:
            self._check_group()
        try:
            self.make_schedule()
        except ValueError as error:
            raise ValueError(f"schedule: {error}") from error
        try:
            self.make_task()
        except (ValueError, TypeError) as error:
            raise ValueError(f"task {self.task!r}: {error}") from error
        return self

    def _check_group(self) -> None:
        """A learner group splits the budget and each batch evenly among its ranks (pogrl.learner.sharding)."""
        n = self.learners
        if not self.algorithm.data_parallel:
            raise ValueError(f"learners must be 1 for {self.algo}: it does not run as a data-parallel learner group "
                             "(ppo and sac do)")
        if self.steps % n:
            raise ValueError(f"learners {n}: steps ({self.steps}) must be a multiple of learners")
        if getattr(self.algo_settings, "obs_norm", False):
            raise ValueError(f"learners {n}: {self.algorithm.section}.obs_norm is not supported (each rank would keep "
                             "its own input statistics)")
        try:
            shard_section(self.algo_settings, self.algorithm.family, n)
        except (ValueError, TypeError) as error:
            raise ValueError(f"learners {n}: {self.algorithm.section} cannot be split among the ranks: "
                             f"{error}") from None

    @property
    def algorithm(self) -> registry.AlgorithmBuilder:
        """The run's algorithm, from the registry."""
        return registry.get(self.algo)

    @property
    def algo_settings(self) -> Any:
        """The run's algorithm's section, validated by its config model."""
        section = self.algorithm.section
        if section in type(self).model_fields:
            return getattr(self, section)
        return TypeAdapter(self.algorithm.config).validate_python(self.plugin_sections.get(section, {}))

    def facts(self, discrete: bool | None) -> registry.RunFacts:
        """What the algorithm's constraints check (`discrete`: the task's actions, None before its env is built)."""
        return registry.RunFacts(discrete=discrete, obs=self.obs, max_policy_lag=self.max_policy_lag,
                                 learners=self.learners)

    @property
    def off_policy(self) -> bool:
        return self.algorithm.family == "off-policy"

    @property
    def replay_checkpoint_every(self) -> int:
        """Off-policy: iterations between replay checkpoints (0: not saved, and always 0 on-policy)."""
        return int(getattr(self.algo_settings, "replay_checkpoint_every", 0)) if self.off_policy else 0

    @property
    def policy_lag_limit(self) -> int | None:
        """The learner's `max_policy_lag`, with the algorithm's default where unset."""
        if self.max_policy_lag is not None:
            return self.max_policy_lag
        return None if self.off_policy else 0

    @property
    def batch_steps_per_version(self) -> int | None:
        """What one actor may step per policy version: the on-policy batch when no policy lag is allowed
        (None: no per-version limit, as off-policy or with `max_policy_lag` above 0)."""
        if self.off_policy or self.policy_lag_limit != 0:
            return None
        return self.algorithm.batch_steps(self.algo_settings)

    @property
    def recurrent(self) -> bool:
        return self.algorithm.recurrent

    @property
    def policy_history_length(self) -> int:
        """Frames in the policy input: the configured history, or one frame for an LSTM policy."""
        return 1 if self.recurrent else self.history_length

    def make_schedule(self) -> Schedule:
        s = self.schedule
        return make_schedule(self.obs, self.steps, self.n_mix, s.kind, s.levels, s.rate, s.table)

    def acting_p_partial(self, p_partial: float) -> float:
        """The share of steps an actor acts on the partial view: the schedule's, except in relabel mode,
        which acts on full views while the learner relabels the batch (the paper's Algorithm 1) and on
        partial views once mixing is over, so the second half of a run is evaluated on partial views."""
        if self.obs == "guided" and self.guided_mode == "relabel":
            return 1.0 if p_partial >= 1.0 else 0.0
        return p_partial

    def rescheduled(self, args: dict[str, Any]) -> Schedule:
        """The schedule a `set_schedule` command asks for: `schedule` linear (guided), full (p = 0) or
        partial (p = 1), and/or a new `n_mix` for the run's own schedule shape."""
        kind = args.get("schedule")
        n_mix = args.get("n_mix")
        if kind not in (None, "linear", "full", "partial") or (n_mix is not None and not isinstance(n_mix, int)):
            raise ValueError(f"set_schedule takes schedule linear|full|partial and an integer n_mix, got {args}")
        if kind in ("full", "partial"):
            return make_schedule(kind, self.steps)
        s = self.schedule
        return make_schedule("guided", self.steps, n_mix or self.n_mix, "linear" if kind else s.kind, s.levels,
                             s.rate, s.table)

    @property
    def observation_tables(self) -> list[dict[str, Any]] | None:
        """The observation spec as plain tables, as a run config writes it (for a process that rebuilds it)."""
        return None if self.observation is None else [stage.model_dump(mode="json") for stage in self.observation]

    def make_task(self) -> Task:
        """The run's task, with its observation spec and options applied."""
        observation = None if self.observation is None else ObservationSpec(stages=self.observation)
        return make_task(self.task, self.mask, observation=observation, **self.task_options)


def _resolved_section(section: str, model: type, value: Any) -> Any:
    """A plugin's section with every default written out; ValueError naming the section and field."""
    holder = _section_holder(model)
    try:
        return holder.model_validate({"section": value}).model_dump(mode="json")["section"]
    except ValidationError as error:
        raise ValueError(format_validation_error(error).replace("invalid config: section", section)) from None


@functools.cache
def _section_holder(model: type) -> type[BaseModel]:
    """A model with one field of `model`, validated as RunConfig validates a built-in section."""
    return create_model("Section", __config__=ConfigDict(extra="forbid"), section=(model, ...))


class ConfigError(ValueError):
    """A config that cannot be used; the message names the offending field."""


def format_validation_error(error: ValidationError) -> str:
    lines = []
    for item in error.errors():
        where = ".".join(str(part) for part in item["loc"]) or "(top level)"
        lines.append(f"{where}: {item['msg']}")
    return "invalid config: " + "; ".join(lines)


@functools.cache
def run_config_schema() -> dict[str, Any]:
    """RunConfig's JSON Schema, with every field's description and default (do not change the returned dict)."""
    return RunConfig.model_json_schema()


def build_config(base: dict[str, Any] | None = None, sets: Sequence[str] = (), **overrides: Any) -> RunConfig:
    """A RunConfig from a dict (e.g. a YAML file), then the `--set FIELD=VALUE` items in `sets`, then the CLI
    flags in `overrides` (None means unset): a flag wins over --set, --set over the dict; the task's presets
    fill in only what none of them sets."""
    try:
        data = apply_assignments(base or {}, [parse_assignment(item) for item in sets], run_config_schema())
    except OverrideError as error:
        raise ConfigError(str(error)) from error
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        config = RunConfig.model_validate(data)
    except ValidationError as error:
        raise ConfigError(format_validation_error(error)) from error
    try:
        return resolved(config)
    except ValueError as error:  # a run-dependent field that cannot be filled in (distill: an unreadable teacher)
        raise ConfigError(f"invalid config: {error}") from error


def resolved(config: RunConfig) -> RunConfig:
    """`config` with its algorithm's run-dependent defaults filled in (COPOS: total_steps), as config.yaml holds it."""
    builder, section = config.algorithm, config.algo_settings
    new = builder.resolve(section, config.steps)
    if new == section:
        return config
    if builder.section in type(config).model_fields:
        return config.model_copy(update={builder.section: new})
    dumped = TypeAdapter(builder.config).dump_python(new, mode="json")
    return config.model_copy(update={"plugin_sections": {**config.plugin_sections, builder.section: dumped}})


def load_config(path: Path | None, sets: Sequence[str] = (), **overrides: Any) -> RunConfig:
    """The config in the YAML file `path` (None: the defaults) with `sets` and `overrides` as in build_config;
    ConfigError naming the path or the field."""
    base: dict[str, Any] = {}
    if path is not None:
        loaded = read_yaml(path)
        if loaded is not None and not isinstance(loaded, dict):
            raise ConfigError(f"invalid config: {path} must hold a mapping at the top level")
        base = loaded or {}
    return build_config(base, sets, **overrides)


def read_yaml(path: Path) -> Any:
    """The YAML document in `path`; ConfigError (one line naming the path) when it cannot be read or parsed."""
    try:
        return yaml.safe_load(path.read_text())
    except OSError as error:
        raise ConfigError(f"invalid config: cannot read {path}: {error.strerror or error}") from error
    except UnicodeDecodeError as error:
        raise ConfigError(f"invalid config: {path} is not a text file ({error.reason})") from error
    except yaml.YAMLError as error:
        raise ConfigError(f"invalid config: {path} is not valid YAML ({_yaml_problem(error)})") from error


def _yaml_problem(error: yaml.YAMLError) -> str:
    if isinstance(error, yaml.MarkedYAMLError) and error.problem_mark is not None:
        mark = error.problem_mark
        return f"{error.problem} at line {mark.line + 1}, column {mark.column + 1}"
    return str(error).splitlines()[0] if str(error) else type(error).__name__


def dump_config(config: RunConfig, path: Path) -> None:
    path.write_text(yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False))
