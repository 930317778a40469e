"""Sample efficiency against Stable-Baselines3: the same algorithm, settings and wrapped env, at N seeds.

Per task and seed, one after the other: pogrl's run on threads in a process of its own (the same
services as `pogrl train`, over the in-memory bus: placement changes no sample), then SB3's PPO or SAC
in a process of its own, one torch thread, a DummyVecEnv of as many environments as pogrl's actors step
together. Both get pogrl's own `make_env` (the mask, the partial view, the 4-frame history) and the
settings of pogrl's resolved run config, presets included (SB3's arguments are derived from it:
benchmarks/peers_sb3.py). The metric is the mean undiscounted return of the last 40 episodes of
training, at the same budget; per task: each side's mean +- standard error over the seeds, and the
paired difference (pogrl - SB3, seed by seed) with its standard error and their ratio (a t statistic).

Tasks: SAC on Pendulum without its angular velocity (20k), on the masked Hopper (100k), on
LunarLanderContinuous without its velocities (100k); PPO on CartPole without its velocities (100k) and
on the masked Hopper (1M).

    python benchmarks/bench_sample_efficiency.py [--tasks pendulum-sac,...] [--seeds 5] [--write-docs]
    python benchmarks/bench_sample_efficiency.py --tasks pendulum-sac --seeds 1 --steps 512 --tiny  # smoke
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

DOC = Path(__file__).resolve().parent.parent / "docs" / "results" / "sample-efficiency.md"


@dataclass(frozen=True)
class Case:
    """One comparison: a task, its mask, the algorithm and the budget."""

    name: str
    task: str
    mask: str | None
    algo: str
    steps: int


CASES: dict[str, Case] = {case.name: case for case in (
    Case("pendulum-sac", "gym:Pendulum-v1", "2", "sac", 20_000),
    Case("hopper-sac", "hopper", None, "sac", 100_000),
    Case("lunarlander-sac", "gym:LunarLanderContinuous-v3", "2,3", "sac", 100_000),
    Case("cartpole-ppo", "cartpole", "1,3", "ppo", 100_000),
    Case("hopper-ppo", "hopper", None, "ppo", 1_000_000),
)}


@dataclass(frozen=True)
class Estimate:
    """Mean and standard error over seeds (None with one seed)."""

    mean: float
    se: float | None

    def __str__(self) -> str:
        return f"{self.mean:.1f}" + ("" if self.se is None else f" +- {self.se:.1f}")


def estimate(values: list[float]) -> Estimate | None:
    """None for no values."""
    n = len(values)
    if n == 0:
        return None
    mean = sum(values) / n
    if n < 2:
        return Estimate(mean, None)
    return Estimate(mean, math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1) / n))


def run_config(case: Case, steps: int, seed: int, tiny: bool) -> Any:
    """pogrl's resolved run config for the case: the defaults and presets a user gets, the partial view."""
    from bench_end_to_end import TINY_FIELDS

    from pogrl.services.config.settings import build_config

    data: dict[str, Any] = {"run_id": f"sample-efficiency-{case.name}-{seed}", "task": case.task, "algo": case.algo,
                            "obs": "partial", "steps": steps, "seed": seed, "log": ["jsonl"]}
    if case.mask is not None:
        data["mask"] = case.mask
    if tiny:
        data[case.algo] = dict(TINY_FIELDS[case.algo])
    return build_config(data)


def train_pogrl(config: Any, run_dir: Path) -> dict[str, Any]:
    """pogrl's run of `config` on threads (a spawned child's entry point): its summary."""
    from pogrl.services.runtime.launcher import train_in_process

    return train_in_process(config, run_dir)


def run_pair(case: Case, steps: int, seed: int, tiny: bool, out: Path) -> tuple[float | None, float | None]:
    """(pogrl's, SB3's) return_last40 of one seed; None for a side that finished no episode."""
    import peers_sb3

    config = run_config(case, steps, seed, tiny)
    summary, _ = peers_sb3.in_own_session(train_pogrl, config, out / case.name / f"pogrl-{seed}")
    run = peers_sb3.MatchedRun(task=config.task, mask=config.mask, view="partial", history=config.history_length,
                               envs=config.actors * config.envs_per_actor, settings=config.algo_settings,
                               steps=config.steps, seed=seed)
    record, _ = peers_sb3.in_own_session(peers_sb3.train_matched, run)
    return summary.get("return_last40"), record["return_last40"]


