"""The message-capacity study (chapter 04, the paper's Table 6): the message spaces of
``N_comp`` tokens of ``N_sym`` symbols (columns ``N_sym``, ``N_comp``, the symbols of
``book/notation.md``), their untrained success, one run of the sweep trained live,
the committed paper-budget sweep as one table, and the two structural measurements of the
untrained networks (how much of the first layer's input and of the gradient the message
takes). The chapter calls these; the plots are in :mod:`plancomm.plots.capacity`."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable

import numpy as np
import pandas as pd
import torch

from .. import paper
from ..agents.common import log_prob_entropy
from ..agents.ldc import LDCAgent, message_features, message_input_dim
from ..budgets import Budget
from ..config import Config, make_agent, seed_everything
from ..env import GridConfig
from ..evaluation import evaluate
from ..experiments import CAPACITY_COUNTS, CAPACITY_RANGES, RunSpec, registry

#: The observation stack an LDC agent of the 6 x 6 grid reads before the message.
OBS_WIDTH = GridConfig(grid_size=6).obs_dim * paper.HYPERPARAMETERS["frame_stack"]
#: The setting of the whole study: the fully observable 6 x 6 grid of the paper's Section 4.
SETTING = "6x6 FO"


def space_label(k: int, m: int) -> str:
    """A message space as the paper's Table 6 writes it: the token range and the count."""
    return f"0-{k - 1}, {m}"


def capacity_config(
    k: int, m: int, seed: int, budget: Budget, scheme: str = "rolling", **overrides
) -> Config:
    """The configuration of the sweep's run ``(N_sym=k, N_comp=m, seed)`` at ``budget``, with
    ``overrides`` (Config fields, e.g. ``message_entropy_coef``)."""
    spec = RunSpec("table6", "ldc", SETTING, scheme, seed, budget.capacity_env_steps, k, m)
    return dataclasses.replace(spec.config(budget), **overrides)


def message_spaces(
    ranges: Iterable[int] = CAPACITY_RANGES, counts: Iterable[int] = CAPACITY_COUNTS
) -> pd.DataFrame:
    """One row per message space: its size ``N_sym^N_comp`` and bits, the width of the network's input,
    the speaker's outputs, the message loss's log-probability terms, the parameters of one
    agent, and whether the paper's Table 6 lists it."""
    rows = []
    for k in ranges:
        for m in counts:
            agent = LDCAgent(GridConfig(grid_size=6).obs_dim, message_range=k, message_count=m)
            rows.append(
                {
                    "N_sym": k,
                    "N_comp": m,
                    "|space| = N_sym^N_comp": f"{k**m:,}" if k**m < 10**7 else f"{k**m:.1e}",
                    "bits = N_comp log2 N_sym": m * math.log2(k),
                    "input width": OBS_WIDTH + message_input_dim(m, k),
                    "speaker outputs": 1 if agent.binary else m * k,
                    "log-prob terms": m,
                    "parameters per agent": sum(p.numel() for p in agent.parameters()) // 2,
                    "in Table 6": (k, m) in paper.TABLE_6_CONVERGED,
                }
            )
    return pd.DataFrame(rows)


def untrained_success(
    budget: Budget,
    ranges: Iterable[int] = CAPACITY_RANGES,
    counts: Iterable[int] = CAPACITY_COUNTS,
) -> pd.DataFrame:
    """Greedy success of the untrained network of every message space and seed of ``budget``
    (the weights its run starts from), and sampled success for seed 0: columns ``N_sym``,
    ``N_comp``, ``seed``, ``greedy``, ``sampled`` (NaN for the other seeds)."""
    rows = []
    for k in ranges:
        for m in counts:
            for seed in range(budget.seeds):
                cfg = capacity_config(k, m, seed, budget)
                seed_everything(cfg.seed)
                agent = make_agent(cfg)
                greedy = evaluate(agent, cfg, cfg.eval_episodes, greedy=True)["success_rate"]
                sampled = (
                    evaluate(agent, cfg, cfg.eval_episodes)["success_rate"]
                    if seed == 0
                    else float("nan")
                )
                rows.append(
                    {"N_sym": k, "N_comp": m, "seed": seed, "greedy": greedy, "sampled": sampled}
                )
    return pd.DataFrame(rows)


