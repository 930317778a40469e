"""Guided against partial in `pogrl report`: known differences, the summed-s.e. rule, which rows pair."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from pogrl.experiments.report import load_experiment, markdown, rows
from pogrl.experiments.report.comparison import comparisons
from tests.experiments.report.test_report import write_run


def write_seeds(root: Path, task: str, method: str, values: list[float], *, peer: str | None = None,
                algo: str | None = None, obs: str | None = None) -> None:
    for seed, value in enumerate(values):
        write_run(root, task, method, seed, value, peer=peer, algo=algo, obs=obs)


def pairs(root: Path) -> dict[tuple[str, str], tuple[str, str, float | None, float | None]]:
    return {(c.guided.group.task, c.guided.group.method):
            (c.partial.group.method, c.verdict, c.difference, c.combined_se)
            for c in comparisons(rows(load_experiment(root)))}


def test_difference_summed_se_and_verdict_are_the_known_answers(tmp_path: Path) -> None:
    write_seeds(tmp_path, "hopper", "copos-guided", [10.0, 12.0, 14.0])  # mean 12, s.e. 2/sqrt(3)
    write_seeds(tmp_path, "hopper", "copos-partial", [4.0, 6.0, 8.0])  # mean 6, s.e. 2/sqrt(3)
    write_seeds(tmp_path, "swimmer", "copos-guided", [5.0, 7.0])  # mean 6, s.e. 1
    write_seeds(tmp_path, "swimmer", "copos-partial", [4.0, 6.0])  # mean 5, s.e. 1: 1 < 2
    write_seeds(tmp_path, "reacher", "copos-guided", [-9.0, -9.2])  # mean -9.1, s.e. 0.1
    write_seeds(tmp_path, "reacher", "copos-partial", [-4.0, -4.2])  # mean -4.1: 5 behind, 0.2 summed
    found = pairs(tmp_path)
    partner, verdict, difference, combined = found[("hopper", "copos-guided")]
    assert (partner, verdict) == ("copos-partial", "guided ahead")
    assert difference == pytest.approx(6.0)
    assert combined == pytest.approx(4 / math.sqrt(3))
    assert found[("swimmer", "copos-guided")][1:] == ("within the summed s.e.", pytest.approx(1.0), pytest.approx(2.0))
    assert found[("reacher", "copos-guided")][1] == "partial ahead"
    assert found[("reacher", "copos-guided")][2] == pytest.approx(-5.0)


def test_a_guided_row_pairs_with_its_own_override_then_the_plain_partial_then_the_only_one(tmp_path: Path) -> None:
    for method in ("ppo-partial-obsnorm", "ppo-partial-raw", "ppo-guided-obsnorm",
                   "copos-partial", "copos-guided-nmix25", "sac-partial-baseline", "sac-guided-insert"):
        write_seeds(tmp_path, "hopper", method, [1.0, 2.0])
    found = pairs(tmp_path)
    assert found[("hopper", "ppo-guided-obsnorm")][0] == "ppo-partial-obsnorm"
    assert found[("hopper", "copos-guided-nmix25")][0] == "copos-partial"
    assert found[("hopper", "sac-guided-insert")][0] == "sac-partial-baseline"
    assert len(found) == 3


def test_peers_unpaired_guided_rows_and_single_seeds_are_handled(tmp_path: Path) -> None:
    write_seeds(tmp_path, "hopper", "sb3-ppo-partial", [1.0, 2.0], peer="sb3", algo="ppo", obs="partial")
    write_seeds(tmp_path, "hopper", "ppo-guided", [1.0, 2.0])  # only a peer's partial: nothing to stand against
    write_seeds(tmp_path, "hopper", "trpo-partial-a", [1.0, 2.0])
    write_seeds(tmp_path, "hopper", "trpo-partial-b", [1.0, 2.0])
    write_seeds(tmp_path, "hopper", "trpo-guided-c", [3.0, 4.0])  # two partial overrides, none its own: ambiguous
    write_seeds(tmp_path, "swimmer", "copos-guided", [3.0])
    write_seeds(tmp_path, "swimmer", "copos-partial", [1.0, 2.0])
    found = pairs(tmp_path)
    assert set(found) == {("swimmer", "copos-guided")}
    assert found[("swimmer", "copos-guided")][1:] == ("too few seeds", pytest.approx(1.5), None)


def test_the_markdown_table_carries_the_section_only_when_there_is_a_pair(tmp_path: Path) -> None:
    write_seeds(tmp_path / "a", "hopper", "copos-guided", [10.0, 12.0, 14.0])
    write_seeds(tmp_path / "a", "hopper", "copos-partial", [4.0, 6.0, 8.0])
    write_seeds(tmp_path / "b", "hopper", "copos-partial", [4.0, 6.0, 8.0])
    with_pair = load_experiment(tmp_path / "a")
    text = markdown(with_pair, rows(with_pair))
    assert "## Guided against partial" in text
    assert "| hopper | COPOS-guided | COPOS | 3 / 3 | +6.00 | 2.31 | guided ahead |" in text
    alone = load_experiment(tmp_path / "b")
    assert "Guided against partial" not in markdown(alone, rows(alone))
