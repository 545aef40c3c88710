# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Chapter 6. The scaling showdown (Table 5)
#
# This is the paper's headline. Section 6 puts the three agents on partially observable grids
# of $10 \times 10$ and $15 \times 15$ cells, where each agent sees only the cells within
# Chebyshev distance 2 of itself, with 200 steps per episode:
#
# > The baseline model, without communication, fails to learn a successful policy. This is
# > expected and highlights the necessity of communication for this task. LDC achieves a 30.8%
# > success rate in the $10 \times 10$ grid, showing an emergent protocol can provide some
# > benefit. However, its performance collapses to 12.2% in the larger $15 \times 15$ grid.
#
# and Intention Communication reaches 99.9% and 96.5%. Two things in that paragraph are
# claims about the *task* ("the necessity of communication") and two are claims about the
# *agents*. A reproduction has to separate them, so this chapter does four things:
#
# 1. measures what the task itself allows, with scripted policies that read the true state
#    but only use what they could have seen: no communication at all, perfect communication of
#    every goal seen, and an all-seeing oracle. They are the floor and the ceiling of what a
#    message can add;
# 2. trains the three agents live on the $10 \times 10$ grid at this chapter's budget, so the
#    reader sees the experiment run;
# 3. reads the full Table 5 (3 models x 2 grids x 2 update schemes x 5 seeds, at the `paper`
#    budget) from the committed results: success beside the paper's, sample-efficiency
#    curves, wall-clock, the goal-order shuffle switched off, and whether the messages carry
#    anything;
# 4. discusses why the ordering comes out as it does.

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import PercentFormatter

from plancomm import paper, plots
from plancomm.budgets import BUDGETS, get_budget
from plancomm.config import SCHEME_SETTINGS
from plancomm.env import GridConfig
from plancomm.experiments import (
    SETTINGS,
    TABLE5_MODELS,
    TABLE5_SETTINGS,
    TUNING_LRS,
    registry,
    scripted_reference_table,
    spec,
)
from plancomm.report import extra_rows, table_rows
from plancomm.results import (
    binned_curves,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
)
from plancomm.rollout import RandomPolicy, play_episodes
from plancomm.sweep import run_all

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
NAMES = paper.MODEL_NAMES
MODEL_ORDER = [NAMES[m] for m in TABLE5_MODELS]

# %% [markdown]
# ## 1. The floor and the ceiling: scripted policies
#
# Before training anything we ask what the task allows. `plancomm.scripted` holds three
# hand-written policies, all run on the same environment (goal order shuffled, vision 2,
# 200 steps):
#
# * **scripted no-comm**: each agent sweeps the grid in lanes as wide as its window, remembers
#   every goal it has seen, and claims the nearest known goal that it does not see its
#   teammate standing on. It never uses anything its own observation did not show.
# * **scripted perfect-comm**: the same sweep, but the two agents pool every goal either has
#   seen (free, perfect communication of percepts) and, once both goals are known, go to the
#   optimal assignment.
# * **oracle**: sees everything from the first step and walks the optimal assignment; its
#   episode length is the shortest possible.
#
# The random policy is the level of an untrained agent.

# %%
references = scripted_reference_table(budget)
rows = []
for setting, refs in references.items():
    config = GridConfig(**SETTINGS[setting])
    rnd = play_episodes(RandomPolicy(0), config, budget.eval_episodes, seed=0)
    rows.append({"setting": setting, "policy": "random", "success_rate": rnd.success_rate,
                 "avg_steps": rnd.avg_steps})  # fmt: skip
    for name, r in refs.items():
        rows.append({"setting": setting, "policy": name.replace("_", " "),
                     "success_rate": r["success_rate"], "avg_steps": r["avg_steps"]})  # fmt: skip
scripted = pd.DataFrame(rows)
display(scripted.pivot(index="policy", columns="setting", values=["success_rate", "avg_steps"]))

