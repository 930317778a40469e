"""Start-up of `pogrl train`: seconds from the launch to the learner's first accepted sample, its first update
and the run's end, against `python -c "import torch"` (what each torch-importing process pays) measured in the
same run.

The run is `pogrl train --task cartpole --steps STEPS --actors 1` as a user runs it (processes over Zenoh, the
API on a free port); the times to the first sample and update are the learner's `first_sample_at` /
`first_update_at` in summary.json (wall clock, time.time()) less this script's clock when it launched the
command, so they include the interpreter's start; the total is the command's wall time. Goal on
a 2-core machine: the first sample within 5 s. Last line: time to the first sample over the baseline.

    python benchmarks/bench_startup.py [--steps 4096] [--repeat 1]

Each round runs the launch twice: cold (`warm_start=false`: every role starts an interpreter of its own) and warm
(the default: the learner and actor fork from one warm interpreter that imported torch once).
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BASELINE = [sys.executable, "-c", "import torch"]
BASELINE_NAME = 'python -c "import torch"'


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def seconds(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def since(at: float | None, launched_at: float) -> float:
    return float("nan") if at is None else float(at) - launched_at


def train_once(steps: int, warm: bool) -> dict[str, float]:
    """One run in a fresh directory: its times to the first sample and update (nan: none, e.g. a budget below
    one PPO batch), and the command's wall time. `warm`: the learner and actor fork from the launcher's warm
    interpreter (the default); otherwise each starts an interpreter of its own (`warm_start=false`)."""
    with tempfile.TemporaryDirectory(prefix="pogrl-bench-startup-") as tmp:
        run_dir = Path(tmp) / "run"
        command = [sys.executable, "-m", "pogrl.cli.main", "train", "--task", "cartpole", "--steps", str(steps),
                   "--actors", "1", "--run-dir", str(run_dir), "--api-port", str(free_port()), "--no-progress",
                   "--set", f"warm_start={'true' if warm else 'false'}"]
        launched_at = time.time()
        total = seconds(command)
        summary = json.loads((run_dir / "summary.json").read_text())
    return {"first sample": since(summary["first_sample_at"], launched_at),
            "first update": since(summary["first_update_at"], launched_at), "total": total}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4096)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    baseline: list[float] = []
    runs: dict[bool, list[dict[str, float]]] = {True: [], False: []}
    for _ in range(args.repeat):  # alternating, so load drifts hit both alike
        baseline.append(seconds(BASELINE))
        for warm in (False, True):
            runs[warm].append(train_once(args.steps, warm))
    base = statistics.median(baseline)
    print(f"{BASELINE_NAME:34s} {base:7.3f} s (median of {args.repeat})")
    for warm, label in ((False, "cold"), (True, "warm")):
        for name in ("first sample", "first update", "total"):
            median = statistics.median(run[name] for run in runs[warm])
            print(f"{f'pogrl train ({label}): ' + name:34s} {median:7.3f} s  ratio {median / base:6.1f}")
    first = {warm: statistics.median(run["first sample"] for run in runs[warm]) for warm in (False, True)}
    print(f"first sample, warm over cold: {first[True] / first[False]:.2f}")
    print(f"ratio (time to first sample, warm / import torch): {first[True] / base:.1f}")


if __name__ == "__main__":
    main()
