"""Building a TrajectoryChunk as the actor does: unchecked (`pogrl.proto.unchecked`) against checked
(`NDArray.from_numpy` and `TrajectoryChunk(...)`, which run every `__post_init__` check).

The fields are slices of [envs, rows, ...] row arrays, as `VectorAdder` cuts them, at the actor's
sizes (4 context rows, history 4): a 64-row chunk of Hopper (11 float32 observations, 3 float32
actions) and of RockSample(4,4) (its observation width, one int64 action), and RockSample's usual
chunk, a whole 6-step episode. Both sides build the same chunk (checked once: equal, and equal when
encoded). Rounds alternate the sides, each timed by this process's CPU time (`time.process_time`),
best round counts.

The unchecked path has a price the chunk does not show: the adder checks every vector step's rows
for finiteness as they are written (`_check_finite`, what the checked constructors would find).
That cost per vector step is printed too, with the cost of each side per step of the actor's usual
configurations: Hopper, 4 environments, one 64-row chunk per environment every 64 steps; RockSample,
32 boards, episodes of about 5 steps (about 6 chunks per vector step). Last line: the smallest ratio
of checked over unchecked chunk-building time.

    python benchmarks/bench_chunk_build.py [--calls 3000] [--rounds 5] [--write-docs]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from pogrl.actor.adder import _check_finite
from pogrl.actor.tasks import make_task
from pogrl.proto import PROTOCOL_MAJOR, NDArray, TrajectoryChunk, encode
from pogrl.proto.unchecked import unchecked_array, unchecked_chunk

CONTEXT = 4
ARRAYS = ("full_obs", "partial_obs", "acted_partial", "actions", "log_probs", "rewards", "terminated", "truncated")


def obs_width(task_id: str) -> int:
    env = make_task(task_id).make_env()
    width = int(np.prod(env.observation_space.shape))
    env.close()
    return width


class Rows:
    """One environment's row arrays as VectorAdder holds them ([envs, context + max_rows + 1, ...])."""

    def __init__(self, envs: int, width: int, action_shape: tuple[int, ...], action_dtype: Any, seed: int) -> None:
        rng = np.random.default_rng(seed)
        rows = CONTEXT + 64 + 1
        self.full = rng.normal(size=(envs, rows, width)).astype(np.float32)
        self.partial = self.full * np.float32(0.5)
        self.acted = rng.random((envs, rows)) < 0.5
        self.actions = (rng.normal(size=(envs, rows, *action_shape)).astype(np.float32) if action_dtype == np.float32
                        else rng.integers(0, 9, (envs, rows)).astype(np.int64))
        self.log_probs = -rng.random((envs, rows)).astype(np.float32)
        self.rewards = rng.normal(size=(envs, rows)).astype(np.float32)
        self.terminated = np.zeros((envs, rows), bool)
        self.truncated = np.zeros((envs, rows), bool)

    def arrays(self, i: int, rows: int) -> dict[str, np.ndarray]:
        acted = rows - 1
        self.terminated[i, acted - 1] = True
        return {"full_obs": self.full[i, :rows], "partial_obs": self.partial[i, :rows],
                "acted_partial": self.acted[i, :rows], "actions": self.actions[i, :acted],
                "log_probs": self.log_probs[i, :acted], "rewards": self.rewards[i, :acted],
                "terminated": self.terminated[i, :acted], "truncated": self.truncated[i, :acted]}


def builder(rows: Rows, n_rows: int, n_context: int, checked: bool) -> Callable[[], TrajectoryChunk]:
    """The chunk of environment 1's first n_rows rows (bootstrap row included), built one way."""
    wire = NDArray.from_numpy if checked else unchecked_array
    make: Callable[..., TrajectoryChunk] = TrajectoryChunk if checked else unchecked_chunk

    def build() -> TrajectoryChunk:
        arrays = rows.arrays(1, n_rows)
        return make(v=PROTOCOL_MAJOR, run_id="bench", actor_id="actor-0", env_index=1, episode_id=3, seq=7,
                    policy_version=2, first_step=64 if n_context else 0, n_context=n_context,
                    **{name: wire(arrays[name]) for name in ARRAYS}, policy_state=None)
    return build