# %%
fig, axes = plt.subplots(1, 2, figsize=(10.5, 3.6), layout="constrained")
order = ["random", "scripted nocomm", "scripted perfectcomm", "oracle"]
sns.barplot(data=scripted, x="policy", y="success_rate", hue="setting", order=order,
            palette="deep", ax=axes[0])  # fmt: skip
axes[0].set_ylabel("success rate")
axes[0].yaxis.set_major_formatter(PercentFormatter(1.0))
sns.barplot(data=scripted, x="policy", y="avg_steps", hue="setting", order=order,
            palette="deep", ax=axes[1], legend=False)  # fmt: skip
axes[1].set_ylabel("steps to success (successful episodes)")
for ax in axes:
    ax.set_xlabel("policy")
    ax.tick_params(axis="x", labelrotation=15)
plt.show()

# %% [markdown]
# **Figure 1.** Success rate (left) and average steps of the successful episodes (right) of
# the random policy, the scripted no-communication and perfect-communication policies and the
# oracle, on the partially observable $10 \times 10$ and $15 \times 15$ grids (vision 2, 200
# steps), over `budget.eval_episodes` episodes each.


# %%
def ref(setting: str, name: str, key: str = "success_rate") -> float:
    """One number of the scripted references."""
    return references[setting][name][key]


s10, s15 = TABLE5_SETTINGS
display(
    Markdown(
        f"A policy without any communication succeeds in **{ref(s10, 'scripted_nocomm'):.1%}** "
        f"of the $10 \\times 10$ episodes and **{ref(s15, 'scripted_nocomm'):.1%}** of the "
        f"$15 \\times 15$ ones, in {ref(s10, 'scripted_nocomm', 'avg_steps'):.1f} and "
        f"{ref(s15, 'scripted_nocomm', 'avg_steps'):.1f} steps. Perfect communication of "
        f"percepts brings that to {ref(s10, 'scripted_perfectcomm'):.1%} / "
        f"{ref(s15, 'scripted_perfectcomm'):.1%} in "
        f"{ref(s10, 'scripted_perfectcomm', 'avg_steps'):.1f} / "
        f"{ref(s15, 'scripted_perfectcomm', 'avg_steps'):.1f} steps; the oracle needs "
        f"{ref(s10, 'oracle', 'avg_steps'):.1f} / {ref(s15, 'oracle', 'avg_steps'):.1f}."
    )
)

# %% [markdown]
# So the paper's sentence "highlights the necessity of communication for this task" is not
# true of the task: two agents that never exchange a symbol can solve it almost always. What
# communication can buy is *speed* (the steps saved between the no-comm and the
# perfect-comm columns), not success. Whatever the learned agents do below, a learned
# no-comm agent at 0% is a statement about the learner, not about the task.
#
# ## 2. The experiment, live
#
# Each Table 5 run is one `RunSpec` of the registry: model x grid x update scheme x seed,
# the same settings for every model (`config.SCHEME_SETTINGS`: the paper's end-of-episode
# updates with 16 episodes per update and lr 3e-3, or rolling 20-step GAE updates over 64
# environments with lr 1e-3, as chosen in Chapter 2; the rolling scheme is now Chapter 2's
# corrected learner, with time-outs bootstrapped and a constant learning rate). LDC sends one
# bit, Intention Communication 8 symbols of 8 (Table 7). Here we train the three models on the
# $10 \times 10$ grid with the rolling scheme, one seed, at this chapter's budget.

# %%
live_steps = budget.train_env_steps(10)
live_specs = [spec("table5", model, s10, "rolling", 0, live_steps) for model in TABLE5_MODELS]
live_root = Path(tempfile.mkdtemp(prefix="plancomm-ch06-"))
live = run_all(live_specs, budget, live_root, jobs=1).results
live_eval = evaluations_frame(live)
live_eval["model"] = live_eval["model"].map(NAMES)
display(
    live_eval.pivot_table(index="model", columns=["mode", "ablate"], values="success_rate").reindex(
        MODEL_ORDER
    )
)
print(f"{live_steps:,} environment steps per run; wall-clock per run (s):",
      {NAMES[r["spec"]["model"]]: round(r["train_wall_s"], 1) for r in live})  # fmt: skip

