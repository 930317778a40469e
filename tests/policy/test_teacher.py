"""A student acting with its teacher: who acts which row (DAgger's mixing at p_partial), on which view's history,
and what travels in one weights message."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from pogrl.actor.core import ActorCore, ActorSettings, task_layout
from pogrl.actor.tasks import make_task
from pogrl.policy.networks import PolicyNet, tensors_from_module
from pogrl.policy.teacher import TeacherActingPolicy, TeacherStudentNet, deployed_module, signature_with_teacher
from pogrl.proto import PROTOCOL_MAJOR, PolicySpec, PolicyWeights, TrajectoryChunk
from pogrl.proto.bulk import split

TEACHER_ACTION, STUDENT_ACTION = 0, 1
MASK = "1,3"  # CartPole without its velocities


def _forcing(net: PolicyNet, action: int) -> None:
    """The net picks `action` whatever its input (a zero last layer and a large logit)."""
    head = net.body[-1]
    assert isinstance(head, torch.nn.Linear)
    with torch.no_grad():
        head.weight.zero_()
        head.bias.copy_(torch.full((2,), -30.0))
        head.bias[action] = 30.0


def _weights() -> tuple[PolicyWeights, PolicySpec]:
    """A student and a teacher of different shapes, each forced to its own action."""
    layout = task_layout(make_task("cartpole", MASK), 4)
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[8], activation="tanh")
    teacher = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[6, 4],
                         activation="relu")
    net = TeacherStudentNet(spec, teacher)
    _forcing(net.student, STUDENT_ACTION)
    _forcing(net.teacher, TEACHER_ACTION)
    weights = PolicyWeights(v=PROTOCOL_MAJOR, run_id="r", version=0, iteration=0, spec=spec,
                            tensors=tensors_from_module(net))
    return weights, teacher


def _rows(p_partial: float, steps: int = 60, envs: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(acted_partial, actions) of every new row of an actor that stepped with the forcing student and teacher."""
    weights, teacher = _weights()
    policy = TeacherActingPolicy(weights, teacher, seed=1)
    core = ActorCore(make_task("cartpole", MASK), ActorSettings("r", "a", num_envs=envs, chunk_rows=16, seed=4))
    chunks = []
    for _ in range(steps):
        chunks += core.step(policy, p_partial)
    chunks += core.flush()
    singles = [c for m in chunks for c in (split(m) if not isinstance(m, TrajectoryChunk) else [m])]
    acted = np.concatenate([c.acted_partial.to_numpy()[c.n_context : c.n_rows] for c in singles])
    actions = np.concatenate([c.actions.to_numpy()[c.n_context :] for c in singles])
    core.close()
    return acted, actions


@pytest.mark.parametrize(("p_partial", "teacher_share"), [(0.0, 1.0), (1.0, 0.0)])
def test_at_p_0_the_teacher_acts_every_row_and_at_p_1_none(p_partial: float, teacher_share: float) -> None:
    acted, actions = _rows(p_partial)
    assert len(actions) == 60 * 8
    assert float(np.mean(actions == TEACHER_ACTION)) == teacher_share
    assert float(np.mean(~acted)) == teacher_share


def test_in_between_each_row_is_acted_by_whoever_its_drawn_view_says_at_share_p() -> None:
    p = 0.3
    acted, actions = _rows(p)
    np.testing.assert_array_equal(actions == STUDENT_ACTION, acted)  # partial rows the student's, full the teacher's
    n = len(acted)
    bound = 4.0 * math.sqrt(p * (1 - p) / n)  # four standard deviations of a binomial share
    assert abs(float(acted.mean()) - p) < bound


class _Recording(TeacherActingPolicy):
    def act_views(self, partial_rows: np.ndarray, partial_inputs: np.ndarray,
                  full_inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.seen.append((partial_inputs.copy(), full_inputs.copy()))
        return super().act_views(partial_rows, partial_inputs, full_inputs)


def test_the_student_reads_the_partial_history_and_the_teacher_the_full_one() -> None:
    weights, teacher = _weights()
    policy = _Recording(weights, teacher, seed=0)
    policy.seen = []
    core = ActorCore(make_task("cartpole", MASK), ActorSettings("r", "a", num_envs=4, seed=2))
    for _ in range(6):
        core.step(policy, 0.5)
    core.close()
    frame = 1 + 4 + 2
    partial, full = policy.seen[-1]
    for k in range(4):  # every frame of the window (six steps in: no episode has ended, all are real)
        assert (partial[:, k * frame] == 1.0).all()
        assert (full[:, k * frame] == 0.0).all()
        assert (partial[:, [k * frame + 2, k * frame + 4]] == 0.0).all()
        assert (full[:, k * frame + 2] != 0.0).all()  # the velocity the partial view masks
        np.testing.assert_array_equal(partial[:, k * frame + 1 + 4 :(k + 1) * frame],
                                      full[:, k * frame + 1 + 4 :(k + 1) * frame])  # the same previous actions


def test_one_message_carries_both_and_the_run_keeps_the_student_alone() -> None:
    weights, teacher = _weights()
    names = set(weights.tensors)
    assert names == set(signature_with_teacher(weights.spec, teacher))
    assert {n.split(".", 1)[0] for n in names} == {"student", "teacher"}
    net = TeacherStudentNet(weights.spec, teacher)
    kept = deployed_module(net)
    assert isinstance(kept, PolicyNet)
    assert kept.spec == weights.spec
    assert not any(name.startswith("teacher") for name in kept.state_dict())
    plain = PolicyNet(weights.spec)
    assert deployed_module(plain) is plain
