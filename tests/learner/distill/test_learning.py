"""The distillation loss against closed forms, and its fixed point: no gradient when the student is the teacher."""

from __future__ import annotations

import math

import pytest
import torch
from torch.distributions import Independent, Normal, kl_divergence

from pogrl.learner.distill.agent import Distill, DistillBatch
from pogrl.learner.distill.config import DistillConfig
from pogrl.learner.distill.learning import categorical_kl, gaussian_kl, policy_kl
from pogrl.policy.networks import PolicyNet
from pogrl.policy.teacher import TeacherStudentNet
from pogrl.proto import PolicySpec

KINDS = ["categorical", "gaussian", "squashed_gaussian"]


def _spec(kind: str, hidden: tuple[int, ...] = (8,)) -> PolicySpec:
    return PolicySpec(kind=kind, input_dim=5, action_dim=3, hidden=list(hidden), activation="tanh")  # type: ignore[arg-type]


def _randomised(net: PolicyNet, seed: int) -> PolicyNet:
    generator = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for parameter in net.parameters():
            parameter.copy_(torch.randn(parameter.shape, generator=generator) * 0.5)
    return net


def test_categorical_kl_is_the_closed_form_of_two_known_distributions() -> None:
    p, q = torch.tensor([[0.5, 0.5]]), torch.tensor([[0.9, 0.1]])
    expected = 0.5 * math.log(0.5 / 0.9) + 0.5 * math.log(0.5 / 0.1)
    assert categorical_kl(p.log(), q.log()).item() == pytest.approx(expected, rel=1e-6)
    assert categorical_kl(q.log() + 3.0, q.log()).item() == pytest.approx(0.0, abs=1e-7)  # logits up to a constant


def test_gaussian_kl_is_the_closed_form_summed_over_dimensions() -> None:
    # KL(N(0, 1) || N(1, 2^2)) = log 2 + (1 + 1) / 8 - 1/2; KL(N(2, 1) || N(2, 1)) = 0
    mean_t, log_std_t = torch.tensor([[0.0, 2.0]]), torch.tensor([[0.0, 0.0]])
    mean_s, log_std_s = torch.tensor([[1.0, 2.0]]), torch.tensor([[math.log(2.0), 0.0]])
    kl = gaussian_kl(mean_t, log_std_t, mean_s, log_std_s)
    assert kl.item() == pytest.approx(math.log(2.0) + 0.25 - 0.5, rel=1e-6)


@pytest.mark.parametrize("kind", ["categorical", "gaussian"])
def test_policy_kl_matches_torch_distributions(kind: str) -> None:
    teacher, student = _randomised(PolicyNet(_spec(kind)), 1), _randomised(PolicyNet(_spec(kind, (6, 4))), 2)
    teacher_inputs, student_inputs = torch.randn(16, 5), torch.randn(16, 5)
    expected = kl_divergence(teacher.distribution(teacher_inputs), student.distribution(student_inputs))
    got = policy_kl(teacher, teacher_inputs, student, student_inputs)
    assert got.shape == (16,)
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)
    assert bool((got > 0).all())


def test_squashed_kl_is_the_kl_of_the_gaussians_before_the_squash() -> None:
    teacher, student = _randomised(PolicyNet(_spec("squashed_gaussian")), 3), _randomised(
        PolicyNet(_spec("squashed_gaussian")), 4)
    inputs = torch.randn(10, 5)
    mean_t, log_std_t = teacher.mean_log_std(inputs)
    mean_s, log_std_s = student.mean_log_std(inputs)
    expected = kl_divergence(Independent(Normal(mean_t, log_std_t.exp()), 1),
                             Independent(Normal(mean_s, log_std_s.exp()), 1))
    torch.testing.assert_close(policy_kl(teacher, inputs, student, inputs), expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("kind", KINDS)
def test_no_gradient_when_the_student_is_the_teacher(kind: str) -> None:
    teacher = _randomised(PolicyNet(_spec(kind)), 5)
    student = PolicyNet(_spec(kind))
    student.load_state_dict(teacher.state_dict())
    inputs = torch.randn(32, 5)
    kl = policy_kl(teacher, inputs, student, inputs).mean()
    kl.backward()
    assert kl.item() == pytest.approx(0.0, abs=1e-6)
    for name, parameter in student.named_parameters():
        assert parameter.grad is not None, name
        assert parameter.grad.abs().max().item() < 1e-6, name


def test_a_student_of_another_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="a categorical teacher and a gaussian student"):
        policy_kl(PolicyNet(_spec("categorical")), torch.zeros(1, 5), PolicyNet(_spec("gaussian")), torch.zeros(1, 5))


@pytest.mark.parametrize("kind", ["categorical", "gaussian"])
def test_an_update_moves_the_student_towards_the_teacher_and_leaves_the_teacher(kind: str) -> None:
    net = TeacherStudentNet(_spec(kind), _spec(kind, (16,)))
    _randomised(net.teacher, 6)
    teacher_before = {k: v.clone() for k, v in net.teacher.state_dict().items()}
    agent = Distill(net, DistillConfig(batch_steps=256, minibatches=4, epochs=20, lr=1e-2))
    generator = torch.Generator().manual_seed(0)
    full = torch.randn(256, 5)
    partial = full * torch.tensor([1.0, 1.0, 1.0, 1.0, 0.0])  # a masked view of the same states
    batch = DistillBatch(partial, full, torch.rand(256, generator=generator) < 0.25)
    info = agent.update(batch, generator)
    with torch.no_grad():
        after = float(policy_kl(net.teacher, full, net.student, partial).mean())
    assert after < 0.5 * info["distill/kl_before"]
    assert info["distill/teacher_share"] == pytest.approx(1.0 - float(batch.partial.float().mean()))
    for name, tensor in net.teacher.state_dict().items():
        torch.testing.assert_close(tensor, teacher_before[name])