# %%
live_curves = binned_curves(curves_frame(live_root, live), bins=30, by=("model",))
live_curves["model"] = live_curves["model"].map(NAMES)
live_curves["setting"] = s10
fig = plots.plot_learning_curves(
    live_curves, col="setting", hue="model",
    references={s10: [(ref(s10, "scripted_nocomm"), "scripted no-comm")]},
)  # fmt: skip
plt.show()

# %% [markdown]
# **Figure 2.** Training success rate (episodes finished in each bin of environment steps)
# of the three models trained live at this budget on the $10 \times 10$ grid, rolling scheme,
# one seed; the dashed line is the scripted no-communication policy.
#
# At the `smoke` and `quick` budgets these runs are far too short to say anything about
# Table 5; they show the machinery. The numbers that matter come next.
#
# ## 3. Table 5 at the paper budget
#
# The committed results under `data/results/paper/table5` were produced by
#
# ```
# python -m plancomm reproduce --budget paper --only table5 --jobs 2 --out data/results/paper
# ```
#
# (5 seeds per cell, `paper`-budget training length, 2,000 evaluation episodes per condition).
# These runs predate the time-limit correction of Chapter 2: both schemes were trained with
# time-outs scored as terminal and the learning rate decayed over the run (each run's
# `config.json` says `bootstrap_truncation: false, lr_schedule: "linear"`), so the rolling
# results below are the rolling scheme as it was, not today's corrected learner, and
# `reproduce` would train them again. Chapter 2 measures what the correction changes for the
# no-communication agent on the $10 \times 10$ grid.

# %%
paper_budget = BUDGETS["paper"]
root = paper_results_dir()
results = load_results(root, "table5")
expected = registry(paper_budget, ["table5"])
print(f"{len(results)} of {len(expected)} Table 5 runs present in {root.name}/; "
      f"{paper_budget.train_env_steps(10):,} environment steps per run")  # fmt: skip
have_results = bool(results)

# %%
if have_results:
    rows5 = pd.DataFrame([r for r in table_rows(results) if r["table"] == "5"])
    for mode in ("greedy", "sampled"):
        sampled = pd.DataFrame([r for r in table_rows(results, mode) if r["table"] == "5"])
        rows5[f"{mode} mean"] = sampled["mean"].to_numpy()
    show = rows5.assign(model=rows5["model"].map(NAMES))[
        [
            "setting",
            "model",
            "scheme",
            "paper",
            "mean",
            "ci_low",
            "ci_high",
            "sampled mean",
            "n_seeds",
            "verdict",
        ]
    ].rename(columns={"mean": "ours (greedy)", "sampled mean": "ours (sampled)"})
    display(show)
else:
    print("no committed Table 5 results yet: run the command above")

# %% [markdown]
# The table gives, for every number of the paper's Table 5 and each update scheme, the mean
# over seeds of the greedy evaluation success (each seed's 2,000 episodes averaged first),
# its bootstrap 95% CI over seeds, the sampled-action success beside it, and the verdict
# (*reproduced* when the paper's number lies within our CI widened by 5 points).