@dataclass(frozen=True)
class Result:
    case: Case
    steps: int
    seeds: int
    pogrl: Estimate | None  # None: no seed finished an episode
    sb3: Estimate | None
    difference: Estimate | None  # over the seeds where both sides finished one

    @property
    def t_ratio(self) -> float | None:
        if self.difference is None or not self.difference.se:
            return None
        return self.difference.mean / self.difference.se

    def _cells(self) -> list[str]:
        t = self.t_ratio
        return [str(e) if e is not None else "-" for e in (self.pogrl, self.sb3, self.difference)] + [
            "-" if t is None else f"{t:.2f}"]

    def line(self) -> str:
        ours, theirs, difference, t = self._cells()
        return (f"{self.case.name}: pogrl {ours} vs SB3 {theirs}; paired difference {difference} "
                f"(t ratio {t}; {self.seeds} seeds, {self.steps:,} steps)")

    def row(self) -> str:
        c = self.case
        task = f"{c.task}{f' --mask {c.mask}' if c.mask else ''}"
        return " | ".join([f"| {c.name}", f"{c.algo.upper()} on {task}", f"{self.steps:,}", str(self.seeds),
                           *self._cells()]) + " |"


def compare(case: Case, steps: int, seeds: int, tiny: bool, out: Path) -> Result:
    pairs = [run_pair(case, steps, seed, tiny, out) for seed in range(seeds)]
    for seed, pair in enumerate(pairs):
        ours, theirs = ("-" if v is None else f"{v:.1f}" for v in pair)
        unfinished = " (-: no episode finished)" if None in pair else ""
        print(f"  {case.name} seed {seed}: pogrl {ours}, SB3 {theirs}{unfinished}", flush=True)
    return Result(case, steps, seeds, estimate([p for p, _ in pairs if p is not None]),
                  estimate([s for _, s in pairs if s is not None]),
                  estimate([p - s for p, s in pairs if p is not None and s is not None]))


HEADER = """# Sample efficiency against Stable-Baselines3

Written by `benchmarks/bench_sample_efficiency.py --write-docs`: pogrl and SB3 with the same algorithm,
hyper-parameters (pogrl's resolved run config, presets included; SB3's arguments derived from it) and
wrapped env (pogrl's `make_env`: the mask, the partial view, a 4-frame history), at the same budget.
Return: the mean undiscounted return of the last 40 training episodes, mean +- standard error over the
seeds; the paired difference is pogrl - SB3 seed by seed, and the t ratio is that difference over its
standard error. A row is replaced when its task is run again.

| task | algorithm and env | steps | seeds | pogrl | SB3 | pogrl - SB3 (paired) | t ratio |
|---|---|---|---|---|---|---|---|
"""


def write_docs(results: list[Result], command: str) -> None:
    """The table with the rows of the tasks run replaced (or added), and the command and date below it."""
    old = DOC.read_text().splitlines() if DOC.exists() else []
    rows = [line for line in old if line.startswith("| ") and not line.startswith("| task |")]
    notes = [line for line in old if line.startswith("- ")]
    mine = {r.case.name: r.row() for r in results}
    kept = [row for row in rows if row.split(" | ")[0][2:] not in mine]
    note = f"- {datetime.date.today().isoformat()}: `{command}`"
    DOC.parent.mkdir(parents=True, exist_ok=True)
    DOC.write_text(HEADER + "\n".join([*kept, *mine.values()]) + "\n\nRuns:\n\n" + "\n".join([*notes, note]) + "\n")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)}")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1, each on both sides")
    parser.add_argument("--steps", type=int, default=None, help="one budget for every task (smoke runs)")
    parser.add_argument("--tiny", action="store_true", help="tiny batches and networks on both sides (smoke runs)")
    parser.add_argument("--write-docs", action="store_true", help=f"write the rows into {DOC.name}")
    args = parser.parse_args(argv)
    unknown = [name for name in args.tasks.split(",") if name not in CASES]
    if unknown:
        parser.error(f"unknown task {unknown[0]!r}; one of {', '.join(CASES)}")
    if args.seeds < 1 or (args.steps is not None and args.steps < 1):
        parser.error("--seeds and --steps must be at least 1")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    results = []
    with tempfile.TemporaryDirectory(prefix="pogrl-sample-efficiency-") as tmp:
        for name in args.tasks.split(","):
            case = CASES[name]
            steps = args.steps or case.steps
            print(f"{name}: {case.algo.upper()} on {case.task}{f' --mask {case.mask}' if case.mask else ''}, "
                  f"{steps:,} steps, {args.seeds} seeds", flush=True)
            results.append(compare(case, steps, args.seeds, args.tiny, Path(tmp)))
            print("  " + results[-1].line(), flush=True)
    ratios = [r.t_ratio for r in results if r.t_ratio is not None]
    print("worst paired t ratio (pogrl - SB3 over its s.e.): " + (f"{min(ratios):.2f}" if ratios else "- (one seed)"))
    if args.write_docs:
        flags = [f"--tasks {args.tasks}", f"--seeds {args.seeds}"] + ([f"--steps {args.steps}"] if args.steps else [])
        write_docs(results, " ".join(["python benchmarks/bench_sample_efficiency.py", *flags,
                                      *(["--tiny"] if args.tiny else [])]))


if __name__ == "__main__":
    main()
