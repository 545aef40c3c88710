"""What an Intention Communication agent carries inside (book chapter 05): record its latent
states, imagined plans, attention weights and messages while it plays, and read them with
linear probes.

A *probe* is a linear map fitted by ridge regression (closed form) from an internal vector to
something about the world, trained on some episodes and scored on others. If a linear readout
of the imagined state ``z_{t+k}`` finds the agent's real position ``k`` steps later better than
a readout of the present ``z_t`` does, the transition model is a world model in the sense that
matters; if not, the "plan" is only a learned feature of the present. The same probes read the
messages: what does a message say about the sender's goals, position and actions?

Recorded arrays are indexed ``(row, agent, ...)``: one row per step that belongs to an episode,
sorted by episode then step, so the rows of one episode are contiguous.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import torch
from torch import nn

from .env.core import ACTION_NAMES, MOVES, NUM_ACTIONS

if TYPE_CHECKING:
    from .train import Config


# ---------------------------------------------------------------------------- the recording
@dataclass
class ICTrace:
    """Every step of ``E`` episodes played by an Intention Communication team, flattened to
    ``N`` rows (one per episode step), each with both agents' internals and the true state."""

    episode: np.ndarray
    """``(N,)``: the episode (environment) of each row."""
    step: np.ndarray
    """``(N,)``: the step ``t`` within the episode, 0 first."""
    z: np.ndarray
    """``(N, 2, D)``: each agent's encoder output ``z_t``."""
    plan: np.ndarray
    """``(N, 2, H, D)``: the imagined trajectory ``tau = <z_{t+1}, ..., z_{t+H}>``."""
    imagined: np.ndarray
    """``(N, 2, H)``: the imagined actions ``a~_t, ..., a~_{t+H-1}`` behind the plan."""
    attention: np.ndarray
    """``(N, 2, H, H)``: the MGN's attention weights (row i: how plan step i attends over j)."""
    message_logits: np.ndarray
    """``(N, 2, N_comp, N_sym)``: the logits of the message policy."""
    sent: np.ndarray
    """``(N, 2, N_comp)``: the message each agent sent at step t (heard by its mate at t+1)."""
    received: np.ndarray
    """``(N, 2, N_comp)``: the message each agent heard at step t (after any ablation)."""
    actions: np.ndarray
    """``(N, 2)``: the real action each agent took at step t."""
    positions: np.ndarray
    """``(N, 2, 2)``: each agent's (row, col) when it chose its step-t action."""
    next_positions: np.ndarray
    """``(N, 2, 2)``: each agent's (row, col) after the step-t joint move."""
    obs: np.ndarray
    """``(N, 2, obs_dim)``: each agent's newest observation frame at step t."""
    goals: np.ndarray
    """``(E, 2, 2)``: the (row, col) of goal 0 and goal 1 of each episode."""
    swap: np.ndarray
    """``(E,)``: whether agent 1 saw the goals in swapped order (its goal_a is goal 1)."""
    success: np.ndarray
    """``(E,)``: whether the episode ended in success."""
    grid_size: int
    """X of the X x X grid."""
    partially_observable: bool
    """Whether ``obs`` ends with the three visibility flags (mate, goal_a, goal_b)."""

    @property
    def rows(self) -> int:
        """Number of recorded (episode, step) rows."""
        return int(self.episode.shape[0])

    @property
    def episodes(self) -> int:
        """Number of episodes recorded."""
        return int(self.goals.shape[0])

    @property
    def horizon(self) -> int:
        """H, the number of imagined steps."""
        return int(self.plan.shape[2])


