"""benchmarks/bench_sample_efficiency.py: known-answer statistics, and --write-docs replaces only its own rows."""

from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def bench() -> Iterator[ModuleType]:
    sys.path.insert(0, str(BENCHMARKS))  # it imports its sibling benchmarks by name
    try:
        spec = importlib.util.spec_from_file_location("bench_sample_efficiency", BENCHMARKS /
                                                      "bench_sample_efficiency.py")
        assert spec is not None
        assert spec.loader is not None
        sys.modules["bench_sample_efficiency"] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_mean_and_standard_error_are_known_answers(bench: ModuleType) -> None:
    e = bench.estimate([1.0, 2.0, 3.0, 6.0])
    assert (e.mean, e.se) == (3.0, pytest.approx(math.sqrt((4 + 1 + 0 + 9) / 3 / 4)))
    assert bench.estimate([5.0]).se is None
    assert bench.estimate([]) is None


def test_the_paired_difference_cancels_what_the_seeds_share(bench: ModuleType) -> None:
    case = bench.CASES["pendulum-sac"]
    pairs = [(-200.0, -210.0), (-900.0, -905.0), (-500.0, -512.0)]  # seeds differ a lot, the sides little
    result = bench.Result(case, 20_000, 3, bench.estimate([p for p, _ in pairs]),
                          bench.estimate([s for _, s in pairs]), bench.estimate([p - s for p, s in pairs]))
    assert result.difference.mean == pytest.approx(9.0)
    assert result.pogrl.se > 100 > 10 * result.difference.se
    assert result.t_ratio == pytest.approx(9.0 / result.difference.se)
    assert result.row().startswith("| pendulum-sac | SAC on gym:Pendulum-v1 --mask 2 | 20,000 | 3 | ")


def test_write_docs_replaces_the_rows_it_ran_and_keeps_the_others(bench: ModuleType, tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "DOC", tmp_path / "results" / "sample-efficiency.md")
    one = bench.estimate([1.0])

    def result(name: str, value: float) -> object:
        return bench.Result(bench.CASES[name], 100, 1, bench.estimate([value]), one, one)

    bench.write_docs([result("pendulum-sac", -800.0), result("cartpole-ppo", 50.0)], "first")
    bench.write_docs([result("pendulum-sac", -300.0)], "second")
    text = bench.DOC.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| task")]
    assert [r.split(" | ")[0] for r in rows] == ["| cartpole-ppo", "| pendulum-sac"]
    assert "-300.0" in rows[1]
    assert "-800.0" not in text
    assert "`first`" in text
    assert "`second`" in text
