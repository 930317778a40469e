"""One COPOS update (policy step and value fit) with the value fit in numpy against the same update
with the value fit in torch, on batches the size and shape of RockSample(4,4) and Hopper.

Per task: a COPOS agent with the paper's settings (2x32 tanh, 5 value epochs of 64-sample Adam
minibatches at 1e-3, input standardisation) gets the same synthetic batch (histories with the
task's layout, its own sampled actions, random advantages and returns) on both sides; each side
starts from the same agent state; the two differ only in `COPOSConfig.value_fit`. Both are timed
by process CPU time, one thread, rounds alternating, best round counts. Last line: the worst task's
ratio of whole-update time, torch value fit over numpy value fit (how much faster the update is).

    python benchmarks/bench_copos_update.py [--rounds 5] [--write-docs]
"""

from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import torch

from pogrl.learner.copos import COPOS, COPOSConfig
from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.trust_region import fit_value
from pogrl.policy.history import HistoryLayout

# (obs_dim, action_dim, discrete, batch_steps) of each task's policy input (history length 4)
TASKS = {"rocksample-4-4": (13, 9, True, 5000), "hopper": (11, 3, False, 2000)}


def batch_for(agent: COPOS, layout: HistoryLayout, n: int, seed: int) -> RolloutBatch:
    gen = torch.Generator().manual_seed(seed)
    inputs = torch.randn(n, layout.input_dim, generator=gen)
    with torch.no_grad():
        dist = agent.policy.distribution(inputs)
        actions = dist.sample()
        log_probs = dist.log_prob(actions)
    return RolloutBatch(inputs, actions, log_probs, torch.randn(n, generator=gen), 10 * torch.randn(n, generator=gen),
                        torch.zeros(n), torch.zeros(n, dtype=torch.bool))


def agents(layout: HistoryLayout, n: int) -> dict[bool, COPOS]:
    """The same COPOS agent (same initial weights) with the value fit in numpy (True) and in torch (False)."""
    built = {}
    for use_numpy in (False, True):
        torch.manual_seed(0)
        built[use_numpy] = COPOS(layout, COPOSConfig(batch_steps=n, total_steps=1_000_000,
                                                     value_fit="numpy" if use_numpy else "torch"))
    return built


def timed_update(agent: COPOS, batch: RolloutBatch) -> tuple[float, float]:
    """(update CPU seconds, value-fit CPU seconds) of one update of a copy of `agent`, and of the
    value fit alone on another copy."""
    update_copy, fit_copy = copy.deepcopy(agent), copy.deepcopy(agent)
    use_numpy = agent.config.value_fit == "numpy"
    started = time.process_time()
    update_copy.update(batch, torch.Generator().manual_seed(0))
    update_s = time.process_time() - started
    config = fit_copy.settings
    started = time.process_time()
    fit_value(fit_copy.value, fit_copy.value_optimizer, batch.inputs, batch.returns, config.vf_iters,
              config.vf_minibatch, torch.Generator().manual_seed(0), use_numpy=use_numpy)
    return update_s, time.process_time() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--write-docs", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results = []
    for task, (obs_dim, action_dim, discrete, n) in TASKS.items():
        layout = HistoryLayout(obs_dim=obs_dim, action_dim=action_dim, discrete=discrete, length=4)
        both = agents(layout, n)
        batch = batch_for(both[True], layout, n, seed=1)
        best = {True: (float("inf"), 0.0), False: (float("inf"), 0.0)}
        for _ in range(args.rounds):
            for use_numpy in (False, True):
                update_s, value_s = timed_update(both[use_numpy], batch)
                if update_s < best[use_numpy][0]:
                    best[use_numpy] = (update_s, value_s)
        (torch_update, torch_value), (numpy_update, numpy_value) = best[False], best[True]
        ratio = torch_update / numpy_update
        results.append((task, ratio, torch_update, numpy_update, torch_value, numpy_value, n))
        print(f"{task:16s} batch {n}: update {torch_update * 1e3:7.1f} ms (torch value fit {torch_value * 1e3:6.1f} ms)"
              f" -> {numpy_update * 1e3:7.1f} ms (numpy value fit {numpy_value * 1e3:6.1f} ms): "
              f"value fit {torch_value / numpy_value:.1f}x, update {ratio:.2f}x")
    worst = min(r[1] for r in results)
    if args.write_docs:
        from perfdoc import record

        detail = "; ".join(f"{t} (batch {n}): update {tu * 1e3:.0f} -> {nu * 1e3:.0f} ms CPU, value fit "
                           f"{tv * 1e3:.0f} -> {nv * 1e3:.0f} ms ({tv / nv:.1f}x)"
                           for t, _, tu, nu, tv, nv, n in results)
        record("bench_copos_update", f"`python benchmarks/bench_copos_update.py --rounds {args.rounds}`",
               f"{detail}; whole update {worst:.2f}x faster (worst task)")
    print(f"ratio (worst task, COPOS update with the torch value fit / with the numpy value fit): {worst:.2f}")


if __name__ == "__main__":
    main()
