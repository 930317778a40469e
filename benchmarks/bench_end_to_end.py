"""End to end against Stable-Baselines3: wall time to the same budget and the final returns, in one run.

Per task, one after the other on this machine:

- pogrl: `pogrl train` as a user runs it (the embedded default: a router, the scheduler, the learner and the
  preset's actor processes over Zenoh on loopback; `--no-api`), its wall time from the command's launch to
  its exit;
- SB3: PPO or SAC in one process of its own session (as each pogrl process is), one torch thread, SB3's
  DummyVecEnv of as many environments as pogrl's actors step together, its wall time from the spawn to the
  end of learn() (interpreter start and imports included, as on the pogrl side).

Both sides get pogrl's own `make_env` (the same mask, the partial view, the same 4-frame history) and the
settings of pogrl's resolved run config (SB3's arguments are derived from it: benchmarks/peers_sb3.py), so
they do equal work: the same samples per update, minibatch, epochs, learning rate and networks (PPO); the
same gradient steps per sample, batch, replay and networks (SAC). The returns are the same metric on both
sides: the mean undiscounted return of the last 40 episodes of training.

Tasks: PPO on CartPole without its velocities (`--mask 1,3`, 100k steps), PPO on the masked Hopper (1M;
200k with `--quick`), SAC on Pendulum without its angular velocity (`--mask 2`, 20k). Goals: pogrl at
most 0.7 of SB3's wall time on each, at most 0.5 on Hopper. Where pogrl's time goes comes from its
summary.json (time to the first sample and update) and the learner's per-iteration timers (metrics.jsonl).
Each side's load average at its end is printed too: on a loaded machine the kernel's autogroups share CPU
per session, so pogrl's processes (a session each) get more of it than SB3's one, and the sides run one
after the other under whatever load comes and goes: quote ratios measured on a quiet machine. Last line:
the worst ratio over its goal.

    python benchmarks/bench_end_to_end.py [--tasks cartpole,hopper,pendulum] [--quick] [--write-docs]
    python benchmarks/bench_end_to_end.py --tasks cartpole --steps 1024 --tiny     # the smoke test's run
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

TINY_FIELDS: dict[str, dict[str, Any]] = {  # --tiny: batches and networks small enough for a smoke run
    "ppo": {"batch_steps": 256, "minibatches": 4, "epochs": 2, "hidden": [16, 16]},
    "sac": {"learning_starts": 128, "batch_size": 32, "buffer_size": 10_000, "hidden": [32, 32],
            "iteration_updates": 100},
}


@dataclass(frozen=True)
class Case:
    """One comparison: a task, its mask, the algorithm, its budget and the goal for pogrl's wall-time ratio."""

    name: str
    task: str
    mask: str | None
    algo: str
    steps: int
    quick_steps: int
    goal: float


CASES: dict[str, Case] = {case.name: case for case in (
    Case("cartpole", "cartpole", "1,3", "ppo", 100_000, 100_000, 0.7),
    Case("hopper", "hopper", None, "ppo", 1_000_000, 200_000, 0.5),
    Case("pendulum", "gym:Pendulum-v1", "2", "sac", 20_000, 20_000, 0.7),
)}


@dataclass(frozen=True)
class Side:
    """One side's result: wall seconds, the return metric and what it ran with."""

    wall_s: float
    return_last40: float | None
    episodes: int
    detail: dict[str, Any]
    load: float = 0.0  # the load average when it ended


def measured(run: Callable[[], Side]) -> Side:
    """`run()` with the load average at its end."""
    return replace(run(), load=os.getloadavg()[0])


def run_config(case: Case, steps: int, seed: int, tiny: bool) -> Any:
    """pogrl's resolved run config for the case: the defaults and presets a user gets, the partial view."""
    from pogrl.services.config.settings import build_config

    data: dict[str, Any] = {"run_id": f"bench-{case.name}", "task": case.task, "algo": case.algo, "obs": "partial",
                            "steps": steps, "seed": seed}
    if case.mask is not None:
        data["mask"] = case.mask
    if tiny:
        data[case.algo] = dict(TINY_FIELDS[case.algo])
    return build_config(data)