class _Hooks:
    """Forward hooks on the encoder, ITGM and MGN that keep each call's outputs (agent-major
    inside the model, turned to ``(N, 2, ...)`` here)."""

    def __init__(self, agent: nn.Module) -> None:
        self.out: dict[str, torch.Tensor] = {}
        self.handles = [
            agent.encoder.register_forward_hook(self._keep("z")),
            agent.itgm.register_forward_hook(self._keep_itgm),
            agent.mgn.register_forward_hook(self._keep_mgn),
        ]

    def _keep(self, name: str):
        def hook(module: nn.Module, args: tuple, output: torch.Tensor) -> None:
            self.out[name] = output.detach().transpose(0, 1)

        return hook

    def _keep_itgm(self, module: nn.Module, args: tuple, output: tuple) -> None:
        tau, actions = output
        self.out["plan"] = tau.detach().transpose(0, 1)
        self.out["imagined"] = actions.detach().transpose(0, 1)

    def _keep_mgn(self, module: nn.Module, args: tuple, output: torch.Tensor) -> None:
        self.out["message_logits"] = output.detach().transpose(0, 1)
        self.out["attention"] = module.last_attention.transpose(0, 1)

    def remove(self) -> None:
        """Detach every hook from the agent."""
        for handle in self.handles:
            handle.remove()


@torch.no_grad()
def record_ic_episodes(
    agent: nn.Module,
    cfg: Config,
    episodes: int = 500,
    seed: int = 2024,
    greedy: bool = False,
    ablate: str = "none",
) -> ICTrace:
    """Play one episode in each of ``episodes`` environments of ``cfg`` with the training
    code's ``Runner`` and record every step: the true positions from the core and the agent's
    internals from forward hooks (so nothing of the model or the loop is re-implemented)."""
    from .train import Runner

    for name in ("encoder", "itgm", "mgn"):
        if not isinstance(getattr(agent, name, None), nn.Module):
            raise ValueError(
                f"record_ic_episodes needs an IntentionAgent (with encoder, itgm and mgn), "
                f"got a {type(agent).__name__} without {name!r}"
            )
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an int >= 1, got {episodes!r}")
    runner = Runner(agent, cfg, episodes, seed=seed, ablate=ablate, greedy=greedy)
    runner.reset()
    core = runner.core
    obs_dim = core.config.obs_dim
    goals = core.goals.long().cpu().numpy().copy()
    swap = core.swap.cpu().numpy().copy()
    alive = torch.ones(episodes, dtype=torch.bool)
    success = torch.zeros(episodes, dtype=torch.bool)
    keys = ("z", "plan", "imagined", "attention", "message_logits", "sent", "received",
            "actions", "positions", "next_positions", "obs", "episode", "step")  # fmt: skip
    cols: dict[str, list[torch.Tensor]] = {k: [] for k in keys}
    hooks = _Hooks(agent)
    try:
        for t in range(cfg.max_cycles):
            before = core.agents.long().clone()
            rec = runner.step(autoreset=False)
            idx = alive.nonzero().squeeze(1).to(runner.device)
            got = {
                **hooks.out, "sent": rec["messages"], "received": rec["received"],
                "actions": rec["actions"], "positions": before,
                "next_positions": core.agents.long(), "obs": rec["stack"][..., -obs_dim:],
            }  # fmt: skip
            for k in keys[:-2]:
                cols[k].append(got[k].index_select(0, idx).cpu().clone())
            cols["episode"].append(idx.cpu().clone())
            cols["step"].append(torch.full_like(idx, t).cpu())
            success |= rec["terminated"].cpu() & alive
            alive &= ~rec["done"].cpu()
            if not bool(alive.any()):
                break
    finally:
        hooks.remove()
    flat = {k: torch.cat(v).numpy() for k, v in cols.items()}
    order = np.lexsort((flat["step"], flat["episode"]))  # by episode, then step
    flat = {k: v[order] for k, v in flat.items()}
    return ICTrace(
        **flat, goals=goals, swap=swap, success=success.numpy(), grid_size=cfg.grid_size,
        partially_observable=core.config.partially_observable,
    )  # fmt: skip


