"""RockSample on many boards at once, in numpy.

Actions: 0 north (y+1), 1 east (x+1), 2 south (y-1), 3 west (x-1), 4 sample, 5+i check rock i.
Rewards (as zmdp's gen_RockSample): +10 for moving east off the grid (ends), -100 for any other
move off the grid or for sampling where there is no rock (ends), +10 / -10 for sampling a good /
bad rock (a sampled rock turns bad, so sampling it again is -10), 0 otherwise. A check reports the
rock's true value with probability (1 + 2^(-d/20)) / 2, d the Euclidean distance from agent to
rock. Rocks are good with p = 0.5 at reset. Each board ends (truncated) after `max_steps` steps.

Observation per board, float32: rock values (+1 good, -1 bad; k), one-hot x (size), one-hot y
(size), the check observation (+1 reported good, -1 reported bad, 0 when the action was no check).
"""

from __future__ import annotations

import numpy as np

from pogrl.actor.tasks.rocksample.layout import RockSampleLayout

NORTH, EAST, SOUTH, WEST, SAMPLE, CHECK = range(6)
EXIT_REWARD, PENALTY, GOOD_REWARD, BAD_REWARD = 10.0, -100.0, 10.0, -10.0
HALF_EFFICIENCY_DISTANCE = 20.0
_DX = np.array([0, 1, 0, -1, 0], dtype=np.int64)  # by action, clipped to SAMPLE
_DY = np.array([1, 0, -1, 0, 0], dtype=np.int64)


def check_accuracy(distance: np.ndarray | float) -> np.ndarray:
    """P(a check reports the true value) at a Euclidean distance."""
    return (1.0 + np.exp2(-np.asarray(distance, dtype=np.float64) / HALF_EFFICIENCY_DISTANCE)) / 2.0


