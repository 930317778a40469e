"""A learner group of two real processes (gloo on loopback) updates as one learner does on the whole batch."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest
import torch

from pogrl.learner.ppo import PPOConfig
from pogrl.learner.sac import SACConfig
from pogrl.learner.sharding import GroupSchedule, shard_section, shard_steps
from pogrl.scheduler import LinearSchedule
from tests.learner.group_cases import N, half, ppo_params, sac_params

WORLD = 2


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture(scope="module")
def ranks(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, torch.Tensor]]:
    """Both ranks' final parameters, from two processes that joined one group."""
    out = tmp_path_factory.mktemp("group")
    port = _free_port()
    paths = [out / f"rank{r}.pt" for r in range(WORLD)]
    procs = [subprocess.Popen([sys.executable, "-m", "tests.learner.group_cases", str(r), str(WORLD), str(port),
                               str(paths[r])], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
             for r in range(WORLD)]
    try:
        for proc in procs:
            output, _ = proc.communicate(timeout=120)
            assert proc.returncode == 0, output.decode()[-3000:]
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return [torch.load(path, weights_only=True) for path in paths]


@pytest.mark.parametrize(("algo", "params"), [("ppo", ppo_params), ("sac", sac_params)])
def test_two_ranks_update_as_one_learner_on_the_whole_batch(ranks: list[dict[str, torch.Tensor]], algo: str,
                                                            params: object) -> None:
    assert callable(params)
    whole = params(torch.arange(N), seed=0)
    alone = params(half(0, WORLD), seed=0)  # rank 0's half without the others: what a missing all-reduce gives
    rank0, rank1 = ranks[0][algo], ranks[1][algo]
    assert torch.equal(rank0, rank1)  # one model: the broadcast and the averaged gradients keep them identical
    torch.testing.assert_close(rank0, whole, rtol=1e-5, atol=1e-6)
    assert (alone - whole).abs().max() > 1e-3


def test_a_rank_takes_its_share_of_the_budget_and_of_each_batch() -> None:
    assert shard_steps(1000, 2) == 500
    with pytest.raises(ValueError, match="multiple"):
        shard_steps(1001, 2)
    assert shard_section(PPOConfig(batch_steps=2049, minibatches=4), "on-policy", 2).batch_steps == 1025
    sac = shard_section(SACConfig(batch_size=256, buffer_size=1001, learning_starts=1000, updates_per_step=0.5,
                                  max_ahead_steps=100), "off-policy", 2)
    assert (sac.batch_size, sac.buffer_size, sac.learning_starts, sac.updates_per_step, sac.max_ahead_steps) == (
        128, 501, 500, 1.0, 50)
    with pytest.raises(ValueError, match="minibatches"):
        shard_section(PPOConfig(batch_steps=32, minibatches=32), "on-policy", 2)
    assert shard_section(SACConfig(), "off-policy", 1) == SACConfig()


def test_a_rank_reads_the_schedule_at_the_group_count() -> None:
    schedule = LinearSchedule(1000)
    assert GroupSchedule(schedule, 2).p_partial(250) == schedule.p_partial(500)
