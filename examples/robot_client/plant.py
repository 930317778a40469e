"""The stand-in robot: a cart-pole (the classic dynamics of gymnasium's CartPole-v1) in numpy.

Replace this class with the driver of a real system: `reset()` and `step(action)` return the full
observation, `step` also the reward and whether the episode terminated or was truncated.
"""

from __future__ import annotations

import numpy as np

GRAVITY, CART_MASS, POLE_MASS, HALF_LENGTH, FORCE, TAU = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02
X_LIMIT, ANGLE_LIMIT, MAX_STEPS = 2.4, 12 * 2 * np.pi / 360, 500


class CartPole:
    obs_dim, action_dim, discrete = 4, 2, True

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.state = np.zeros(4)
        self.t = 0

    def reset(self) -> np.ndarray:
        self.state = self.rng.uniform(-0.05, 0.05, 4)
        self.t = 0
        return self.state.astype(np.float32)

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool]:
        x, x_dot, theta, theta_dot = self.state
        force = FORCE if action == 1 else -FORCE
        total = CART_MASS + POLE_MASS
        cos, sin = np.cos(theta), np.sin(theta)
        temp = (force + POLE_MASS * HALF_LENGTH * theta_dot**2 * sin) / total
        theta_acc = (GRAVITY * sin - cos * temp) / (HALF_LENGTH * (4.0 / 3.0 - POLE_MASS * cos**2 / total))
        x_acc = temp - POLE_MASS * HALF_LENGTH * theta_acc * cos / total
        self.state = np.array([x + TAU * x_dot, x_dot + TAU * x_acc, theta + TAU * theta_dot,
                               theta_dot + TAU * theta_acc])
        self.t += 1
        terminated = bool(abs(self.state[0]) > X_LIMIT or abs(self.state[2]) > ANGLE_LIMIT)
        return self.state.astype(np.float32), 1.0, terminated, not terminated and self.t >= MAX_STEPS
