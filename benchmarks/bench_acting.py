"""The actor's acting step: `ActingPolicy.act` (numpy copy of the network) against the same step in torch.

Per network and environment count, one call is what the actor makes once per vector step: a batch
of [envs, input_dim] float32 histories in, sampled actions and their log-probabilities out. The
networks are the paper's small ones, on each task's real layout (history of 4):

- RockSample(4,4), COPOS: categorical, 2x32 tanh, input standardisation;
- Hopper, COPOS: Gaussian, 2x32 tanh, input standardisation;
- Hopper, PPO: Gaussian, 2x64 tanh.

The sides: `numpy` is `ActingPolicy.act` as actors run it; `torch` is the leanest torch form of the
same step, what the actor would run without the numpy copy (copies of the weights, `addmm` and
in-place activations under `torch.inference_mode`, no module calls; closed-form sampling and
log-probabilities, noise from a torch generator); `torch.distributions` (printed, not compared) is
`PolicyNet.distribution(x).sample()` and `log_prob`. Before timing, each
torch side's log-probabilities are checked against `PolicyNet.distribution` on its own actions.
Rounds alternate the sides; every side is timed by the CPU time of this process
(`time.process_time`), one thread, and the best round counts. Last line: the smallest ratio of
torch over numpy CPU time per call.

    python benchmarks/bench_acting.py [--envs 4,32] [--calls 2000] [--rounds 5] [--write-docs]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import torch
from torch import nn

from pogrl.actor.core import layout_for
from pogrl.actor.tasks import make_task
from pogrl.policy.acting import ActingPolicy
from pogrl.policy.networks import PolicyNet, standardize_inputs, tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, PolicySpec, PolicyWeights

Act = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
# name: (task, hidden, input standardisation)
NETS = {
    "rocksample-4-4 COPOS 2x32": ("rocksample-4-4", [32, 32], True),
    "hopper COPOS 2x32": ("hopper", [32, 32], True),
    "hopper PPO 2x64": ("hopper", [64, 64], False),
}


def network(task_id: str, hidden: list[int], obs_norm: bool) -> PolicyNet:
    """An untrained policy net of the task's layout, with non-trivial input statistics."""
    env = make_task(task_id).make_env()
    layout = layout_for(env.action_space, int(np.prod(env.observation_space.shape)), 4)
    env.close()
    spec = PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.input_dim,
                      action_dim=layout.action_dim, hidden=hidden, activation="tanh", obs_norm=obs_norm)
    torch.manual_seed(0)
    net = PolicyNet(spec)
    if obs_norm:
        with torch.no_grad():
            net.obs_mean.normal_()
            net.obs_std.uniform_(0.5, 2.0)
    return net


def numpy_act(net: PolicyNet) -> Act:
    weights = PolicyWeights(v=PROTOCOL_MAJOR, run_id="bench", version=0, iteration=0, spec=net.spec,
                            tensors=tensors_from_module(net))
    return ActingPolicy(weights, seed=0).act


def torch_body(net: PolicyNet) -> Callable[[torch.Tensor], torch.Tensor]:
    """PolicyNet.normalize and body as plain tensor calls on copies of the weights (no module calls)."""
    layers = [(m.weight.detach().T.contiguous(), m.bias.detach().clone()) for m in net.body if isinstance(m, nn.Linear)]
    activation = torch.tanh_ if net.spec.activation == "tanh" else torch.relu_
    stats = (net.obs_mean.detach().clone(), net.obs_std.detach().clone()) if net.spec.obs_norm else None

    def body(x: torch.Tensor) -> torch.Tensor:
        if stats is not None:
            x = standardize_inputs(x, *stats)
        for weight, bias in layers[:-1]:
            x = activation(torch.addmm(bias, x, weight))
        return torch.addmm(layers[-1][1], x, layers[-1][0])
    return body


