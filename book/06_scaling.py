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
#    curves, wall-clock, runs four times longer, the goal-order shuffle switched off, the
#    corrected learner of Chapter 2, whether the messages carry anything, and the one
#    learning rate we tried besides the scheme's;
# 4. discusses why the ordering comes out as it does, and ends with what we found.

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import EngFormatter, PercentFormatter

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
from plancomm.report import PROTOCOL_DROP, TOLERANCE, table_rows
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

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
NAMES = paper.MODEL_NAMES
SHORT = {"nocomm": "no-comm", "ldc": "LDC", "ic": "Intention Communication"}  # in sentences
MODEL_ORDER = [NAMES[m] for m in plots.MODEL_ORDER]  # the book's one model order ...
PALETTE = plots.model_palette(NAMES)  # ... and its one colour per model
paper_budget = BUDGETS["paper"]
TABLE5_STEPS = paper_budget.train_env_steps(10)  # where Table 5's training ends
s10, s15 = TABLE5_SETTINGS


def pct(frame: pd.DataFrame, columns, digits: int = 1) -> pd.DataFrame:
    """``frame`` with ``columns`` written as percentages, so that no rate prints as 8e-04."""
    return frame.assign(**{c: frame[c].map(lambda v: "-" if pd.isna(v) else f"{v:.{digits}%}")
                           for c in columns})  # fmt: skip


