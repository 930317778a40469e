"""Task presets fill what a run config leaves unset, and never override what it sets."""

from __future__ import annotations

from pathlib import Path

from pogrl.learner.copos import COPOSConfig
from pogrl.services.presets import TASK_PRESETS
from pogrl.services.settings import build_config, dump_config, load_config


def test_rocksample_takes_the_paper_trust_region_and_mujoco_the_paper_batch() -> None:
    rock = build_config({"task": "rocksample-4-4", "algo": "copos"})
    assert (rock.copos.kl, rock.copos.entropy_bound_discrete, rock.copos.batch_steps) == (0.01, 0.01, 5000)
    hopper = build_config({"task": "hopper", "algo": "trpo"})
    assert (hopper.trpo.batch_steps, hopper.copos.batch_steps) == (2000, 2000)
    assert hopper.copos.entropy_exact_continuous
    assert not rock.copos.entropy_exact_continuous
    assert build_config({"task": "cartpole"}).copos == COPOSConfig()


def test_a_field_the_user_sets_wins_and_the_rest_of_the_preset_stays() -> None:
    config = build_config({"task": "hopper", "copos": {"kl": 0.02, "vf_iters": 3}})
    assert (config.copos.kl, config.copos.batch_steps, config.copos.vf_iters) == (0.02, 2000, 3)
    pinned = build_config({"task": "hopper", "copos": {"entropy_exact_continuous": False}})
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
    for task_id in TASK_PRESETS:
        build_config({"task": task_id})  # a misspelt preset field fails validation here



def test_rocksample_guided_acts_on_drawn_views_unless_told_to_relabel() -> None:
    assert build_config({"task": "rocksample-4-4", "obs": "guided"}).guided_mode == "act"
    assert build_config({"task": "rocksample-4-4"}, guided_mode="relabel").guided_mode == "relabel"
