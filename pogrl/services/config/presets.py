"""Named config fragments, filled in where a run config is silent, and listed in its config.yaml.

Two kinds:
- a task's: RockSample's boards run fastest as one actor process stepping 32 boards at once
  (`benchmarks/`: the learner and that actor then take one core each on a 2-core machine; more actor
  processes only compete with the learner);
- an algorithm's for some tasks, declared by its builder (pogrl.learner.registry), named
  `<algo>/<name>`: as the paper's supplementary table, COPOS and TRPO take batches of 2000 steps on
  the MuJoCo tasks (5000 elsewhere, their default). On the MuJoCo tasks COPOS also takes the lab's
  Gaussian entropy schedule (`entropy_exact_continuous`: the entropy falls by exactly 2 H_init /
  iterations per update), which is what brings its masked-MuJoCo returns to the paper's
  (docs/results/log/2026-12-17.md); elsewhere the bound stays an inequality, which is also safe for
  short runs, where the exact schedule asks for more entropy drop per update than the KL bound allows.

COPOS keeps the paper's table bounds everywhere (KL and discrete entropy 0.01): the lab's RockSample
script used 0.005, which makes more seeds find rock sampling, but as much on the partial view alone
as with guidance (docs/results/log/2026-12-17.md), so it is a choice to make with
`copos: {kl: 0.005, entropy_bound_discrete: 0.005}`, not a preset.

A field the user sets always wins. `presets: []` turns them all off; a list names exactly the ones to apply.
"""

from __future__ import annotations

from typing import Any

from pogrl.actor.tasks.mujoco import MASKED_MUJOCO
from pogrl.learner import registry
from pogrl.learner.registry import Preset
from pogrl.learner.trust_region.builder import MASKED_MUJOCO_GROUP
from pogrl.services.config.docs import PresetRow

TASK_GROUPS: dict[str, frozenset[str]] = {
    MASKED_MUJOCO_GROUP: frozenset(MASKED_MUJOCO),
    "rocksample": frozenset({"rocksample-4-4", "rocksample-5-7"}),
}

RUN_PRESETS: dict[str, Preset] = {  # fields of the run config itself
    "rocksample-throughput": Preset(tasks=frozenset({"rocksample"}), fields={"actors": 1, "envs_per_actor": 32},
                                    why="one actor process stepping 32 boards: the fastest on 2 cores"),
}


def _applies(preset: Preset, task: str) -> bool:
    return any(task == name or task in TASK_GROUPS.get(name, frozenset()) for name in preset.tasks)


def all_presets(algo: str) -> dict[str, tuple[str | None, Preset]]:
    """Every preset a run of `algo` can name: name -> (the section it fills, None for the top level; the preset)."""
    builder = registry.get(algo)
    named: dict[str, tuple[str | None, Preset]] = {name: (None, preset) for name, preset in RUN_PRESETS.items()}
    named.update({f"{algo}/{name}": (builder.section, preset) for name, preset in builder.presets.items()})
    return named


def task_presets(task: str, algo: str) -> list[str]:
    """The presets that apply to `task` with `algo`, by name."""
    return [name for name, (_, preset) in all_presets(algo).items() if _applies(preset, task)]


def with_presets(data: dict[str, Any]) -> dict[str, Any]:
    """`data` with the fields of its presets added where it does not set them, and `presets` resolved to the
    names applied; ValueError naming an unknown preset or algorithm. A section given as an object rather than
    a mapping is left alone."""
    algo = str(data.get("algo", "ppo"))
    if algo not in registry.names():
        return data  # the config's own validation names the algorithm
    known = all_presets(algo)
    names = data.get("presets")
    if names is None:
        names = task_presets(str(data.get("task", "cartpole")), algo)
    if not isinstance(names, list) or not all(isinstance(name, str) for name in names):
        return data  # the config's own validation says what `presets` must be
    unknown = [name for name in names if name not in known]
    if unknown:
        raise ValueError(f"presets: unknown {', '.join(map(repr, unknown))}; a run of {algo} knows "
                         f"{', '.join(sorted(known))}")
    merged = {**data, "presets": list(names)}
    for name in names:
        section, preset = known[name]
        if section is None:
            for field, value in preset.fields.items():
                merged.setdefault(field, value)
            continue
        given = merged.get(section)
        if given is None:
            merged[section] = dict(preset.fields)
        elif isinstance(given, dict):
            merged[section] = {**preset.fields, **given}
    return merged


def preset_rows() -> list[PresetRow]:
    """Every preset of the built-in algorithms and the tasks, for docs/configuration.md."""
    rows = []
    for algo in ["", *registry.builtin_names()]:
        named = RUN_PRESETS.items() if not algo else [(f"{algo}/{n}", p) for n, p in registry.get(algo).presets.items()]
        for name, preset in named:
            tasks = tuple(sorted(t for group in preset.tasks for t in TASK_GROUPS.get(group, {group})))
            rows.append(PresetRow(name, registry.get(algo).section if algo else None, tasks, preset.fields,
                                  preset.why))
    return rows
