"""SAC settings; defaults are the paper's (supplementary table) and, where it is silent, SB3's."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pogrl.learner.replay_modes import REPLAY_MODES, ReplayMode
from pogrl.learner.views import CriticView


@dataclass(frozen=True)
class SACConfig:
    hidden: tuple[int, ...] = (256, 256)
    """Hidden layer widths, policy and each Q network."""
    activation: Literal["tanh", "relu"] = "relu"
    """Hidden-layer nonlinearity."""
    lr: float = 3e-4
    """Adam learning rate: policy, critics and temperature."""
    batch_size: int = 256
    """Transitions per gradient step."""
    buffer_size: int = 500_000
    """Replay row slots (see pogrl.learner.replay)."""
    gamma: float = 0.99
    """Discount."""
    tau: float = 0.005
    """Polyak factor of the target critics."""
    target_update_interval: int = 1
    """Updates between target updates."""
    updates_per_step: float = 1.0
    """Gradient steps per environment step."""
    learning_starts: int = 100
    """Environment steps before the first update: SB3's default, 100; the masked MuJoCo tasks take RL Zoo's
    10,000 (preset `sac/mujoco-warmup`)."""
    init_alpha: float = 1.0
    """Initial temperature (SB3's "auto" starts at 1.0)."""
    target_entropy: float | None = None
    """Target entropy of the temperature loss; None: -action_dim."""
    replay_mode: ReplayMode = "insert"
    """How a sample's view is chosen: insert (the view acted on, the paper's), sample (redrawn with the current
    p_partial), full or partial (pogrl.learner.replay)."""
    critic_view: CriticView = "same"
    """same: the Q networks see the actor's view; full: an asymmetric critic, they see the full-view history."""
    iteration_updates: int = 1000
    """Updates per learner iteration: a weights broadcast and a metrics record."""
    max_ahead_steps: int = 1000
    """The data's most environment steps ahead of the updates it calls for (the actors' credits)."""
    matmul_dtype: Literal["float32", "bfloat16"] = "float32"
    """Precision of the update's matrix products: bfloat16 runs the forward passes under torch.autocast (weights,
    optimiser state, Q outputs and losses stay float32), about 1.7x the float32 update rate on a CPU with
    AVX512-BF16 (docs/performance.md), gradients within about 5% of float32's."""
    replay_checkpoint_every: int = 0
    """Learner iterations between replay-buffer checkpoints (replay.pt, restored by --resume); 0: the replay is
    not saved and refills on resume."""

    def __post_init__(self) -> None:
        for name in ("batch_size", "buffer_size", "target_update_interval", "iteration_updates", "max_ahead_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(f"hidden must be positive widths, got {self.hidden}")
        if self.replay_checkpoint_every < 0:
            raise ValueError("replay_checkpoint_every must be >= 0")
        if self.learning_starts < 0 or self.updates_per_step <= 0:
            raise ValueError("learning_starts must be >= 0 and updates_per_step > 0")
        if not (0.0 < self.tau <= 1.0) or not (0.0 <= self.gamma <= 1.0):
            raise ValueError(f"tau must be in (0, 1] and gamma in [0, 1], got {self.tau}, {self.gamma}")
        if self.lr <= 0 or self.init_alpha <= 0:
            raise ValueError("lr and init_alpha must be positive")
        if self.replay_mode not in REPLAY_MODES:
            raise ValueError(f"replay_mode must be one of {REPLAY_MODES}, got {self.replay_mode!r}")
        if self.matmul_dtype not in ("float32", "bfloat16"):
            raise ValueError(f"matmul_dtype must be 'float32' or 'bfloat16', got {self.matmul_dtype!r}")
        if self.critic_view not in ("same", "full"):
            raise ValueError(f"critic_view must be 'same' or 'full', got {self.critic_view!r}")