def in_model_order(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows sorted by the book's model order (then scheme and seed, where present)."""
    keys = ["_order"] + [c for c in ("setting", "scheme", "seed") if c in frame]
    return (frame.assign(_order=frame["model"].map(MODEL_ORDER.index)).sort_values(keys)
            .drop(columns="_order"))  # fmt: skip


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
# The random policy is the level of an untrained agent. It costs almost nothing to play, so we
# give it at least 8,192 episodes per grid whatever the budget: its success on these grids is a
# few percent or less, and the committed runs below are compared with it to a few tenths of a
# point.

# %%
RANDOM_EPISODES = max(budget.eval_episodes, 8192)
references = scripted_reference_table(budget)
rows = []
for setting, refs in references.items():
    config = GridConfig(**SETTINGS[setting])
    rnd = play_episodes(RandomPolicy(0), config, RANDOM_EPISODES, seed=0)
    rows.append({"setting": setting, "policy": "random", "success_rate": rnd.success_rate,
                 "avg_steps": rnd.avg_steps, "episodes": RANDOM_EPISODES})  # fmt: skip
    for name, r in refs.items():
        rows.append({"setting": setting, "policy": name.replace("_", " "),
                     "success_rate": r["success_rate"], "avg_steps": r["avg_steps"],
                     "episodes": r["episodes"]})  # fmt: skip
scripted = pd.DataFrame(rows)
random_level = {s: float(scripted.query("setting == @s and policy == 'random'")["success_rate"]
                         .iloc[0]) for s in TABLE5_SETTINGS}  # fmt: skip
display(pct(scripted, ["success_rate"]).pivot(index="policy", columns="setting",
                                              values=["success_rate", "avg_steps"]))  # fmt: skip

# %%
fig, axes = plt.subplots(1, 2, figsize=(11.5, 3.6), layout="constrained")
order = ["random", "scripted nocomm", "scripted perfectcomm", "oracle"]
sns.barplot(data=scripted, x="policy", y="success_rate", hue="setting", order=order,
            palette="deep", ax=axes[0], legend=False)  # fmt: skip
axes[0].set_ylabel("success rate")
axes[0].yaxis.set_major_formatter(PercentFormatter(1.0))
sns.barplot(data=scripted, x="policy", y="avg_steps", hue="setting", order=order,
            palette="deep", ax=axes[1])  # fmt: skip
axes[1].set_ylabel("steps to success (successful episodes)")
sns.move_legend(axes[1], "upper left", bbox_to_anchor=(1.0, 1.0), title=None, frameon=False)
for ax in axes:
    ax.set_xlabel("policy")
plots.wrap_xticklabels(fig, width=12)
plt.show()

# %% [markdown]
# **Figure 1.** Success rate (left) and average steps of the successful episodes (right) of
# the random policy, the scripted no-communication and perfect-communication policies and the
# oracle, on the partially observable $10 \times 10$ and $15 \times 15$ grids (vision 2, 200
# steps); the episodes per policy are in the table above.


# %%
def ref(setting: str, name: str, key: str = "success_rate") -> float:
    """One number of the scripted references."""
    return references[setting][name][key]


def steps_saved(setting: str) -> float:
    """Steps per successful episode that perfect communication saves over silence."""
    return ref(setting, "scripted_nocomm", "avg_steps") - ref(
        setting, "scripted_perfectcomm", "avg_steps")  # fmt: skip


display(
    Markdown(
        f"A policy without any communication succeeds in **{ref(s10, 'scripted_nocomm'):.1%}** "
        f"of the $10 \\times 10$ episodes and **{ref(s15, 'scripted_nocomm'):.1%}** of the "
        f"$15 \\times 15$ ones, in {ref(s10, 'scripted_nocomm', 'avg_steps'):.1f} and "
        f"{ref(s15, 'scripted_nocomm', 'avg_steps'):.1f} steps. Perfect communication of "
        f"percepts brings that to {ref(s10, 'scripted_perfectcomm'):.1%} / "
        f"{ref(s15, 'scripted_perfectcomm'):.1%} in "
        f"{ref(s10, 'scripted_perfectcomm', 'avg_steps'):.1f} / "
        f"{ref(s15, 'scripted_perfectcomm', 'avg_steps'):.1f} steps, "
        f"{steps_saved(s10):.1f} and {steps_saved(s15):.1f} steps fewer; the oracle needs "
        f"{ref(s10, 'oracle', 'avg_steps'):.1f} / {ref(s15, 'oracle', 'avg_steps'):.1f}. "
        f"The random policy succeeds in {random_level[s10]:.2%} and {random_level[s15]:.2%}."
    )
)

# %% [markdown]
# So the paper's sentence "highlights the necessity of communication for this task" is a
# claim the task itself can answer, and the scripted no-comm row answers it: two agents that
# never exchange a symbol solve the episodes in the share printed above. What communication
# can buy on this task is *speed*, the steps saved between the no-comm and the perfect-comm
# rows, not success. Whatever the learned agents do below, a learned no-comm agent at 0% is a
# statement about the learner, not about the task.
#
# ## 2. The experiment, live
#
# Each Table 5 run is one `RunSpec` of the registry: model x grid x update scheme x seed,
# the same settings for every model (`config.SCHEME_SETTINGS`: the paper's end-of-episode
# updates with 16 episodes per update and lr 3e-3, or rolling 20-step GAE updates over 64
# environments with lr 1e-3, as chosen in Chapter 2; the rolling scheme is Chapter 2's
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
live_table = live_eval.pivot_table(index="model", columns=["mode", "ablate"],
                                   values="success_rate").reindex(MODEL_ORDER)  # fmt: skip
display(live_table.apply(lambda col: col.map(lambda v: "-" if pd.isna(v) else f"{v:.1%}")))
print(f"{live_steps:,} environment steps per run ({live_steps / TABLE5_STEPS:.0%} of Table 5's "
      f"{TABLE5_STEPS:,}); wall-clock per run (s):",
      {NAMES[r["spec"]["model"]]: round(r["train_wall_s"], 1) for r in live})  # fmt: skip


# %%
def mark_levels(ax, setting: str, random_at: str = "right", scripted_at: str = "left") -> None:
    """The random policy's level (dotted) and the scripted no-comm team's (dashed) on one
    panel, each labelled at the ``left`` or ``right`` edge (where the data leaves room)."""
    for y, label, ls, side in ((random_level[setting], "random policy", ":", random_at),
                               (ref(setting, "scripted_nocomm"), "scripted no-comm", "--",
                                scripted_at)):  # fmt: skip
        ax.axhline(y, color="0.3", ls=ls, lw=1.2, zorder=1)
        high = y > 0.9
        ax.annotate(label, (0.01 if side == "left" else 0.99, y), xycoords=("axes fraction",
                    "data"), ha=side, va="top" if high else "bottom",
                    xytext=(0, -2 if high else 2), textcoords="offset points",
                    fontsize="small", color="0.25")  # fmt: skip


def plot_curves(curves: pd.DataFrame, style: str | None = None, title: str | None = None):
    """Training success against environment steps: one panel per setting, one colour per model
    (the book's palette), the random and scripted no-comm levels, and a vertical line where
    Table 5's training ends when the curves reach it."""
    panels = list(dict.fromkeys(curves["setting"]))
    hue_order = [m for m in MODEL_ORDER if m in set(curves["model"])]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.4 * len(panels) + 2.4, 3.6),
                             squeeze=False, sharey=True, layout="constrained")  # fmt: skip
    for k, (ax, setting) in enumerate(zip(axes.flat, panels, strict=True)):
        sns.lineplot(data=curves[curves["setting"] == setting], x="env_steps", y="success_rate",
                     hue="model", hue_order=hue_order, palette=PALETTE, style=style,
                     errorbar=("ci", 95), seed=0, ax=ax, legend=k == len(panels) - 1)  # fmt: skip
        ax.set_ylim(-0.02, 1.05)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        mark_levels(ax, setting)
        if curves["env_steps"].max() >= 0.98 * TABLE5_STEPS:
            ax.axvline(TABLE5_STEPS, color="0.15", ls="-.", lw=1.2, zorder=1)
            ax.annotate("end of Table 5's training", (TABLE5_STEPS, 0.5), rotation=90,
                        xycoords=("data", "axes fraction"), ha="right", va="center",
                        xytext=(-3, 0), textcoords="offset points", fontsize="small",
                        color="0.15")  # fmt: skip
        ax.set_title(setting, fontsize="medium")
        ax.set_xlabel("environment steps")
        ax.set_ylabel("training success rate")
    sns.move_legend(axes.flat[-1], "upper left", bbox_to_anchor=(1.0, 1.0), title=None,
                    frameon=False)  # fmt: skip
    if title:
        fig.suptitle(title, fontsize="medium")
    return fig


live_curves = binned_curves(curves_frame(live_root, live), bins=30, by=("model",))
live_curves = in_model_order(live_curves.assign(model=live_curves["model"].map(NAMES),
                                                setting=s10))  # fmt: skip
fig = plot_curves(live_curves)
plt.show()

