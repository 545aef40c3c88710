"""Linear probes, fitted in closed form and scored on held-out episodes: the generic toolkit
behind every "does this vector know that?" question of the book (chapter 05 asks it of
Intention Communication's latent states, plans and messages).

A *probe* is a linear map fitted by ridge regression from some features (an internal vector, a
one-hot message) to something about the world (a grid cell, a class such as an action). It is
trained on some episodes and scored on others (:func:`episode_split` holds out whole episodes,
so steps of one episode, which are correlated, never sit on both sides). A probe's score means
little alone: it is read beside the constant answers a probe from uninformative features
would reach (:func:`majority_cell_accuracy`, :func:`mean_cell_accuracy`, and the
``majority`` of :func:`probe_classes`). A discrete message can also be read by a lookup table
(:func:`probe_lookup`), the decoder that assumes nothing about the code's layout.

Nothing here knows about agents or traces: inputs are plain arrays, rows are samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class RidgeProbe:
    """A fitted linear map ``y = x W + b``."""

    weight: np.ndarray
    """``(features, outputs)``."""
    bias: np.ndarray
    """``(outputs,)``."""

    def predict(self, x: np.ndarray) -> np.ndarray:
        """``(n, features) -> (n, outputs)``."""
        return np.asarray(x, dtype=np.float64) @ self.weight + self.bias


def fit_ridge(x: np.ndarray, y: np.ndarray, alpha: float = 1.0) -> RidgeProbe:
    """Ridge regression in closed form, ``W = (Xc'Xc + alpha I)^-1 Xc'Yc`` on centred data,
    with an unpenalised intercept: the linear probe, cheap and deterministic (no optimiser,
    so a score never depends on a training schedule)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or y.ndim not in (1, 2) or x.shape[0] != y.shape[0]:
        raise ValueError(
            f"fit_ridge needs x of shape (n, features) and y of shape (n,) or (n, outputs), "
            f"got {x.shape} and {y.shape}"
        )
    if x.shape[0] < 1:
        raise ValueError("fit_ridge needs at least one sample, got 0")
    if not (math.isfinite(alpha) and alpha >= 0):
        raise ValueError(f"alpha must be a finite number >= 0, got {alpha!r}")
    y2 = y.reshape(len(y), -1)
    mx, my = x.mean(0), y2.mean(0)
    xc, yc = x - mx, y2 - my
    gram = xc.T @ xc + alpha * np.eye(x.shape[1])
    weight = np.linalg.lstsq(gram, xc.T @ yc, rcond=None)[0]  # lstsq: safe if singular
    return RidgeProbe(weight, my - mx @ weight)


def r2_score(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """Coefficient of determination ``1 - SS_res / SS_tot``, averaged over output columns
    (a column with no variance counts 1 if predicted exactly, else 0): how much of the
    target's spread a probe explains, beyond predicting its mean."""
    t = np.asarray(y_true, dtype=np.float64).reshape(len(y_true), -1)
    p = np.asarray(y_pred, dtype=np.float64).reshape(len(y_pred), -1)
    if t.shape != p.shape or len(t) == 0:
        raise ValueError(f"r2_score needs equal, non-empty shapes, got {t.shape} and {p.shape}")
    ss_res = ((t - p) ** 2).sum(0)
    ss_tot = ((t - t.mean(0)) ** 2).sum(0)
    safe = np.where(ss_tot > 0, ss_tot, 1.0)
    r2 = np.where(ss_tot > 0, 1.0 - ss_res / safe, (ss_res == 0).astype(float))
    return float(r2.mean())


def cell_accuracy(y_true: np.ndarray, y_pred: np.ndarray, grid_size: int) -> float:
    """The fraction of predicted (row, col) that, rounded to the nearest cell of the grid,
    are exactly the true cell: a position probe's score in the grid's own terms."""
    t = np.asarray(y_true).reshape(-1, 2)
    p = np.clip(np.rint(np.asarray(y_pred, dtype=np.float64)), 0, grid_size - 1).reshape(-1, 2)
    if t.shape != p.shape or len(t) == 0:
        raise ValueError(f"cell_accuracy needs equal, non-empty shapes, got {t.shape}, {p.shape}")
    return float((t == p).all(-1).mean())


def episode_split(episode: np.ndarray, test_fraction: float = 0.3, seed: int = 0) -> np.ndarray:
    """A boolean test mask over rows that holds out whole episodes (a random
    ``test_fraction`` of them), so that a probe is never scored on steps of an episode it saw."""
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test_fraction must be in (0, 1), got {test_fraction!r}")
    ids = np.unique(episode)
    if len(ids) < 2:
        raise ValueError(f"episode_split needs at least 2 episodes, got {len(ids)}")
    rng = np.random.default_rng(seed)
    n_test = min(max(1, round(test_fraction * len(ids))), len(ids) - 1)
    test_ids = rng.choice(ids, size=n_test, replace=False)
    return np.isin(episode, test_ids)


def one_hot(symbols: np.ndarray, n_sym: int) -> np.ndarray:
    """``(n, C)`` symbols in ``0..n_sym-1`` -> ``(n, C * n_sym)`` concatenated one-hot codes:
    discrete messages as features a linear probe can read without assuming an order."""
    s = np.asarray(symbols)
    if s.ndim != 2 or (s.size and (s.min() < 0 or s.max() >= n_sym)):
        raise ValueError(f"one_hot needs (n, C) symbols in 0..{n_sym - 1}, got shape {s.shape}")
    return np.eye(n_sym)[s].reshape(len(s), -1)


def probe_cells(
    x: np.ndarray, cells: np.ndarray, test: np.ndarray, grid_size: int, alpha: float = 1.0
) -> dict[str, float]:
    """Fit a ridge probe from ``x`` to (row, col) ``cells`` on the rows not in ``test`` and
    score it on ``test``: cell accuracy, R^2 and the number of test rows."""
    test = np.asarray(test, dtype=bool)
    if test.all() or not test.any():
        raise ValueError("probe_cells needs both training and test rows")
    probe = fit_ridge(x[~test], cells[~test], alpha)
    pred = probe.predict(x[test])
    return {
        "accuracy": cell_accuracy(cells[test], pred, grid_size),
        "R2": r2_score(cells[test], pred),
        "n_test": int(test.sum()),
    }


def probe_classes(
    x: np.ndarray, labels: np.ndarray, test: np.ndarray, n_classes: int, alpha: float = 1.0
) -> dict[str, float]:
    """A linear classifier by ridge regression on one-hot targets (argmax of the fitted
    scores), trained on the rows not in ``test``; its held-out accuracy, and the accuracy of
    always answering the training rows' most frequent class (the level it must beat)."""
    test = np.asarray(test, dtype=bool)
    labels = np.asarray(labels)
    if test.all() or not test.any():
        raise ValueError("probe_classes needs both training and test rows")
    if labels.min() < 0 or labels.max() >= n_classes:
        raise ValueError(
            f"labels must lie in 0..{n_classes - 1}, got {labels.min()}..{labels.max()}"
        )
    probe = fit_ridge(x[~test], np.eye(n_classes)[labels[~test]], alpha)
    pred = probe.predict(x[test]).argmax(-1)
    majority = np.bincount(labels[~test], minlength=n_classes).argmax()
    return {
        "accuracy": float((pred == labels[test]).mean()),
        "majority": float((labels[test] == majority).mean()),
        "n_test": int(test.sum()),
    }


def mean_cell_accuracy(cells: np.ndarray, test: np.ndarray, grid_size: int) -> float:
    """Held-out accuracy of always answering the training rows' mean cell, rounded: what a
    ridge probe from uninformative features predicts."""
    test = np.asarray(test, dtype=bool)
    mean = cells[~test].reshape(-1, 2).mean(0)
    return cell_accuracy(cells[test], np.tile(mean, (int(test.sum()), 1)), grid_size)


def majority_cell_accuracy(cells: np.ndarray, test: np.ndarray) -> float:
    """Held-out accuracy of always answering the most frequent training cell: the other
    constant answer a position probe must beat."""
    test = np.asarray(test, dtype=bool)
    train_cells, counts = np.unique(cells[~test].reshape(-1, 2), axis=0, return_counts=True)
    mode = train_cells[counts.argmax()]
    return float((cells[test].reshape(-1, 2) == mode).all(-1).mean())


def probe_lookup(symbols: np.ndarray, labels: np.ndarray, test: np.ndarray) -> dict[str, float]:
    """The best decoder of a discrete message, scored on held-out rows: each message seen in
    training answers its most frequent training label, an unseen one the training rows' most
    frequent label. Unlike a linear probe it assumes nothing about how the code is laid out, so
    what it misses the message does not say; returns the accuracy, the majority answer's
    (the level it must beat) and the number of test rows."""
    test = np.asarray(test, dtype=bool)
    symbols, labels = np.asarray(symbols), np.asarray(labels)
    if symbols.shape != labels.shape or symbols.ndim != 1:
        raise ValueError(
            f"probe_lookup needs 1-D symbols and labels of one length, got shapes "
            f"{symbols.shape} and {labels.shape}"
        )
    if test.shape != labels.shape or test.all() or not test.any():
        raise ValueError("probe_lookup needs a test mask with both training and test rows")
    sym_ids, sym = np.unique(symbols, return_inverse=True)
    lab_ids, lab = np.unique(labels, return_inverse=True)
    counts = np.zeros((len(sym_ids), len(lab_ids)), dtype=np.int64)
    np.add.at(counts, (sym[~test], lab[~test]), 1)
    majority = counts.sum(0).argmax()
    answer = np.where(counts.sum(1) > 0, counts.argmax(1), majority)
    return {
        "accuracy": float((answer[sym[test]] == lab[test]).mean()),
        "majority": float((lab[test] == majority).mean()),
        "n_test": int(test.sum()),
    }
