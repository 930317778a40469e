"""The acting link trusts no weights publisher: it takes only weights of the run's own policy (sizes
from the task and the config, never from the peer), newer by (epoch, version), and never raises."""

from __future__ import annotations

import logging
import threading
from typing import Any

import msgpack
import msgspec
import numpy as np
import pytest

from pogrl.actor.core import task_layout
from pogrl.proto import PROTOCOL_MAJOR, Keys, MixingState, NDArray, PolicySpec, PolicyWeights, encode
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles import acting_link
from pogrl.services.roles.acting_link import ActingLink
from pogrl.services.roles.learner_service import build_core

CONFIG = build_config({"task": "cartpole", "mask": "1,3", "ppo": {"hidden": [8]}})


def real_weights(config: RunConfig = CONFIG, version: int = 1, epoch: int = 0) -> PolicyWeights:
    """What the run's own learner publishes, at `version` of learner incarnation `epoch`."""
    task = config.make_task()
    core = build_core(config, "learner", task_layout(task, config.policy_history_length), task)
    return msgspec.structs.replace(core.weights(), version=version, iteration=version, epoch=epoch)


def with_tensors(weights: PolicyWeights, **tensors: NDArray | None) -> PolicyWeights:
    """`weights` with the named tensors replaced (None: removed) or added."""
    changed = {**weights.tensors, **{k: v for k, v in tensors.items() if v is not None}}
    for name in [k for k, v in tensors.items() if v is None]:
        del changed[name]
    return msgspec.structs.replace(weights, tensors=changed)


def mixing(version: int) -> bytes:
    return encode(MixingState(v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, seq=version, global_samples=0,
                              target_samples=CONFIG.steps, iteration=version, policy_version=version, p_partial=0.0,
                              phase="training", paused=False, accepting=True))


class Linked:
    """An opened link and a second bus that plays every other role."""

    def __init__(self, config: RunConfig = CONFIG) -> None:
        hub = MemoryHub()
        self.link, self.other = ActingLink(MemoryBus(hub), config, "actor-0", 0, "actor actor-0"), MemoryBus(hub)
        self.keys, self.stop = Keys(config.run_id), threading.Event()
        self.link.open(threading.Event())

    def send(self, weights: PolicyWeights | bytes) -> None:
        self.other.publish(self.keys.weights, weights if isinstance(weights, bytes) else encode(weights))
        assert self.link.poll(self.stop)

    def held(self) -> tuple[int, int] | None:
        policy = self.link.policy
        return None if policy is None else (policy.epoch, policy.version)


@pytest.fixture
def run() -> Linked:
    linked = Linked()
    linked.send(real_weights(version=1))
    assert linked.held() == (0, 1)
    return linked


@pytest.mark.parametrize(("algo", "task"), [("ppo", "cartpole"), ("ppo-lstm", "cartpole"), ("copos", "cartpole"),
                                            ("trpo", "gym:Pendulum-v1"), ("sac", "gym:Pendulum-v1"),
                                            ("ppo-lstm", "gym:Pendulum-v1")])
def test_honest_weights_of_every_algorithm_are_taken(algo: str, task: str) -> None:
    config = build_config({"task": task, "algo": algo, "obs": "full"})
    linked = Linked(config)
    linked.send(real_weights(config, version=3))
    assert linked.held() == (0, 3)
    assert linked.link.rejections.counts == {}