# %% [markdown]
# **Figure 2.** Training success rate (episodes finished in each bin of environment steps)
# of the three models trained live at this budget on the $10 \times 10$ grid, rolling scheme,
# one seed; the dotted line is the random policy, the dashed one the scripted
# no-communication policy. Table 5's training is 3 million steps, beyond the right edge at
# the `smoke` and `quick` budgets.

# %%
live_sampled = live_table[("sampled", "none")]
display(Markdown(
    f"After {live_steps:,} steps the live runs succeed in {live_sampled.min():.1%} to "
    f"{live_sampled.max():.1%} of episodes with sampled actions, against the random policy's "
    f"{random_level[s10]:.1%}, and in at most {live_table[('greedy', 'none')].max():.1%} with "
    f"greedy ones. These runs show the machinery; the numbers that answer Table 5 come next."
))  # fmt: skip

# %% [markdown]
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
# `config.json` says `bootstrap_truncation: false, lr_schedule: "linear"`). For the episode
# scheme that is today's scheme, which keeps the paper's reading; the rolling results below
# are the rolling scheme as it was, not today's corrected learner, and `reproduce` would train
# them again. What the correction changes is measured, for the no-communication agent on the
# $10 \times 10$ grid, in Chapter 2, and read again further down.

# %%
root = paper_results_dir()
results = load_results(root, "table5")
expected = registry(paper_budget, ["table5"])
print(f"{len(results)} of {len(expected)} Table 5 runs present in {root.name}/; "
      f"{TABLE5_STEPS:,} environment steps per run")  # fmt: skip
have_results = bool(results)


# %%
def cell(model: str, setting: str, scheme: str, mode: str = "greedy") -> dict | None:
    """The Table 5 row of one model, grid and scheme."""
    for r in table_rows(results, mode) if have_results else []:
        if r["table"] == "5" and (r["model"], r["setting"], r["scheme"]) == (model, setting,
                                                                              scheme):  # fmt: skip
            return r
    return None


CELLS = [(m, s, sc) for sc in SCHEME_SETTINGS for s in TABLE5_SETTINGS for m in TABLE5_MODELS]
if have_results:
    t5 = pd.DataFrame([
        {"setting": s, "model": NAMES[m], "scheme": sc, "paper": g["paper"],
         "ours (greedy)": g["mean"], "CI low": g["ci_low"], "CI high": g["ci_high"],
         "ours (sampled)": cell(m, s, sc, "sampled")["mean"], "random": random_level[s],
         "seeds": g["n_seeds"], "verdict": g["verdict"]}
        for m, s, sc in CELLS if (g := cell(m, s, sc)) is not None
    ])  # fmt: skip
    display(pct(t5, ["paper", "ours (greedy)", "CI low", "CI high", "ours (sampled)", "random"],
                digits=2))  # fmt: skip
else:
    print("no committed Table 5 results yet: run the command above")

# %% [markdown]
# The table gives, for every number of the paper's Table 5 and each update scheme, the mean
# over seeds of the greedy evaluation success (each seed's 2,000 episodes averaged first),
# its bootstrap 95% CI over seeds, the sampled-action success beside it, the random policy's
# success on the same grid, and the verdict (*reproduced* when the paper's number lies within
# our CI widened by the tolerance of `report.TOLERANCE`, printed below).

# %%
if have_results:
    ev = evaluations_frame(results)
    ev = ev[(ev["mode"] == "greedy") & (ev["ablate"] == "none") & ev["shuffle_goals"]]
    ev = in_model_order(ev.assign(model=ev["model"].map(NAMES)))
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
        mark_levels(ax, setting, random_at="left")
    plots.wrap_xticklabels(fig)
    plt.show()

# %% [markdown]
# **Figure 3.** Table 5 reproduced: the paper's success rates (grey bars) and ours, one dot
# per seed (greedy evaluation, 2,000 episodes), coloured by update scheme, on the $10 \times
# 10$ (left) and $15 \times 15$ (right) grids; the dotted line is the random policy, the dashed
# one the scripted no-communication policy.

# %%
if have_results:
    fig = plots.plot_seed_results(
        ev, x="model", y="success_rate", hue="scheme", col="setting",
        references={s: [(random_level[s], "random policy"),
                        (ref(s, "scripted_nocomm"), "scripted no-comm")] for s in TABLE5_SETTINGS},
        xlabel="model", ylabel="greedy success rate",
    )  # fmt: skip
    plots.wrap_xticklabels(fig)
    plt.show()

# %% [markdown]
# **Figure 4.** The same results as means with 95% bootstrap CIs over seeds (diamonds) beside
# the seeds (dots); dashed lines: the random policy and the scripted no-communication policy.

# %%
if have_results:
    gap = max(abs(t5["ours (sampled)"] - t5["random"]))
    reproduced = t5[t5["verdict"] == "reproduced"]
    display(Markdown(
        f"Over the {len(t5)} cells (3 models x 2 grids x 2 schemes), mean greedy success lies "
        f"between {t5['ours (greedy)'].min():.2%} and {t5['ours (greedy)'].max():.2%}, and "
        f"mean sampled success between {t5['ours (sampled)'].min():.2%} and "
        f"{t5['ours (sampled)'].max():.2%}; no cell's sampled success is more than "
        f"**{100 * gap:.1f} points** from the random policy's on its grid. With a tolerance of "
        f"{100 * TOLERANCE['success_rate']:.0f} points, {len(reproduced)} of the {len(t5)} rows "
        f"are *reproduced*: "
        + ", ".join(f"{r.model} at {r.paper:.1%} ({r.setting.split()[0]}, {r.scheme})"
                    for r in reproduced.itertuples())
        + "."
    ))  # fmt: skip