# ---------------------------------------------------------------------------- targets
def future_positions(trace: ICTrace, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Each agent's real (row, col) ``k`` steps after each row's step, ``(N, 2, 2)``, and
    ``(N,)`` whether the episode lasts that long (``k = 0``: the position at t)."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ValueError(f"k must be an int >= 0, got {k!r}")
    if k == 0:
        return trace.positions.copy(), np.ones(trace.rows, dtype=bool)
    n = trace.rows
    src = np.arange(n) + (k - 1)  # the row of step t+k-1, whose next position is step t+k's
    inside = src < n
    src = np.minimum(src, n - 1)
    valid = inside & (trace.episode[src] == trace.episode) & (trace.step[src] == trace.step + k - 1)
    return trace.next_positions[src], valid


def walk_actions(positions: np.ndarray, actions: np.ndarray, grid_size: int) -> np.ndarray:
    """Where ``actions`` ``(..., K)`` lead from ``positions`` ``(..., 2)`` on the real grid,
    walls included: the plan's imagined actions taken literally."""
    moves = np.asarray(MOVES)
    if actions.shape[:-1] != positions.shape[:-1]:
        raise ValueError(
            f"actions {actions.shape} and positions {positions.shape} must share leading axes"
        )
    out = positions.astype(np.int64).copy()
    for j in range(actions.shape[-1]):
        out = np.clip(out + moves[actions[..., j]], 0, grid_size - 1)
    return out


def goals_in_view(trace: ICTrace) -> np.ndarray:
    """``(N, 2 agents, 2 slots, 2)``: the (row, col) of goal_a and goal_b as each agent
    orders them (agent 1's order is swapped where the episode's ``swap`` is set)."""
    g = trace.goals[trace.episode]  # (N, 2 goals, 2)
    sw = trace.swap[trace.episode]
    agent1 = np.where(sw[:, None, None], g[:, ::-1], g)
    return np.stack((g, agent1), axis=1)


def goal_visible(trace: ICTrace) -> np.ndarray:
    """``(N, 2 agents, 2 slots)``: whether each agent sees its goal_a and goal_b at step t
    (always, when the grid is fully observable)."""
    if not trace.partially_observable:
        return np.ones((trace.rows, 2, 2), dtype=bool)
    return trace.obs[..., -2:] > 0.5


# ---------------------------------------------------------------------------- the probe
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
    with an unpenalised intercept: the linear probe of this module."""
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
    (a column with no variance counts 1 if predicted exactly, else 0)."""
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
    are exactly the true cell."""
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
    """``(n, C)`` symbols in ``0..n_sym-1`` -> ``(n, C * n_sym)`` concatenated one-hot codes."""
    s = np.asarray(symbols)
    if s.ndim != 2 or (s.size and (s.min() < 0 or s.max() >= n_sym)):
        raise ValueError(f"one_hot needs (n, C) symbols in 0..{n_sym - 1}, got shape {s.shape}")
    return np.eye(n_sym)[s].reshape(len(s), -1)


def probe_cells(
    x: np.ndarray, cells: np.ndarray, test: np.ndarray, grid_size: int, alpha: float = 1.0
) -> dict[str, float]:
    """Fit a ridge probe from ``x`` to (row, col) ``cells`` on the rows not in ``test`` and
    score it on ``test``: cell accuracy and R^2."""
    test = np.asarray(test, dtype=bool)
    if test.all() or not test.any():
        raise ValueError("probe_cells needs both training and test rows")
    probe = fit_ridge(x[~test], cells[~test], alpha)
    pred = probe.predict(x[test])
    return {"accuracy": cell_accuracy(cells[test], pred, grid_size),
            "R2": r2_score(cells[test], pred), "n_test": int(test.sum())}  # fmt: skip


def probe_classes(
    x: np.ndarray, labels: np.ndarray, test: np.ndarray, n_classes: int, alpha: float = 1.0
) -> dict[str, float]:
    """A linear classifier by ridge regression on one-hot targets (argmax of the fitted
    scores), trained on the rows not in ``test``; its held-out accuracy, and the accuracy of
    always answering the training rows' most frequent class."""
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
    return {"accuracy": float((pred == labels[test]).mean()),
            "majority": float((labels[test] == majority).mean()), "n_test": int(test.sum())}  # fmt: skip


def mean_cell_accuracy(cells: np.ndarray, test: np.ndarray, grid_size: int) -> float:
    """Held-out accuracy of always answering the training rows' mean cell, rounded: what a
    ridge probe from uninformative features predicts."""
    test = np.asarray(test, dtype=bool)
    mean = cells[~test].reshape(-1, 2).mean(0)
    return cell_accuracy(cells[test], np.tile(mean, (int(test.sum()), 1)), grid_size)


def majority_cell_accuracy(cells: np.ndarray, test: np.ndarray) -> float:
    """Held-out accuracy of always answering the most frequent training cell."""
    test = np.asarray(test, dtype=bool)
    train_cells, counts = np.unique(cells[~test].reshape(-1, 2), axis=0, return_counts=True)
    mode = train_cells[counts.argmax()]
    return float((cells[test].reshape(-1, 2) == mode).all(-1).mean())


# ---------------------------------------------------------------------------- chapter tables
def plan_position_probes(trace: ICTrace, test: np.ndarray, alpha: float = 1.0) -> pd.DataFrame:
    """Does the imagined ``z_{t+k}`` know where the agent will be? For each agent and
    ``k = 1..H``: a probe from ``z_{t+k}`` to the real position at ``t+k``, the same probe from
    the present ``z_t``, the imagined actions walked on the real grid, and "has not moved"
    (the position at t); plus the probe from ``z_t`` to the present position (``k = 0``)."""
    rows = []
    x_size = trace.grid_size
    for agent in (0, 1):
        z = trace.z[:, agent]
        for k in range(trace.horizon + 1):
            target, valid = future_positions(trace, k)
            target = target[:, agent]
            te = test & valid
            if not te.any() or not (~test & valid).any():
                continue
            sources = {"current z_t": z}
            if k >= 1:
                sources = {"imagined z_(t+k)": trace.plan[:, agent, k - 1], **sources}
            for name, x in sources.items():  # fitted and scored on the rows where t+k exists
                score = probe_cells(x[valid], target[valid], test[valid], x_size, alpha)
                rows.append({"agent": agent, "k": k, "source": name, **score})
            if k >= 1:
                now = trace.positions[te, agent]
                walked = walk_actions(trace.positions[:, agent], trace.imagined[:, agent, :k],
                                      x_size)[te]  # fmt: skip
                for name, pred in (("imagined actions walked", walked), ("has not moved", now)):
                    rows.append({"agent": agent, "k": k, "source": name,
                                 "accuracy": cell_accuracy(target[te], pred, x_size),
                                 "R2": r2_score(target[te], pred), "n_test": int(te.sum())})  # fmt: skip
    return pd.DataFrame(rows)


def message_probes(trace: ICTrace, test: np.ndarray, alpha: float = 1.0) -> pd.DataFrame:
    """What a sent message says, per sender: held-out accuracy of a linear probe from the
    message's one-hot code, of the same probe from the sender's own ``z_t`` (what it could have
    said), and of two constant answers (the most frequent training value, and for cells the
    rounded mean cell), for the goals it sees, its position now and at the plan's end (with the
    probes' R^2), and its action at t and at t+1."""
    n_sym = trace.message_logits.shape[-1]
    x_size = trace.grid_size
    view = goals_in_view(trace)
    seen = goal_visible(trace)
    h = trace.horizon
    end, end_valid = future_positions(trace, h)
    nxt = np.minimum(np.arange(trace.rows) + 1, trace.rows - 1)
    next_valid = (trace.episode[nxt] == trace.episode) & (trace.step[nxt] == trace.step + 1)
    rows = []
    for agent in (0, 1):
        code = one_hot(trace.sent[:, agent], n_sym)
        z = trace.z[:, agent]
        cell_targets = {
            "goal_a position (when seen)": (view[:, agent, 0], seen[:, agent, 0]),
            "goal_b position (when seen)": (view[:, agent, 1], seen[:, agent, 1]),
            "own position at t": (trace.positions[:, agent], np.ones(trace.rows, dtype=bool)),
            f"own position at t+{h}": (end[:, agent], end_valid),
        }
        for target, (cells, mask) in cell_targets.items():
            if not (mask & test).any() or not (mask & ~test).any():
                continue
            m, c, te = code[mask], cells[mask], test[mask]
            from_m = probe_cells(m, c, te, x_size, alpha)
            from_z = probe_cells(z[mask], c, te, x_size, alpha)
            rows.append({
                "sender": agent, "target": target, "kind": "cell",
                "from message": from_m["accuracy"], "from z_t": from_z["accuracy"],
                "majority": majority_cell_accuracy(c, te),
                "mean cell": mean_cell_accuracy(c, te, x_size),
                "R2 from message": from_m["R2"], "R2 from z_t": from_z["R2"],
                "n_test": int(te.sum()),
            })  # fmt: skip
        action_targets = {
            "own action at t": (trace.actions[:, agent], np.ones(trace.rows, dtype=bool)),
            "own action at t+1": (trace.actions[nxt, agent], next_valid),
        }
        for target, (labels, mask) in action_targets.items():
            if not (mask & test).any() or not (mask & ~test).any():
                continue
            m, lab, te = code[mask], labels[mask], test[mask]
            from_m = probe_classes(m, lab, te, len(MOVES), alpha)
            from_z = probe_classes(z[mask], lab, te, len(MOVES), alpha)
            rows.append({
                "sender": agent, "target": target, "kind": "action",
                "from message": from_m["accuracy"], "from z_t": from_z["accuracy"],
                "majority": from_m["majority"], "n_test": from_m["n_test"],
            })  # fmt: skip
    return pd.DataFrame(rows)


def _entropy_bits(p: np.ndarray) -> np.ndarray:
    """Entropy in bits of distributions along the last axis."""
    q = np.clip(p, 1e-300, 1.0)
    return -(p * np.log2(q)).sum(-1)


def message_statistics(trace: ICTrace) -> tuple[np.ndarray, pd.DataFrame]:
    """How the channel is used: the frequency of each symbol per sender and component,
    ``(2, N_comp, N_sym)``, and per sender and component the entropy of the sent symbols
    ``H(M^k)`` (from the mean message policy over the visited steps), the mean entropy of the
    policy at a step ``H(M^k | plan)``, and their difference, the information
    ``I(M^k; plan)`` the component carries about the plan it summarises, in bits: since the
    message depends on the world only through the plan, no probe can find more in it."""
    n_sym = trace.message_logits.shape[-1]
    freq = np.stack([
        np.stack([np.bincount(trace.sent[:, a, c], minlength=n_sym) / trace.rows
                  for c in range(trace.sent.shape[-1])])
        for a in (0, 1)
    ])  # fmt: skip
    logits = torch.as_tensor(trace.message_logits, dtype=torch.float64)
    probs = torch.softmax(logits, -1).numpy()  # (N, 2, C, S)
    marginal = _entropy_bits(probs.mean(0))  # (2, C)
    conditional = _entropy_bits(probs).mean(0)  # (2, C)
    rows = [
        {"sender": a, "component": c, "H(M) bits": marginal[a, c],
         "H(M | plan) bits": conditional[a, c],
         "I(M; plan) bits": marginal[a, c] - conditional[a, c],
         "most frequent symbol share": freq[a, c].max()}
        for a in (0, 1) for c in range(marginal.shape[1])
    ]  # fmt: skip
    return freq, pd.DataFrame(rows)


@torch.no_grad()
def imagine_each_action(agent: nn.Module, z: np.ndarray) -> np.ndarray:
    """``(N, 2, D)`` present states -> ``(N, 2, A, H, D)``: the plan the agent's own ITGM
    imagines if every imagined action were action ``a`` (the module itself, replaying fixed
    actions), for a counterfactual test of the transition model."""
    zt = torch.as_tensor(np.asarray(z), dtype=torch.float32)
    if zt.ndim != 3 or zt.shape[1] != 2:
        raise ValueError(f"z must be (N, 2, D), got shape {tuple(zt.shape)}")
    zt = zt.transpose(0, 1)  # agent-major, as inside the model
    n, h = zt.shape[1], agent.itgm.horizon
    plans = []
    for a in range(NUM_ACTIONS):
        fixed = torch.full((2, n, h), a, dtype=torch.long)
        tau, _ = agent.itgm(zt, agent.policy, imagined=fixed)
        plans.append(tau.transpose(0, 1))  # (N, 2, H, D)
    return torch.stack(plans, 2).numpy()


def counterfactual_moves(
    agent: nn.Module, trace: ICTrace, test: np.ndarray, alpha: float = 1.0
) -> pd.DataFrame:
    """Does the transition model move the agent? Fit the probe from the imagined ``z_{t+k}``
    to the real position at ``t+k`` on the training episodes, then decode, on the test
    episodes, the plans imagined for "repeat action a for k steps" (:func:`imagine_each_action`).
    Per agent, ``k`` and action: the mean decoded displacement from the position at t, beside
    the displacement the same actions make on the real grid (walls included)."""
    plans = imagine_each_action(agent, trace.z[test])  # (n, 2, A, H, D)
    rows = []
    for agent_index in (0, 1):
        now = trace.positions[test, agent_index]
        for k in range(1, trace.horizon + 1):
            target, valid = future_positions(trace, k)
            fit = ~test & valid
            if not fit.any():
                continue
            probe = fit_ridge(trace.plan[fit, agent_index, k - 1], target[fit, agent_index], alpha)
            for a in range(NUM_ACTIONS):
                decoded = probe.predict(plans[:, agent_index, a, k - 1]) - now
                walked = walk_actions(now, np.full((len(now), k), a), trace.grid_size) - now
                rows.append({
                    "agent": agent_index, "k": k, "action": ACTION_NAMES[a],
                    "decoded d_row": decoded[:, 0].mean(), "decoded d_col": decoded[:, 1].mean(),
                    "real d_row": walked[:, 0].mean(), "real d_col": walked[:, 1].mean(),
                })  # fmt: skip
    return pd.DataFrame(rows)


def mean_attention(trace: ICTrace) -> np.ndarray:
    """``(2, H, H)``: each agent's attention weights averaged over every recorded step."""
    return trace.attention.mean(0)


# ---------------------------------------------------------------------------- gradients
def message_term(agent: nn.Module, batch: dict[str, torch.Tensor], cfg: Config) -> torch.Tensor:
    """The message term of the A2C loss on ``batch``, ``-mean(A_t sum_k log pi_msg^(k)(m_t^(k)))``
    with ``A_t = G_t - V(s_t)`` (detached): ``train.a2c_terms``'s, with its gradient."""
    from .train import a2c_terms

    terms, _ = a2c_terms(agent, batch, cfg)
    if "message_loss" not in terms:
        raise ValueError(f"message_term needs an agent that sends messages, got {cfg.model!r}")
    return terms["message_loss"]


@contextlib.contextmanager
def straight_through(agent: nn.Module, on: bool) -> Iterator[nn.Module]:
    """Temporarily switch the ITGM's straight-through estimator on or off."""
    if not hasattr(agent, "straight_through"):
        raise ValueError(f"{type(agent).__name__} has no straight_through switch")
    before = agent.straight_through
    agent.straight_through = on
    try:
        yield agent
    finally:
        agent.straight_through = before


#: The parameters the chapter follows, by the paper's names.
GRADIENT_TARGETS = {
    "W_enc (encoder)": "encoder.linear.weight",
    "embed(m) (received-message table)": "encoder.embedding",
    "pi_act hidden layer": "policy.hidden.weight",
    "pi_act output layer": "policy.out.weight",
    "embed(a~) (action table)": "itgm.action_embedding",
    "W_trans (ITGM)": "itgm.trans.weight",
    "W_Q, W_K, W_V (MGN)": "mgn.qkv.weight",
    "W_1 (MGN)": "mgn.h1.weight",
    "W_2 (MGN)": "mgn.h2.weight",
    "W_head (MGN)": "mgn.heads.weight",
    "critic": "critic.out.weight",
}


def message_gradient_norms(
    agent: nn.Module, batch: dict[str, torch.Tensor], cfg: Config, use_straight_through: bool
) -> dict[str, float]:
    """The norm of the gradient of :func:`message_term` with respect to each parameter of
    :data:`GRADIENT_TARGETS` (0 where no gradient arrives), with the straight-through
    estimator on or off."""
    params = dict(agent.named_parameters())
    missing = [p for p in GRADIENT_TARGETS.values() if p not in params]
    if missing:
        raise ValueError(f"the agent has no parameters {missing}: is it an IntentionAgent?")
    with straight_through(agent, use_straight_through), torch.enable_grad():
        term = message_term(agent, batch, cfg)
        chosen = [params[p] for p in GRADIENT_TARGETS.values()]
        grads = torch.autograd.grad(term, chosen, allow_unused=True)
    return {
        name: 0.0 if g is None else float(g.norm())
        for name, g in zip(GRADIENT_TARGETS, grads, strict=True)
    }