def train_capacity_run(
    k: int,
    m: int,
    seed: int,
    budget: Budget,
    scheme: str = "rolling",
    agent_factory: Callable[[Config], torch.nn.Module] | None = None,
    label: str | None = None,
    **overrides,
) -> tuple[dict, pd.DataFrame]:
    """Train one run of the sweep at ``budget`` (the agent ``agent_factory`` builds, default
    the standard one) and evaluate it as the sweep's runs are: greedy before training, greedy
    and sampled after. Returns ``(row, curve)``: the row has ``run`` (``label``),
    ``N_sym``, ``N_comp``, ``seed``, ``greedy``, ``sampled``, ``greedy/init``, ``train s`` and ``agent`` (the
    class trained); the curve is the run's metrics with ``run`` and ``seed``."""
    from ..a2c import train

    factory = agent_factory or make_agent
    cfg = capacity_config(k, m, seed, budget, scheme, **overrides)
    seed_everything(cfg.seed)  # the weights train() starts from
    before = evaluate(factory(cfg), cfg, cfg.eval_episodes, greedy=True)["success_rate"]
    result = train(cfg, progress=False, agent_factory=factory)
    label = label or f"N_sym={k}, N_comp={m}"
    row = {
        "run": label,
        "N_sym": k,
        "N_comp": m,
        "seed": seed,
        "greedy": evaluate(result.agent, cfg, cfg.eval_episodes, greedy=True)["success_rate"],
        "sampled": evaluate(result.agent, cfg, cfg.eval_episodes)["success_rate"],
        "greedy/init": before,
        "train s": result.wall_s,
        "agent": type(result.agent).__name__,
    }
    curve = pd.DataFrame(result.metrics).assign(run_id=f"{label}/seed{seed}", seed=seed, run=label)
    return row, curve


def load_sweep(root, budget: Budget) -> list:
    """The records of the committed capacity sweep at ``budget`` under ``root``, every run the
    registry expects; a ValueError naming what is missing (and the command that makes it)
    otherwise."""
    from ..runcheck import load_result

    expected = registry(budget, only=["table6"])
    found = [r for spec in expected if (r := load_result(root, spec)) is not None]
    if len(found) < len(expected):
        raise ValueError(
            f"{len(found)} of the {len(expected)} runs of the capacity sweep at the "
            f"{budget.name} budget are under {root}; make the rest with `python -m plancomm "
            f"reproduce --budget {budget.name} --only table6 --out {root}`"
        )
    return found


def sweep_runs(results: list) -> pd.DataFrame:
    """One row per run of the sweep: ``message_range``, ``message_count``, ``seed``, its greedy
    and sampled success after training, ``greedy/init`` before, ``converged`` (greedy above
    1%, the paper's criterion), ``message_bits`` and ``input_width``."""
    from ..results import evaluations_frame

    ev = evaluations_frame(results)
    ev = ev[ev["ablate"].isin(["none", "init"])]
    names = {("greedy", "none"): "greedy", ("sampled", "none"): "sampled"}
    ev = ev.assign(
        condition=[
            names.get(k, f"{k[0]}/{k[1]}") for k in zip(ev["mode"], ev["ablate"], strict=True)
        ]
    )
    runs = ev.pivot_table(
        index=["run_id", "message_range", "message_count", "seed"],
        columns="condition",
        values="success_rate",
    ).reset_index()
    runs.columns.name = None
    runs["converged"] = (runs["greedy"] > 0.01).astype(float)
    runs["message_bits"] = runs["message_count"] * np.log2(runs["message_range"])
    runs["input_width"] = [
        OBS_WIDTH + message_input_dim(m, k)
        for k, m in zip(runs["message_range"], runs["message_count"], strict=True)
    ]
    return runs


def cell_summary(runs: pd.DataFrame) -> pd.DataFrame:
    """Per message space ``(N_sym, N_comp)``: mean greedy, sampled and untrained greedy success, the
    fraction of seeds converged, the seeds, and the paper's Yes/No ("not in paper")."""
    cells = runs.groupby(["message_range", "message_count"])
    out = cells[["greedy", "sampled", "greedy/init", "converged"]].mean()
    out["seeds"] = cells.size()
    out["paper"] = [
        {True: "Yes", False: "No"}.get(paper.TABLE_6_CONVERGED.get(key), "not in paper")
        for key in out.index
    ]
    out.index.names = ["N_sym", "N_comp"]
    return out