# %% [markdown]
# ### Sample efficiency
#
# The paper calls Intention Communication more sample-efficient. The curves below are the
# training success rate (sampled actions, episodes finished in each bin) against environment
# steps, mean over seeds with a 95% bootstrap band.

# %%
if have_results:
    main = [r for r in results if r["spec"].get("shuffle_goals", True)]
    curves = binned_curves(curves_frame(root, main), bins=40, by=("model", "setting", "scheme"))
    curves = in_model_order(curves.assign(model=curves["model"].map(NAMES)))
    for scheme in SCHEME_SETTINGS:
        sub = curves[curves["scheme"] == scheme]
        if not sub.empty:
            fig = plot_curves(sub, title=f"{scheme} scheme")
            plt.show()

# %% [markdown]
# **Figure 5.** Training success rate against environment steps for the three models, one
# figure per update scheme (the paper's end-of-episode `episode` scheme first, then
# `rolling`), mean over 5 seeds with 95% bootstrap bands; dotted: the random policy, dashed:
# the scripted no-communication policy, dash-dotted: the end of Table 5's training.

# %%
if have_results:
    keys = ["setting", "scheme", "model"]
    first = curves[curves["env_steps"] < 0.1 * TABLE5_STEPS].groupby(keys)["success_rate"].mean()
    last = curves[curves["env_steps"] > 0.9 * TABLE5_STEPS].groupby(keys)["success_rate"].mean()
    far = max(abs(v - random_level[s]) for (s, _, _), v in last.items())
    display(Markdown(
        f"Over the last tenth of training, the mean training success of the {len(last)} "
        f"curves is {last.min():.1%} to {last.max():.1%}, the farthest from the random "
        f"policy's level on its grid {100 * far:.1f} points away; from the first tenth of "
        f"training to the last, no curve gains more than {100 * (last - first).max():.1f} "
        f"points. Flat curves at the random level rank no model ahead of another in samples."
    ))  # fmt: skip

# %% [markdown]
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
    per_model = wall.groupby("model")["env_steps_per_s"].mean().reindex(MODEL_ORDER)
    display(
        in_model_order(wall.groupby(["scheme", "setting", "model"], as_index=False)
                       [["train_wall_s", "env_steps_per_s"]].mean().round(0))
        .set_index(["scheme", "setting", "model"])
    )  # fmt: skip
    total = sum(r.get("run_wall_s", r["train_wall_s"]) for r in results)
    print(f"all {len(results)} Table 5 runs: {total / 3600:.2f} h of single-thread time, "
          f"{total / 2 / 60:.0f} min on 2 cores; environment steps per second, mean over runs: "
          + ", ".join(f"{m} {v:,.0f}" for m, v in per_model.items()))  # fmt: skip

# %% [markdown]
# ### Longer training, and the goal-order shuffle
#
# A flat curve at the end of the budget says the budget was too short for this learner, not
# that the model cannot learn. So we trained one seed of each model four times longer
# (`Budget.long_env_steps`) on the $10 \times 10$ grid with the rolling scheme (the `long`
# experiment of the registry: `python -m plancomm reproduce --budget paper --only long
# --out data/results/paper`; like Table 5's, these runs predate the time-limit correction, so
# they show what more steps do for the learner Table 5 was trained with).
#
# The same runs answer a second question. The environment shuffles the order of the two
# goals in agent 1's observation every episode (the paper's "symmetry-breaking"), so "agent
# $i$ takes the goal listed $i$-th" is not a convention the agents can share. With the
# shuffle off, that convention solves the assignment without a word. We trained no-comm and
# Intention Communication with the shuffle off as well.

# %%
ORDER_NAMES = {True: "shuffled (paper)", False: "fixed"}
long_runs = load_results(root, "long")
if long_runs:
    lr_ = in_model_order(pd.DataFrame([
        {"model": NAMES[r["spec"]["model"]],
         "goal order": ORDER_NAMES[r["spec"].get("shuffle_goals", True)],
         "env steps": r["env_steps"], "train wall (s)": round(r["train_wall_s"]),
         "greedy": r["evaluations"]["greedy/none"]["success_rate"],
         "sampled": r["evaluations"]["sampled/none"]["success_rate"],
         "greedy steps": r["evaluations"]["greedy/none"]["avg_steps"],
         "greedy, messages shuffled": r["evaluations"].get("greedy/shuffle", {}).get(
             "success_rate", np.nan)}
        for r in long_runs
    ]))  # fmt: skip
    display(pct(lr_, ["greedy", "sampled", "greedy, messages shuffled"]).set_index(
        ["model", "goal order"]))  # fmt: skip
    long_curves = binned_curves(curves_frame(root, long_runs), bins=40, by=("model",))
    order_of = {r["run_id"]: ORDER_NAMES[r["spec"].get("shuffle_goals", True)]
                for r in long_runs}  # fmt: skip
    long_curves = in_model_order(long_curves.assign(
        model=long_curves["model"].map(NAMES), setting=s10,
        **{"goal order": long_curves["run_id"].map(order_of)}))  # fmt: skip
    crossing = pd.DataFrame({
        f"first bin above {level:.0%}": long_curves[long_curves["success_rate"] > level]
        .groupby(["model", "goal order"])["env_steps"].min()
        for level in (0.1, 0.5, 0.9)
    })  # fmt: skip
    at_end = (long_curves[long_curves["env_steps"] < TABLE5_STEPS].sort_values("env_steps")
              .groupby(["model", "goal order"])["success_rate"].last())  # fmt: skip
    crossing.insert(0, "training success in the bin before 3M", at_end.map("{:.1%}".format))
    display(crossing.apply(lambda c: c.map(lambda v: v if isinstance(v, str) else
                                           f"{v / 1e6:.2f}M")))  # fmt: skip
    fig = plot_curves(long_curves, style="goal order")
    fig.axes[0].set_title(f"{s10}, rolling scheme, one seed each", fontsize="medium")
    plt.show()
