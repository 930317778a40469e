"""Experiments: a grid of runs (task x algo x obs x seed x override) from one YAML config."""

from pogrl.experiments.grid import CELLS_FILE, GRID_FILE, Cell, deep_merge, expand, n_mix_samples, select
from pogrl.experiments.runner import CellResult, CellState, GridResult, cell_state, run_grid
from pogrl.experiments.schema import GridConfig, GridError, Override, load_grid, parse_grid

__all__ = [
    "CELLS_FILE", "GRID_FILE", "Cell", "CellResult", "CellState", "GridConfig", "GridError", "GridResult", "Override",
    "cell_state", "deep_merge", "expand", "load_grid", "n_mix_samples", "parse_grid", "run_grid", "select",
]