def init_structure(
    budget: Budget,
    ranges: Iterable[int] = CAPACITY_RANGES,
    counts: Iterable[int] = CAPACITY_COUNTS,
) -> pd.DataFrame:
    """Two measurements of the untrained network of every message space (mean over the seeds
    of ``budget``), on one rollout each: the share of the first layer's pre-activation
    variance that uniformly random received messages contribute, and the ratio of the
    gradient norms, at the shared hidden layers, of the message term (``beta`` included) and
    of the action term. Indexed by ``(N_sym, N_comp)``."""
    from ..a2c import collect_rollout
    from ..rollout import Runner

    rows = []
    for k in ranges:
        for m in counts:
            for seed in range(budget.seeds):
                cfg = dataclasses.replace(capacity_config(k, m, seed, budget), total_env_steps=1)
                seed_everything(cfg.seed)
                agent = make_agent(cfg)
                runner = Runner(agent, cfg, cfg.num_envs, seed=cfg.seed)
                runner.reset()
                batch = collect_rollout(runner)
                flat = {
                    key: getattr(batch.steps, key).flatten(0, 1)
                    for key in ("stack", "received", "actions", "messages")
                }
                out = agent(flat["stack"], flat["received"])
                advantage = (batch.returns.flatten(0, 1) - out.value).detach()
                logp, _ = log_prob_entropy(out.action_logits, flat["actions"])
                m_logp, _ = log_prob_entropy(out.message_logits, flat["messages"])
                shared = list(agent.trunk.parameters())
                norms = []
                for term in (
                    -(advantage * logp).mean(),
                    -cfg.message_coef * (advantage * m_logp.sum(-1)).mean(),
                ):
                    grads = torch.autograd.grad(term, shared, retain_graph=True)
                    norms.append(float(torch.sqrt(sum((g**2).sum() for g in grads))))
                with torch.no_grad():  # the first layer: observation part and message part
                    weight = agent.trunk.layers[0].weight  # (agents, inputs, units)
                    obs = torch.einsum("nai,aio->nao", flat["stack"], weight[:, :OBS_WIDTH])
                    noise = torch.randint(0, k, flat["received"].shape)
                    msg = torch.einsum(
                        "nai,aio->nao", message_features(noise, k), weight[:, OBS_WIDTH:]
                    )
                    var_obs, var_msg = obs.var(0).mean(), msg.var(0).mean()
                rows.append(
                    {
                        "N_sym": k,
                        "N_comp": m,
                        "message share of first-layer variance": float(
                            var_msg / (var_obs + var_msg)
                        ),
                        "message / action gradient norm": norms[1] / norms[0],
                    }
                )
    return pd.DataFrame(rows).groupby(["N_sym", "N_comp"]).mean()


def capacity_slopes(
    runs: pd.DataFrame, y: str, resamples: int = 2000, seed: int = 0
) -> dict[str, tuple[float, float, float]]:
    """OLS slopes ``b_sym``, ``b_comp`` of ``y ~ a + b_sym log2 N_sym + b_comp log2 N_comp``
    over the runs, each as ``(estimate, low, high)`` with a 95% stratified bootstrap (the seeds
    of each message space resampled within it). Needs two or more values of N_sym and of N_comp
    and 2 seeds a cell."""
    groups = [
        np.asarray(ix) for ix in runs.groupby(["message_range", "message_count"]).indices.values()
    ]
    if runs["message_range"].nunique() < 2 or runs["message_count"].nunique() < 2:
        raise ValueError("capacity_slopes needs two or more values of N_sym and of N_comp")
    if min(g.size for g in groups) < 2:
        raise ValueError("capacity_slopes needs at least 2 seeds in every message space")
    X = np.column_stack(
        [np.ones(len(runs)), np.log2(runs["message_range"]), np.log2(runs["message_count"])]
    )
    values = runs[y].to_numpy(dtype=float)
    rng = np.random.default_rng(seed)

    def fit(rows: np.ndarray) -> np.ndarray:
        return np.linalg.lstsq(X[rows], values[rows], rcond=None)[0][1:]

    draws = np.array(
        [
            fit(np.concatenate([g[rng.integers(0, g.size, g.size)] for g in groups]))
            for _ in range(resamples)
        ]
    )
    estimate = fit(np.arange(len(runs)))
    low, high = np.quantile(draws, [0.025, 0.975], axis=0)
    return {name: (estimate[i], low[i], high[i]) for i, name in enumerate(("b_sym", "b_comp"))}


def curve_labels(
    curves: pd.DataFrame, random_level: float, ceiling: float = 1.0, by: str = "run_id"
) -> pd.Series:
    """:func:`plancomm.judgement.curve_label` of every run of ``curves`` (one per ``by``)."""
    from ..judgement import curve_label

    return curves.groupby(by, sort=False).apply(
        lambda c: curve_label(c, random_level, ceiling), include_groups=False
    )