else:
    print("the long runs are not in the committed results yet: run the command above")

# %% [markdown]
# **Figure 6.** Training success rate of the long runs (one seed each, $10 \times 10$,
# rolling scheme): the three models with the paper's goal-order shuffle (solid), and no-comm
# and Intention Communication with the goal order fixed (dashed); dotted: the random policy,
# dashed grey: the scripted no-communication policy, dash-dotted: where Table 5's training
# ends.


# %%
def long_result(model: str, shuffled: bool = True) -> dict | None:
    """The evaluations of one long run, or None."""
    for r in long_runs:
        sp = r["spec"]
        if sp["model"] == model and sp.get("shuffle_goals", True) == shuffled:
            return r["evaluations"]
    return None


def rate(evals: dict | None, condition: str = "greedy/none") -> float:
    """One success rate of an evaluation dict (nan if absent)."""
    return float("nan") if not evals or condition not in evals else evals[condition][
        "success_rate"]  # fmt: skip


if long_runs:
    shuffled = lr_[lr_["goal order"] == ORDER_NAMES[True]]
    above_tenth, above_half = crossing["first bin above 10%"], crossing["first bin above 50%"]
    display(Markdown(
        f"In the bin just before Table 5's {TABLE5_STEPS / 1e6:.0f}M steps the long runs' "
        f"training success is {at_end.min():.1%} to {at_end.max():.1%} (the random policy: "
        f"{random_level[s10]:.1%}); every run passes 10% between "
        f"{above_tenth.min() / 1e6:.2f}M and {above_tenth.max() / 1e6:.2f}M steps and 50% "
        f"between {above_half.min() / 1e6:.2f}M and {above_half.max() / 1e6:.2f}M. After "
        f"{shuffled['env steps'].max() / 1e6:.0f}M steps, with the goal order shuffled, greedy "
        f"success is {shuffled['greedy'].min():.1%} to {shuffled['greedy'].max():.1%} and sampled "
        f"{shuffled['sampled'].min():.1%} to {shuffled['sampled'].max():.1%}. Replacing the "
        f"messages by another episode's changes greedy success by "
        f"{100 * (rate(long_result('ldc'), 'greedy/shuffle') - rate(long_result('ldc'))):+.1f} "
        f"points for LDC and "
        f"{100 * (rate(long_result('ic'), 'greedy/shuffle') - rate(long_result('ic'))):+.1f} for "
        f"Intention Communication. Fixing the goal order takes no-comm from "
        f"{rate(long_result('nocomm')):.1%} to {rate(long_result('nocomm', False)):.1%} and "
        f"Intention Communication from {rate(long_result('ic')):.1%} to "
        f"{rate(long_result('ic', False)):.1%} (greedy, one seed each)."
    ))  # fmt: skip

# %% [markdown]
# ### The corrected learner
#
# Chapter 2 traced the flat curves to the learner rather than to the budget: scoring a
# time-out as the end of the task, and decaying the learning rate over the run, are each
# enough to hold the no-communication agent near the random level on this grid. Its $2 \times
# 2$ study (`data/results/paper/timelimits`: no-comm, $10 \times 10$, rolling scheme, Table
# 5's 3 million steps, 5 seeds per cell) is committed, so we read it here.

# %%
CORRECTIONS = {(False, "linear"): "the paper's reading (Table 5's runs)",
               (True, "linear"): "time-outs bootstrapped only",
               (False, "constant"): "constant lr only",
               (True, "constant"): "both (today's rolling scheme)"}  # fmt: skip
tl_runs = load_results(root, "timelimits")
if tl_runs:
    tl = evaluations_frame(tl_runs)
    tl["learner"] = tl["run_id"].map({
        r["run_id"]: CORRECTIONS[tuple(dict(map(tuple, r["spec"]["settings"]))[k]
                                       for k in ("bootstrap_truncation", "lr_schedule"))]
        for r in tl_runs})  # fmt: skip
    tl_table = (tl[tl["ablate"] == "none"].pivot_table(index="learner", columns="mode",
                values="success_rate", aggfunc="mean").reindex(list(CORRECTIONS.values())))  # fmt: skip
    tl_table["seeds"] = tl[tl["mode"] == "greedy"].groupby("learner")["seed"].nunique()
    display(pct(tl_table, ["greedy", "sampled"]))
    fixed_nc = tl_table.loc[CORRECTIONS[(True, "constant")]]
    display(Markdown(
        f"With both corrections the no-communication agent succeeds in "
        f"**{fixed_nc['sampled']:.1%}** of episodes with sampled actions and "
        f"{fixed_nc['greedy']:.1%} with greedy ones after the same {TABLE5_STEPS / 1e6:.0f}M "
        f"steps at which every Table 5 run is at the random level (the paper's reading: "
        f"{tl_table.loc[CORRECTIONS[(False, 'linear')], 'sampled']:.1%} / "
        f"{tl_table.loc[CORRECTIONS[(False, 'linear')], 'greedy']:.1%}). No committed run "
        f"trains LDC or Intention Communication with the corrected learner on Table 5's grids, "
        f"so how the three models compare under it is not measured here."
    ))  # fmt: skip