# %%
if have_results:
    ev = evaluations_frame(results)
    ev = ev[(ev["mode"] == "greedy") & (ev["ablate"] == "none") & ev["shuffle_goals"]]
    ev = ev.assign(model=ev["model"].map(NAMES))
    paper_df = pd.DataFrame(
        [{"setting": n.setting, "model": NAMES[n.model], "success_rate": n.value}
         for n in paper.TABLE_5]
    )  # fmt: skip
    fig = plots.plot_against_paper(
        ev, paper_df, x="model", y="success_rate", hue="scheme", col="setting",
        order=MODEL_ORDER, xlabel="model", ylabel="greedy success rate",
    )  # fmt: skip
    for ax, setting in zip(fig.axes, TABLE5_SETTINGS, strict=False):
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        ax.axhline(ref(setting, "scripted_nocomm"), color="0.35", ls="--", lw=1)
        ax.text(2.45, ref(setting, "scripted_nocomm"), "scripted no-comm", ha="right",
                va="bottom", fontsize="x-small", color="0.35")  # fmt: skip
    plots.wrap_xticklabels(fig)
    plt.show()

# %% [markdown]
# **Figure 3.** Table 5 reproduced: the paper's success rates (grey bars) and ours, one dot
# per seed (greedy evaluation, 2,000 episodes), coloured by update scheme, on the $10 \times
# 10$ (left) and $15 \times 15$ (right) grids; the dashed line is the scripted
# no-communication policy.

# %%
if have_results:
    fig = plots.plot_seed_results(
        ev, x="model", y="success_rate", hue="scheme", col="setting",
        references={s: [(ref(s, "scripted_nocomm"), "scripted no-comm")] for s in TABLE5_SETTINGS},
        xlabel="model", ylabel="greedy success rate",
    )  # fmt: skip
    plots.wrap_xticklabels(fig)
    plt.show()

# %% [markdown]
# **Figure 4.** The same results as means with 95% bootstrap CIs over seeds (diamonds) beside
# the seeds (dots).
#
# ### Sample efficiency
#
# The paper calls Intention Communication more sample-efficient. The curves below are the
# training success rate (sampled actions, episodes finished in each bin) against environment
# steps, mean over seeds with a 95% bootstrap band.

# %%
if have_results:
    main = [r for r in results if r["spec"].get("shuffle_goals", True)]
    curves = binned_curves(curves_frame(root, main), bins=40, by=("model", "setting", "scheme"))
    curves["model"] = curves["model"].map(NAMES)
    for scheme in SCHEME_SETTINGS:
        sub = curves[curves["scheme"] == scheme]
        if sub.empty:
            continue
        fig = plots.plot_learning_curves(
            sub, col="setting", hue="model",
            references={s: [(ref(s, "scripted_nocomm"), "scripted no-comm")]
                        for s in TABLE5_SETTINGS},
        )  # fmt: skip
        fig.suptitle(f"{scheme} scheme", fontsize="medium")
        plt.show()

# %% [markdown]
# **Figure 5.** Training success rate against environment steps for the three models, one
# figure per update scheme (the paper's end-of-episode `episode` scheme first, then
# `rolling`), mean over 5 seeds with 95% bootstrap bands.
#
# ### Wall-clock
#
# Each run trains in one process with one torch thread; two run side by side on the two
# cores of the machine. The cost per environment step differs by model: Intention
# Communication evaluates the policy head $H + 1 = 4$ times and the attention once per agent
# and step.

# %%
if have_results:
    wall = pd.DataFrame([
        {"model": NAMES[r["spec"]["model"]], "setting": r["spec"]["setting"],
         "scheme": r["spec"]["scheme"], "train_wall_s": r["train_wall_s"],
         "env_steps_per_s": r["env_steps"] / r["train_wall_s"]}
        for r in main
    ])  # fmt: skip
    display(
        wall.groupby(["scheme", "setting", "model"])[["train_wall_s", "env_steps_per_s"]]
        .mean().round(0)
    )  # fmt: skip
    total = sum(r.get("run_wall_s", r["train_wall_s"]) for r in results)
    print(f"all {len(results)} Table 5 runs: {total / 3600:.2f} h of single-thread time, "
          f"{total / 2 / 60:.0f} min on 2 cores")  # fmt: skip

