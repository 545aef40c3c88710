"""What an Intention Communication agent carries inside (book chapter 05): record its latent
states, imagined plans, attention weights and messages while it plays, and read them with the
linear probes of :mod:`plancomm.regression`. Which parts of the network the message loss trains
is :mod:`plancomm.analysis.gradients`'s question.

If a linear readout of the imagined state ``z_{t+k}`` finds the agent's real position ``k``
steps later better than a readout of the present ``z_t`` does, the transition model is a world
model in the sense that matters; if not, the "plan" is only a learned feature of the present.
The same probes read the messages: what does a message say about the sender's goals, position
and actions?

:func:`record_ic_episodes` returns a :class:`~plancomm.rollout.Trace` whose per-step rows carry,
besides the step's inputs and outputs, the internals of :data:`INTERNALS`; all per-step arrays
are indexed ``(row, agent, ...)``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import torch
from torch import nn

from ..agents.common import TeamAgent
from ..config import Config
from ..env.core import MOVES
from ..names import ACTION_NAMES, NUM_ACTIONS, NUM_AGENTS
from ..regression import (
    cell_accuracy,
    fit_ridge,
    majority_cell_accuracy,
    mean_cell_accuracy,
    one_hot,
    probe_cells,
    probe_classes,
    r2_score,
)
from ..rollout import EVAL_SEED, Trace, play_episodes

#: What :func:`record_ic_episodes` records at every step, from the runner and the core.
RECORDED = ("sent", "received", "actions", "positions", "next_positions", "obs")
#: The agent's internals it adds, from forward hooks, each ``(N, 2, ...)``: ``z`` ``(D)``, the
#: encoder's ``z_t``; ``plan`` ``(H, D)``, the imagined ``tau = <z_{t+1}, ..., z_{t+H}>``;
#: ``imagined`` ``(H)``, the imagined actions behind it; ``attention`` ``(H, H)``, the MGN's
#: weights (row i: how plan step i attends over j); ``message_logits`` ``(N_comp, N_sym)``.
INTERNALS = ("z", "plan", "imagined", "attention", "message_logits")


# ------------------------------------------------------------------- recording
class _Hooks:
    """Forward hooks on the encoder, ITGM and MGN that keep each call's outputs (agent-major
    inside the model, turned to ``(N, 2, ...)`` here)."""

    def __init__(self, agent: nn.Module) -> None:
        self.out: dict[str, torch.Tensor] = {}
        self.handles = [
            agent.encoder.register_forward_hook(self._keep_z),
            agent.itgm.register_forward_hook(self._keep_itgm),
            agent.mgn.register_forward_hook(self._keep_mgn),
        ]

    def _keep_z(self, module: nn.Module, args: tuple, output: torch.Tensor) -> None:
        self.out["z"] = output.detach().transpose(0, 1)

    def _keep_itgm(self, module: nn.Module, args: tuple, output: tuple) -> None:
        tau, actions = output
        self.out["plan"] = tau.detach().transpose(0, 1)
        self.out["imagined"] = actions.detach().transpose(0, 1)

    def _keep_mgn(self, module: nn.Module, args: tuple, output: torch.Tensor) -> None:
        self.out["message_logits"] = output.detach().transpose(0, 1)
        self.out["attention"] = module.last_attention.transpose(0, 1)

    def observe(self) -> dict[str, torch.Tensor]:
        """The internals of the last forward pass, for ``play_episodes(observe=...)``."""
        return dict(self.out)

    def remove(self) -> None:
        """Detach every hook from the agent."""
        for handle in self.handles:
            handle.remove()


@torch.no_grad()
def record_ic_episodes(
    agent: TeamAgent,
    cfg: Config,
    episodes: int = 500,
    seed: int = EVAL_SEED,
    greedy: bool = False,
    ablate: str = "none",
) -> Trace:
    """Play one episode in each of ``episodes`` environments of ``cfg`` with
    :func:`~plancomm.rollout.play_episodes` and record every step: the :data:`RECORDED`
    fields from the runner and the core, and the agent's :data:`INTERNALS` from forward hooks
    (so nothing of the model or the loop is re-implemented)."""
    for name in ("encoder", "itgm", "mgn"):
        if not isinstance(getattr(agent, name, None), nn.Module):
            raise ValueError(
                f"record_ic_episodes needs an IntentionAgent (with encoder, itgm and mgn), "
                f"got a {type(agent).__name__} without {name!r}"
            )
    hooks = _Hooks(agent)
    try:
        return play_episodes(
            agent, cfg, episodes, seed, greedy, ablate, record=RECORDED, observe=hooks.observe
        )
    finally:
        hooks.remove()


def plan_horizon(trace: Trace) -> int:
    """H, the number of imagined steps of the recorded plans."""
    return int(trace["plan"].shape[2])


# --------------------------------------------------------------------- targets
def future_positions(trace: Trace, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Each agent's real (row, col) ``k`` steps after each row's step, ``(N, 2, 2)``, and
    ``(N,)`` whether the episode lasts that long (``k = 0``: the position at t): the targets
    of a probe that asks whether the plan forecasts."""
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


