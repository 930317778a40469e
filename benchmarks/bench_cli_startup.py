"""Start-up time of `pogrl --help` and `pogrl status --help` against a bare `python -c pass`, measured in the same run.

Each command runs `--repeat` times in a fresh process, alternating with the baseline; the median of each
counts (wall time, including the interpreter's own start). Target: `pogrl --help` within 1 s on a 2-core
machine (it took 6-9 s while the CLI imported torch). Last line: the worst command's ratio to the baseline.

    python benchmarks/bench_cli_startup.py [--repeat 10]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

BASELINE = [sys.executable, "-c", "pass"]


def pogrl_command() -> list[str]:
    """The installed `pogrl` script beside this interpreter (what a user runs), else the module."""
    script = Path(sys.executable).with_name("pogrl")
    return [str(script)] if script.exists() else [sys.executable, "-m", "pogrl.cli.main"]


def seconds(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    commands = {"pogrl --help": [*pogrl_command(), "--help"],
                "pogrl status --help": [*pogrl_command(), "status", "--help"]}
    times: dict[str, list[float]] = {"python -c pass": [], **{name: [] for name in commands}}
    for _ in range(args.repeat):
        times["python -c pass"].append(seconds(BASELINE))
        for name, command in commands.items():
            times[name].append(seconds(command))
    baseline = statistics.median(times["python -c pass"])
    print(f"{'python -c pass':22s} {baseline:7.3f} s (median of {args.repeat})")
    ratios = []
    for name in commands:
        median = statistics.median(times[name])
        ratios.append(median / baseline)
        print(f"{name:22s} {median:7.3f} s  ratio {median / baseline:6.1f}")
    print(f"ratio (worst command / python -c pass): {max(ratios):.1f}")


if __name__ == "__main__":
    main()