else:
    print("the time-limit study is not committed: see Chapter 2")

# %% [markdown]
# ### Do the messages carry anything?
#
# The `shuffle` ablation replaces every received message by the message sent, at the same
# step, in *another* episode: the channel keeps its statistics but loses everything about
# this episode. A seed "formed a protocol" when this costs it at least
# `report.PROTOCOL_DROP` of sampled success.

# %%
if have_results:
    talk = evaluations_frame([r for r in results if r["spec"]["model"] != "nocomm"])
    talk = talk.pivot_table(index=["setting", "model", "scheme", "seed"],
                            columns=["mode", "ablate"], values="success_rate").reset_index()  # fmt: skip
    talk.columns = [" ".join(c).strip() if isinstance(c, tuple) else c for c in talk.columns]
    talk["drop"] = talk["sampled none"] - talk["sampled shuffle"]
    heard = talk.groupby(["setting", "model", "scheme"]).agg(
        **{"sampled": ("sampled none", "mean"), "sampled, messages shuffled":
           ("sampled shuffle", "mean"), "greedy": ("greedy none", "mean"),
           "greedy, messages shuffled": ("greedy shuffle", "mean"),
           "seeds": ("seed", "nunique"),
           "formed a protocol": ("drop", lambda d: int((d >= PROTOCOL_DROP).sum()))}
    ).reset_index()  # fmt: skip
    heard = in_model_order(heard.assign(model=heard["model"].map(NAMES)))
    display(pct(heard, ["sampled", "sampled, messages shuffled", "greedy",
                        "greedy, messages shuffled"], digits=2)
            .set_index(["setting", "model", "scheme"]))  # fmt: skip
    display(Markdown(
        f"{int(heard['formed a protocol'].sum())} of {int(heard['seeds'].sum())} talking seeds "
        f"lose {100 * PROTOCOL_DROP:.0f} points or more of sampled success when their messages "
        f"are shuffled; "
        f"the largest loss of any seed is {100 * talk['drop'].max():.1f} points. A team at the "
        f"random policy's level has no learned behaviour for a message to steer, so at this "
        f"budget the ablation has nothing to find."
    ))  # fmt: skip

# %% [markdown]
# ### Tuning: one other learning rate, for the episode scheme
#
# The episode scheme departs from the paper's $\text{lr}_0 = 10^{-3}$ (Table 7) and starts at
# $3 \times 10^{-3}$ (Chapter 2). The registry's `tuning` experiment (`experiments.TUNING_LRS`)
# checks that choice where it matters most, on Table 5: each model trained once more under the
# episode scheme with the paper's $10^{-3}$, on the $10 \times 10$ grid, seed 0, for Table 5's
# 3 million steps, evaluated like Table 5 (`python -m plancomm reproduce --budget paper --only
# tuning --out data/results/paper`). Beside it stands Table 5's own seed 0 at $3 \times
# 10^{-3}$. That is the whole search: one other value, one scheme, one grid, one seed per
# model; the rolling scheme's learning rate and the $15 \times 15$ grid were not searched, and
# one seed per value can show a large difference, not a small one.

# %%
tuning = load_results(root, "tuning")
if tuning and have_results:
    base = [r for r in results if r["spec"]["seed"] == 0 and r["spec"]["setting"] == s10
            and r["spec"]["scheme"] in TUNING_LRS]  # fmt: skip
    t = in_model_order(pd.DataFrame([
        {"scheme": r["spec"]["scheme"], "model": NAMES[r["spec"]["model"]],
         "lr_0": r["spec"].get("lr") or SCHEME_SETTINGS[r["spec"]["scheme"]]["lr"],
         "greedy": r["evaluations"]["greedy/none"]["success_rate"],
         "sampled": r["evaluations"]["sampled/none"]["success_rate"]}
        for r in tuning + base
    ]))  # fmt: skip
    t["lr_0"] = t["lr_0"].map("{:g}".format)
    display(pct(t, ["greedy", "sampled"], digits=2).set_index(["scheme", "model", "lr_0"]))
    display(Markdown(
        f"Every one of the {len(t)} runs ends between {t['sampled'].min():.1%} and "
        f"{t['sampled'].max():.1%} sampled success (the random policy: "
        f"{random_level[s10]:.1%}) and at most {t['greedy'].max():.2%} greedy: at Table 5's "
        f"length neither learning rate takes any model off the random level, so the search "
        f"cannot prefer one."
    ))  # fmt: skip
else:
    print("no tuning runs committed yet: run the command above")

