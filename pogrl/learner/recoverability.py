"""How much of a hidden state an input recovers: held-out R^2 of linear and MLP regressions.

The probe fits the hidden full-observation entries from the partial view's input (the newest frame
alone, or the whole history window) on some episodes and scores the fit on the others.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

Regressor = str  # "linear" or "mlp"
REGRESSORS: tuple[Regressor, ...] = ("linear", "mlp")


@dataclass(frozen=True)
class ProbeSettings:
    test_every: int = 5  # episode k is held out when k % test_every == 0 (and the MLP's validation when 1)
    ridge: float = 1e-4  # L2 penalty on standardised features, per training row
    hidden: tuple[int, ...] = (128, 128)  # MLP hidden layers (ReLU)
    epochs: int = 40
    batch_size: int = 256
    learning_rate: float = 1e-3
    seed: int = 0


def held_out(episode: np.ndarray, test_every: int) -> np.ndarray:
    """[n] bool, true for rows of held-out episodes. Splitting by episode keeps neighbouring,
    nearly identical steps from landing on both sides."""
    if test_every < 2:
        raise ValueError(f"test_every must be at least 2, got {test_every}")
    test = np.asarray(episode) % test_every == 0
    if test.all() or not test.any():
        raise ValueError("the probe needs at least one training and one held-out episode; collect more episodes")
    return test


def r2_scores(truth: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """Per column: 1 - SS_res / SS_tot about the column's own mean; nan where the column is constant."""
    residual = ((truth - predicted) ** 2).sum(axis=0)
    spread = ((truth - truth.mean(axis=0)) ** 2).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(spread > 1e-12, 1.0 - residual / np.where(spread > 1e-12, spread, 1.0), np.nan)


@dataclass(frozen=True)
class _Standardiser:
    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def of(cls, rows: np.ndarray) -> _Standardiser:
        std = rows.std(axis=0)
        return cls(rows.mean(axis=0), np.where(std > 1e-8, std, 1.0))

    def apply(self, rows: np.ndarray) -> np.ndarray:
        return (rows - self.mean) / self.std

    def undo(self, rows: np.ndarray) -> np.ndarray:
        return rows * self.std + self.mean


def fit_predict(regressor: Regressor, x_train: np.ndarray, y_train: np.ndarray, x_test: np.ndarray,
                settings: ProbeSettings, validation: np.ndarray | None = None) -> np.ndarray:
    """Fit y from x on the training rows; predictions for the test rows, in y's units.

    `validation` ([n_train] bool) sets training rows aside for the MLP to stop early on: it keeps
    the epoch with the lowest validation error. The linear fit uses every training row."""
    x_scale, y_scale = _Standardiser.of(x_train), _Standardiser.of(y_train)
    xs, ys, xt = x_scale.apply(x_train), y_scale.apply(y_train), x_scale.apply(x_test)
    if regressor == "linear":
        gram = xs.T @ xs + settings.ridge * len(xs) * np.eye(xs.shape[1])
        return y_scale.undo(xt @ np.linalg.solve(gram, xs.T @ ys))
    if regressor == "mlp":
        return y_scale.undo(_mlp(xs, ys, xt, settings, validation))
    raise ValueError(f"unknown regressor {regressor!r}; known: {', '.join(REGRESSORS)}")


def _mlp(xs: np.ndarray, ys: np.ndarray, xt: np.ndarray, settings: ProbeSettings,
         validation: np.ndarray | None) -> np.ndarray:
    generator = torch.Generator().manual_seed(settings.seed)
    torch.manual_seed(settings.seed)
    layers: list[nn.Module] = []
    width = xs.shape[1]
    for size in settings.hidden:
        layers += [nn.Linear(width, size), nn.ReLU()]
        width = size
    net = nn.Sequential(*layers, nn.Linear(width, ys.shape[1]))
    optimiser = torch.optim.Adam(net.parameters(), lr=settings.learning_rate)
    x, y = torch.as_tensor(xs, dtype=torch.float32), torch.as_tensor(ys, dtype=torch.float32)
    keep = torch.ones(len(x), dtype=torch.bool) if validation is None else torch.as_tensor(~validation)
    x_fit, y_fit, x_val, y_val = x[keep], y[keep], x[~keep], y[~keep]
    best, best_state = math.inf, copy.deepcopy(net.state_dict())
    for _ in range(settings.epochs):
        for batch in torch.randperm(len(x_fit), generator=generator).split(settings.batch_size):
            loss = ((net(x_fit[batch]) - y_fit[batch]) ** 2).mean()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
        if len(x_val):
            with torch.no_grad():
                error = float(((net(x_val) - y_val) ** 2).mean())
            if error < best:
                best, best_state = error, copy.deepcopy(net.state_dict())
    if len(x_val):
        net.load_state_dict(best_state)
    with torch.no_grad():
        return net(torch.as_tensor(xt, dtype=torch.float32)).numpy().astype(np.float64)


def recoverability(inputs: dict[str, np.ndarray], targets: np.ndarray, episode: np.ndarray,
                   settings: ProbeSettings) -> dict[str, dict[Regressor, np.ndarray]]:
    """Held-out R^2 per target column, for every named input and regressor."""
    test = held_out(episode, settings.test_every)
    validation = np.asarray(episode)[~test] % settings.test_every == 1
    if validation.all() or not validation.any():
        validation = None
    y = np.asarray(targets, dtype=np.float64)
    scores: dict[str, dict[Regressor, np.ndarray]] = {}
    for name, rows in inputs.items():
        x = np.asarray(rows, dtype=np.float64)
        scores[name] = {
            regressor: r2_scores(y[test], fit_predict(regressor, x[~test], y[~test], x[test], settings, validation))
            for regressor in REGRESSORS
        }
    return scores