def test_a_huge_input_dim_is_rejected_without_allocating(run: Linked, monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[PolicyWeights] = []
    monkeypatch.setattr(acting_link, "make_acting_policy", lambda weights, seed: built.append(weights))
    spec = PolicySpec(kind="categorical", input_dim=2**40, action_dim=2, hidden=[4], activation="tanh")
    tiny = {"body.0.weight": NDArray.from_numpy(np.zeros((1, 1), np.float32))}
    payload = encode(PolicyWeights(v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, version=2, iteration=2, spec=spec,
                                   tensors=tiny))
    assert len(payload) < 200  # the forged message of the finding was 150 bytes
    before = run.link.policy
    run.send(payload)
    assert built == []  # no network was built for it
    assert run.link.policy is before
    assert run.link.rejections.counts == {"spec": 1}


def _f32(*shape: int) -> NDArray:
    return NDArray.from_numpy(np.zeros(shape, np.float32))


def _nan_payload(weights: PolicyWeights) -> bytes:
    raw: dict[str, Any] = msgpack.unpackb(encode(weights))
    tensor = raw["tensors"]["body.0.bias"]
    values = np.frombuffer(tensor["data"], "<f4").copy()
    values[0] = np.nan
    tensor["data"] = values.tobytes()
    return msgpack.packb(raw)


def _wrong(kind: str) -> PolicyWeights | bytes:
    honest = real_weights(version=2)
    if kind == "hidden sizes":
        return real_weights(build_config({"task": "cartpole", "mask": "1,3", "ppo": {"hidden": [16]}}), version=2)
    if kind == "activation":
        return real_weights(build_config({"task": "cartpole", "mask": "1,3", "ppo": {"hidden": [8],
                                                                                      "activation": "relu"}}), 2)
    if kind == "missing tensor":
        return with_tensors(honest, **{"body.2.bias": None})
    if kind == "extra tensor":
        return with_tensors(honest, **{"body.4.weight": _f32(2, 2)})
    if kind == "wrong shape":
        return with_tensors(honest, **{"body.2.bias": _f32(3)})
    if kind == "wrong dtype":
        return with_tensors(honest, **{"body.2.bias": NDArray.from_numpy(np.zeros(2, np.float64))})
    assert kind == "nan"
    return _nan_payload(honest)


@pytest.mark.parametrize(("kind", "reason"), [
    ("hidden sizes", "spec"), ("activation", "spec"), ("missing tensor", "spec"), ("extra tensor", "spec"),
    ("wrong shape", "spec"), ("wrong dtype", "spec"), ("nan", "nonfinite")])
def test_weights_unlike_the_runs_policy_are_rejected(run: Linked, kind: str, reason: str) -> None:
    before = run.link.policy
    run.send(_wrong(kind))
    assert run.link.policy is before  # still acting with the honest version 1
    assert run.link.rejections.counts == {reason: 1}
    run.send(real_weights(version=2))  # the honest version 2 is still taken
    assert run.held() == (0, 2)


def test_rejections_are_logged_once_per_reason(run: Linked, caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING, logger="pogrl"):
        run.send(_wrong("hidden sizes"))
        run.send(_wrong("missing tensor"))
    assert run.link.rejections.counts == {"spec": 2}
    assert len([r for r in caplog.records if "spec" in r.getMessage()]) == 1


def test_a_policy_that_cannot_be_built_is_counted_not_raised(run: Linked, monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(weights: PolicyWeights, seed: int) -> None:
        raise RuntimeError("out of memory")

    monkeypatch.setattr(acting_link, "make_acting_policy", fail)
    before = run.link.policy
    run.send(real_weights(version=2))
    assert run.link.policy is before
    assert run.link.rejections.counts == {"spec": 1}


def test_the_newest_weights_win_by_epoch_then_version(run: Linked, caplog: pytest.LogCaptureFixture) -> None:
    run.send(real_weights(version=3))
    with caplog.at_level(logging.WARNING, logger="pogrl"):
        run.send(real_weights(version=2))  # a replay of an older version of the same epoch
        run.send(real_weights(version=1))
    assert run.held() == (0, 3)
    assert run.link.rejections.counts == {"stale_weights": 2}
    assert caplog.records == []  # counted, not logged
    run.send(real_weights(version=3))  # the same weights again (broadcast and query answer): not stale
    assert run.link.rejections.counts == {"stale_weights": 2}
    run.send(real_weights(version=1, epoch=1))  # a resumed learner: newer epoch, older version
    assert run.held() == (1, 1)
    run.send(real_weights(version=7, epoch=0))  # the previous incarnation, however new its version
    assert run.held() == (1, 1)
    assert run.link.rejections.counts == {"stale_weights": 3}
    run.send(real_weights(version=2, epoch=1))
    assert run.held() == (1, 2)


def test_a_resumed_learner_is_followed_even_when_its_broadcast_is_lost(run: Linked) -> None:
    run.send(real_weights(version=5))
    served = [real_weights(version=2, epoch=1)]  # resumed from an older checkpoint; its broadcast never came
    run.other.serve(run.keys.weights, lambda: encode(served[0]))
    run.other.token(run.keys.alive("scheduler", "s"))
    run.other.publish(run.keys.mixing, mixing(2))
    run.other.token(run.keys.alive("learner", "l"))  # the learner's token appears
    assert run.link.poll(run.stop)
    assert run.held() == (1, 2)
    assert run.link.can_act()  # acts on the version the resumed learner collects for
    served[0] = real_weights(version=3, epoch=1)
    run.other.publish(run.keys.mixing, mixing(3))  # its next update, broadcast lost too
    assert run.link.poll(run.stop)
    assert run.held() == (1, 3)
    assert run.link.can_act()


def test_weights_larger_than_the_runs_network_can_be_are_dropped_uncopied(run: Linked) -> None:
    honest = encode(real_weights(version=2))
    cap = acting_link.ExpectedWeights.of_run(CONFIG).max_bytes
    assert len(honest) < cap < 64 * 1024 * 1024
    run.send(honest + b"\x00" * cap)  # trailing bytes: over the cap before any decoding
    assert run.held() == (0, 1)
    assert run.link.rejections.counts["oversized"] == 1
    run.send(honest)
    assert run.held() == (0, 2)


def test_a_mixing_state_of_another_budget_is_not_believed(run: Linked) -> None:
    forged = encode(MixingState(v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, seq=1, global_samples=50,
                                target_samples=100, iteration=1, policy_version=1, p_partial=0.0, phase="done",
                                paused=False, accepting=False))
    run.other.publish(run.keys.mixing, forged)
    assert run.link.poll(run.stop)  # a "done" of another budget does not end the actor
    assert run.link.mixing is None
    assert run.link.rejections.counts["counter"] == 1
    run.other.publish(run.keys.mixing, mixing(1))
    assert run.link.poll(run.stop)
    assert run.link.mixing is not None
    assert run.link.mixing.phase == "training"