# %% [markdown]
# ## 4. Why the ordering comes out as it does
#
# The paper's ordering, no-comm < LDC < Intention Communication, rests on three things: a task
# that needs communication, a budget at which the learners differ, and a learner that turns
# experience into a policy. The sections above measure each.
#
# **The task.** Section 1's scripted team solves both grids without a word, and perfect
# communication of percepts only shortens its episodes. A learned no-comm agent at 0% measures
# the learner, and the paper's "highlights the necessity of communication" does not follow
# from its Table 5.
#
# **The budget.** With the learner of the committed runs, 3 million steps are not enough for
# any model on either grid: every Table 5 cell sits at the random policy's level under both
# update schemes (the paragraph under Figure 4, and Figure 5). The reward is sparse: a random
# pair of agents finishes a $10 \times 10$ episode in a few percent of tries (Section 1), so
# the first updates see few successes to learn from. The long runs show where this learner
# turns: the paragraph under Figure 6 gives where each run passes 10% and 50% training
# success, against the dash-dotted line where Table 5's training stops.
#
# **The learner.** For the no-communication agent, Chapter 2's corrected learner (time-outs
# bootstrapped, a constant learning rate) learns the $10 \times 10$ grid within the same 3
# million steps (the table of "The corrected learner"). So the zeros of Table 5 say more about
# how time-outs and the learning rate were handled than about what the agents can learn.
#
# **The cost.** Intention Communication is the most expensive model per step: its update
# passes through the policy head four times, the transition and the attention per agent and
# step, so at a fixed step budget it has also had the most wall-clock (the wall-clock table).
#
# What we cannot say: how the paper's agents were trained so that LDC reached 30.8% while its
# no-communication baseline stayed at 0.0%. Under our reading of the paper, with the same
# settings for every model, that ordering appears neither at Table 5's budget (everything is at
# the random level) nor in the long runs (one seed each); no committed run trains longer than
# Table 5 on the $15 \times 15$ grid, and none trains LDC or Intention Communication with the
# corrected learner.
#
# ## What we found

# %%
if have_results and long_runs and tl_runs:
    long_speed = {r["spec"]["model"]: r["env_steps"] / r["train_wall_s"] for r in long_runs
                  if r["spec"].get("shuffle_goals", True)}  # fmt: skip
    wall_ratio = long_speed["nocomm"] / long_speed["ic"]
    display(Markdown(
        f"A scripted team that never communicates solves {ref(s10, 'scripted_nocomm'):.1%} of "
        f"the $10 \\times 10$ episodes and {ref(s15, 'scripted_nocomm'):.1%} of the "
        f"$15 \\times 15$ ones; perfect communication of percepts changes that by "
        f"{100 * (ref(s10, 'scripted_perfectcomm') - ref(s10, 'scripted_nocomm')):+.1f} and "
        f"{100 * (ref(s15, 'scripted_perfectcomm') - ref(s15, 'scripted_nocomm')):+.1f} points "
        f"and saves {steps_saved(s10):.1f} and {steps_saved(s15):.1f} steps per episode. "
        f"At Table 5's {TABLE5_STEPS / 1e6:.0f}M steps, trained as the committed runs were "
        f"(time-outs terminal, learning rate decayed), all {len(t5)} cells of models, grids and "
        f"update schemes stay within {100 * gap:.1f} points of the random policy's sampled "
        f"success, with greedy success of at most {t5['ours (greedy)'].max():.2%}: none of the "
        f"paper's LDC and Intention Communication numbers is reproduced, and its 0.0% for "
        f"no-comm is matched by agents that have learned nothing. "
        f"Four times the steps on $10 \\times 10$ (one seed each, the same learner) take every "
        f"model past 50% training success between {above_half.min() / 1e6:.2f}M and "
        f"{above_half.max() / 1e6:.2f}M steps, to greedy success of "
        + ", ".join(f"{rate(long_result(m)):.1%} ({SHORT[m]})" for m in TABLE5_MODELS)
        + f" with the goal order shuffled; Intention Communication's run took {wall_ratio:.1f} "
        f"times the no-comm agent's wall-clock per step. Replacing the talking agents' messages by another episode's "
        f"changes their long runs' greedy success by "
        f"{100 * (rate(long_result('ldc'), 'greedy/shuffle') - rate(long_result('ldc'))):+.1f} "
        f"(LDC) and "
        f"{100 * (rate(long_result('ic'), 'greedy/shuffle') - rate(long_result('ic'))):+.1f} "
        f"points (Intention Communication). With Chapter 2's corrected learner the "
        f"no-communication agent alone reaches {fixed_nc['sampled']:.1%} sampled and "
        f"{fixed_nc['greedy']:.1%} greedy success on $10 \\times 10$ within Table 5's steps; "
        f"the other two models have not been trained that way."
    ))  # fmt: skip
else:
    print("the committed Table 5, long and time-limit runs are needed for this summary")