def torch_act(net: PolicyNet) -> Act:
    """The acting step in torch at its leanest: what ActingPolicy would run without its numpy copy."""
    generator = torch.Generator().manual_seed(0)
    body = torch_body(net)
    if net.spec.kind == "categorical":
        def act(inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            with torch.inference_mode():
                log_p = torch.log_softmax(body(torch.from_numpy(inputs)), dim=-1)
                actions = torch.multinomial(log_p.exp(), 1, generator=generator)
                return actions.squeeze(1).numpy(), log_p.gather(1, actions).squeeze(1).numpy()
        return act
    with torch.no_grad():
        std = net.log_std.exp()
        log_norm = float(net.log_std.sum()) + net.spec.action_dim * 0.5 * math.log(2.0 * math.pi)

    def act_gaussian(inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with torch.inference_mode():
            mean = body(torch.from_numpy(inputs))
            noise = torch.randn(mean.shape, generator=generator)
            return (mean + noise * std).numpy(), (noise.square().sum(-1) * -0.5 - log_norm).numpy()
    return act_gaussian


def distributions_act(net: PolicyNet) -> Act:
    def act(inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with torch.no_grad():
            dist = net.distribution(torch.from_numpy(inputs))
            actions = dist.sample()
            return actions.numpy(), dist.log_prob(actions).numpy()
    return act


def check(net: PolicyNet, act: Act, inputs: np.ndarray) -> None:
    """The side's log-probabilities are PolicyNet.distribution's on its actions: the sides do the same work."""
    actions, log_probs = act(inputs)
    with torch.no_grad():
        expected = net.distribution(torch.from_numpy(inputs)).log_prob(torch.from_numpy(actions)).numpy()
    np.testing.assert_allclose(log_probs, expected, rtol=1e-4, atol=1e-4)


def cpu_seconds_per_call(act: Act, inputs: np.ndarray, calls: int) -> float:
    started = time.process_time()
    for _ in range(calls):
        act(inputs)
    return (time.process_time() - started) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="4,32", help="environments per actor: the batch of one call")
    parser.add_argument("--calls", type=int, default=2000, help="calls per round and side")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--write-docs", action="store_true", help="record the result in docs/performance.md")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results: list[tuple[str, int, float, float, float]] = []
    for name, (task_id, hidden, obs_norm) in NETS.items():
        net = network(task_id, hidden, obs_norm)
        sides = {"numpy": numpy_act(net), "torch": torch_act(net), "distributions": distributions_act(net)}
        for envs in (int(e) for e in args.envs.split(",")):
            inputs = np.random.default_rng(envs).normal(size=(envs, net.spec.input_dim)).astype(np.float32)
            for act in sides.values():
                check(net, act, inputs)
                act(inputs)  # warm
            best = dict.fromkeys(sides, math.inf)
            for _ in range(args.rounds):
                for side, act in sides.items():
                    best[side] = min(best[side], cpu_seconds_per_call(act, inputs, args.calls))
            ratio = best["torch"] / best["numpy"]
            results.append((name, envs, best["numpy"], best["torch"], best["distributions"]))
            us = {side: f"{seconds * 1e6:6.1f} us" for side, seconds in best.items()}
            print(f"{name:28s} {envs:3d} envs: numpy {us['numpy']}, torch {us['torch']}, torch.distributions "
                  f"{us['distributions']} per call; torch / numpy {ratio:.2f}", flush=True)
    worst = min(t / n for _, _, n, t, _ in results)
    if args.write_docs:
        from perfdoc import record

        cells = "; ".join(f"{name} at {envs}: {n * 1e6:.0f} vs {t * 1e6:.0f} us ({t / n:.2f}x)"
                          for name, envs, n, t, _ in results)
        record("bench_acting", f"`python benchmarks/bench_acting.py --envs {args.envs} --calls {args.calls} "
               f"--rounds {args.rounds}`", f"acting step, numpy vs torch CPU time per call: {cells}; "
               f"smallest {worst:.2f}x")
    print(f"ratio (smallest over nets and env counts, torch / numpy CPU time per acting call): {worst:.2f}")


if __name__ == "__main__":
    main()
