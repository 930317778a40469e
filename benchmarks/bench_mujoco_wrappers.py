"""Step rate of each masked MuJoCo task against raw gymnasium, measured in the same run.

Both run the same seeded actions with resets on episode end; rounds alternate raw and wrapped and
the best round of each counts. Target: wrapped / raw >= 0.9. Last line: the worst task's ratio.

    python benchmarks/bench_mujoco_wrappers.py [--steps 5000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import pogrl.actor.tasks  # noqa: F401  (registers pogrl/*)
from pogrl.actor.tasks.mujoco import MASKED_MUJOCO
from pogrl.actor.tasks.registration import ENVIRONMENTS


def seconds(env: gym.Env, actions: np.ndarray) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    env_ids = {task: env_id for env_id, task in ENVIRONMENTS.items()}
    ratios = []
    for task, spec in MASKED_MUJOCO.items():
        raw, wrapped = gym.make(spec.gym_id), gym.make(env_ids[task])
        space = raw.action_space
        actions = np.random.default_rng(0).uniform(space.low, space.high, (args.steps, *space.shape)).astype(np.float32)
        best = {"raw": np.inf, "wrapped": np.inf}
        for _ in range(args.rounds):
            best["raw"] = min(best["raw"], seconds(raw, actions))
            best["wrapped"] = min(best["wrapped"], seconds(wrapped, actions))
        ratio = best["raw"] / best["wrapped"]
        ratios.append(ratio)
        raw_rate, wrapped_rate = args.steps / best["raw"], args.steps / best["wrapped"]
        print(f"{task:26s} raw {raw_rate:8.0f} steps/s  wrapped {wrapped_rate:8.0f} steps/s  ratio {ratio:.3f}")
    print(f"ratio (worst task, wrapped / raw, target >= 0.9): {min(ratios):.3f}")


if __name__ == "__main__":
    main()
