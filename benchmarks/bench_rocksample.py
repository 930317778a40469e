"""RockSample board-steps per second: VectorRockSample on one core against the single-board env.

Random actions on RS(5,7), boards that end are reset in place (as an actor would). Target:
1M board-steps/s. Last line: vectorized rate over the single-board rate measured in the same run.

    python benchmarks/bench_rocksample.py [--boards 4096] [--steps 500]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pogrl.actor.tasks.rocksample import CANONICAL, RockSampleEnv, VectorRockSample

TARGET = 1_000_000


def vector_rate(boards: int, steps: int) -> float:
    rng = np.random.default_rng(0)
    game = VectorRockSample(CANONICAL[(5, 7)], boards, max_steps=100)
    actions = rng.integers(0, game.num_actions, (steps, boards))
    game.reset(rng)
    start = time.perf_counter()
    for row in actions:
        _, _, terminated, truncated = game.step(row, rng)
        ended = terminated | truncated
        if ended.any():
            game.reset(rng, ended)
    return boards * steps / (time.perf_counter() - start)


def single_rate(steps: int) -> float:
    env = RockSampleEnv(CANONICAL[(5, 7)])
    actions = np.random.default_rng(0).integers(0, int(env.action_space.n), steps)
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boards", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    vector = max(vector_rate(args.boards, args.steps) for _ in range(args.rounds))
    single = max(single_rate(20_000) for _ in range(args.rounds))
    print(f"VectorRockSample RS(5,7), {args.boards} boards: {vector:,.0f} board-steps/s")
    print(f"against the 1M/s target: {vector / TARGET:.2f}")
    print(f"RockSampleEnv single board (baseline): {single:,.0f} steps/s")
    print(f"ratio (vectorized / single board): {vector / single:.1f}")


if __name__ == "__main__":
    main()
