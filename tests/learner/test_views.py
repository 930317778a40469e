import numpy as np
import pytest

from pogrl.learner.views import chunk_view, relabel_flags
from pogrl.proto import TrajectoryChunk
from tests.one_env_adder import OneEnvAdder


def episode_chunks(length: int, cut: int) -> list[TrajectoryChunk]:
    adder = OneEnvAdder("run", "a", context=2, max_rows=cut)
    obs = np.arange(2 * (length + 1), dtype=np.float32).reshape(length + 1, 2)
    adder.start(0, obs[0], -obs[0], False)
    chunks = []
    for t in range(length):
        chunk = adder.add(np.array(0), 0.0, 1.0, t == length - 1, False, obs[t + 1], -obs[t + 1], True, 0, len(chunks))
        if chunk is not None:
            chunks.append(chunk)
    return chunks


def test_views_pick_full_partial_and_acted_rows() -> None:
    chunk = episode_chunks(4, 10)[0]
    full, flags = chunk_view(chunk, "full")
    assert not flags.any()
    assert (full >= 0).all()
    partial, flags = chunk_view(chunk, "partial")
    assert flags.all()
    assert (partial <= 0).all()
    acted, flags = chunk_view(chunk, "acted")
    np.testing.assert_array_equal(flags, [False, True, True, True, True])
    np.testing.assert_array_equal(acted[1:], partial[1:])
    np.testing.assert_array_equal(acted[0], full[0])


@pytest.mark.parametrize("p", [0.0, 0.25, 0.5, 1.0])
def test_relabel_makes_the_batch_share_exact(p: float) -> None:
    chunks = episode_chunks(37, 8)
    flags = relabel_flags(chunks, p, np.random.default_rng(0))
    new = np.concatenate([f[c.n_context : c.n_rows] for c, f in zip(chunks, flags, strict=True)])
    assert len(new) == 37
    assert new.sum() == round(37 * p)
    assert all(len(f) == c.n_rows + 1 for c, f in zip(chunks, flags, strict=True))
