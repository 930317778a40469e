"""Grid expansion: every cell (task x algo x obs x seed x override) as a validated RunConfig."""

from __future__ import annotations

import copy
import fnmatch
import hashlib
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import Any

from pogrl.experiments.schema import GridConfig, GridError, Override, matches
from pogrl.scheduler import default_n_mix
from pogrl.services.config.settings import ConfigError, RunConfig, build_config

CELLS_FILE = "cells.json"  # the expanded grid, written into the experiment directory
GRID_FILE = "grid.yaml"  # the grid config as given


def deep_merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    """`top` over `base`; mappings merge key by key, anything else is replaced."""
    merged = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


@dataclass(frozen=True)
class Cell:
    """One run of the grid."""

    task: str
    algo: str
    obs: str
    seed: int
    override: str | None
    config: RunConfig

    @property
    def method(self) -> str:
        """The method directory: algo-obs[-override]."""
        return f"{self.algo}-{self.obs}" + (f"-{self.override}" if self.override else "")

    @property
    def path(self) -> Path:
        """Deterministic run directory, relative to the experiment directory."""
        return Path(self.task) / self.method / f"seed-{self.seed}"

    @property
    def cell_id(self) -> str:
        return self.path.as_posix()

    def record(self) -> dict[str, Any]:
        """What the report needs to know about a cell without loading its config."""
        return {"path": self.cell_id, "task": self.task, "algo": self.algo, "obs": self.obs, "seed": self.seed,
                "override": self.override, "method": self.method, "steps": self.config.steps,
                "n_mix": n_mix_samples(self.config)}


def n_mix_samples(config: RunConfig) -> int | None:
    """Samples until p_partial reaches 1 for a guided run (None otherwise); the default is half the budget."""
    if config.obs != "guided":
        return None
    return config.n_mix if config.n_mix is not None else default_n_mix(config.steps)


def run_id(grid: str, task: str, method: str, seed: int) -> str:
    """A run id naming the cell in RunConfig's alphabet and 64 characters. Characters outside it (the
    colon of `gym:Pendulum-v1`) become '-'; a changed or too long name gets a hash of the original, so
    two cells never share an id."""
    text = f"{grid}.{task}.{method}.s{seed}"
    safe = re.sub(r"[^A-Za-z0-9_.\-]", "-", text)
    if safe == text and len(text) <= 64:
        return text
    digest = hashlib.sha1(text.encode()).hexdigest()[:10]
    return f"{safe[:53]}.{digest}"


def _cell_data(
    grid: GridConfig, task: str, algo: str, obs: str, seed: int, override: Override | None
) -> dict[str, Any]:
    data = deep_merge(grid.base, grid.task_overrides.get(task, {}))
    data = deep_merge(data, grid.algo_overrides.get(algo, {}))
    data.update(task=task, algo=algo, obs=obs, seed=seed)
    if obs != "guided":
        data.pop("n_mix", None)  # a base n_mix is meant for the guided cells
    if override is not None:
        data = deep_merge(data, override.config)
        if override.n_mix_fraction is not None:
            steps = int(data.get("steps", RunConfig.model_fields["steps"].default))
            data["n_mix"] = max(1, round(override.n_mix_fraction * steps))
    method = f"{algo}-{obs}" + (f"-{override.name}" if override else "")
    data.setdefault("run_id", run_id(grid.name, task, method, seed))
    return data


def expand(grid: GridConfig, check: bool = True) -> list[Cell]:
    """Every cell of the grid, each config validated; GridError names the first bad cell and field.

    `check` also builds each distinct task once and checks it fits the algorithm (e.g. SAC needs
    continuous actions), as `pogrl train` does before it starts anything.
    """
    cells: list[Cell] = []
    variants: list[Override | None] = list(grid.overrides) or [None]
    checked: set[str] = set()
    cells_in_order = product(grid.axes.seed_list, grid.axes.tasks, grid.axes.algos, grid.axes.obs, variants)
    for seed, task, algo, obs, variant in cells_in_order:  # seed-major: a grid cut short has whole seeds
        values = {"task": task, "algo": algo, "obs": obs, "seed": seed}
        if any(matches(rule, values) for rule in grid.exclude):
            continue
        if variant is not None and not variant.applies(values):
            continue
        data = _cell_data(grid, task, algo, obs, seed, variant)
        name = f"{task}/{algo}-{obs}" + (f"-{variant.name}" if variant else "") + f"/seed-{seed}"
        try:
            config = build_config(data)
        except ConfigError as error:
            raise GridError(f"cell {name}: {error}") from error
        cell = Cell(task, algo, obs, seed, variant.name if variant else None, config)
        if check:
            _check_task(cell, checked)
        cells.append(cell)
    if not cells:
        raise GridError(f"grid {grid.name!r} has no cells (everything excluded?)")
    return cells


def select(cells: Sequence[Cell], patterns: Sequence[str]) -> list[Cell]:
    """The cells whose id (`task/method/seed-N`) matches any of the shell patterns, in grid order
    (all of them when there are none). A pattern that matches no cell is a GridError: a typo would
    otherwise run nothing and look done."""
    if not patterns:
        return list(cells)
    unmatched = [p for p in patterns if not any(fnmatch.fnmatchcase(c.cell_id, p) for c in cells)]
    if unmatched:
        raise GridError(f"--only {unmatched[0]!r} matches no cell; cell ids look like {cells[0].cell_id}")
    return [c for c in cells if any(fnmatch.fnmatchcase(c.cell_id, p) for p in patterns)]


def _check_task(cell: Cell, checked: set[str]) -> None:
    from pogrl.services.runtime.launcher import RunFailedError, check_task

    key = json.dumps({k: v for k, v in cell.config.model_dump(mode="json").items()
                      if k in ("task", "mask", "observation", "task_options", "algo", "history_length")},
                     sort_keys=True)
    if key in checked:
        return
    try:
        check_task(cell.config)
    except RunFailedError as error:
        raise GridError(f"cell {cell.cell_id}: {error}") from error
    checked.add(key)