# %% [markdown]
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** Section 1 says that what a channel can buy on this
# task is speed. Put a number on it: with the reward of Chapter 1 (each step costs 0.01, each
# step on a shared goal 0.10 more, success pays 1.0), how much more return per episode does
# the perfect-comm team collect than the scripted no-comm team, on each grid? Compare it with
# what the long-run no-communication agent, evaluated greedily, leaves on the table against
# the scripted no-comm team.
#
# <details><summary>Solution</summary>
#
# Both scripted teams succeed in every episode, so success pays both the same 1.0 and the
# difference is in the costs: $\Delta G = 0.01\,\Delta L + 0.10\,\Delta k$, with $\Delta L$ the
# steps saved (a step or two per episode on either grid, Section 1) and $\Delta k$ the steps
# on a shared goal saved (the scripted no-comm team sometimes steps onto the goal its teammate
# already holds before it sees it there). Both together come to one or two hundredths of
# return per episode: that is the whole value of a perfect channel here. The long-run agent leaves far more
# than that: each greedy failure is an episode of 200 steps at $-0.01$, about $-2$, against
# about $+0.85$ for a quick success, so a few points of greedy failures cost it several tenths
# of return per episode, over ten times what any message could add.
#
# ```python
# from plancomm.scripted import ScriptedNoCommPolicy, ScriptedPerfectCommPolicy
#
# for s in TABLE5_SETTINGS:
#     g = {name: play_episodes(policy, GridConfig(**SETTINGS[s]), budget.eval_episodes,
#                              seed=0).summary()["mean_return"]
#          for name, policy in (("no-comm", ScriptedNoCommPolicy(seed=0)),
#                               ("perfect-comm", ScriptedPerfectCommPolicy()))}
#     print(f"{s}: mean return {g}; a perfect channel adds {g['perfect-comm'] - g['no-comm']:+.3f}")
# learned = long_result("nocomm")["greedy/none"]
# print(f"long-run no-comm agent, greedy: success {learned['success_rate']:.1%}, mean return "
#       f"{learned['mean_return']:+.3f}")
# ```
#
# </details>
#
# **Exercise 2 (greedy against sampled).** The long-run agents succeed more often with
# sampled actions than with greedy ones (the table of the long runs). A greedy policy is the
# more confident one; why does it fail more? Load the long-run no-communication agent, play
# 500 greedy and 500 sampled episodes, and look at how the failures end: how many cells each
# agent visits in the last 50 steps of a failed episode, and whether both agents stand on the
# same goal.
#
# <details><summary>Solution</summary>
#
# Greedy failures are loops, not collisions. The agent sees only its $5 \times 5$ window and
# the last four frames, and a greedy policy maps the same input to the same action every time.
# Where no goal is in view, the argmax action can walk the agent into a wall and keep it there,
# or step it back and forth between two cells; the four-frame stack then repeats, and so does
# the action, until the 200 steps run out. Sampling leaves such a loop by chance within a few
# steps, which is why the sampled agent almost always finishes. The measurement shows most
# failed greedy agents confined to one or two cells over their last 50 steps, and almost no
# failure with both agents on one goal: the agents do not fight over a goal, they stop
# searching. The paper's 0.0% for its baseline, below the random policy's level (Chapter 1),
# is what greedy evaluation of a policy that has not learned the search looks like.
#
# ```python
# from plancomm.runio import load_run
#
# agent, cfg = load_run(root / "long/nocomm_10x10-PO-vision-2_rolling/seed0")
# for greedy in (True, False):
#     tr = play_episodes(agent, cfg, 500, seed=1, greedy=greedy, record=("positions",))
#     failed = ~tr.success
#     last = tr.dense("positions")[failed, -50:]            # (failures, 50, agent, (row, col))
#     cells = np.array([[len({tuple(p) for p in ep[:, a]}) for a in (0, 1)] for ep in last])
#     on = (last[:, -1, :, None, :] == tr.goals[failed][:, None, :, :]).all(-1)
#     print("greedy" if greedy else "sampled", f"success {tr.success_rate:.1%}",
#           f"failures {int(failed.sum())}, failed agents in at most 2 cells "
#           f"{(cells <= 2).mean():.0%}, both on one goal {(on[:, 0] & on[:, 1]).any(-1).mean():.0%}")
# ```
#
# </details>
#
# **Exercise 3 (what a verdict says).** The no-communication agent's rows of our Table 5 come
# out *reproduced*: the paper's 0.0% on both grids, under both update schemes. Does that
# support the paper's reading, that the task needs communication? Answer from three numbers
# this chapter computes.
#
# <details><summary>Solution</summary>
#
# No. The verdict compares success rates, and a success rate near zero is what any learner
# that has not left the random level scores under greedy evaluation: our LDC and Intention
# Communication runs score as little, and their rows are *not reproduced* only because the
# paper's numbers for them are high. The three numbers: the scripted no-comm team's success
# (the task can be solved without a word), the no-comm cell's sampled success beside the
# random policy's (the learner has learned nothing, so the near-zero greedy score says nothing
# about communication), and the corrected learner's success on the same grid after the same
# steps (the same agent without any channel learns the task once time-outs and the learning
# rate are handled as Chapter 2 does). A *reproduced* verdict is a statement about two
# numbers agreeing, not about the reason the paper gives for its number.
#
# ```python
# nocomm_cells = t5[t5["model"] == NAMES["nocomm"]]
# print(nocomm_cells[["setting", "scheme", "ours (greedy)", "ours (sampled)", "random",
#                     "verdict"]])
# print("scripted no-comm:", {s: ref(s, "scripted_nocomm") for s in TABLE5_SETTINGS})
# print(f"corrected learner, no-comm, 10x10: sampled {fixed_nc['sampled']:.1%}, "
#       f"greedy {fixed_nc['greedy']:.1%}")
# ```
#
# </details>