# %% [markdown]
# ### Longer training, and the goal-order shuffle
#
# A flat curve at the end of the budget says the budget was too short, not that the model
# cannot learn. So we trained one seed of each model four times longer
# (`Budget.long_env_steps`) on the $10 \times 10$ grid with the rolling scheme (the `long`
# experiment of the registry: `python -m plancomm reproduce --budget paper --only long
# --out data/results/paper`; like Table 5's, these runs predate the time-limit correction).
#
# The same runs answer a second question. The environment shuffles the order of the two
# goals in agent 1's observation every episode (the paper's "symmetry-breaking"), so "agent
# $i$ takes the goal listed $i$-th" is not a convention the agents can share. With the
# shuffle off, that convention solves the assignment without a word. We trained no-comm and
# Intention Communication with the shuffle off as well.

# %%
long_runs = load_results(root, "long")
if long_runs:
    lr_ = pd.DataFrame([
        {"model": NAMES[r["spec"]["model"]],
         "goal order": "shuffled (paper)" if r["spec"].get("shuffle_goals", True) else "fixed",
         "env steps": r["env_steps"], "train wall (s)": round(r["train_wall_s"]),
         "greedy": r["evaluations"]["greedy/none"]["success_rate"],
         "sampled": r["evaluations"]["sampled/none"]["success_rate"],
         "greedy steps": r["evaluations"]["greedy/none"]["avg_steps"],
         "greedy, messages shuffled": r["evaluations"].get("greedy/shuffle", {}).get(
             "success_rate", np.nan)}
        for r in long_runs
    ])  # fmt: skip
    display(lr_)
    long_curves = binned_curves(curves_frame(root, long_runs), bins=40, by=("model",))
    order_of = {r["run_id"]: "fixed order" if not r["spec"].get("shuffle_goals", True)
                else "shuffled" for r in long_runs}  # fmt: skip
    long_curves["run"] = [
        f"{NAMES[m]}, {order_of[i]}"
        for m, i in zip(long_curves["model"], long_curves["run_id"], strict=True)
    ]
    long_curves["setting"] = f"{s10}, rolling, one seed"
    takeoff = (
        long_curves[long_curves["success_rate"] > 0.5].groupby("run")["env_steps"].min()
        .rename("first bin above 50% training success (env steps)")
    )  # fmt: skip
    display(takeoff.map("{:,.0f}".format).to_frame())
    fig = plots.plot_learning_curves(
        long_curves, col="setting", hue="run", panel_inches=7.0,
        references={long_curves["setting"].iloc[0]:
                    [(ref(s10, "scripted_nocomm"), "scripted no-comm")]},
    )  # fmt: skip
    plt.show()
else:
    print("the long runs are not in the committed results yet: run the command above")

# %% [markdown]
# **Figure 6.** Training success rate of the long runs (one seed each, $10 \times 10$,
# rolling scheme): the three models with the paper's goal-order shuffle, and no-comm and
# Intention Communication with the goal order fixed; the dashed line is the scripted
# no-communication policy.
#
# ### Do the messages carry anything?
#
# The `shuffle` ablation replaces every received message by the message sent, at the same
# step, in *another* episode: the channel keeps its statistics but loses everything about
# this episode. A seed "formed a protocol" when this costs it at least
# `report.PROTOCOL_DROP` of sampled success.

# %%
if have_results:
    extras = pd.DataFrame(extra_rows(results))
    heard = extras[extras["condition"].str.contains("messages shuffled")
                   | (extras["metric"] == "formed_protocol")]  # fmt: skip
    heard = heard[heard["table"] == "5"].assign(model=lambda d: d["model"].map(NAMES))
    display(heard[["setting", "model", "scheme", "metric", "condition", "mean", "ci_low",
                   "ci_high", "per_seed"]])  # fmt: skip

