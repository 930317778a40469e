"""The CLI starts without torch: importing it, and `pogrl --help`, `pogrl status --help` and friends, load neither
torch nor MuJoCo (each command imports what it needs when it runs); the roles that need no torch (router,
scheduler, API) and a run config of every algorithm load no torch; and the start-up benchmarks run."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("torch", "mujoco")
HELP_PAGES = (["--help"], ["--version"], ["status", "--help"], ["train", "--help"], ["config", "--help"],
              ["config", "show", "--help"], ["export", "--help"], ["eval", "--help"], ["learner", "--help"],
              ["router", "--help"], ["scheduler", "--help"], ["api", "--help"])
RUN_HELP_PAGES = f"""
from pogrl.cli.main import app
for args in {HELP_PAGES!r}:
    try:
        app(args, prog_name="pogrl")
    except SystemExit:
        pass
"""

ROLES_AND_CONFIGS = """
import pogrl.services.roles.router_service, pogrl.services.roles.scheduler_service, pogrl.services.roles.api.server
import pogrl.services.runtime.role
import tempfile
from pathlib import Path
from pogrl.services.config.settings import build_config, dump_config
for task, algo in [("cartpole", "ppo"), ("cartpole", "ppo-lstm"), ("cartpole", "copos"), ("cartpole", "trpo"),
                   ("gym:Pendulum-v1", "sac")]:
    config = build_config({"task": task, "algo": algo})
    assert config.algorithm.name == algo, config.algo
    assert config.algorithm.batch_steps(config.algo_settings) != 0
    assert config.off_policy == (algo == "sac")
    with tempfile.TemporaryDirectory() as tmp:
        dump_config(config, Path(tmp) / "config.yaml")
"""


def heavy_modules_after(script: str) -> list[str]:
    """The heavy modules a fresh interpreter holds after running `script`."""
    report = f"\nimport sys\nprint('heavy:' + ','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    done = subprocess.run([sys.executable, "-c", script + report], capture_output=True, text=True, timeout=120,
                          cwd=ROOT)
    assert done.returncode == 0, done.stderr
    line = done.stdout.splitlines()[-1]
    assert line.startswith("heavy:"), done.stdout
    return [name for name in line.removeprefix("heavy:").split(",") if name]


def test_importing_the_cli_loads_no_heavy_module() -> None:
    assert heavy_modules_after("import pogrl.cli.main") == []


def test_the_help_pages_load_no_heavy_module() -> None:
    assert heavy_modules_after(RUN_HELP_PAGES) == []


def test_the_check_sees_a_heavy_import() -> None:
    assert "torch" in heavy_modules_after("from pogrl.learner.ppo import PPO")


def test_the_roles_without_torch_and_every_run_config_load_no_torch() -> None:
    assert "torch" not in heavy_modules_after(ROLES_AND_CONFIGS)  # MuJoCo: the task registry's, for now


def test_version_prints_the_package_version() -> None:
    from pogrl import __version__

    done = subprocess.run([sys.executable, "-m", "pogrl.cli.main", "--version"], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"pogrl {__version__}"


def test_the_startup_benchmark_prints_times_and_a_ratio() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_cli_startup.py"), "--repeat", "1"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert re.fullmatch(r"python -c pass +\d+\.\d{3} s \(median of 1\)", lines[0])
    for line, name in zip(lines[1:3], ("pogrl --help", "pogrl status --help"), strict=True):
        assert re.fullmatch(rf"{re.escape(name)} +\d+\.\d{{3}} s  ratio +\d+\.\d", line), line
    assert re.fullmatch(r"ratio \(worst command / python -c pass\): \d+\.\d", lines[-1])
