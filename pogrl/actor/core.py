"""The actor core: steps a vector of environments, draws the acted view, feeds the adder."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from pogrl.actor.adder import Segments, VectorAdder
from pogrl.actor.observation import ObservationModel, Stage
from pogrl.actor.observation.base import is_stateless, views_of_rows
from pogrl.actor.tasks import Task
from pogrl.policy.history import HistoryLayout, HistoryWindow
from pogrl.proto import NDArray, TrajectoryBulk, TrajectoryChunk
from pogrl.proto.bulk import split
from pogrl.proto.version import PROTOCOL_MAJOR

if TYPE_CHECKING:
    from pogrl.policy.acting import AnyActingPolicy


@dataclass(frozen=True)
class ActorSettings:
    run_id: str
    actor_id: str
    num_envs: int = 4  # environments stepped together, one batched inference per step
    history_length: int = 4  # frames in the policy input
    chunk_rows: int = 64  # new rows after which a chunk is sent even if the episode goes on
    seed: int = 0  # seeds environments, view draws and action sampling
    id_base: int = 0  # first chunk seq and episode id; a restarted actor must start above its predecessor
    bulk_rows: int = 0  # bulk mode: a TrajectoryBulk is sent once its rows reach this (0: chunk_rows * num_envs)


def layout_for(space: gym.Space, obs_dim: int, history_length: int) -> HistoryLayout:
    """The history layout for an action space and a view of `obs_dim` entries."""
    if isinstance(space, gym.spaces.Discrete):
        return HistoryLayout(obs_dim=obs_dim, action_dim=int(space.n), discrete=True, length=history_length)
    if isinstance(space, gym.spaces.Box):
        return HistoryLayout(obs_dim=obs_dim, action_dim=int(np.prod(space.shape)), discrete=False,
                             length=history_length)
    raise TypeError(f"action space {space} is not supported (Discrete or Box only)")


def task_layout(task: Task, history_length: int) -> HistoryLayout:
    """The history layout of a task, from one throwaway environment."""
    env = task.make_env()
    try:
        obs_dim = int(np.prod(env.observation_space.shape or (1,)))
        view_dim = task.make_observation_model().view_dim(obs_dim)
        return layout_for(env.action_space, view_dim, history_length)
    finally:
        env.close()


class ActorCore:
    """Holds no training state: environments, views, histories and unsent rows only."""

    def __init__(self, task: Task, settings: ActorSettings) -> None:
        self.settings = settings
        self.envs: gym.vector.VectorEnv = (
            task.make_vector_env(settings.num_envs) if task.make_vector_env is not None else gym.vector.SyncVectorEnv(
                [task.make_env for _ in range(settings.num_envs)], autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
        )
        self.models: list[ObservationModel] = [task.make_observation_model() for _ in range(settings.num_envs)]
        # a stateless model makes every environment's views in one call (the models are all alike)
        self._rows_model = self.models[0] if all(is_stateless(m) for m in self.models) else None
        obs_dim = int(np.prod(self.envs.single_observation_space.shape or (1,)))
        self.action_space = self.envs.single_action_space
        self.layout = layout_for(self.action_space, self.models[0].view_dim(obs_dim), settings.history_length)
        space = self.action_space
        self._bounds = (space.low, space.high) if isinstance(space, gym.spaces.Box) else None  # actions are clipped
        self.rng = np.random.default_rng([settings.seed, 1])
        self.history = HistoryWindow(self.layout, settings.num_envs)
        self._view_histories: tuple[HistoryWindow, HistoryWindow] | None = None  # (full, partial): a teacher's run
        self.adder = VectorAdder(settings.run_id, settings.actor_id, settings.num_envs, settings.history_length,
                                 settings.chunk_rows)
        self.env_steps = 0
        self._seq = settings.id_base
        self._episodes = settings.id_base
        self._p_partial = 0.0
        self._version = 0  # policy version of the unsent rows
        self._acted = np.zeros(settings.num_envs, dtype=bool)
        self._started = False
        self._bulk_rows = settings.bulk_rows or settings.chunk_rows * settings.num_envs

    @property
    def bulk(self) -> bool:
        """Whether finished chunks go out as TrajectoryBulk messages (a learner of minor 8 on takes them)."""
        return self.adder.bulk

    def use_bulk(self, on: bool) -> list[TrajectoryChunk | TrajectoryBulk]:
        """Switch bulk mode; what was held for a bulk leaves as chunks when it is turned off."""
        if on == self.adder.bulk:
            return []
        held = [] if on else self._emit(self._version)
        self.adder.bulk = on
        return [chunk for bulk in held for chunk in self._split(bulk)]

    def _split(self, bulk: TrajectoryChunk | TrajectoryBulk) -> list[TrajectoryChunk]:
        assert isinstance(bulk, TrajectoryBulk)
        chunks = split(bulk, bulk.seq)
        self._seq = bulk.seq + len(chunks)
        return chunks

    def _emit(self, version: int, at_least: int = 1) -> list[TrajectoryChunk | TrajectoryBulk]:
        """The taken Segments as one bulk of `version` numbered `self._seq`, once they hold `at_least` rows."""
        taken = self.adder.take(at_least)
        if not taken:
            return []
        bulk = _bulk_of(taken, self.settings.run_id, self.settings.actor_id, self._seq, version)
        self._seq += 1
        return [bulk]

    def _begin(self) -> None:
        """Reset every environment; deferred to the first step so the first views use its p_partial."""
        n = self.settings.num_envs
        obs, _ = self.envs.reset(seed=[self.settings.seed * 10_000 + i for i in range(n)])  # type: ignore[arg-type]
        full, partial = self._views(self._rows(obs), True)
        self._acted = self._draw(n)
        self.adder.start(np.arange(n), self._next_episodes(n), full, partial, self._acted)
        self._push(full, partial, np.zeros((n, self.layout.action_dim), np.float32), np.ones(n, dtype=bool))
        self._started = True

    def _next_episodes(self, n: int) -> np.ndarray:
        self._episodes += n
        return np.arange(self._episodes - n, self._episodes)

    def _numbered(self, chunks: list[TrajectoryChunk]) -> list[TrajectoryChunk]:
        """Chunks the adder numbered from `self._seq`; the next ones start after them."""
        self._seq += len(chunks)
        return chunks

    def _draw(self, n: int) -> np.ndarray:
        return self.rng.random(n) < self._p_partial

    @staticmethod
    def _rows(obs: np.ndarray) -> np.ndarray:
        """[n, obs_dim] float32 observations of the vector env's batch."""
        return np.asarray(obs, dtype=np.float32).reshape(len(obs), -1)

    def _views(self, obs: np.ndarray, first: bool, envs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(full, partial) views of [m, obs_dim] observations of `envs` (default: every environment);
        `first`: the observations start episodes (model.reset) rather than continue them (model.step)."""
        if self._rows_model is not None:
            assert isinstance(self._rows_model, Stage)
            return views_of_rows(self._rows_model, obs, self.rng)
        indices = range(len(self.models)) if envs is None else envs.tolist()
        pairs = [(self.models[i].reset if first else self.models[i].step)(row, self.rng)
                 for i, row in zip(indices, obs, strict=True)]
        return np.stack([f for f, _ in pairs]), np.stack([p for _, p in pairs])

    def _push(self, full: np.ndarray, partial: np.ndarray, prev: np.ndarray, start: np.ndarray) -> None:
        acted_obs = np.where(self._acted[:, None], partial, full)
        self.history.push(acted_obs, self._acted, prev, start)
        if self._view_histories is not None:
            full_window, partial_window = self._view_histories
            full_window.push(full, np.zeros(len(full), dtype=bool), prev, start)
            partial_window.push(partial, np.ones(len(full), dtype=bool), prev, start)
        self._newest = (full, prev, start)  # for a recurrent policy whose critic reads full-view frames

    def _full_frames(self) -> np.ndarray:
        """[n, frame_dim] full-view frames of the newest step (flag 0), as the learner rebuilds them."""
        full, prev, start = self._newest
        return self.layout.frames(full, np.zeros(len(full), dtype=bool), np.where(start[:, None], 0.0, prev))

    def step(self, policy: AnyActingPolicy, p_partial: float) -> list[TrajectoryChunk | TrajectoryBulk]:
        """One step of every environment; returns the chunks that became complete (bulk mode: a bulk once
        the finished chunks hold `bulk_rows` rows)."""
        self._p_partial = p_partial
        chunks = self.flush(self._version) if policy.version != self._version else []
        self._version = policy.version
        if not self._started:
            if getattr(policy, "needs_view_histories", False):  # the student and its teacher read one view each
                n = self.settings.num_envs
                self._view_histories = (HistoryWindow(self.layout, n), HistoryWindow(self.layout, n))
            self._begin()
        states = policy.state_rows(self.settings.num_envs)
        if states is not None:
            self.adder.set_policy_states(states)
        if self._view_histories is not None and hasattr(policy, "act_views"):
            full_window, partial_window = self._view_histories
            actions, log_probs = policy.act_views(self._acted, partial_window.inputs(), full_window.inputs())
        elif getattr(policy, "needs_full_frames", False):
            actions, log_probs = policy.act(self.history.inputs(), self._full_frames())  # type: ignore[call-arg]
        else:
            actions, log_probs = policy.act(self.history.inputs())
        env_actions = actions
        if self._bounds is not None:
            env_actions = np.minimum(np.maximum(actions, self._bounds[0]), self._bounds[1])
        obs, rewards, terminated, truncated, infos = self.envs.step(env_actions)
        obs = self._rows(obs)
        done = terminated | truncated
        ended = np.flatnonzero(done)
        after = obs
        if len(ended):
            after = obs.copy()
            final = infos["final_obs"]
            for k in ended.tolist():
                after[k] = np.asarray(final[k], dtype=np.float32).ravel()
        next_full, next_partial = self._views(after, False)
        next_acted = self._draw(len(done))
        chunks += self._numbered(self.adder.add(actions, log_probs, rewards, terminated, truncated, next_full,
                                                next_partial, next_acted, policy.version, self._seq))
        self.env_steps += len(done)
        prev = self.layout.encode_actions(actions)
        if len(ended):
            next_full[ended], next_partial[ended] = self._views(obs[ended], True, ended)
            next_acted[ended] = self._draw(len(ended))
            self.adder.start(ended, self._next_episodes(len(ended)), next_full[ended], next_partial[ended],
                             next_acted[ended])
        self._acted = next_acted
        self._push(next_full, next_partial, prev, done)
        policy.reset(done)
        if self.adder.taken:
            chunks += self._emit(self._version, self._bulk_rows)
        return chunks

    def flush(self, policy_version: int | None = None) -> list[TrajectoryChunk | TrajectoryBulk]:
        """Chunks (bulk mode: one bulk) of every environment's unsent rows, tagged with the version that acted
        them."""
        version = self._version if policy_version is None else policy_version
        chunks: list[TrajectoryChunk | TrajectoryBulk] = []
        chunks += self._numbered(self.adder.flush(version, self._seq))
        if self.adder.bulk:
            chunks += self._emit(version)
        return chunks

    def close(self) -> None:
        self.envs.close()


def _bulk_of(taken: list[Segments], run_id: str, actor_id: str, seq: int, version: int) -> TrajectoryBulk:
    """One TrajectoryBulk of the Segments, in order (built checked: once per many vector steps)."""
    def joined(name: str) -> NDArray:
        return NDArray.from_numpy(np.concatenate([getattr(t, name) for t in taken]))

    rows = np.concatenate([t.rows for t in taken])
    states = None if taken[0].policy_state is None else joined("policy_state")
    return TrajectoryBulk(
        v=PROTOCOL_MAJOR, run_id=run_id, actor_id=actor_id, seq=seq, policy_version=version,
        env_index=joined("env_index"), episode_id=joined("episode_id"), first_step=joined("first_step"),
        n_context=joined("n_context"), offsets=NDArray.from_numpy(np.concatenate([[0], np.cumsum(rows)])),
        full_obs=joined("full_obs"), partial_obs=joined("partial_obs"), acted_partial=joined("acted_partial"),
        actions=joined("actions"), log_probs=joined("log_probs"), rewards=joined("rewards"),
        terminated=joined("terminated"), truncated=joined("truncated"), policy_state=states,
    )