class VectorRockSample:
    """`num_boards` independent boards; boards that end must be `reset` before they step again."""

    def __init__(self, layout: RockSampleLayout, num_boards: int, max_steps: int) -> None:
        if num_boards < 1 or max_steps < 1:
            raise ValueError(f"need positive num_boards and max_steps, got {num_boards} and {max_steps}")
        self.layout, self.num_boards, self.max_steps = layout, num_boards, max_steps
        n, k, size = num_boards, layout.num_rocks, layout.size
        self.num_actions = CHECK + k
        self.obs_dim = k + 2 * size + 1
        self.rock_positions = np.array(layout.rocks, dtype=np.int64)  # [k, 2] (x, y)
        self._rock_at = np.full((size, size), -1, dtype=np.int64)  # [x, y] -> rock index or -1
        self._rock_at[self.rock_positions[:, 0], self.rock_positions[:, 1]] = np.arange(k)
        cells = np.stack(np.meshgrid(np.arange(size), np.arange(size), indexing="ij"), axis=-1)
        distance = np.linalg.norm(cells[:, :, None, :] - self.rock_positions[None, None], axis=-1)
        self._accuracy = check_accuracy(distance)  # [x, y, rock]
        self._boards = np.arange(n)
        self.position = np.zeros((n, 2), dtype=np.int64)  # (x, y) per board
        self.good = np.zeros((n, k), dtype=bool)  # current value: a sampled rock is bad
        self.steps = np.zeros(n, dtype=np.int64)
        self.check = np.zeros(n, dtype=np.float32)

    def reset(
        self, rng: np.random.Generator, which: np.ndarray | None = None, rock_values: np.ndarray | None = None
    ) -> np.ndarray:
        """Restart the boards in `which` (bool [n]; None: all) and return every board's observation.

        `rock_values` ([k] or [m, k] bool) replaces the random draw for the restarted boards.
        """
        rows = self._boards if which is None else np.flatnonzero(which)
        self.position[rows] = self.layout.start
        if rock_values is None:
            self.good[rows] = rng.random((len(rows), self.layout.num_rocks)) < 0.5
        else:
            self.good[rows] = np.asarray(rock_values, dtype=bool)
        self.steps[rows] = 0
        self.check[rows] = 0.0
        return self.observe()

    def step(
        self, actions: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One action per board; returns observations, rewards, terminated, truncated."""
        a = np.asarray(actions, dtype=np.int64)
        if a.shape != (self.num_boards,):
            raise ValueError(f"need {self.num_boards} actions, got {a}")
        if self.num_boards == 1 and 0 <= a[0] < self.num_actions:
            return self._step_one(int(a[0]), rng)
        if a.min() < 0 or a.max() >= self.num_actions:
            raise ValueError(f"need actions in [0, {self.num_actions}), got {a}")
        return self._step_many(a, rng)

    def _step_one(self, a: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """`_step_many` for a single board in plain Python (the same rules and random draws)."""
        x, y = int(self.position[0, 0]), int(self.position[0, 1])
        size = self.layout.size
        reward, terminated, check = 0.0, False, 0.0
        if a < SAMPLE:
            nx, ny = x + int(_DX[a]), y + int(_DY[a])
            if nx >= size:
                reward, terminated = EXIT_REWARD, True
            elif nx < 0 or ny < 0 or ny >= size:
                reward, terminated = PENALTY, True
            else:
                self.position[0] = nx, ny
        elif a == SAMPLE:
            rock = int(self._rock_at[x, y])
            if rock < 0:
                reward, terminated = PENALTY, True
            else:
                reward = GOOD_REWARD if self.good[0, rock] else BAD_REWARD
                self.good[0, rock] = False
        else:
            rock = a - CHECK
            correct = rng.random() < self._accuracy[x, y, rock]
            check = 1.0 if bool(self.good[0, rock]) == correct else -1.0
        self.check[0] = check
        self.steps[0] += 1
        truncated = not terminated and self.steps[0] >= self.max_steps
        obs = np.zeros((1, self.obs_dim), dtype=np.float32)
        k = self.layout.num_rocks
        obs[0, :k] = self.good[0]
        obs[0, :k] *= 2.0
        obs[0, :k] -= 1.0
        x, y = int(self.position[0, 0]), int(self.position[0, 1])
        obs[0, k + x] = obs[0, k + size + y] = 1.0
        obs[0, -1] = check
        return obs, np.array([reward]), np.array([terminated]), np.array([truncated])

    def _step_many(
        self, a: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        x, y = self.position[:, 0], self.position[:, 1]
        size = self.layout.size
        move = a < SAMPLE
        toward = np.minimum(a, SAMPLE)
        nx, ny = x + _DX[toward], y + _DY[toward]
        exited = nx >= size
        off_grid = (nx < 0) | (ny < 0) | (ny >= size)
        walks = move & ~exited & ~off_grid
        x[walks], y[walks] = nx[walks], ny[walks]

        rock = self._rock_at[x, y]
        rock_index = np.maximum(rock, 0)
        sample = a == SAMPLE
        takes = sample & (rock >= 0)
        was_good = self.good[self._boards, rock_index]
        self.good[self._boards[takes], rock_index[takes]] = False

        self.check[:] = 0.0
        checks = np.flatnonzero(a >= CHECK)
        if len(checks):
            target = a[checks] - CHECK
            correct = rng.random(len(checks)) < self._accuracy[x[checks], y[checks], target]
            truth = self.good[checks, target]
            self.check[checks] = np.where(truth == correct, 1.0, -1.0)

        failed = (move & off_grid & ~exited) | (sample & (rock < 0))
        rewards = (
            EXIT_REWARD * exited + PENALTY * failed + np.where(takes, np.where(was_good, GOOD_REWARD, BAD_REWARD), 0.0)
        )
        terminated = exited | failed
        self.steps += 1
        truncated = ~terminated & (self.steps >= self.max_steps)
        return self.observe(), rewards, terminated, truncated

    def observe(self) -> np.ndarray:
        """[n, obs_dim] float32 observations of the current states."""
        k, size = self.layout.num_rocks, self.layout.size
        obs = np.zeros((self.num_boards, self.obs_dim), dtype=np.float32)
        obs[:, :k] = np.where(self.good, 1.0, -1.0)
        obs[self._boards, k + self.position[:, 0]] = 1.0
        obs[self._boards, k + size + self.position[:, 1]] = 1.0
        obs[:, -1] = self.check
        return obs
