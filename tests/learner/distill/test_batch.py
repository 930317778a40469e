"""The learner's distillation batch: both views' histories of every new row, rebuilt from the chunks, and who
acted each row (the teacher share of the metrics)."""

from __future__ import annotations

import numpy as np
import torch

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import make_task
from pogrl.learner.distill.agent import distill_batch
from pogrl.policy.networks import tensors_from_module
from pogrl.policy.teacher import TeacherActingPolicy, TeacherStudentNet
from pogrl.proto import PROTOCOL_MAJOR, PolicySpec, PolicyWeights, TrajectoryChunk
from pogrl.proto.bulk import split
from tests.learner.distill.teachers import balancing_teacher, cartpole_layout


class _Recording(TeacherActingPolicy):
    """Keeps the histories each row was acted on, by acting step."""

    def act_views(self, partial_rows: np.ndarray, partial_inputs: np.ndarray,
                  full_inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.seen.append((partial_inputs.copy(), full_inputs.copy()))
        return super().act_views(partial_rows, partial_inputs, full_inputs)


def test_the_batch_holds_the_histories_the_actor_acted_on_and_who_acted() -> None:
    layout = cartpole_layout()
    teacher = balancing_teacher(layout)
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[8], activation="tanh")
    net = TeacherStudentNet(spec, teacher.spec)
    net.teacher.load_state_dict(teacher.state_dict())
    weights = PolicyWeights(v=PROTOCOL_MAJOR, run_id="r", version=0, iteration=0, spec=spec,
                            tensors=tensors_from_module(net))
    policy = _Recording(weights, teacher.spec, seed=0)
    policy.seen = []
    core = ActorCore(make_task("cartpole", "1,3"), ActorSettings("r", "a", num_envs=1, chunk_rows=8, seed=3))
    messages = []
    for _ in range(40):
        messages += core.step(policy, 0.5)
    messages += core.flush()
    core.close()
    chunks = [c for m in messages for c in (split(m) if not isinstance(m, TrajectoryChunk) else [m])]
    batch = distill_batch(chunks, layout)
    assert batch.size == 40  # one environment: row k of the batch is acting step k
    partial_seen = np.concatenate([p for p, _ in policy.seen])
    full_seen = np.concatenate([f for _, f in policy.seen])
    np.testing.assert_array_equal(batch.student_inputs.numpy(), partial_seen)
    np.testing.assert_array_equal(batch.teacher_inputs.numpy(), full_seen)
    acted = np.concatenate([c.acted_partial.to_numpy()[c.n_context : c.n_rows] for c in chunks])
    np.testing.assert_array_equal(batch.partial.numpy(), acted)
    assert 0 < int(batch.partial.sum()) < 40  # both acted
    assert batch.partial.dtype == torch.bool