def goals_in_view(trace: Trace) -> np.ndarray:
    """``(N, 2 agents, 2 slots, 2)``: the (row, col) of goal_a and goal_b as each agent
    orders them (agent 1's order is swapped where the episode's ``swap`` is set)."""
    g = trace.goals[trace.episode]  # (N, 2 goals, 2)
    sw = trace.swap[trace.episode]
    agent1 = np.where(sw[:, None, None], g[:, ::-1], g)
    return np.stack((g, agent1), axis=1)


def goal_visible(trace: Trace) -> np.ndarray:
    """``(N, 2 agents, 2 slots)``: whether each agent sees its goal_a and goal_b at step t
    (always, when the grid is fully observable)."""
    if not trace.partially_observable:
        return np.ones((trace.rows, NUM_AGENTS, 2), dtype=bool)
    return trace.obs[..., -2:] > 0.5


# -------------------------------------------------------------- chapter tables
def plan_position_probes(trace: Trace, test: np.ndarray, alpha: float = 1.0) -> pd.DataFrame:
    """Does the imagined ``z_{t+k}`` know where the agent will be? For each agent and
    ``k = 1..H``: a probe from ``z_{t+k}`` to the real position at ``t+k``, the same probe from
    the present ``z_t``, the imagined actions walked on the real grid, and "has not moved"
    (the position at t); plus the probe from ``z_t`` to the present position (``k = 0``)."""
    rows = []
    x_size = trace.grid_size
    for agent in range(NUM_AGENTS):
        z = trace.z[:, agent]
        for k in range(plan_horizon(trace) + 1):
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
                walked = walk_actions(
                    trace.positions[:, agent], trace.imagined[:, agent, :k], x_size
                )[te]
                for name, pred in (("imagined actions walked", walked), ("has not moved", now)):
                    rows.append(
                        {
                            "agent": agent,
                            "k": k,
                            "source": name,
                            "accuracy": cell_accuracy(target[te], pred, x_size),
                            "R2": r2_score(target[te], pred),
                            "n_test": int(te.sum()),
                        }
                    )
    return pd.DataFrame(rows)


def message_probes(trace: Trace, test: np.ndarray, alpha: float = 1.0) -> pd.DataFrame:
    """What a sent message says, per sender: held-out accuracy of a linear probe from the
    message's one-hot code, of the same probe from the sender's own ``z_t`` (what it could have
    said), and of two constant answers (the most frequent training value, and for cells the
    rounded mean cell), for the goals it sees, its position now and at the plan's end (with the
    probes' R^2), and its action at t and at t+1."""
    n_sym = trace.message_logits.shape[-1]
    x_size = trace.grid_size
    view = goals_in_view(trace)
    seen = goal_visible(trace)
    h = plan_horizon(trace)
    end, end_valid = future_positions(trace, h)
    nxt = np.minimum(np.arange(trace.rows) + 1, trace.rows - 1)
    next_valid = (trace.episode[nxt] == trace.episode) & (trace.step[nxt] == trace.step + 1)
    every = np.ones(trace.rows, dtype=bool)
    rows = []
    for agent in range(NUM_AGENTS):
        code = one_hot(trace.sent[:, agent], n_sym)
        z = trace.z[:, agent]
        cell_targets = {
            "goal_a position (when seen)": (view[:, agent, 0], seen[:, agent, 0]),
            "goal_b position (when seen)": (view[:, agent, 1], seen[:, agent, 1]),
            "own position at t": (trace.positions[:, agent], every),
            f"own position at t+{h}": (end[:, agent], end_valid),
        }
        for target, (cells, mask) in cell_targets.items():
            if not (mask & test).any() or not (mask & ~test).any():
                continue
            m, c, te = code[mask], cells[mask], test[mask]
            from_m = probe_cells(m, c, te, x_size, alpha)
            from_z = probe_cells(z[mask], c, te, x_size, alpha)
            rows.append(
                {
                    "sender": agent,
                    "target": target,
                    "kind": "cell",
                    "from message": from_m["accuracy"],
                    "from z_t": from_z["accuracy"],
                    "majority": majority_cell_accuracy(c, te),
                    "mean cell": mean_cell_accuracy(c, te, x_size),
                    "R2 from message": from_m["R2"],
                    "R2 from z_t": from_z["R2"],
                    "n_test": int(te.sum()),
                }
            )
        action_targets = {
            "own action at t": (trace.actions[:, agent], every),
            "own action at t+1": (trace.actions[nxt, agent], next_valid),
        }
        for target, (labels, mask) in action_targets.items():
            if not (mask & test).any() or not (mask & ~test).any():
                continue
            m, lab, te = code[mask], labels[mask], test[mask]
            from_m = probe_classes(m, lab, te, NUM_ACTIONS, alpha)
            from_z = probe_classes(z[mask], lab, te, NUM_ACTIONS, alpha)
            rows.append(
                {
                    "sender": agent,
                    "target": target,
                    "kind": "action",
                    "from message": from_m["accuracy"],
                    "from z_t": from_z["accuracy"],
                    "majority": from_m["majority"],
                    "n_test": from_m["n_test"],
                }
            )
    return pd.DataFrame(rows)


