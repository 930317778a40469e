from pogrl.services.config.settings import build_config
from pogrl.services.runtime.result_line import result_line


def test_rocksample_line_shows_the_exit_only_value_and_the_paper() -> None:
    config = build_config({"task": "rocksample-4-4", "algo": "copos", "obs": "guided"})
    line = result_line(config, {"discounted_return_last40": 9.1234, "p_partial_final": 1.0})
    assert line == ("result: discounted_return_last40 9.12 (partial view, last 40 training episodes); "
                    "exit-only 8.57; paper COPOS-guided 11.83")


def test_a_task_without_references_shows_its_return_only() -> None:
    config = build_config({"task": "cartpole", "obs": "full"})
    assert result_line(config, {"return_last40": None, "p_partial_final": 0.0}) == (
        "result: return_last40 - (full view, last 40 training episodes)")
