"""Peers: Stable-Baselines3 PPO and SAC, sb3-contrib TRPO and RecurrentPPO on our registered tasks.

Same tasks (gymnasium ids pogrl/...-v0, `view=partial` or `full`), the same history input as our
policies (`HistoryObservation`: 4 frames of [flag, observation, previous action]; RecurrentPPO reads
one frame, as our PPO-LSTM does), the paper's budgets and settings (supplementary table), and one
summary.json + metrics.jsonl per seed in the experiment layout, so `pogrl report DIR` shows them as
peer rows:

    DIR/TASK/sb3-ALGO-VIEW/seed-N/{summary.json, metrics.jsonl, config.json}

    python benchmarks/peers_sb3.py --out runs/experiments/table2-partial --tasks hopper --algos ppo,sac --seeds 5
    python benchmarks/peers_sb3.py --out /tmp/peers --tasks rocksample-4-4 --algos ppo --seeds 1 --steps 512 --quick
    python benchmarks/peers_sb3.py --out runs/experiments/lunarlander-band --tasks lunarlander-pomdp --envs 8
    python benchmarks/peers_sb3.py --out runs/experiments/mujoco-copos-exact --tasks hopper --algos ppo-lstm --obs-norm
    python benchmarks/peers_sb3.py --out runs/ll --tasks lunarlander-pomdp --algos ppo --first-seed 3 --seeds 5

`--obs-norm` standardises the peer's input with running statistics (SB3's VecNormalize, observations
only, clipped to +-5), as our COPOS and TRPO do (the lab's baselines obfilter) and as baselines'
PPO did on MuJoCo; its runs go to `sb3-ALGO-VIEW-obsnorm`, a row of their own. `--reward-norm` also
divides the rewards the learner sees by a running standard deviation of their discounted sum
(VecNormalize's reward scaling, gamma 0.99), as baselines' PPO did on MuJoCo too; `-rewnorm` is added
to the row's name. Returns are always the environment's own rewards. `--no-grad-clip` lifts SB3's clip of
PPO's gradient norm (0.5 over the policy and value losses together; `-noclip` in the row's name), to
test whether the clip starves the policy of gradient when the value loss is large.

`--envs N` steps N environments together in this one process (SB3's DummyVecEnv), as one of our
actors steps several boards or landers: each update still sees the paper's number of samples (PPO
2048, TRPO our batch), split as N rollouts of 1/N the length, and SAC makes N gradient steps per
N samples. SB3 cannot train guided (it has no second view); only full and partial runs exist for peers.
A finished seed (summary.json present) is skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import torch

import pogrl.actor.tasks  # noqa: F401  (registers pogrl/* ids)
from pogrl.actor.tasks import make_task
from pogrl.actor.tasks.gym_env import make_env as make_task_env
from pogrl.actor.tasks.paper_results import paper_steps
from pogrl.actor.tasks.registration import ENVIRONMENTS
from pogrl.actor.tasks.view import View
from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.sac.config import SACConfig

GYM_IDS = {task: env_id for env_id, task in ENVIRONMENTS.items()}
ALGOS = ("ppo", "sac", "trpo", "ppo-lstm")  # ppo-lstm: sb3-contrib RecurrentPPO
MUJOCO = {"halfcheetah", "hopper", "inverted-double-pendulum", "reacher", "swimmer", "walker2d"}
WINDOW = 40


class EpisodeTally:
    """Returns (and discounted returns) of the last WINDOW episodes over all environments, and a step count."""

    def __init__(self, discount: float | None) -> None:
        self.discount = discount
        self.returns: deque[float] = deque(maxlen=WINDOW)
        self.discounted: deque[float] = deque(maxlen=WINDOW)
        self.episodes = 0
        self.samples = 0

    def record(self) -> dict[str, Any]:
        record: dict[str, Any] = {
            "global_samples": self.samples, "episodes": self.episodes,
            "return_last40": float(np.mean(self.returns)) if self.returns else None,
        }
        if self.discount is not None:
            record["discounted_return_last40"] = float(np.mean(self.discounted)) if self.discounted else None
        return record


class EpisodeLog(gym.Wrapper[Any, Any, Any, Any]):
    """Adds one environment's steps and finished episodes to a tally (shared by a vector's environments)."""

    def __init__(self, env: gym.Env[Any, Any], tally: EpisodeTally) -> None:
        super().__init__(env)
        self.tally = tally
        self._total = self._disc = 0.0
        self._t = 0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._total = self._disc = 0.0
        self._t = 0
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        r = float(reward)
        self._total += r
        self._disc += r * (self.tally.discount or 1.0) ** self._t
        self._t += 1
        self.tally.samples += 1
        if terminated or truncated:
            self.tally.returns.append(self._total)
            self.tally.discounted.append(self._disc)
            self.tally.episodes += 1
        return obs, reward, terminated, truncated, info


def rollout_steps(algo: str, task: str, quick: bool) -> int | None:
    """Samples per policy update of an on-policy peer (split evenly over its environments); SAC: None."""
    if algo == "sac":
        return None  # off-policy: one gradient step per sample, made as `envs` steps per vector step
    if quick:
        return 64
    return (2000 if task in MUJOCO else 5000) if algo == "trpo" else 2048  # TRPO batch, as our COPOS/TRPO


def make_model(algo: str, task: str, env: Any, seed: int, quick: bool, grad_clip: bool = True) -> Any:
    """The peer with the paper's settings on `env`, an SB3 VecEnv.

    Each update sees the same number of samples whatever the number of environments; quick: tiny
    rollouts and networks, so a few hundred steps make updates. grad_clip False: PPO and RecurrentPPO
    step on the whole gradient (SB3's max_grad_norm is 0.5 otherwise).
    """
    from stable_baselines3 import PPO, SAC

    envs = env.num_envs
    n_steps = (rollout_steps(algo, task, quick) or envs) // envs  # per environment; SAC does not use it
    clip: dict[str, Any] = {} if grad_clip else {"max_grad_norm": float("inf")}
    if algo == "ppo":
        # SB3's defaults are the paper's: 2x64 tanh, 2048 steps, minibatch 64 (32 per batch), 10 epochs
        kwargs: dict[str, Any] = {"n_steps": n_steps, "batch_size": 64, "n_epochs": 10, "gae_lambda": 0.95,
                                  "learning_rate": 3e-4, "clip_range": 0.2, **clip}
        if quick:
            kwargs.update(batch_size=16, n_epochs=1)
        return PPO("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **kwargs)
    if algo == "sac":
        ours = SACConfig()
        kwargs = {"buffer_size": ours.buffer_size, "batch_size": ours.batch_size, "learning_rate": ours.lr,
                  "train_freq": 1, "gradient_steps": envs, "target_update_interval": 1, "tau": ours.tau,
                  "learning_starts": ours.learning_starts, "policy_kwargs": {"net_arch": list(ours.hidden)}}
        if quick:
            kwargs.update(learning_starts=64, batch_size=32, buffer_size=10_000, policy_kwargs={"net_arch": [32, 32]})
        return SAC("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **kwargs)
    from sb3_contrib import TRPO, RecurrentPPO

    if algo == "trpo":
        kwargs = {"n_steps": n_steps, "batch_size": 64, "target_kl": 0.01, "cg_max_steps": 10, "cg_damping": 0.1,
                  "gae_lambda": 0.98, "n_critic_updates": 5, "learning_rate": 1e-3, "sub_sampling_factor": 5,
                  "policy_kwargs": {"net_arch": [32, 32], "activation_fn": torch.nn.Tanh}}
        if quick:
            kwargs.update(batch_size=32, n_critic_updates=1)
        return TRPO("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **kwargs)
    # RecurrentPPO: LSTM 32 for the policy and one for the critic, linear heads, 2048 steps, 1 minibatch
    kwargs = {"n_steps": n_steps, "batch_size": n_steps * envs, "n_epochs": 10, "gae_lambda": 0.95,
              "learning_rate": 3e-4, **clip,
              "policy_kwargs": {"lstm_hidden_size": 32, "net_arch": [], "enable_critic_lstm": True}}
    if quick:
        kwargs.update(n_epochs=1)
    return RecurrentPPO("MlpLstmPolicy", env, seed=seed, verbose=0, device="cpu", **kwargs)


@dataclass(frozen=True)
class Options:
    """What every run of one invocation shares."""

    out: Path
    history: int
    quick: bool
    log_every: int
    envs: int
    obs_norm: bool = False
    reward_norm: bool = False
    grad_clip: bool = True


OBS_CLIP = 5.0  # as our networks' clip((x - mean) / std, -5, 5)


REWARD_GAMMA = 0.99  # SB3's default discount for PPO and TRPO, so the scaled return is the one they estimate


def method_name(algo: str, view: str, obs_norm: bool, reward_norm: bool = False, grad_clip: bool = True) -> str:
    """The run's method directory: sb3-ALGO-VIEW, with -obsnorm, -rewnorm and -noclip (an override row) for
    standardised input, scaled rewards and an unclipped gradient."""
    return (f"sb3-{algo}-{view}" + ("-obsnorm" if obs_norm else "") + ("-rewnorm" if reward_norm else "")
            + ("" if grad_clip else "-noclip"))


def make_vec_env(task: str, view: str, length: int, options: Options, tally: EpisodeTally) -> Any:
    """`options.envs` logged environments in this process (one core, as one of our actors), standardised
    with `options.obs_norm`, rewards scaled with `options.reward_norm`; the tally sits inside, so it counts
    the environment's own rewards."""
    from stable_baselines3.common.vec_env import VecNormalize

    env = logged_vec_env(lambda: gym.make(GYM_IDS[task], view=view, history_length=length), options.envs, tally)
    if options.obs_norm or options.reward_norm:
        return VecNormalize(env, norm_obs=options.obs_norm, norm_reward=options.reward_norm, clip_obs=OBS_CLIP,
                            gamma=REWARD_GAMMA)
    return env


def logged_vec_env(make: Callable[[], gym.Env[Any, Any]], envs: int, tally: EpisodeTally) -> Any:
    """SB3's DummyVecEnv of `envs` environments from `make`, each counted in `tally`."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: EpisodeLog(make(), tally)] * envs)


ACTIVATIONS: dict[str, type[torch.nn.Module]] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}


def sb3_ppo_kwargs(config: PPOConfig, envs: int) -> dict[str, Any]:
    """SB3 PPO's arguments for the update our PPO makes with `config` when `envs` environments fill its batch:
    the same samples per update, minibatch, epochs, losses, clip, optimiser step and separate networks."""
    if config.batch_steps % envs:
        raise ValueError(f"a batch of {config.batch_steps} samples does not split over {envs} environments")
    if config.obs_norm or config.critic_view != "same":
        raise ValueError("SB3 PPO has no counterpart of obs_norm or an asymmetric critic")
    return {"n_steps": config.batch_steps // envs, "batch_size": config.batch_steps // config.minibatches,
            "n_epochs": config.epochs, "gamma": config.gamma, "gae_lambda": config.gae_lambda,
            "learning_rate": config.lr, "clip_range": config.clip, "ent_coef": config.entropy_coef,
            "vf_coef": config.value_coef, "max_grad_norm": config.max_grad_norm,
            "normalize_advantage": config.normalize_advantages,
            "policy_kwargs": {"net_arch": {"pi": list(config.hidden), "vf": list(config.hidden)},
                              "activation_fn": ACTIVATIONS[config.activation]}}


def sb3_sac_kwargs(config: SACConfig, envs: int) -> dict[str, Any]:
    """SB3 SAC's arguments for our SAC with `config` fed by `envs` environments: as many gradient steps per
    sample, the same replay, batch, learning rate, temperature and target updates."""
    steps = config.updates_per_step * envs
    if steps != int(steps) or config.critic_view != "same":
        raise ValueError(f"SB3 SAC makes whole gradient steps per vector step ({steps}) and no asymmetric critic")
    return {"buffer_size": config.buffer_size, "batch_size": config.batch_size, "learning_rate": config.lr,
            "gamma": config.gamma, "tau": config.tau, "train_freq": 1, "gradient_steps": int(steps),
            "target_update_interval": config.target_update_interval, "learning_starts": config.learning_starts,
            "ent_coef": f"auto_{config.init_alpha}",
            "target_entropy": "auto" if config.target_entropy is None else config.target_entropy,
            "policy_kwargs": {"net_arch": list(config.hidden), "activation_fn": ACTIVATIONS[config.activation]}}


@dataclass(frozen=True)
class MatchedRun:
    """An SB3 run that mirrors one of ours: its task (our `make_env`, the same mask and history), as many
    environments as our actors step together, and our algorithm's settings."""

    task: str
    mask: str | None
    view: View
    history: int
    envs: int
    settings: PPOConfig | SACConfig  # PPO's or SAC's
    steps: int
    seed: int


def matched_model(run: MatchedRun, tally: EpisodeTally) -> Any:
    """SB3's PPO or SAC for `run`, on its environments, each counted in `tally`."""
    from stable_baselines3 import PPO, SAC

    env = logged_vec_env(lambda: make_task_env(run.task, view=run.view, history_length=run.history, mask=run.mask),
                         run.envs, tally)
    if isinstance(run.settings, PPOConfig):
        return PPO("MlpPolicy", env, seed=run.seed, verbose=0, device="cpu", **sb3_ppo_kwargs(run.settings, run.envs))
    return SAC("MlpPolicy", env, seed=run.seed, verbose=0, device="cpu", **sb3_sac_kwargs(run.settings, run.envs))


def train_matched(run: MatchedRun) -> dict[str, Any]:
    """Train `run` in this process (one torch thread): learn()'s wall time and the tally's record."""
    torch.set_num_threads(1)
    tally = EpisodeTally(make_task(run.task).discount)
    model = matched_model(run, tally)
    started = time.monotonic()
    model.learn(total_timesteps=run.steps)
    learn_s = time.monotonic() - started
    model.get_env().close()
    return {"learn_s": learn_s, **tally.record()}


def _session_child(target: Callable[..., Any], args: tuple[Any, ...], result: Any) -> None:
    os.setsid()  # its own session, as each pogrl process has: the kernel's autogroups then share CPU alike
    result.put(target(*args))


def in_own_session(target: Callable[..., Any], *args: Any) -> tuple[Any, float]:
    """`target(*args)` in a spawned child process of its own session: its result, and the seconds from the
    spawn to the result (the child's interpreter start and imports included). RuntimeError naming the exit
    code when the child dies first (its traceback is on stderr)."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    result = ctx.Queue()
    started = time.monotonic()
    child = ctx.Process(target=_session_child, args=(target, args, result))
    child.start()
    try:
        while True:
            try:
                return result.get(timeout=5.0), time.monotonic() - started
            except queue.Empty:
                if not child.is_alive():
                    raise RuntimeError(f"the peer process exited with code {child.exitcode} before it finished "
                                       "(its traceback is above)") from None
    finally:
        child.join(60)
        if child.is_alive():
            child.terminate()


def run_one(task: str, algo: str, view: str, seed: int, steps: int, options: Options) -> dict[str, Any] | None:
    from stable_baselines3.common.callbacks import BaseCallback

    method = method_name(algo, view, options.obs_norm, options.reward_norm, options.grad_clip)
    run_dir = options.out / task / method / f"seed-{seed}"
    if (run_dir / "summary.json").exists():
        return None
    run_dir.mkdir(parents=True, exist_ok=True)
    tally = EpisodeTally(make_task(task).discount)
    length = 1 if algo == "ppo-lstm" else options.history
    env = make_vec_env(task, view, length, options, tally)
    model = make_model(algo, task, env, seed, options.quick, options.grad_clip)
    metrics = (run_dir / "metrics.jsonl").open("w")
    logged = [0]  # metrics lines written so far

    class Log(BaseCallback):  # one metrics line each time the samples pass a multiple of log_every
        def _on_step(self) -> bool:
            if tally.samples // options.log_every > logged[0]:
                logged[0] = tally.samples // options.log_every
                metrics.write(json.dumps({"iteration": logged[0], **tally.record()}) + "\n")
                metrics.flush()
            return True

    started = time.monotonic()
    model.learn(total_timesteps=steps, callback=Log())
    metrics.close()
    library = "sb3-contrib" if algo in ("trpo", "ppo-lstm") else "stable-baselines3"
    summary = {"task": task, "algo": algo, "obs": view, "seed": seed, "steps": steps, "peer": "sb3",
               "library": f"{library} {version(library)}", "history_length": length, "envs": options.envs,
               "torch_threads": torch.get_num_threads(), "obs_norm": options.obs_norm,
               "reward_norm": options.reward_norm, "grad_clip": options.grad_clip,
               "wall_s": time.monotonic() - started, **tally.record()}
    (run_dir / "config.json").write_text(json.dumps({"task": task, "algo": algo, "view": view, "seed": seed,
                                                     "steps": steps, "quick": options.quick, "envs": options.envs,
                                                     "obs_norm": options.obs_norm,
                                                     "reward_norm": options.reward_norm,
                                                     "grad_clip": options.grad_clip,
                                                     "gym_id": GYM_IDS[task]}))
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    env.close()
    return summary


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, required=True, help="experiment directory (pogrl report DIR)")
    parser.add_argument("--tasks", default="hopper", help="comma-separated task ids")
    parser.add_argument("--algos", default="ppo,sac,trpo,ppo-lstm", help=f"comma-separated, of {ALGOS}")
    parser.add_argument("--views", default="partial", help="comma-separated: partial, full")
    parser.add_argument("--seeds", type=int, default=1, help="seeds FIRST..N-1")
    parser.add_argument("--first-seed", type=int, default=0,
                        help="the first seed (0), so two processes can share one grid's seeds")
    parser.add_argument("--steps", type=int, default=None, help="budget per run (default: the paper's for the task)")
    parser.add_argument("--history-length", type=int, default=4)
    parser.add_argument("--log-every", type=int, default=1000, help="samples between metrics lines")
    parser.add_argument("--quick", action="store_true", help="tiny rollouts and networks (smoke tests)")
    parser.add_argument("--torch-threads", type=int, default=1,
                        help="torch threads (as our processes' torch_threads; more threads than free cores "
                             "made SB3 PPO 5x slower beside two training runs on 2 cores)")
    parser.add_argument("--envs", type=int, default=1,
                        help="environments stepped together in this process (each update still sees the paper's "
                             "number of samples; SAC makes one gradient step per sample)")
    parser.add_argument("--obs-norm", action="store_true",
                        help="standardise the input with running statistics (VecNormalize, clip 5), as our COPOS "
                             "and TRPO do; runs go to sb3-ALGO-VIEW-obsnorm")
    parser.add_argument("--reward-norm", action="store_true",
                        help="divide rewards by a running standard deviation of the discounted return "
                             "(VecNormalize), as baselines' PPO did on MuJoCo; runs go to ...-rewnorm")
    parser.add_argument("--no-grad-clip", action="store_true",
                        help="PPO and PPO-LSTM: no clip of the gradient norm (SB3's is 0.5); runs go to ...-noclip")
    args = parser.parse_args(argv)
    if args.torch_threads < 1:
        parser.error("--torch-threads must be at least 1")
    if args.envs < 1:
        parser.error("--envs must be at least 1")
    if not 0 <= args.first_seed < args.seeds:
        parser.error(f"--first-seed {args.first_seed} must lie in 0..{args.seeds - 1} (--seeds {args.seeds})")
    tasks, algos, views = args.tasks.split(","), args.algos.split(","), args.views.split(",")
    for task in tasks:
        if task not in GYM_IDS:
            parser.error(f"unknown task {task!r}; one of {sorted(GYM_IDS)}")
    for algo in algos:
        if algo not in ALGOS:
            parser.error(f"unknown algo {algo!r}; one of {ALGOS}")
        if args.no_grad_clip and algo not in ("ppo", "ppo-lstm"):
            parser.error(f"--no-grad-clip: {algo} does not clip its gradient norm; only ppo and ppo-lstm do")
        for task in tasks:
            batch = rollout_steps(algo, task, args.quick)
            if batch is not None and batch % args.envs:
                parser.error(f"--envs {args.envs}: {algo} on {task} collects {batch} samples per update, "
                             "which must split evenly over the environments")
    for view in views:
        if view not in ("partial", "full"):
            parser.error(f"unknown view {view!r}; partial or full")
    torch.set_num_threads(args.torch_threads)
    options = Options(out=args.out, history=args.history_length, quick=args.quick, log_every=args.log_every,
                      envs=args.envs, obs_norm=args.obs_norm, reward_norm=args.reward_norm,
                      grad_clip=not args.no_grad_clip)
    for task in tasks:
        discrete = isinstance(gym.make(GYM_IDS[task]).action_space, gym.spaces.Discrete)
        for algo in algos:
            if algo == "sac" and discrete:
                print(f"skip: sac on {task} (discrete actions)")
                continue
            for view in views:
                steps = args.steps or paper_steps(task, view) or 1_000_000
                for seed in range(args.first_seed, args.seeds):
                    summary = run_one(task, algo, view, seed, steps, options)
                    status = "done already" if summary is None else f"return_last40={summary['return_last40']}"
                    print(f"{task} {method_name(algo, view, args.obs_norm, args.reward_norm, options.grad_clip)} "
                          f"seed-{seed}: {status}", flush=True)

if __name__ == "__main__":
    main()