def _entropy_bits(p: np.ndarray) -> np.ndarray:
    """Entropy in bits of distributions along the last axis."""
    q = np.clip(p, 1e-300, 1.0)
    return -(p * np.log2(q)).sum(-1)


def message_statistics(trace: Trace) -> tuple[np.ndarray, pd.DataFrame]:
    """How the channel is used: the frequency of each symbol per sender and component,
    ``(2, N_comp, N_sym)``, and per sender and component the entropy of the sent symbols
    ``H(M^k)`` (from the mean message policy over the visited steps), the mean entropy of the
    policy at a step ``H(M^k | plan)``, and their difference, the information
    ``I(M^k; plan)`` the component carries about the plan it summarises, in bits: since the
    message depends on the world only through the plan, no probe can find more in it."""
    n_sym = trace.message_logits.shape[-1]
    freq = np.stack(
        [
            np.stack(
                [
                    np.bincount(trace.sent[:, a, c], minlength=n_sym) / trace.rows
                    for c in range(trace.sent.shape[-1])
                ]
            )
            for a in range(NUM_AGENTS)
        ]
    )
    logits = torch.as_tensor(trace.message_logits, dtype=torch.float64)
    probs = torch.softmax(logits, -1).numpy()  # (N, 2, C, S)
    marginal = _entropy_bits(probs.mean(0))  # (2, C)
    conditional = _entropy_bits(probs).mean(0)  # (2, C)
    rows = [
        {
            "sender": a,
            "component": c,
            "H(M) bits": marginal[a, c],
            "H(M | plan) bits": conditional[a, c],
            "I(M; plan) bits": marginal[a, c] - conditional[a, c],
            "most frequent symbol share": freq[a, c].max(),
        }
        for a in range(NUM_AGENTS)
        for c in range(marginal.shape[1])
    ]
    return freq, pd.DataFrame(rows)


@torch.no_grad()
def imagine_each_action(agent: nn.Module, z: np.ndarray) -> np.ndarray:
    """``(N, 2, D)`` present states -> ``(N, 2, A, H, D)``: the plan the agent's own ITGM
    imagines if every imagined action were action ``a`` (the module itself, replaying fixed
    actions), for a counterfactual test of the transition model."""
    zt = torch.as_tensor(np.asarray(z), dtype=torch.float32)
    if zt.ndim != 3 or zt.shape[1] != NUM_AGENTS:
        raise ValueError(f"z must be (N, 2, D), got shape {tuple(zt.shape)}")
    zt = zt.transpose(0, 1)  # agent-major, as inside the model
    n, h = zt.shape[1], agent.itgm.horizon
    plans = []
    for a in range(NUM_ACTIONS):
        fixed = torch.full((NUM_AGENTS, n, h), a, dtype=torch.long)
        tau, _ = agent.itgm(zt, agent.policy, imagined=fixed)
        plans.append(tau.transpose(0, 1))  # (N, 2, H, D)
    return torch.stack(plans, 2).numpy()


def counterfactual_moves(
    agent: nn.Module, trace: Trace, test: np.ndarray, alpha: float = 1.0
) -> pd.DataFrame:
    """Does the transition model move the agent? Fit the probe from the imagined ``z_{t+k}``
    to the real position at ``t+k`` on the training episodes, then decode, on the test
    episodes, the plans imagined for "repeat action a for k steps" (:func:`imagine_each_action`).
    Per agent, ``k`` and action: the mean decoded displacement from the position at t, beside
    the displacement the same actions make on the real grid (walls included)."""
    plans = imagine_each_action(agent, trace.z[test])  # (n, 2, A, H, D)
    rows = []
    for agent_index in range(NUM_AGENTS):
        now = trace.positions[test, agent_index]
        for k in range(1, plan_horizon(trace) + 1):
            target, valid = future_positions(trace, k)
            fit = ~test & valid
            if not fit.any():
                continue
            probe = fit_ridge(trace.plan[fit, agent_index, k - 1], target[fit, agent_index], alpha)
            for a in range(NUM_ACTIONS):
                decoded = probe.predict(plans[:, agent_index, a, k - 1]) - now
                walked = walk_actions(now, np.full((len(now), k), a), trace.grid_size) - now
                rows.append(
                    {
                        "agent": agent_index,
                        "k": k,
                        "action": ACTION_NAMES[a],
                        "decoded d_row": decoded[:, 0].mean(),
                        "decoded d_col": decoded[:, 1].mean(),
                        "real d_row": walked[:, 0].mean(),
                        "real d_col": walked[:, 1].mean(),
                    }
                )
    return pd.DataFrame(rows)


def mean_attention(trace: Trace) -> np.ndarray:
    """``(2, H, H)``: each agent's attention weights averaged over every recorded step."""
    return trace.attention.mean(0)