# %% [markdown]
# ### Tuning: the same search for every model
#
# Every model gets the same settings, so every model gets the same search: the initial
# learning rate a factor of about three below and above each scheme's (`experiments.
# TUNING_LRS`), on the $10 \times 10$ grid, one seed each, at the paper budget's length
# (`python -m plancomm reproduce --budget paper --only tuning --out data/results/paper`).
# The middle value of each row is Table 5's own seed 0. One seed is a search, not a result:
# a setting is worth adopting only if it wins by far more than the seed-to-seed spread of
# Figure 4.

# %%
tuning = load_results(root, "tuning")
if tuning and have_results:
    base = [r for r in results if r["spec"]["seed"] == 0 and r["spec"]["setting"] == s10
            and r["spec"]["scheme"] in TUNING_LRS]  # fmt: skip
    t = pd.DataFrame([
        {"scheme": r["spec"]["scheme"], "model": NAMES[r["spec"]["model"]],
         "lr_0": r["spec"].get("lr") or SCHEME_SETTINGS[r["spec"]["scheme"]]["lr"],
         "greedy": r["evaluations"]["greedy/none"]["success_rate"],
         "sampled": r["evaluations"]["sampled/none"]["success_rate"]}
        for r in tuning + base
    ])  # fmt: skip
    display(t.pivot_table(index=["scheme", "model"], columns="lr_0", values=["greedy", "sampled"]))
else:
    print("no tuning runs committed yet: run the command above")

# %% [markdown]
# ## 4. Why the ordering comes out as it does
#
# The discussion below is computed from the committed results (it changes if they change).


# %%
def cell(model: str, setting: str, scheme: str, mode: str = "greedy") -> dict | None:
    """The Table 5 row of one model, grid and scheme."""
    for r in table_rows(results, mode) if have_results else []:
        if r["table"] == "5" and (r["model"], r["setting"], r["scheme"]) == (
            model,
            setting,
            scheme,
        ):
            return r
    return None


def fmt(r: dict | None) -> str:
    """A row as 'mean [low, high]'."""
    if r is None or r["n_seeds"] == 0:
        return "not run"
    return f"{r['mean']:.1%} [{r['ci_low']:.1%}, {r['ci_high']:.1%}]"


if have_results:
    lines = []
    for scheme in SCHEME_SETTINGS:
        for setting in TABLE5_SETTINGS:
            parts = ", ".join(f"{NAMES[m]} {fmt(cell(m, setting, scheme))}" for m in TABLE5_MODELS)
            lines.append(f"* **{scheme}**, {setting}: {parts}")
    display(Markdown("Greedy success, mean [95% CI] over seeds:\n\n" + "\n".join(lines)))

# %%
random_level = {s: float(scripted.query("setting == @s and policy == 'random'")["success_rate"]
                         .iloc[0]) for s in TABLE5_SETTINGS}  # fmt: skip


def sampled_mean(model: str, setting: str, scheme: str) -> float:
    """Mean sampled-action success over seeds (nan if not run)."""
    r = cell(model, setting, scheme, "sampled")
    return float("nan") if r is None else r["mean"]


if have_results:
    facts = []
    for scheme in SCHEME_SETTINGS:
        best = max(
            (cell(m, s, scheme) or {"mean": float("nan")})["mean"]
            for m in TABLE5_MODELS for s in TABLE5_SETTINGS
        )  # fmt: skip
        samp = ", ".join(f"{NAMES[m]} {sampled_mean(m, s10, scheme):.1%}" for m in TABLE5_MODELS)
        facts.append(
            f"* **{scheme}** scheme, {paper_budget.train_env_steps(10):,} steps: the best greedy "
            f"success of any model on either grid is {best:.1%}; with sampled actions on "
            f"$10 \\times 10$: {samp} (the random policy: {random_level[s10]:.1%})."
        )
    if long_runs:
        for r in long_runs:
            sp = r["spec"]
            order = "" if sp.get("shuffle_goals", True) else ", goal order fixed"
            facts.append(
                f"* long run, {NAMES[sp['model']]}{order}, {r['env_steps']:,} steps: greedy "
                f"{r['evaluations']['greedy/none']['success_rate']:.1%}, sampled "
                f"{r['evaluations']['sampled/none']['success_rate']:.1%}"
            )
    display(Markdown("\n".join(facts)))


