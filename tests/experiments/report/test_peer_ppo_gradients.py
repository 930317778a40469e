"""benchmarks/peer_ppo_gradients.py: the gradient norms it reports obey the clip's arithmetic."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

BENCHMARKS = Path(__file__).resolve().parents[3] / "benchmarks"
pytestmark = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                                reason="Stable-Baselines3 is not installed (pip install -e '.[peers]')")


def _diagnostic() -> ModuleType:
    if "peer_ppo_gradients" not in sys.modules:
        sys.path.insert(0, str(BENCHMARKS))  # the script imports peers_sb3 from beside it
        spec = importlib.util.spec_from_file_location("peer_ppo_gradients", BENCHMARKS / "peer_ppo_gradients.py")
        assert spec is not None
        assert spec.loader is not None
        sys.modules["peer_ppo_gradients"] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return sys.modules["peer_ppo_gradients"]


def _trained_quick_ppo(reward_norm: bool) -> object:
    peers = _diagnostic().peers_sb3
    options = peers.Options(out=Path("unused"), history=4, quick=True, log_every=10**9, envs=2, obs_norm=True,
                            reward_norm=reward_norm)
    env = peers.make_vec_env("hopper", "partial", 4, options, peers.EpisodeTally(None))
    model = peers.make_model("ppo", "hopper", env, 0, True)
    model.learn(total_timesteps=128)
    return model


@pytest.mark.parametrize("reward_norm", [False, True])
def test_one_minibatch_obeys_the_triangle_inequality_and_the_clip(reward_norm: bool) -> None:
    model = _trained_quick_ppo(reward_norm)
    share = _diagnostic().gradient_share(model, minibatch=64)  # the quick rollout is 64 samples: one minibatch
    assert abs(share.policy_grad_norm - share.value_grad_norm) <= share.total_grad_norm + 1e-6
    assert share.total_grad_norm <= share.policy_grad_norm + share.value_grad_norm + 1e-6
    assert share.clip_scale == pytest.approx(min(1.0, 0.5 / share.total_grad_norm))
    assert share.policy_step_norm == pytest.approx(share.policy_grad_norm * share.clip_scale)
    assert share.policy_step_rms == pytest.approx(share.policy_step_norm / share.policy_params**0.5)
    assert share.adam_eps == 1e-5  # SB3's ActorCriticPolicy default


def test_without_a_value_loss_the_total_is_the_policy_gradient() -> None:
    model = _trained_quick_ppo(reward_norm=False)
    model.vf_coef = 0.0
    share = _diagnostic().gradient_share(model, minibatch=64)
    assert share.value_grad_norm == 0.0
    assert share.total_grad_norm == pytest.approx(share.policy_grad_norm)
    assert share.policy_grad_norm > 0
    # the policy loss reaches no value-function parameter
    value_params = sum(p.numel() for name, p in model.policy.named_parameters() if "value" in name)
    total_params = sum(p.numel() for p in model.policy.parameters())
    assert 0 < share.policy_params <= total_params - value_params


def test_the_script_prints_one_line_per_setting(capsys: pytest.CaptureFixture[str]) -> None:
    _diagnostic().main(["--task", "hopper", "--steps", "128", "--envs", "2", "--quick"])
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(line["reward_norm"], line["steps"]) for line in lines] == [(False, 128), (True, 128)]
    assert all(0 < line["clip_scale"] <= 1 for line in lines)
