"""The paper's numbers (Weigand et al., arXiv 2104.10986; /work/shared/reference/PAPER_NOTES.md section 4).

Mean return of the last 40 episodes (RockSample: average *discounted* return) over 50 seeds. The
paper prints no standard errors in the notes' copy, only the means. Keys are (algo, obs) as in
`pogrl train`: "COPOS" in Table II is ("copos", "partial"), "COPOS-guided" is ("copos", "guided").
"""

from __future__ import annotations

PAPER_SEEDS = 50

# Budget (environment steps) per task in Table II; Table I's Noisy-LunarLander ran 5M (FULL_STEPS).
PAPER_STEPS: dict[str, int] = {
    "halfcheetah": 1_000_000,
    "hopper": 1_000_000,
    "inverted-double-pendulum": 1_000_000,
    "lunarlander-pomdp": 5_000_000,
    "noisy-lunarlander": 10_000_000,
    "reacher": 1_000_000,
    "rocksample-4-4": 3_000_000,
    "rocksample-5-7": 10_000_000,
    "swimmer": 1_000_000,
    "walker2d": 1_000_000,
}
FULL_STEPS: dict[str, int] = {**PAPER_STEPS, "noisy-lunarlander": 5_000_000}

# The paper reports the average discounted return (discount 0.95) on these tasks.
DISCOUNTED_TASKS = frozenset({"rocksample-4-4", "rocksample-5-7"})

Key = tuple[str, str]  # (algo, obs)

# Table II: partially observable. "-" cells of the paper are absent. The best method per task is BEST_II.
TABLE_II: dict[str, dict[Key, float]] = {
    "halfcheetah": {("copos", "partial"): 1490.79, ("copos", "guided"): 1491.02, ("ppo", "partial"): 1314.10,
                    ("ppo-lstm", "partial"): 1157.11, ("sac", "partial"): 1536.54, ("sac", "guided"): 1835.62,
                    ("trpo", "partial"): 1049.87},
    "hopper": {("copos", "partial"): 1411.96, ("copos", "guided"): 2219.61, ("ppo", "partial"): 994.93,
               ("ppo-lstm", "partial"): 955.15, ("sac", "partial"): 726.70, ("sac", "guided"): 858.00,
               ("trpo", "partial"): 1038.55},
    "inverted-double-pendulum": {("copos", "partial"): 5528.74, ("copos", "guided"): 7535.25,
                                 ("ppo", "partial"): 2629.53, ("ppo-lstm", "partial"): 935.93,
                                 ("sac", "partial"): 6661.90, ("sac", "guided"): 5922.65,
                                 ("trpo", "partial"): 5089.96},
    "lunarlander-pomdp": {("copos", "partial"): 81.03, ("copos", "guided"): 154.16, ("ppo", "partial"): -195.06,
                          ("ppo-lstm", "partial"): -272.95, ("sac", "partial"): -70.13, ("trpo", "partial"): -52.43},
    "noisy-lunarlander": {("copos", "partial"): 124.34, ("copos", "guided"): 132.74, ("ppo", "partial"): -153.24,
                          ("ppo-lstm", "partial"): -117.54, ("trpo", "partial"): 123.00},
    "reacher": {("copos", "partial"): -9.35, ("copos", "guided"): -4.69, ("ppo", "partial"): -9.66,
                ("ppo-lstm", "partial"): -14.01, ("sac", "partial"): -11.06, ("sac", "guided"): -11.58,
                ("trpo", "partial"): -9.34},
    "rocksample-4-4": {("copos", "partial"): 9.95, ("copos", "guided"): 11.83, ("trpo", "partial"): 8.57},
    "rocksample-5-7": {("copos", "partial"): 8.07, ("copos", "guided"): 9.66, ("trpo", "partial"): 8.15},
    "swimmer": {("copos", "partial"): 60.95, ("copos", "guided"): 92.63, ("ppo", "partial"): 38.04,
                ("ppo-lstm", "partial"): 35.82, ("sac", "partial"): 41.47, ("sac", "guided"): 42.25,
                ("trpo", "partial"): 67.67},
    "walker2d": {("copos", "partial"): 780.44, ("copos", "guided"): 993.29, ("ppo", "partial"): 598.23,
                 ("ppo-lstm", "partial"): 699.56, ("sac", "partial"): 1892.36, ("sac", "guided"): 1911.40,
                 ("trpo", "partial"): 862.46},
}
BEST_II: dict[str, Key] = {
    "halfcheetah": ("sac", "guided"), "hopper": ("copos", "guided"), "inverted-double-pendulum": ("copos", "guided"),
    "lunarlander-pomdp": ("copos", "guided"), "noisy-lunarlander": ("copos", "guided"),
    "reacher": ("copos", "guided"), "rocksample-4-4": ("copos", "guided"), "rocksample-5-7": ("copos", "guided"),
    "swimmer": ("copos", "guided"), "walker2d": ("sac", "guided"),
}

# Table I: fully observable (only the entries the notes quote).
TABLE_I: dict[str, dict[Key, float]] = {
    "halfcheetah": {("sac", "full"): 3830.97, ("copos", "full"): 1629.53},
    "hopper": {("sac", "full"): 2130.49, ("copos", "full"): 1899.34},
    "inverted-double-pendulum": {("copos", "full"): 8112.95},
    "lunarlander-pomdp": {("sac", "full"): 240.06, ("copos", "full"): 233.07},
    "noisy-lunarlander": {("copos", "full"): 255.61},
    "reacher": {("copos", "full"): -4.61},
    "rocksample-4-4": {("copos", "full"): 12.82, ("trpo", "full"): 9.03},
    "rocksample-5-7": {("copos", "full"): 13.13, ("trpo", "full"): 8.37},
    "swimmer": {("trpo", "full"): 114.95, ("copos", "full"): 101.03},
    "walker2d": {("sac", "full"): 3740.61},
}

# Model-based upper references quoted for RockSample (HSVI), not learned results.
HSVI: dict[str, float] = {"rocksample-4-4": 18.0, "rocksample-5-7": 23.1}


def paper_value(task: str, algo: str, obs: str) -> float | None:
    """The paper's number for a method on a task, or None where the paper has none."""
    table = TABLE_I if obs == "full" else TABLE_II
    return table.get(task, {}).get((algo, obs))


def paper_label(algo: str, obs: str) -> str:
    """The paper's column name: COPOS, COPOS-guided, PPO-LSTM, ... (full: "COPOS (full)")."""
    name = {"copos": "COPOS", "trpo": "TRPO", "ppo": "PPO", "ppo-lstm": "PPO-LSTM", "sac": "SAC"}.get(algo, algo)
    return {"guided": f"{name}-guided", "full": f"{name} (full)"}.get(obs, name)


def paper_steps(task: str, obs: str) -> int | None:
    return (FULL_STEPS if obs == "full" else PAPER_STEPS).get(task)