def step_check(rows: Rows, envs: int) -> Callable[[], None]:
    """The adder's per-vector-step finiteness check of `envs` environments' new rows."""
    f32 = np.dtype(np.float32)
    actions, full = rows.actions[:envs, 0], rows.full[:envs, 0]

    def check() -> None:
        _check_finite(("actions", actions, rows.actions.dtype), ("log_probs", rows.log_probs[:envs, 0], f32),
                      ("rewards", rows.rewards[:envs, 0], f32), ("full_obs", full, f32),
                      ("partial_obs", rows.partial[:envs, 0], f32))
    return check


def cpu_seconds_per_call(fn: Callable[[], object], calls: int) -> float:
    started = time.process_time()
    for _ in range(calls):
        fn()
    return (time.process_time() - started) / calls


def best_of(sides: dict[str, Callable[[], object]], calls: int, rounds: int) -> dict[str, float]:
    best = dict.fromkeys(sides, math.inf)
    for _ in range(rounds):
        for side, fn in sides.items():
            best[side] = min(best[side], cpu_seconds_per_call(fn, calls))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=3000, help="chunks per round and side")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--write-docs", action="store_true", help="record the result in docs/performance.md")
    args = parser.parse_args()
    hopper = Rows(4, obs_width("hopper"), (3,), np.float32, seed=0)
    rocksample = Rows(32, obs_width("rocksample-4-4"), (), np.int64, seed=1)
    # name: (rows, chunk rows with the bootstrap row, context rows, chunks per vector step of the usual actor)
    cases = {"hopper 64 rows": (hopper, CONTEXT + 64 + 1, CONTEXT, 4 / 64),
             "rocksample-4-4 64 rows": (rocksample, CONTEXT + 64 + 1, CONTEXT, None),
             "rocksample-4-4 6-step episode": (rocksample, 6 + 1, 0, 6.0)}
    checks = {"hopper": step_check(hopper, 4), "rocksample-4-4": step_check(rocksample, 32)}
    per_step = best_of(checks, args.calls, args.rounds)
    results = []
    for name, (rows, n_rows, n_context, per_vector_step) in cases.items():
        sides = {side: builder(rows, n_rows, n_context, side == "checked") for side in ("checked", "unchecked")}
        made = {side: build() for side, build in sides.items()}
        assert made["checked"] == made["unchecked"]
        assert encode(made["checked"]) == encode(made["unchecked"])
        best = best_of(sides, args.calls, args.rounds)
        ratio = best["checked"] / best["unchecked"]
        results.append((name, best["checked"], best["unchecked"], ratio))
        line = (f"{name:30s} checked {best['checked'] * 1e6:6.1f} us, unchecked {best['unchecked'] * 1e6:6.1f} us "
                f"per chunk: {ratio:.2f}x")
        if per_vector_step is not None:
            check = per_step[name.split()[0]]
            line += (f"; per vector step of the usual actor: checked {per_vector_step * best['checked'] * 1e6:.1f} us,"
                     f" unchecked {(per_vector_step * best['unchecked'] + check) * 1e6:.1f} us "
                     f"(the adder's finiteness check {check * 1e6:.1f} us of it)")
        print(line, flush=True)
    worst = min(r[3] for r in results)
    if args.write_docs:
        from perfdoc import record

        cells = "; ".join(f"{name}: {c * 1e6:.0f} vs {u * 1e6:.0f} us ({r:.2f}x)" for name, c, u, r in results)
        checks_text = ", ".join(f"{task} {s * 1e6:.1f} us" for task, s in per_step.items())
        record("bench_chunk_build", f"`python benchmarks/bench_chunk_build.py --calls {args.calls} --rounds "
               f"{args.rounds}`", f"chunk build, checked vs unchecked CPU time: {cells}; smallest {worst:.2f}x; "
               f"the adder's per-step finiteness check {checks_text}")
    print(f"ratio (smallest over the chunk sizes, checked / unchecked CPU time per chunk): {worst:.2f}")


if __name__ == "__main__":
    main()