# %%
def long_result(model: str, shuffled: bool = True) -> dict | None:
    """The evaluation of one long run (greedy and sampled), or None."""
    for r in long_runs:
        sp = r["spec"]
        if sp["model"] == model and sp.get("shuffle_goals", True) == shuffled:
            return r
    return None


if long_runs:
    base = long_result("nocomm")
    ic_long = long_result("ic")
    if base is not None and ic_long is not None:
        g_nc = base["evaluations"]["greedy/none"]["success_rate"]
        g_ic = ic_long["evaluations"]["greedy/none"]["success_rate"]
        s_ic = ic_long["evaluations"]["sampled/none"]["success_rate"]
        verdict_ic = (
            "ahead of" if g_ic > g_nc + 0.05 else "behind" if g_ic < g_nc - 0.05 else "level with"
        )
        speed = ic_long["env_steps"] / ic_long["train_wall_s"]
        speed_nc = base["env_steps"] / base["train_wall_s"]
        display(
            Markdown(
                f"After {ic_long['env_steps']:,} steps, Intention Communication reaches {g_ic:.1%} "
                f"greedy ({s_ic:.1%} sampled): **{verdict_ic}** the no-communication agent's "
                f"{g_nc:.1%}, at {speed_nc / speed:.1f} times the wall-clock per step "
                f"({speed:,.0f} against {speed_nc:,.0f} environment steps per second in these runs)."
            )
        )