def run_pogrl(config: Any, out: Path) -> Side:
    """`pogrl train --config` in its own session, timed from the launch to the exit."""
    from pogrl.services.config.settings import dump_config

    out.mkdir(parents=True)
    config_path, run_dir = out / "config.yaml", out / "run"
    dump_config(config, config_path)
    command = [sys.executable, "-m", "pogrl.cli.main", "train", "--config", str(config_path), "--run-dir",
               str(run_dir), "--no-api", "--no-progress"]
    with (out / "train.log").open("w") as log:
        started = time.monotonic()
        code = subprocess.run(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True).returncode
        wall = time.monotonic() - started
    if code != 0:
        tail = (out / "train.log").read_text()[-3000:]
        raise RuntimeError(f"pogrl train exited with code {code}:\n{tail}")
    summary = json.loads((run_dir / "summary.json").read_text())
    records = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines() if line.strip()]
    detail = {"summary": summary, "records": records}
    return Side(wall, summary.get("return_last40"), int(summary.get("episodes") or 0), detail)


def run_sb3(case: Case, config: Any) -> Side:
    import peers_sb3

    envs = config.actors * config.envs_per_actor
    run = peers_sb3.MatchedRun(task=config.task, mask=config.mask, view="partial", history=config.history_length,
                               envs=envs, settings=config.algo_settings, steps=config.steps,
                               seed=config.seed)
    record, wall = peers_sb3.in_own_session(peers_sb3.train_matched, run)
    return Side(wall, record["return_last40"], int(record["episodes"]), record)


def settings_line(case: Case, config: Any) -> str:
    """What both sides ran with."""
    s = config.algo_settings
    envs = config.actors * config.envs_per_actor
    net = f"{'x'.join(map(str, s.hidden))} {s.activation}"
    if case.algo == "ppo":
        algo = (f"batch {s.batch_steps} ({s.batch_steps // envs} per env), minibatch {s.batch_steps // s.minibatches},"
                f" {s.epochs} epochs, lr {s.lr:g}, clip {s.clip}, gamma {s.gamma}, lambda {s.gae_lambda}")
    else:
        algo = (f"batch {s.batch_size}, replay {s.buffer_size:,}, lr {s.lr:g}, learning_starts {s.learning_starts:,}"
                f", {s.updates_per_step:g} update per sample, tau {s.tau}")
    return (f"{envs} envs (pogrl: {config.actors} actors x {config.envs_per_actor}; SB3: one DummyVecEnv), "
            f"history {config.history_length}, partial view, {net}, {algo}")


