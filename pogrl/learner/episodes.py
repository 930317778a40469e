"""Returns of completed training episodes, rebuilt from chunks."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from pogrl.proto import TrajectoryBulk, TrajectoryChunk

WINDOW = 40
EPISODE_VIEWS = ("full", "mixed", "partial")


def episode_view(partial_fraction: float) -> str:
    """An episode is full when no step was acted on the partial view, partial when all were."""
    return "full" if partial_fraction == 0.0 else "partial" if partial_fraction == 1.0 else "mixed"


MAX_RUNNING = 65_536  # episodes in progress tracked at once; past it the oldest is forgotten (never completes)


@dataclass
class _Running:
    total: float = 0.0
    discounted: float = 0.0
    steps: int = 0
    partial_steps: int = 0
    whole: bool = True  # every step since the episode's first was seen, in order


@dataclass(frozen=True)
class Episode:
    total: float
    discounted: float
    steps: int
    partial_fraction: float  # share of the episode's steps acted on the partial view


@dataclass
class EpisodeTracker:
    """Sums each episode's new rows; an episode completes on its terminated or truncated row.

    Only whole episodes count: one whose first step, or any step between, never arrived (a chunk dropped
    on arrival, a learner resumed mid-episode, a forged continuation) ends uncounted, in `incomplete`.
    """

    discount: float = 1.0
    window: deque[Episode] = field(default_factory=lambda: deque(maxlen=WINDOW))
    completed: int = 0
    by_view: dict[str, deque[float]] = field(
        default_factory=lambda: {view: deque(maxlen=WINDOW) for view in EPISODE_VIEWS}
    )
    incomplete: int = 0
    _running: dict[tuple[str, int], _Running] = field(default_factory=dict)

    def _episode(self, actor: str, episode: int, first_step: int) -> _Running:
        key = (actor, episode)
        running = self._running.get(key)
        if running is None:
            if len(self._running) >= MAX_RUNNING:
                del self._running[next(iter(self._running))]
            running = self._running[key] = _Running(whole=first_step == 0)
        elif first_step != running.steps:
            running.whole = False
        return running

    def add(self, chunk: TrajectoryChunk) -> Episode | None:
        rewards = chunk.rewards.to_numpy()[chunk.n_context :].astype(np.float64)
        partial = int(chunk.acted_partial.to_numpy()[chunk.n_context : -1].sum())
        ended = bool(chunk.terminated.to_numpy()[-1] or chunk.truncated.to_numpy()[-1])
        episode = self._take(chunk.actor_id, chunk.episode_id, chunk.first_step, rewards, partial, ended)
        if episode is not None:
            self._record([episode])
        return episode

    def _take(self, actor: str, episode_id: int, first_step: int, rewards: np.ndarray, partial: int,
              ended: bool) -> Episode | None:
        """One chunk's new rows (`rewards`, float64; `partial` of them acted on the partial view) added to its
        episode; the episode when this completes it whole (counted, not yet in the windows)."""
        running = self._episode(actor, episode_id, first_step)
        steps = first_step + np.arange(len(rewards))
        running.total += float(rewards.sum())
        running.discounted += float((rewards * self.discount**steps).sum())
        running.steps += len(rewards)
        running.partial_steps += partial
        if not ended:
            return None
        del self._running[(actor, episode_id)]
        if not running.whole:
            self.incomplete += 1
            return None
        self.completed += 1
        return Episode(running.total, running.discounted, running.steps, running.partial_steps / running.steps)

    def _record(self, episodes: list[Episode]) -> None:
        """Completed episodes, in order, into the windows (only the newest WINDOW of each can stay)."""
        for episode in episodes[-WINDOW:]:
            self.window.append(episode)
        for view in EPISODE_VIEWS:
            returns = [e.total for e in episodes if episode_view(e.partial_fraction) == view]
            self.by_view[view].extend(returns[-WINDOW:])

    def add_bulk(self, bulk: TrajectoryBulk) -> None:
        """Every segment of a bulk, as `add` takes chunks in order. The segments that are whole episodes (step 0
        to their end: most of them where episodes are short) are counted in one pass over the arrays, and only
        the newest of them, those the windows keep, are summed; the others (an episode's continuation, or one
        left open) and any whose episode is already running (a forged repeat) go through `_take` one by one."""
        offsets = bulk.offsets.to_numpy()
        rows, first = np.diff(offsets), bulk.first_step.to_numpy()
        ends = offsets[1:] - 1
        whole = (bulk.terminated.to_numpy()[ends] | bulk.truncated.to_numpy()[ends]) & (first == 0)
        episodes = bulk.episode_id.to_numpy()
        if not whole.all():
            whole &= ~np.isin(episodes, episodes[~whole])  # an id shared with another segment: in order, as add
        if self._running and whole.any():
            whole &= np.array([(bulk.actor_id, e) not in self._running for e in episodes.tolist()])
        done = self._take_segments(bulk, np.flatnonzero(~whole))
        picked = np.flatnonzero(whole)
        self.completed += len(picked)
        obs_start = offsets[:-1] + np.arange(len(rows))  # a segment's first observation row
        partial = np.concatenate([[0], np.cumsum(bulk.acted_partial.to_numpy())])
        partial = partial[obs_start + rows] - partial[obs_start]  # whole segments: every row is new
        tail = {*picked[-WINDOW:].tolist(), *done}
        if len(picked) > WINDOW:  # by_view keeps WINDOW of each view: the newest of one may be older than those
            fraction = partial[picked] / rows[picked]
            kind = np.where(fraction == 0.0, 0, np.where(fraction == 1.0, 2, 1))
            for code in range(len(EPISODE_VIEWS)):
                tail.update(picked[kind == code][-WINDOW:].tolist())
        order = sorted(tail)
        summed = self._sums(bulk, np.array([j for j in order if j not in done], np.int64))
        self._record([done[j] if j in done else Episode(*summed.pop(0), int(rows[j]), int(partial[j]) / int(rows[j]))
                      for j in order])

    def _take_segments(self, bulk: TrajectoryBulk, segments: np.ndarray) -> dict[int, Episode]:
        """`_take` for these segments of a bulk, in order: the episodes they complete, by segment."""
        if not len(segments):
            return {}
        offsets, context = bulk.offsets.to_numpy(), bulk.n_context.to_numpy()
        episodes, first = bulk.episode_id.to_numpy(), bulk.first_step.to_numpy()
        rewards, acted = bulk.rewards.to_numpy(), bulk.acted_partial.to_numpy()
        ended = bulk.terminated.to_numpy() | bulk.truncated.to_numpy()
        done = {}
        for j in segments.tolist():
            start, end = int(offsets[j] + context[j]), int(offsets[j + 1])
            episode = self._take(bulk.actor_id, int(episodes[j]), int(first[j]), rewards[start:end].astype(np.float64),
                                 int(acted[start + j : end + j].sum()), bool(ended[end - 1]))
            if episode is not None:
                done[j] = episode
        return done

    def _sums(self, bulk: TrajectoryBulk, segments: np.ndarray) -> list[tuple[float, float]]:
        """(return, discounted return) of whole-episode segments, in one pass over their rows only."""
        if not len(segments):
            return []
        offsets = bulk.offsets.to_numpy()
        rows = offsets[segments + 1] - offsets[segments]
        starts = np.cumsum(rows) - rows
        step = np.arange(int(rows.sum())) - np.repeat(starts, rows)
        rewards = bulk.rewards.to_numpy()[np.repeat(offsets[segments], rows) + step].astype(np.float64)
        totals = np.add.reduceat(rewards, starts)
        discounted = np.add.reduceat(rewards * self.discount**step, starts)
        return list(zip(totals.tolist(), discounted.tolist(), strict=True))

    def mean_return_by_view(self) -> dict[str, float | None]:
        """Mean return of the last 40 full, mixed and partial episodes, each counted apart."""
        return {view: float(np.mean(returns)) if returns else None for view, returns in self.by_view.items()}

    def mean_return(self) -> float | None:
        return float(np.mean([e.total for e in self.window])) if self.window else None

    def mean_discounted_return(self) -> float | None:
        return float(np.mean([e.discounted for e in self.window])) if self.window else None
