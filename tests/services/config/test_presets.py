"""Presets fill what a run config leaves unset, never override what it sets, and are named in config.yaml."""

from __future__ import annotations

from pathlib import Path

import pytest

from pogrl.learner import registry
from pogrl.learner.copos import COPOSConfig
from pogrl.services.config.presets import TASK_GROUPS, task_presets
from pogrl.services.config.settings import ConfigError, build_config, dump_config, load_config


def test_rocksample_takes_the_paper_trust_region_and_mujoco_the_paper_batch() -> None:
    rock = build_config({"task": "rocksample-4-4", "algo": "copos"})
    assert (rock.copos.kl, rock.copos.entropy_bound_discrete, rock.copos.batch_steps) == (0.01, 0.01, 5000)
    hopper = build_config({"task": "hopper", "algo": "trpo"})
    assert hopper.trpo.batch_steps == 2000
    assert hopper.copos == COPOSConfig()  # an algorithm's presets fill only its own section, when it runs
    assert build_config({"task": "hopper", "algo": "copos"}).copos.entropy_exact_continuous
    assert not rock.copos.entropy_exact_continuous
    assert build_config({"task": "cartpole"}).copos == COPOSConfig()


def test_a_field_the_user_sets_wins_and_the_rest_of_the_preset_stays() -> None:
    config = build_config({"task": "hopper", "algo": "copos", "copos": {"kl": 0.02, "vf_iters": 3}})
    assert (config.copos.kl, config.copos.batch_steps, config.copos.vf_iters) == (0.02, 2000, 3)
    pinned = build_config({"task": "hopper", "algo": "copos", "copos": {"entropy_exact_continuous": False}})
    assert not pinned.copos.entropy_exact_continuous


def test_rocksample_runs_one_actor_of_32_boards_unless_told_otherwise() -> None:
    rock = build_config({"task": "rocksample-4-4"})
    assert (rock.actors, rock.envs_per_actor) == (1, 32)
    told = build_config({"task": "rocksample-4-4"}, actors=2)
    assert (told.actors, told.envs_per_actor) == (2, 32)
    assert build_config({"task": "cartpole"}).actors == 2


def test_the_resolved_config_round_trips_unchanged(tmp_path: Path) -> None:
    config = build_config({"task": "swimmer", "algo": "copos", "copos": {"batch_steps": 4000}})
    dump_config(config, tmp_path / "config.yaml")
    assert load_config(tmp_path / "config.yaml") == config
    assert config.copos.batch_steps == 4000


def test_every_preset_names_real_fields() -> None:
    applied = set()
    for task_id in sorted(set().union(*TASK_GROUPS.values())):
        for algo in registry.builtin_names():
            config = build_config({"task": task_id, "algo": algo})  # a misspelt preset field fails here
            assert config.presets == task_presets(task_id, algo)
            applied.update(config.presets)
    assert applied == {"rocksample-throughput", "copos/mujoco", "trpo/mujoco", "sac/mujoco-warmup"}


def test_config_yaml_names_the_presets_applied_and_an_empty_list_turns_them_off(tmp_path: Path) -> None:
    config = build_config({"task": "hopper", "algo": "copos"})
    assert config.presets == ["copos/mujoco"]
    dump_config(config, tmp_path / "config.yaml")
    assert "- copos/mujoco" in (tmp_path / "config.yaml").read_text()
    plain = build_config({"task": "hopper", "algo": "copos", "presets": []})
    assert (plain.presets, plain.copos.batch_steps, plain.copos.entropy_exact_continuous) == ([], 5000, False)
    chosen = build_config({"task": "cartpole", "algo": "copos", "presets": ["copos/mujoco"]})
    assert chosen.copos.batch_steps == 2000


def test_an_unknown_preset_is_named() -> None:
    with pytest.raises(ConfigError, match="presets: unknown 'copos/fast'"):
        build_config({"task": "hopper", "algo": "copos", "presets": ["copos/fast"]})


def test_copos_plans_over_the_run_budget_and_config_yaml_says_so(tmp_path: Path) -> None:
    config = build_config({"task": "cartpole", "algo": "copos", "steps": 12_345})
    assert config.copos.total_steps == 12_345
    dump_config(config, tmp_path / "config.yaml")
    assert "total_steps: 12345" in (tmp_path / "config.yaml").read_text()
    assert build_config({"algo": "copos", "copos": {"total_steps": 99}}).copos.total_steps == 99



def test_rocksample_guided_acts_on_drawn_views_unless_told_to_relabel() -> None:
    assert build_config({"task": "rocksample-4-4", "obs": "guided"}).guided_mode == "act"
    assert build_config({"task": "rocksample-4-4"}, guided_mode="relabel").guided_mode == "relabel"