def where_pogrl_went(side: Side) -> dict[str, float]:
    """pogrl's wall time in phases: start-up to the learner's first sample; on-policy the batches' collection
    and the updates (the actors wait while a batch trains), off-policy the first iteration (`learning_starts`
    samples, then `iteration_updates` updates) and the others (sampling goes on beside the updates); then what
    follows the last update (the last checkpoint, summary and shutdown)."""
    summary, records = side.detail["summary"], side.detail["records"]
    first_sample = float(summary.get("time_to_first_sample_s") or 0.0)
    first_update = summary.get("time_to_first_update_s")
    if not records or first_update is None:
        return {"start-up": first_sample, "rest": side.wall_s - first_sample}
    learner_start = float(first_update) - float(records[0].get("time/wall_s") or 0.0)
    last = learner_start + float(records[-1].get("time/wall_s") or 0.0)
    phases = {"start-up": first_sample}
    if "time/update_s" in records[0]:
        updates = sum(float(r.get("time/update_s") or 0.0) for r in records)
        phases.update({"collecting": max(0.0, last - first_sample - updates), "updates": updates})
    else:
        rates = [float(r["updates_per_s"]) for r in records[1:] if r.get("updates_per_s")]
        phases.update({"to the first iteration": float(first_update) - first_sample,
                       "the other iterations": max(0.0, last - float(first_update))})
        if rates:
            phases["updates/s (median)"] = sorted(rates)[len(rates) // 2]
    phases["after the last update"] = max(0.0, side.wall_s - last)
    return phases


def compare(case: Case, steps: int, seed: int, tiny: bool, out: Path) -> tuple[float, str]:
    """Both sides of one case; prints their lines and returns the ratio and a one-line result."""
    config = run_config(case, steps, seed, tiny)
    print(f"{case.name}: {case.algo.upper()} on {case.task}"
          f"{f' --mask {case.mask}' if case.mask else ''}, {steps:,} steps; both: {settings_line(case, config)}",
          flush=True)
    ours = measured(lambda: run_pogrl(config, out / case.name / "pogrl"))
    print(f"  pogrl train: {ours.wall_s:.1f} s (load {ours.load:.1f}), return_last40 "
          f"{fmt(ours.return_last40)} ({ours.episodes} episodes)", flush=True)
    phases = where_pogrl_went(ours)
    print("  pogrl's time: " + ", ".join(f"{name} {value:.1f}{'' if '/' in name else ' s'}"
                                         for name, value in phases.items()))
    peer = measured(lambda: run_sb3(case, config))
    print(f"  SB3: {peer.wall_s:.1f} s ({peer.detail['learn_s']:.1f} s in learn(); load {peer.load:.1f}), "
          f"return_last40 {fmt(peer.return_last40)} ({peer.episodes} episodes)", flush=True)
    ratio = ours.wall_s / peer.wall_s
    print(f"  {case.name} ratio (pogrl / SB3 wall time, goal <= {case.goal}): {ratio:.2f}", flush=True)
    result = (f"{case.name} {ours.wall_s:.0f} vs {peer.wall_s:.0f} s = {ratio:.2f} (goal {case.goal}), return "
              f"{fmt(ours.return_last40)} vs {fmt(peer.return_last40)}")
    return ratio, result


def fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


ROW_KEY = "| end to end:"  # this benchmark's row of the "Current" table in docs/performance.md


def current_row(text: str, row: str) -> str:
    """`text` with this benchmark's row of the "Current" table replaced by `row`, or added as its last row."""
    lines = text.splitlines()
    mine = [i for i, line in enumerate(lines) if line.startswith(ROW_KEY)]
    if mine:
        lines[mine[0]] = row
    else:
        last = next(i for i in range(lines.index("## Current"), len(lines)) if lines[i].startswith("|"))
        while last + 1 < len(lines) and lines[last + 1].startswith("|"):
            last += 1
        lines.insert(last + 1, row)
    return "\n".join(lines) + "\n"


def write_docs(args: argparse.Namespace, results: list[str], met: bool) -> None:
    """The benchmark log's line; and, when every task ran at its own budget, the row of the "Current" table."""
    import datetime

    from perfdoc import DOC, record

    flags = " ".join(x for x in (f"--tasks {args.tasks}", "--quick" if args.quick else "") if x)
    command = f"`python benchmarks/bench_end_to_end.py {flags}`"
    record("bench_end_to_end", command, "pogrl train vs SB3 wall time, same envs and settings: " + "; ".join(results))
    if args.tiny or args.steps is not None or sorted(args.tasks.split(",")) != sorted(CASES):
        return
    row = (f"{ROW_KEY} `pogrl train` over SB3 wall time, same envs, settings and wrapped env (CartPole PPO 100k, "
           f"Hopper PPO {'200k' if args.quick else '1M'}, Pendulum SAC 20k; returns: last 40 episodes) | 0.7 (Hopper "
           f"0.5) | {'; '.join(results)} ({datetime.date.today().isoformat()}) | {'yes' if met else 'no'} | "
           f"{os.getloadavg()[0]:.1f} | {command} |")
    DOC.write_text(current_row(DOC.read_text(), row))


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)}")
    parser.add_argument("--quick", action="store_true", help="Hopper to 200k steps instead of 1M")
    parser.add_argument("--steps", type=int, default=None, help="one budget for every task (smoke runs)")
    parser.add_argument("--tiny", action="store_true", help="tiny batches and networks on both sides (smoke runs)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--write-docs", action="store_true")
    args = parser.parse_args(argv)
    unknown = [name for name in args.tasks.split(",") if name not in CASES]
    if unknown:
        parser.error(f"unknown task {unknown[0]!r}; one of {', '.join(CASES)}")
    if args.steps is not None and args.steps < 1:
        parser.error("--steps must be at least 1")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    cases = [CASES[name] for name in args.tasks.split(",")]
    ratios, results = [], []
    with tempfile.TemporaryDirectory(prefix="pogrl-bench-e2e-") as tmp:
        for case in cases:
            steps = args.steps or (case.quick_steps if args.quick else case.steps)
            ratio, result = compare(case, steps, args.seed, args.tiny, Path(tmp))
            ratios.append(ratio / case.goal)
            results.append(result)
    if args.write_docs:
        write_docs(args, results, max(ratios) <= 1.0)
    print(f"ratio (worst pogrl/SB3 wall time over its goal, <= 1 meets every goal): {max(ratios):.2f}")


if __name__ == "__main__":
    main()