# %% [markdown]
# What the evidence says, in order:
#
# 1. **The task does not need communication.** A scripted team that never exchanges a symbol
#    solves both grids in every episode (Section 1). What a channel can buy on this task is a
#    few steps per episode, the gap to the perfect-communication team. So a learned no-comm
#    agent at 0% measures the learner, not the task, and the paper's "highlights the
#    necessity of communication" does not follow from its Table 5.
# 2. **At the Table 5 budget, nothing learns.** With 3 million environment steps per run, under
#    the paper's update scheme and under rolling A2C alike (both trained before the time-limit
#    correction, with time-outs scored as terminal and the learning rate decayed over the run),
#    every model on both grids stays at the random policy's level: a few percent of episodes
#    succeed with sampled actions, almost
#    none with greedy ones. The paper's 0.0% for no-comm is "reproduced" in that trivial sense;
#    its 30.8% / 12.2% (LDC) and 99.9% / 96.5% (Intention Communication) are not. The
#    learning curves (Figure 5) are flat to the end: the reward is sparse (a random pair of
#    agents finishes a $10 \times 10$ episode in a few percent of tries), and A2C needs
#    millions of steps before successes become common enough to learn from. The long runs
#    (Figure 6 and the table above it) show how close the budget came: every curve leaves the
#    random level just after 3 million steps, the point where Table 5's runs stop. For the
#    no-communication agent on $10 \times 10$, Chapter 2 shows that this is the learner's limit
#    rather than the budget's: with time-outs bootstrapped and a constant learning rate it takes
#    off within the same 3 million steps.
# 3. **Given four times the steps, the agents without a useful channel solve the task.** In the
#    long runs (Figure 6) the no-communication agent and LDC both take off and reach high
#    success on $10 \times 10$ with the paper's goal shuffle on; LDC does no better with its
#    teammate's messages than with another episode's, so its bit carries nothing this task
#    needs. Fixing the goal order (a free convention) made the no-comm agent better still in
#    its one seed.
# 4. **Intention Communication is the most expensive model per step** (its update is
#    compute-bound: four passes through the policy head, the transition and the attention per
#    agent and step), so at a fixed step budget it has also had several times the
#    wall-clock; the sentence above says where it stands after the long run.
#
# What we cannot say: how the paper's agents were trained long enough for LDC to reach 30.8%
# while its no-communication baseline stayed at 0.0%. Under our reading of the paper, with the
# same settings for every model, the ordering no-comm < LDC < Intention Communication does not
# appear at the Table 5 budget with the learner of the committed runs (everything is at the
# random level) and, in the one long seed,
# LDC is within a few points of the no-comm agent (one seed each). No committed run learns
# the 15 x 15 grid; whether a longer run or a curriculum (a deviation for every model) would,
# this book has not measured.
#
# ## Exercises
#
# **Exercise 1.** The scripted no-comm policy needs no message. Which of its two parts does a
# learned no-comm agent find hardest: the sweep (finding a goal with a window of 5 x 5 cells)
# or the claim (not colliding with the teammate on the same goal)? Measure it: evaluate a
# trained no-comm agent and count the episodes that end with both agents on the *same* goal,
# against those where an agent never saw a goal.
#
# <details><summary>Solution</summary>
#
# ```python
# from plancomm.rollout import Runner
# from plancomm.runio import load_run
#
# agent, cfg = load_run(root / "table5/nocomm_10x10-PO-vision-2_rolling/seed0")
# runner = Runner(agent, cfg, 2000, seed=1, greedy=True)
# runner.reset()
# same_goal = torch.zeros(2000, dtype=torch.bool)
# saw = torch.zeros(2000, 2, dtype=torch.bool)
# alive = torch.ones(2000, dtype=torch.bool)
# for t in range(cfg.max_cycles):
#     obs = runner.core.observe()
#     saw |= obs[..., -2:].amax(-1) > 0        # a goal visible to this agent
#     rec = runner.step(autoreset=False)
#     a, g = runner.core.agents, runner.core.goals
#     on = (a.unsqueeze(2) == g.unsqueeze(1)).all(-1)   # (B, agent, goal)
#     same_goal |= alive & (on[:, 0] & on[:, 1]).any(-1)
#     alive &= ~rec.done
# print("episodes with both agents on one goal at some step:", same_goal.float().mean().item())
# print("agents that never saw a goal:", (~saw).float().mean().item())
# ```
#
# </details>
#
# **Exercise 2.** The long runs of Figure 6 are one seed on the $10 \times 10$ grid. Are
# they typical? Run two more seeds of each, and the same five runs on the $15 \times 15$
# grid, and compare the curves with Figure 6.
#
# <details><summary>Solution</summary>
#
# ```python
# from plancomm.experiments import LONG_RUNS
# pb = BUDGETS["paper"]
# specs = [spec("long", m, setting, "rolling", seed, pb.long_env_steps, shuffle_goals=shuffle)
#          for setting in TABLE5_SETTINGS for seed in (0, 1, 2) for m, shuffle in LONG_RUNS
#          if (setting, seed) != (s10, 0)]   # that one is committed
# more = run_all(specs, pb, Path("runs/long"), jobs=2).results   # hours on 2 cores: IC dominates
# c = binned_curves(curves_frame(Path("runs/long"), more), by=("model", "setting"))
# plots.plot_learning_curves(c, col="setting", hue="model")
# ```
#
# </details>
#
# **Exercise 3.** The paper's Intention Communication has no loss that makes $z_{t+k}$
# predict anything (Chapter 5). Add the simplest one: an auxiliary regression from $z_{t+k}$
# to the agent's own position $k$ steps later, weighted 0.1, and retrain on the $10 \times 10$
# grid. Does success or speed change?
#
# <details><summary>Solution</summary>
#
# Subclass `IntentionAgent` so its forward also returns a position head's output on the plan,
# store the positions of the next $H$ steps with each transition (they are known at the end
# of a rollout), and add `0.1 * mse` to `a2c_loss`'s loss; pass the agent to
# `a2c.train(cfg, agent=MyAgent(...))`. Compare the greedy success with Figure 3's rolling
# dots. (We have not run this at the paper budget; it is an open question of this book.)
#
# </details>
