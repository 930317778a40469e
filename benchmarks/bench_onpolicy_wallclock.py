"""Wall clock to N Hopper steps: COPOS with 2 actor processes against sb3-contrib TRPO, same run.

Same network (2x32 tanh policy and value), same batch (2000 steps per update), same history input
(4 frames, full view), same machine, one after the other in this run:

- pogrl: `train_processes` (`pogrl train`: router, scheduler, learner and 2 actors as processes
  over Zenoh on loopback, 4 envs per actor), COPOS;
- peer: sb3-contrib TRPO through benchmarks/peers_sb3.py (the settings of the results tables), one
  process (in its own session, as each pogrl process is: with the kernel's autogroup scheduling a
  loaded machine shares CPU per session), one env.

Where COPOS's time goes comes from the learner's own per-iteration timers in metrics.jsonl
(time/cg_s, time/dual_s, time/line_search_s, time/value_s, time/update_s, time/broadcast_s,
time/wall_s): sampling is the wall time between iterations minus the update and the broadcast;
"other" is the update's remainder (batch assembly, GAE, the trust-region problem and the surrogate,
KL and entropy evaluations). Target: pogrl wall time <= 0.5 of TRPO's. Last line: the ratio.

    python benchmarks/bench_onpolicy_wallclock.py [--steps 100000] [--seed 0] [--write-docs]
    python benchmarks/bench_onpolicy_wallclock.py --steps 1000000     # the full comparison (hours)
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

TARGET = 0.5
PHASES = ("time/cg_s", "time/dual_s", "time/line_search_s", "time/value_s")


def run_copos(steps: int, seed: int, out: Path) -> tuple[float, list[dict[str, Any]]]:
    from pogrl.learner.artifacts import METRICS_FILE
    from pogrl.services.config.settings import build_config
    from pogrl.services.runtime.launcher import train_processes

    config = build_config({
        "run_id": "bench-copos", "task": "hopper", "algo": "copos", "obs": "full", "steps": steps, "seed": seed,
        "actors": 2, "envs_per_actor": 4, "history_length": 4,
        "copos": {"batch_steps": 2000, "hidden": [32, 32], "activation": "tanh", "total_steps": steps},
    })
    started = time.monotonic()
    train_processes(config, out, progress=False)
    wall = time.monotonic() - started
    records = [json.loads(line) for line in (out / METRICS_FILE).read_text().splitlines() if line.strip()]
    return wall, records


def _trpo(steps: int, seed: int, out: Path) -> float:
    import peers_sb3

    started = time.monotonic()
    options = peers_sb3.Options(out, history=4, quick=False, log_every=10_000, envs=1)
    peers_sb3.run_one("hopper", "trpo", "full", seed, steps, options)
    return time.monotonic() - started


def run_trpo(steps: int, seed: int, out: Path) -> float:
    """TRPO's learn() wall time, in a child process of its own session (imports not counted)."""
    from peers_sb3 import in_own_session

    return float(in_own_session(_trpo, steps, seed, out)[0])


def breakdown(records: list[dict[str, Any]]) -> dict[str, float]:
    """Seconds per phase over the run's iterations (sampling = wall between iterations - update - broadcast)."""
    totals = dict.fromkeys(["sampling", *PHASES, "other", "broadcast"], 0.0)
    previous = 0.0
    for record in records:
        wall = float(record.get("time/wall_s") or 0.0)
        update = float(record.get("time/update_s") or 0.0)
        broadcast = float(record.get("time/broadcast_s") or 0.0)
        phases = {name: float(record.get(name) or 0.0) for name in PHASES}
        totals["sampling"] += max(0.0, wall - previous - update - broadcast)
        for name, value in phases.items():
            totals[name] += value
        totals["other"] += max(0.0, update - sum(phases.values()))
        totals["broadcast"] += broadcast
        previous = wall
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="Hopper steps each side trains for")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--order", choices=("copos-first", "trpo-first"), default="copos-first")
    parser.add_argument("--write-docs", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        runs = ["copos", "trpo"] if args.order == "copos-first" else ["trpo", "copos"]
        for name in runs:
            if name == "copos":
                copos_wall, records = run_copos(args.steps, args.seed, Path(tmp) / "copos")
                print(f"pogrl COPOS, 2 actors x 4 envs, {args.steps:,} steps: {copos_wall:.1f} s "
                      f"({len(records)} iterations)", flush=True)
            else:
                trpo_wall = run_trpo(args.steps, args.seed, Path(tmp) / "trpo")
                print(f"baseline: sb3-contrib TRPO, 1 env, {args.steps:,} steps: {trpo_wall:.1f} s", flush=True)
    totals = breakdown(records)
    learner_wall = float(records[-1].get("time/wall_s") or 0.0) if records else 0.0
    startup = max(0.0, copos_wall - learner_wall)
    print(f"where COPOS's {copos_wall:.1f} s went: start-up and shutdown {startup:.1f} s, then "
          f"{learner_wall:.1f} s from the learner's start to its last iteration:")
    for name, seconds in totals.items():
        share = seconds / learner_wall if learner_wall else float("nan")
        label = name.removeprefix("time/").removesuffix("_s")
        print(f"  {label:12s} {seconds:8.1f} s  {share:6.1%}")
    ratio = copos_wall / trpo_wall
    print(f"without pogrl's start-up and shutdown (processes, imports, Zenoh sessions; fixed, not per step): "
          f"{learner_wall:.1f} s, {learner_wall / trpo_wall:.2f} of TRPO's")
    if args.write_docs:
        from perfdoc import record

        shares = ", ".join(f"{k.removeprefix('time/').removesuffix('_s')} {v / learner_wall:.0%}"
                           for k, v in totals.items()) if learner_wall else ""
        record("bench_onpolicy_wallclock", f"`python benchmarks/bench_onpolicy_wallclock.py --steps {args.steps}`",
               f"COPOS (2 actors) {copos_wall:.0f} s vs sb3-contrib TRPO {trpo_wall:.0f} s to {args.steps:,} Hopper "
               f"steps = {ratio:.2f} (target <= {TARGET}); COPOS time: start-up {startup:.0f} s, {shares}")
    print(f"ratio (pogrl COPOS wall time / TRPO wall time, target <= {TARGET}): {ratio:.2f}")


if __name__ == "__main__":
    main()
