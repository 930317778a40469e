"""Grid configs: schema, expansion, validation of every cell before anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from pogrl.experiments import GridError, deep_merge, expand, load_grid, parse_grid

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def grid(**extra: object) -> dict[str, object]:
    data: dict[str, object] = {
        "name": "t",
        "base": {"steps": 1000, "actors": 1},
        "axes": {"tasks": ["cartpole"], "algos": ["ppo"], "obs": ["partial", "guided"], "seeds": 2},
    }
    data.update(extra)
    return data


def test_expansion_is_the_product_with_deterministic_directories() -> None:
    cells = expand(parse_grid(grid()))
    assert [c.cell_id for c in cells] == [  # seed-major: every method's seed 0 runs before any seed 1
        "cartpole/ppo-partial/seed-0", "cartpole/ppo-guided/seed-0",
        "cartpole/ppo-partial/seed-1", "cartpole/ppo-guided/seed-1",
    ]
    assert [c.config.seed for c in cells] == [0, 0, 1, 1]
    assert all(c.config.steps == 1000 and c.config.actors == 1 for c in cells)
    assert len({c.config.run_id for c in cells}) == 4
    assert [c.cell_id for c in expand(parse_grid(grid()))] == [c.cell_id for c in cells]


def test_any_gymnasium_task_gets_a_valid_run_id() -> None:
    data = grid()
    data["axes"] = {"tasks": ["gym:Pendulum-v1", "gym:MountainCarContinuous-v0"], "algos": ["sac"], "obs": ["full"]}
    cells = expand(parse_grid(data), check=False)  # RunConfig validates each run_id
    ids = [c.config.run_id for c in cells]
    assert ids[0].startswith("t.gym-Pendulum-v1.sac-full.s0.")  # the colon replaced, a hash added
    assert len(set(ids)) == 2
    assert cells[0].cell_id == "gym:Pendulum-v1/sac-full/seed-0"


def test_seeds_as_a_list_and_excludes() -> None:
    data = grid(exclude=[{"obs": "guided", "seed": [5]}])
    data["axes"] = {"tasks": ["cartpole"], "algos": ["ppo", "trpo"], "obs": ["partial", "guided"], "seeds": [3, 5]}
    ids = [c.cell_id for c in expand(parse_grid(data))]
    assert "cartpole/ppo-guided/seed-5" not in ids
    assert "cartpole/trpo-guided/seed-3" in ids
    assert len(ids) == 6


def test_task_and_algo_overrides_merge_nested_sections() -> None:
    data = grid(task_overrides={"cartpole": {"steps": 5000, "ppo": {"batch_steps": 512}}},
                algo_overrides={"ppo": {"ppo": {"epochs": 3}}})
    data["base"] = {"steps": 1000, "ppo": {"batch_steps": 256, "minibatches": 4}}
    config = expand(parse_grid(data))[0].config
    assert config.steps == 5000
    assert (config.ppo.batch_steps, config.ppo.minibatches, config.ppo.epochs) == (512, 4, 3)


def test_named_overrides_with_n_mix_fraction_and_match() -> None:
    data = grid(overrides=[{"name": "fast", "n_mix_fraction": 0.25, "match": {"obs": "guided"}},
                           {"name": "slow", "config": {"n_mix": 900}, "match": {"obs": "guided"}},
                           {"name": "plain", "match": {"obs": "partial"}}])
    cells = expand(parse_grid(data))
    by_id = {c.cell_id: c for c in cells}
    assert by_id["cartpole/ppo-guided-fast/seed-0"].config.n_mix == 250
    assert by_id["cartpole/ppo-guided-slow/seed-1"].config.n_mix == 900
    assert by_id["cartpole/ppo-partial-plain/seed-0"].config.n_mix is None
    assert len(cells) == 6
    assert by_id["cartpole/ppo-guided-fast/seed-0"].record()["n_mix"] == 250


def test_a_bad_field_fails_at_expansion_naming_the_cell_and_field() -> None:
    data = grid(task_overrides={"cartpole": {"ppo": {"epochs": 0}}})
    with pytest.raises(GridError, match=r"cell cartpole/ppo-partial/seed-0: .*ppo"):
        expand(parse_grid(data))
    with pytest.raises(GridError, match=r"cell cartpole/ppo-partial-x/seed-0: .*n_mix only applies"):
        expand(parse_grid(grid(overrides=[{"name": "x", "config": {"n_mix": 5}}])))


def test_an_algorithm_that_does_not_fit_the_task_fails_at_expansion() -> None:
    data = grid()
    data["axes"] = {"tasks": ["rocksample-4-4"], "algos": ["sac"], "obs": ["partial"], "seeds": 1}
    with pytest.raises(GridError, match=r"cell rocksample-4-4/sac-partial/seed-0: .*continuous"):
        expand(parse_grid(data))


@pytest.mark.parametrize(("change", "field"), [
    ({"extra_key": 1}, "extra_key"),
    ({"base": {"seed": 3}}, "base.seed"),
    ({"task_overrides": {"hopper": {}}}, "task_overrides"),
    ({"overrides": [{"name": "a"}, {"name": "a"}]}, "repeated"),
    ({"overrides": [{"name": "bad/name"}]}, "override name"),
    ({"exclude": [{"colour": "red"}]}, "exclude"),
])
def test_schema_rejects_with_the_field_named(change: dict[str, object], field: str) -> None:
    with pytest.raises(GridError, match=field):
        parse_grid(grid(**change))


def test_deep_merge_does_not_touch_its_inputs() -> None:
    base = {"a": {"b": 1, "c": 2}, "d": [1]}
    merged = deep_merge(base, {"a": {"b": 5}, "d": [2]})
    assert merged == {"a": {"b": 5, "c": 2}, "d": [2]}
    assert base == {"a": {"b": 1, "c": 2}, "d": [1]}


def test_the_paper_grids_expand_with_the_paper_budgets() -> None:
    table2 = expand(load_grid(EXPERIMENTS / "table2-partial.yaml"), check=False)
    methods = {(c.task, c.method) for c in table2}
    assert ("hopper", "copos-guided") in methods
    assert ("hopper", "sac-guided") in methods
    assert ("rocksample-4-4", "ppo-partial") not in methods
    assert ("hopper", "trpo-guided") not in methods
    assert len(methods) == 59
    assert len(table2) == 59 * 50
    by = {(c.task, c.algo): c.config for c in table2 if c.seed == 0}
    assert by[("rocksample-5-7", "copos")].steps == 10_000_000
    assert by[("hopper", "copos")].copos.batch_steps == 2000
    assert by[("hopper", "trpo")].trpo.batch_steps == 2000
    assert by[("lunarlander-pomdp", "copos")].copos.batch_steps == 5000
    assert by[("hopper", "ppo")].ppo.obs_norm
    assert by[("swimmer", "ppo-lstm")].ppo_lstm.obs_norm
    assert not by[("lunarlander-pomdp", "ppo")].ppo.obs_norm  # baselines standardised MuJoCo input only
    table1 = expand(load_grid(EXPERIMENTS / "table1-full.yaml"), check=False)
    assert {c.obs for c in table1} == {"full"}
    assert {c.config.steps for c in table1 if c.task == "noisy-lunarlander"} == {5_000_000}


@pytest.mark.parametrize("name", sorted(path.stem for path in EXPERIMENTS.glob("*.yaml")))
def test_every_example_grid_is_valid(name: str) -> None:
    cells = expand(load_grid(EXPERIMENTS / f"{name}.yaml"), check=not name.startswith("table"))
    assert cells
    if name.startswith("quick"):
        assert sum(c.config.steps for c in cells) <= 60_000


def test_sac_grid_runs_both_mixing_modes_on_the_same_seeds() -> None:
    cells = expand(load_grid(EXPERIMENTS / "sac-mujoco.yaml"), check=False)
    modes = {(c.task, c.obs, c.config.sac.replay_mode) for c in cells if c.seed == 0}
    assert modes == {(task, obs, mode) for task in ("hopper", "halfcheetah")
                     for obs, mode in (("partial", "insert"), ("guided", "insert"), ("guided", "sample"))}
    for schedule in (c.config.make_schedule() for c in cells if c.obs == "guided"):
        assert schedule.p_partial(25_000) == pytest.approx(0.5)
        assert schedule.p_partial(50_000) == 1.0


@pytest.mark.parametrize(("name", "block_high"), [("lunarlander-band", 0.75), ("lunarlander-copos", 0.625)])
def test_lunarlander_grids_have_no_guided_trpo_and_record_their_band(name: str, block_high: float) -> None:
    cells = expand(load_grid(EXPERIMENTS / f"{name}.yaml"), check=False)
    assert {(c.algo, c.obs) for c in cells} == {("copos", "partial"), ("copos", "guided"), ("trpo", "partial")}
    assert {c.config.steps for c in cells} == {5_000_000}
    assert {c.config.task_options["block_high"] for c in cells} == {block_high}  # explicit, whatever the default


def test_the_reduced_nmix_grid_differs_from_the_band_grid_only_in_n_mix() -> None:
    band = {c.seed: c for c in expand(load_grid(EXPERIMENTS / "lunarlander-band.yaml"), check=False)
            if c.obs == "guided"}
    sensitivity = expand(load_grid(EXPERIMENTS / "lunarlander-nmix.yaml"), check=False)
    assert {c.config.n_mix for c in sensitivity} == {500_000, 1_250_000, 3_750_000, 5_000_000}
    assert not {c.path for c in sensitivity} & {c.path for c in band.values()}
    for cell in sensitivity:
        ours, theirs = cell.config.model_dump(), band[cell.seed].config.model_dump()
        assert {key for key in ours if ours[key] != theirs[key]} == {"run_id", "n_mix"}
        assert cell.config.run_id.startswith("lunarlander-band.")  # lands in the band grid's directory


@pytest.mark.parametrize(("name", "tasks", "seeds", "methods", "changed"), [
    ("mujoco-copos-exact-seeds", {"hopper", "swimmer", "inverted-double-pendulum", "halfcheetah", "walker2d"},
     {5, 6, 7, 8, 9}, {"copos-partial", "copos-guided"}, set()),
    ("mujoco-copos-exact-tasks", {"halfcheetah", "walker2d"}, {0, 1, 2, 3, 4},
     {"copos-partial", "copos-guided", "copos-full"}, set()),
    ("mujoco-copos-exact-relabel", {"hopper"}, {0, 1, 2, 3, 4}, {"copos-guided-relabel"}, {"guided_mode"}),
    ("mujoco-copos-exact-critic", {"hopper"}, {0, 1, 2, 3, 4},
     {"copos-partial-critic-full", "copos-guided-critic-full"}, {"copos"}),
    ("mujoco-copos-exact-critic-tasks", {"swimmer", "walker2d", "inverted-double-pendulum"}, {0, 1, 2, 3, 4},
     {"copos-partial-critic-full", "copos-guided-critic-full"}, {"copos"}),
    ("mujoco-copos-exact-critic-seeds", {"hopper", "swimmer", "inverted-double-pendulum", "walker2d"},
     {5, 6, 7, 8, 9}, {"copos-partial-critic-full", "copos-guided-critic-full"}, {"copos"}),
])
def test_the_grids_added_to_the_exact_grid_differ_from_it_only_where_they_say(
    name: str, tasks: set[str], seeds: set[int], methods: set[str], changed: set[str],
) -> None:
    exact = expand(load_grid(EXPERIMENTS / "mujoco-copos-exact.yaml"), check=False)
    hopper = {c.obs: c for c in exact if c.task == "hopper" and c.seed == 0}
    added = expand(load_grid(EXPERIMENTS / f"{name}.yaml"), check=False)
    assert {c.task for c in added} == tasks
    assert {c.seed for c in added} == seeds
    assert {c.method for c in added} == methods
    assert not {c.path for c in added} & {c.path for c in exact}
    for cell in added:
        ours, theirs = cell.config.model_dump(), hopper[cell.obs].config.model_dump()
        assert {key for key in ours if ours[key] != theirs[key]} - {"run_id", "seed", "task"} == changed
        assert cell.config.run_id.startswith("mujoco-copos-exact.")  # lands beside the exact grid's runs


def test_the_rocksample_5_7_grid_is_the_4_4_grid_on_the_larger_board_at_the_paper_budget() -> None:
    small = {(c.method, c.seed): c for c in expand(load_grid(EXPERIMENTS / "rocksample-4-4.yaml"), check=False)}
    large = expand(load_grid(EXPERIMENTS / "rocksample-5-7.yaml"), check=False)
    assert len(large) == len(small) == 25
    for cell in large:
        twin = small[cell.method, cell.seed]
        assert (cell.task, cell.config.steps) == ("rocksample-5-7", 10_000_000)
        ours, theirs = cell.config.model_dump(), twin.config.model_dump()
        assert {key for key in ours if ours[key] != theirs[key]} <= {"run_id", "task", "steps", "copos"}
        assert ours["copos"] | {"total_steps": 0} == theirs["copos"] | {"total_steps": 0}  # COPOS plans its budget
