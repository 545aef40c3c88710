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
# # Chapter 8. When must agents talk?
#
# Every talking agent of the earlier chapters could be replaced by one that hears another
# episode's messages without losing anything. That is a finding only if the measurement could
# have found the opposite. So this chapter builds a task where silence fails, in the spirit of
# [Mordatch & Abbeel 2018](references.md), whose agents must talk because the task puts what
# one needs in what the other sees, and asks:
#
# 1. the *forced-communication* variant of the grid world: goal $i$ belongs to agent $i$, and
#    each agent sees only its teammate's goal. Without a message no agent knows where to go;
# 2. a *positive control for the measures*: a scripted team that announces what it sees, and
#    the three measures we use on learned agents (the message ablations; signalling, what a
#    message says about what only the speaker sees; listening, how much a message moves the
#    receiver's action distribution, after [Lowe et al. 2019](references.md));
# 3. the learners at the paper budget and at the long runs' length: no-communication, LDC and
#    Intention Communication, and the channels that pass the receiver's gradient to the
#    sender, DIAL's ([Foerster et al. 2016](references.md)) and a straight-through one;
# 4. the communication *ingredients* of the literature, trained live at this chapter's budget.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# - build a task in which a team can succeed only through its messages, and check that a
#   silent team fails it;
# - validate a measure of communication on a team that talks by construction before reading
#   it off learned agents;
# - state DIAL's channel (noise while training, a hard threshold when evaluated) and tell it
#   from the continuous channel that is its upper bound;
# - tell a result from a run that is limited by its channel's capacity by construction.

# %% tags=["hide-input"]
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import EngFormatter, PercentFormatter

from plancomm import book, claims, judgement, paper, plots
from plancomm.a2c import train
from plancomm.analysis.protocol import (
    channel_measures,
    listening_distance,
    speaker_goal_information,
)
from plancomm.budgets import BUDGETS, get_budget
from plancomm.claims import points_text, rate_text
from plancomm.config import Config, field_docs
from plancomm.env import GridCore
from plancomm.evaluation import evaluate
from plancomm.experiments import CONTROL_CONDITIONS, CONTROL_SPACE, SETTINGS
from plancomm.names import EVAL_MODE_FLAGS
from plancomm.report import PROTOCOL_DROP, table5_cells
from plancomm.results import (
    binned_curves,
    channel_frame,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
    plateau,
)
from plancomm.rollout import play_episodes
from plancomm.runio import load_run
from plancomm.scripted import GoalCellAnnouncer, RandomPolicy

torch.set_num_threads(1)
plots.set_style()
budget = get_budget()

# %% tags=["remove-input"]
display(Markdown(book.chapter_times("08_when_must_agents_talk")))

# %% [markdown]
# ## 1. A task where silence fails
#
# In the forced variant each agent's observation holds its own position, its teammate's, and
# *its teammate's* goal (`goal_a`); its own goal (`goal_b`) is always hidden. Success still
# needs both agents on their own goals at once. The talking models get the message space
# `experiments.CONTROL_SPACE`, as many values as the grid has cells (printed below). Here is
# what agent 0 sees at the first step of one episode, beside the true state:

# %%
K, M = CONTROL_SPACE
cfg = Config(
    model="ldc", **SETTINGS["6x6 FO forced"], scheme="rolling", message_range=K, message_count=M
)
env = cfg.env_config()
SPACE = f"{M} tokens of {K} symbols"  # N_comp tokens of N_sym symbols
print(f"{SPACE}: {K**M} values for {env.grid_size**2} cells")
core = GridCore(env, num_envs=1, seed=3)
obs = core.reset()[0, 0]
print("true positions (agent 0, agent 1, goal 0, goal 1):", core.pos[0].long().tolist())
print("agent 0 sees:", {f: round(float(v), 2) for f, v in zip(env.obs_fields, obs, strict=True)})

# %% [markdown]
# A team that cannot talk can only guess, so the random policy's level is the reference every
# silent learner should sit near. We measure it on this budget's evaluation episodes:

# %%
random_rate = play_episodes(RandomPolicy(0), env, budget.eval_episodes, seed=0).success_rate
print(f"random policy: {random_rate:.1%} success over {budget.eval_episodes} episodes")

# %% [markdown]
# ## 2. A positive control for the measures
#
# `scripted.GoalCellAnnouncer` is a team that talks by construction: every step each agent
# announces its teammate's goal cell as two tokens, (row, column), and walks to the cell its
# teammate announced. We evaluate it with the same code as the learned agents: the real
# messages; another episode's messages at the same step (`shuffle`); every token set to
# symbol 0 (`zero`); random symbols (`random`).

# %%
announcer = GoalCellAnnouncer(env)
ABLATIONS = ("none", "shuffle", "zero", "random")
heard = {a: evaluate(announcer, cfg, budget.eval_episodes, ablate=a) for a in ABLATIONS}
control_table = pd.DataFrame(
    [
        {"messages": a, "success_rate": r["success_rate"], "avg_steps": r["avg_steps"]}
        for a, r in heard.items()
    ]
).set_index("messages")
display(control_table)
trace = play_episodes(announcer, cfg, budget.eval_episodes, seed=1, record=("sent",))
announcer_bits = speaker_goal_information(trace)  # I(message; teammate's goal cell), per agent
announcer_listening = listening_distance(announcer, cfg, episodes=128, steps=10)

# %% tags=["remove-input"]
display(
    Markdown(
        f"All three measures see the protocol: the announcer succeeds in "
        f"{control_table.loc['none', 'success_rate']:.1%} of the episodes with its messages and in "
        f"{control_table.loc['shuffle', 'success_rate']:.1%} with another episode's (the random "
        f"policy: {random_rate:.1%}); a message carries {min(announcer_bits):.2f} bits or more "
        f"about the teammate's goal cell (naming one of {env.grid_size**2} cells takes "
        f"{np.log2(env.grid_size**2):.2f}), and hearing it moves the receiver's action "
        f"distribution by {announcer_listening:.2f} in L1 (at most 2). The next sections read "
        f"the same measures off learned agents."
    )
)

# %% [markdown]
# ## 3. The learners at the paper budget
#
# The registry's `control` experiment trains every model on this task with the corrected
# learner (rolling scheme: time-outs bootstrapped, constant learning rate; chapter 02) for the
# paper budget's training length and seeds: no communication; LDC and Intention Communication
# with the control's message space (above), whose messages learn through the policy gradient
# alone; and LDC with DIAL's channel, 8 bits whose logits the receiver's loss trains directly:
#
# > **Key equations.** While training, DIAL's discretise/regularise unit sends each bit's
# > logit $l_t^{(i)}$ of agent $i$ as a soft value through a noisy sigmoid,
# > $$\hat m_t^{(i)} = \operatorname{sigmoid}\!\left(l_t^{(i)} + \epsilon\right), \qquad
# > \epsilon \sim \mathcal{N}(0, \sigma_{ch}^2), \quad \sigma_{ch} = 2,$$
# > and the teammate $j$ hears $\hat m_{t-1}^{(i)}$, so its A2C loss is differentiable in the
# > sender's parameters: $\partial \mathcal{L}^{(j)} / \partial l_{t-1}^{(i)}$ flows through the
# > channel. When evaluated the channel is a hard threshold, $m_t^{(i)} = \mathbb{1}[l_t^{(i)}
# > > 0]$. With $\sigma_{ch} = 0$ the training channel sends $\operatorname{sigmoid}(l)$ itself: a
# > continuous channel, an upper bound, not bits.
# >
# > **Pseudocode.**
# > ```
# > for each update:
# >     roll out T_roll steps in B environments; at step t each agent emits action and bit logits l_t
# >     channel (training): m_hat_t = sigmoid(l_t + eps), eps ~ N(0, sigma_ch^2), sigma_ch = 2
# >     the teammate hears m_hat_(t-1) as part of its input at step t
# >     replay the rollout step by step (a2c.dial_terms), each agent hearing what its
# >         teammate's network sends now, with the stored noise
# >     loss = actor + critic - entropy terms of both agents; no policy gradient on messages
# >     backpropagate: the receiver's loss reaches the sender's logits through m_hat
# > evaluation: m_t = 1[l_t > 0], discrete bits
# > ```
# >
# > **Quick facts.** Centralised training (gradients cross agents), decentralised execution.
# > The noise makes a bit useful only when its logit is far from 0, so the code saturates and
# > survives the threshold. `Config(channel="dial", channel_noise=sigma_ch)`; the
# > straight-through channel (`channel="straight-through"`) sends exact bits while training and
# > borrows the gradient of $\operatorname{sigmoid}(l + \text{logistic noise})$.
#
# Each run is evaluated in three modes (`names.EVAL_MODES`): `sampled` draws actions and
# messages from the policy; `greedy` takes the argmax of both, which makes every message a
# function of its input; `greedy-actions` takes the argmax action but samples the messages, so
# that an ablation still has something to remove.

# %% tags=["hide-input"]
root = paper_results_dir()
PAPER_LEN = BUDGETS["paper"].train_env_steps(env.grid_size)
MODEL_NAMES = {"nocomm": "No communication", "ldc": "LDC", "ic": "Intention Comm."}
ALL_ARMS = (
    "No communication",
    f"LDC, {SPACE}",
    f"Intention Comm., {SPACE}",
    "LDC, DIAL channel (8 bits)",
    "LDC, continuous channel (upper bound)",
    "Intention Comm., continuous channel (upper bound)",
    "LDC, straight-through bits (8)",
    "Intention Comm., straight-through bits (8)",
)


def arm(spec) -> str:
    """A run's arm (from its spec): its model and message space, with the channel (and DIAL's
    noise) named."""
    settings = dict(spec.settings)
    name, channel = MODEL_NAMES[spec.model], settings.get("channel", "discrete")
    if channel == "dial" and settings.get("channel_noise") == 0:
        return f"{name}, continuous channel (upper bound)"  # sigmoid(l) in training: not bits
    if channel == "dial":
        return f"{name}, DIAL channel ({spec.message_count} bits)"
    if channel == "straight-through":
        return f"{name}, straight-through bits ({spec.message_count})"
    return name if spec.model == "nocomm" else f"{name}, {SPACE}"


def control_runs(experiment: str, setting: str = "6x6 FO forced"):
    """The committed runs of a control experiment on one grid, their evaluations with each
    run's arm and condition, and the arms present (in the book's order)."""
    found = [r for r in load_results(root, experiment) if r.spec.setting == setting]
    if not found:
        raise FileNotFoundError(f"no committed {experiment} run on {setting} under {root}")
    frame = evaluations_frame(found)
    frame["arm"] = frame["run_id"].map({r.run_id: arm(r.spec) for r in found})
    frame["condition"] = frame["mode"] + " / " + frame["ablate"]
    return found, frame, [a for a in ALL_ARMS if a in set(frame["arm"])]


def success_table(frame: pd.DataFrame, arms: list[str]) -> pd.DataFrame:
    """Success per arm and condition: mean over seeds with its interval (claims.rate_text)."""
    return frame.pivot_table(
        index="arm", columns="condition", values="success_rate", aggfunc=rate_text
    ).reindex(arms)


def millions(steps: float) -> str:
    """A number of environment steps in millions, as the text writes it (3M, 12M, 1.5M)."""
    return f"{round(steps / 1e6, 1):g}M"


def success_by_arm(frame: pd.DataFrame, mode: str, ablate: str = "none") -> pd.Series:
    """Mean success over seeds per arm under one evaluation condition."""
    chosen = frame[(frame["mode"] == mode) & (frame["ablate"] == ablate)]
    return chosen.groupby("arm")["success_rate"].mean()


# %%
runs, ev, ARMS = control_runs("control")
seeds_per_arm = ev.drop_duplicates("run_id")["arm"].value_counts()
print(
    f"{len(runs)} committed runs of {', '.join(f'{n:,}' for n in sorted({r.env_steps for r in runs}))} env steps"
)
display(success_table(ev, ARMS).assign(seeds=seeds_per_arm))

# %% tags=["hide-input"]
conds = [f"{m} / {a}" for m, a in CONTROL_CONDITIONS]
ANNOUNCER = "scripted announcer"
announcer_rows = pd.DataFrame(
    [
        {"arm": ANNOUNCER, "condition": f"sampled / {a}", "success_rate": r["success_rate"]}
        for a, r in control_table.iterrows()
        if f"sampled / {a}" in conds
    ]
)
fig, ax = plt.subplots(figsize=(10.5, 4.0), layout="constrained")
sns.barplot(
    data=pd.concat([announcer_rows, ev], ignore_index=True),
    x="arm",
    y="success_rate",
    hue="condition",
    order=[ANNOUNCER, *ARMS],
    hue_order=conds,
    palette=plots.other_palette(conds),
    errorbar=("ci", 95),
    ax=ax,
)
ax.set_ylim(0, 1.05)
ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
ax.set_xlabel(f"team (the learners: {seeds_per_arm.max()} seeds, {millions(PAPER_LEN)} env steps)")
ax.set_ylabel("success rate")
ax.legend(title="mode / messages", bbox_to_anchor=(1.01, 1), loc="upper left", frameon=False)
plots.draw_levels(ax, {"random policy": random_rate})
plots.wrap_xticklabels(fig)
plt.show()

# %% [markdown]
# **Figure 1.** The positive control at the paper budget on the forced $6 \times 6$ grid:
# success rate under each evaluation condition (colour: the evaluation mode, then what the
# receiver hears), for the scripted announcer (left; sampled evaluation, one team) and for each
# learner (the mean over its seeds, with a 95% bootstrap interval over seeds as the black
# bar). The dotted line is the random policy's level. A team that uses its messages loses
# success when the receiver hears another episode's messages (`shuffle`) or only zeros
# (`zero`), as the announcer does; the table above gives every number.


# %% tags=["hide-input"]
def channel_style(spec):
    """A run's line style: its channel (discrete, DIAL, continuous, straight-through)."""
    settings = dict(spec.settings)
    channel = settings.get("channel", "discrete")
    if channel == "dial":
        return "-." if settings.get("channel_noise") == 0 else "--"
    return (0, (1, 1.2)) if channel == "straight-through" else "-"


def plot_curves(found: list, arms: list[str], title: str, bins: int) -> pd.DataFrame:
    """Binned training success per arm (mean over seeds, 95% CI), coloured by model and styled
    by channel, with the random policy's level, the scripted announcer's and, where the runs go
    beyond it, the end of the paper budget's training; returns the binned curves."""
    curves = curves_frame(root, found)
    curves["arm"] = curves["run_id"].map({r.run_id: arm(r.spec) for r in found})
    look = {arm(r.spec): (plots.MODEL_COLORS[r.spec.model], channel_style(r.spec)) for r in found}
    binned = binned_curves(curves, bins=bins, by=("arm",))
    _, ax = plt.subplots(figsize=(12.0, 3.8), layout="constrained")
    for a in arms:
        sns.lineplot(
            data=binned[binned["arm"] == a],
            x="env_steps",
            y="success_rate",
            color=look[a][0],
            linestyle=look[a][1],
            lw=1.8,
            errorbar=("ci", 95),
            seed=0,
            ax=ax,
            label=a,
        )
    ax.set(ylim=(-0.02, 1.05), xlabel="environment steps", ylabel="training success (sampled)")
    ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
    ax.xaxis.set_major_formatter(EngFormatter(sep=""))
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="small", bbox_to_anchor=(1.01, 1), loc="upper left", frameon=False)
    levels = {
        "random policy": random_rate,
        "scripted team: the announcer": control_table.loc["none", "success_rate"],
    }
    plots.draw_levels(ax, levels)
    if binned["env_steps"].max() > PAPER_LEN:
        ax.axvline(PAPER_LEN, **plots.level_style("a training length"))
        plots.add_to_legend(
            ax,
            plots.level_handles(["a training length"]),
            [f"the paper budget's length ({millions(PAPER_LEN)} steps)"],
        )
    plt.show()
    return binned


_ = plot_curves(runs, ARMS, "The control's learners on the forced 6 x 6 grid", bins=30)

# %% [markdown]
# **Figure 2.** Training success rate (sampled actions and messages, the episodes finished in
# each of 30 bins of environment steps) of the control's learners on the forced $6 \times 6$
# grid, up to the end of their training at the paper budget: the mean over each arm's seeds
# with a 95% bootstrap band. Colour is the model (the book's colours), line style the channel
# (solid: discrete symbols; dashed: DIAL's channel, $\sigma_{ch} = 2$; dash-dotted: the continuous
# channel, $\sigma_{ch} = 0$, an upper bound; dotted: straight-through bits). The grey dotted line
# is the random policy's level, the dash-dotted grey line the scripted announcer's evaluation
# success, the level a team that talks reaches.
#
# The same experiment runs on the $10 \times 10$ grid with vision 2 (Table 5's board, goals
# forced the same way): each agent sees its teammate's goal at any distance, but its teammate
# and everything else only within two cells. A message must then name one of 100 cells, and a
# receiver hears only the latest one: a message space with fewer than 100 values cannot tell
# the receiver its goal, whatever the team learns. Those rows are *capacity-limited by
# construction* (`claims.capacity_limited`), not results; the table marks them.

# %% tags=["hide-input"]
big = "10x10 PO vision 2 forced"
big_env = Config(**SETTINGS[big]).env_config()
runs10, ev10, ARMS10 = control_runs("control", big)
random10 = play_episodes(RandomPolicy(0), big_env, budget.eval_episodes, seed=0).success_rate


def capacity(spec) -> str:
    """A run's channel beside the grid in words (``claims.capacity_text``)."""
    return claims.capacity_text(spec.message_range, spec.message_count, big_env.grid_size)


def limited(spec) -> bool:
    """Whether a run's channel cannot name one of the grid's cells (``claims.capacity_limited``)."""
    channel = (spec.message_range, spec.message_count)
    return channel[0] is not None and claims.capacity_limited(*channel, big_env.grid_size)


spec10 = {arm(r.spec): r.spec for r in runs10}  # one spec per arm (its seeds share it)
capacity10 = {a: capacity(sp) for a, sp in spec10.items()}
limited10 = {a: limited(sp) for a, sp in spec10.items()}
display(success_table(ev10, ARMS10).assign(channel=capacity10))
print(f"the random policy on the 10 x 10 forced grid: {random10:.1%}")

# %% [markdown]
# Table 5's forced row (chapter 06) is the same grid trained for Table 5's length, with each
# model's Table 5 message space (the table gives its size) and the discrete channel:

# %% tags=["hide-input"]
forced_cells = {
    m: c
    for (row, m), c in table5_cells(load_results(root, "table5"), BUDGETS["paper"]).items()
    if row.setting == big
}
forced_spec = {m: c.runs[0].spec for m, c in forced_cells.items()}
display(
    pd.DataFrame(
        {
            paper.MODEL_NAMES[m]: {
                "sampled success": rate_text(c.success("sampled")),
                "seeds": len(c.runs),
                "channel": capacity(forced_spec[m]),
            }
            for m, c in forced_cells.items()
        }
    ).T
)
print(f"{BUDGETS['paper'].table5_env_steps:,} env steps per run; random policy {random10:.1%}")

# %% [markdown]
# ## 4. At the long runs' length
#
# A curve that has not left the floor when the budget ends answers nothing, so the registry
# has the same control at the long runs' length (`Budget.long_env_steps`) on the $6 \times 6$
# grid, with the paper budget's seeds per arm:
#
# * no communication, to show the floor does not move;
# * LDC with the control's message space, whose discrete messages learn through the policy
#   gradient alone;
# * LDC with DIAL's channel ($\sigma_{ch} = 2$, 8 bits);
# * the *continuous channel* (DIAL's unit with $\sigma_{ch} = 0$), an upper bound, for LDC and for
#   Intention Communication (which hears a soft value $x$ as
#   $(1 - x)\,\text{embed}(0) + x\,\text{embed}(1)$): it sends $\operatorname{sigmoid}(l)$
#   while training, not bits, and a code that never saturated loses what it carried when it
#   is rounded to bits at evaluation;
# * the straight-through channel for LDC and for Intention Communication, at LDC's bandwidth
#   (8 bits a step): each bit drawn from the message policy and sent as exactly 0 or 1, as in
#   evaluation, with the receiver's loss reaching the sender through the relaxation. A
#   discrete channel with a gradient.
#
# Every arm is evaluated with discrete messages.

# %%
long_runs, long_ev, LONG_ARMS = control_runs("control_long")
long_steps = max(r.env_steps for r in long_runs)
print(f"{len(long_runs)} committed runs of {long_steps:,} env steps")
display(success_table(long_ev, LONG_ARMS))

# %% tags=["hide-input"]
per_run = plot_curves(long_runs, LONG_ARMS, f"The control at {millions(long_steps)} steps", bins=40)

# %% [markdown]
# **Figure 3.** As Figure 2, for the runs at the long runs' length (40 bins); the vertical
# line marks where the paper budget's training, the length of Figure 2's runs, ends.
#
# When does each seed take off, and has the long runs' length been long enough? The first
# table gives, per seed, the first of the 40 bins whose training success passes 50%, in
# millions of steps (an arm without a row never took off); the second, each run's curve as
# `judgement.curve_label` reads it: *converged* (it left the random level and stopped
# rising), *not converged* (still rising) or *not taken off* (windows at the random level, which
# says nothing of whether the task can be learned), with mean training success in the tenth
# of the run ending at 80% and in the last tenth.

# %% tags=["hide-input"]
take_off = (
    per_run[per_run["success_rate"] > 0.5].groupby(["arm", "seed"])["env_steps"].min() / 1e6
).unstack("seed")
display(take_off.reindex([a for a in LONG_ARMS if a in take_off.index]).round(2))
long_curves = curves_frame(root, long_runs)
windows = plateau(long_curves)
windows["arm"] = windows["run_id"].map({r.run_id: arm(r.spec) for r in long_runs})
windows["label"] = [
    judgement.curve_label(long_curves[long_curves["run_id"] == run_id], random_rate, 1.0)
    for run_id in windows["run_id"]
]
labels_by_arm = windows.groupby(["arm", "label"]).size().unstack("label", fill_value=0)
labels_by_arm = labels_by_arm.reindex(columns=list(judgement.PLATEAU_LABELS), fill_value=0)
labels_table = labels_by_arm.join(
    windows.groupby("arm").agg(
        success_at_80pct=("success_before", "mean"), success_at_end=("success_last", "mean")
    )
)
display(labels_table.reindex([a for a in LONG_ARMS if a in labels_table.index]))

# %% [markdown]
# ## 5. What the learned messages carry, and whether anyone listens
#
# Every talking run's record holds its channel's measures, taken on its weights after
# training over 500 sampled evaluation episodes (`analysis.protocol.channel_measures`):
#
# * *saturation*, the share of sent tokens whose most likely symbol has probability 0.95 or
#   more: near 1 the code is discrete, near 0 it is analog, and rounding it to symbols loses
#   what it carried;
# * *signalling*, what a message says about the teammate's goal cell, the one thing only the
#   speaker sees: in bits (the mean of the two speakers), and as the accuracy of a decoder fit
#   on 70% of the episodes and scored on the other 30%, beside always guessing the most common
#   cell;
# * *listening*, how far hearing a message moves the receiver's action distribution (L1);
# * greedy minus sampled success, in points: what taking each argmax gains or costs.
#
# Every run keeps its weights, so any record can be measured again. Here is the first seed
# of LDC with discrete symbols at the long runs' length, measured live beside its record:

# %%
first = next(r for r in long_runs if arm(r.spec) == f"LDC, {SPACE}" and r.spec.seed == 0)
agent, run_cfg = load_run(root / first.run_id)
again = channel_measures(agent, run_cfg, first.channel["episodes"])
display(
    pd.DataFrame(
        {"record": first.channel, "measured now": again}, index=["saturation", "listening"]
    )
)

# %% [markdown]
# The measures of every seed, as means over each arm's seeds at both lengths, under the
# scripted announcer's (whose bits and listening were measured in Section 2):

# %% tags=["hide-input"]
channel = channel_frame(runs + long_runs)
channel["arm"] = channel["run_id"].map({r.run_id: arm(r.spec) for r in runs + long_runs})
channel["steps"] = channel["trained_steps"].map(millions)
measures = channel.groupby(["arm", "steps"], sort=False).agg(
    seeds=("seed", "size"),
    saturation=("saturation", "mean"),
    signalling_bits=("speaker_bits", "mean"),
    decoded=("decoded", "mean"),
    guessing=("decoded_majority", "mean"),
    listening_L1=("listening", "mean"),
    greedy_minus_sampled_points=("greedy_minus_sampled", "mean"),
)
order = [(a, s) for s in (millions(PAPER_LEN), millions(long_steps)) for a in ALL_ARMS]
measures = measures.reindex([k for k in order if k in measures.index])
announcer_row = pd.DataFrame(
    {"signalling_bits": float(np.mean(announcer_bits)), "listening_L1": announcer_listening},
    index=pd.MultiIndex.from_tuples([(ANNOUNCER, "scripted")], names=["arm", "steps"]),
)
display(pd.concat([announcer_row, measures])[measures.columns].round(3))

# %% [markdown]
# ## 6. The ingredients, trained live
#
# The literature offers loss terms that help a protocol start. Each is a `Config` setting,
# applied the same way to every model that talks (`a2c.ingredient_terms`):

# %% tags=["hide-input"]
docs = field_docs(Config)
for name in ("message_entropy_coef", "signalling_coef", "listening_coef", "autoencoder_coef"):
    print(f"{name}: {docs[name]}")

# %% [markdown]
# We train LDC (the control's message space) with each ingredient on its own, for this budget's
# training length on the $6 \times 6$ grid, one seed, and evaluate sampled success with the
# real messages and with another episode's.

# %%
ingredients = {
    "plain": {},
    "message entropy 0.01": {"message_entropy_coef": 0.01},
    "positive signalling 0.1": {"signalling_coef": 0.1},
    "positive listening 0.1": {"listening_coef": 0.1},
    "autoencoder 1.0": {"autoencoder_coef": 1.0},
}
steps = budget.train_env_steps(env.grid_size)
live = {}
for name, extra in ingredients.items():
    run_cfg = Config(**{**cfg.to_dict(), "total_env_steps": steps, **extra})
    agent = train(run_cfg, progress=False).agent
    live[name] = {
        ablate: evaluate(agent, run_cfg, budget.agent_eval_episodes, ablate=ablate)["success_rate"]
        for ablate in ("none", "shuffle")
    }
live = pd.DataFrame(live).T.rename_axis("ingredient")
display(live)

# %% tags=["remove-input"]
lift = live["none"] - live.loc["plain", "none"]
shuffle_gap = live["shuffle"] - live["none"]
used = [n for n, g in shuffle_gap.items() if claims.formed([g])[0]]
display(
    Markdown(
        f"Trained for {steps:,} steps (this budget's length, one seed each), plain LDC succeeds "
        f"in {live.loc['plain', 'none']:.1%} of the episodes (the random policy: "
        f"{random_rate:.1%}). Against it, the ingredients change sampled success by "
        + ", ".join(f"{points_text([lift[n]])} ({n})" for n in lift.index if n != "plain")
        + f". {len(used)} of {len(live)} runs lose {100 * PROTOCOL_DROP:g} points of success or more when "
        f"the receiver hears another episode's messages ({', '.join(used) or 'none'}); the largest change under the shuffle, either way, is "
        f"{100 * shuffle_gap.abs().max():.1f} points. "
        f"One seed at this length shows the machinery at work; the paper-budget controls of "
        f"Sections 3 and 4 are the test."
    )
)

# %% [markdown]
# ## What we found

# %% tags=["remove-input"]
plain, shuffled = success_by_arm(ev, "sampled"), success_by_arm(ev, "sampled", "shuffle")
best = plain.drop(index="No communication").idxmax()  # the best talker at the paper budget
long_greedy = success_by_arm(long_ev, "greedy")
long_actions = success_by_arm(long_ev, "greedy-actions")
long_shuffled = success_by_arm(long_ev, "greedy-actions", "shuffle")
short_bits = channel.loc[channel["steps"] == millions(PAPER_LEN), "speaker_bits"].max()
cont = {m: f"{MODEL_NAMES[m]}, continuous channel (upper bound)" for m in ("ldc", "ic")}
dial, st = "LDC, DIAL channel (8 bits)", "LDC, straight-through bits (8)"
ic_st = "Intention Comm., straight-through bits (8)"
discrete = f"LDC, {SPACE}"


def greedy_of(a: str) -> str:
    """An arm's greedy success at the long runs' length, with its interval over seeds."""
    return rate_text(
        long_ev[
            (long_ev["arm"] == a) & (long_ev["mode"] == "greedy") & (long_ev["ablate"] == "none")
        ]["success_rate"]
    )


def formed_count(a: str) -> str:
    """How many seeds of an arm at the long runs' length formed a protocol (sampled shuffle)."""
    sub = long_ev[(long_ev["arm"] == a) & (long_ev["mode"] == "sampled")].pivot_table(
        index="run_id", columns="ablate", values="success_rate"
    )
    k = sum(claims.formed(claims.paired_gaps(sub["shuffle"], sub["none"])))
    return f"{k} of {len(sub)} seeds"


not_limited = [a for a in ARMS10 if spec10[a].message_range is not None and not limited10[a]]
bullets = [
    f"- **The measures can find a protocol.** The scripted announcer succeeds in "
    f"{control_table.loc['none', 'success_rate']:.1%} of the episodes and in "
    f"{control_table.loc['shuffle', 'success_rate']:.1%} with another episode's messages; its "
    f"messages carry {min(announcer_bits):.2f} bits about the teammate's goal.",
    f"- **At the paper budget's {millions(PAPER_LEN)} steps.** The best talking "
    f"arm, {best}, succeeds in {plain[best]:.1%} (sampled; {shuffled[best]:.1%} with shuffled "
    f"messages), beside {plain['No communication']:.1%} without communication and "
    f"{random_rate:.1%} for the random policy; no seed's messages carry more than "
    f"{short_bits:.3f} bits per speaker at this length.",
    f"- **At {millions(long_steps)} steps, with a gradient through the channel.** Greedy "
    f"success: {dial} {greedy_of(dial)}, {st} {greedy_of(st)}, against "
    f"{greedy_of(discrete)} for LDC's discrete symbols; seeds that formed a protocol (the "
    f"shuffle costs {100 * PROTOCOL_DROP:g} points or more): {formed_count(dial)} with DIAL's channel, "
    f"{formed_count(st)} straight-through, {formed_count(discrete)} with discrete symbols. With "
    f"greedy actions, shuffling the messages moves DIAL's arm from {long_actions[dial]:.1%} "
    f"to {long_shuffled[dial]:.1%}.",
    f"- **Intention Communication with bits at LDC's bandwidth.** Straight-through, it "
    f"reaches {greedy_of(ic_st)} greedy success ({long_actions[ic_st]:.1%} with greedy actions "
    f"and sampled messages); {formed_count(ic_st)} formed a protocol, against "
    f"{formed_count(st)} for LDC on the same channel.",
    f"- **The continuous channel is the upper bound.** Without DIAL's noise, LDC reaches "
    f"{greedy_of(cont['ldc'])} greedy success and Intention Communication "
    f"{greedy_of(cont['ic'])} ({long_actions[cont['ic']]:.1%} with greedy actions and sampled "
    f"messages): soft values in training, bits only when evaluated.",
    "- **The 10 x 10 rows.** Capacity-limited by construction, not results: "
    + "; ".join(
        [a for a in ARMS10 if limited10[a]]
        + [f"Table 5's {paper.MODEL_NAMES[m]}" for m in forced_cells if limited(forced_spec[m])]
    )
    + ". The rows whose channel can name a cell reach "
    + ", ".join(f"{success_by_arm(ev10, 'sampled')[a]:.1%} ({a})" for a in not_limited)
    + f" at {millions(PAPER_LEN)} steps, and Table 5's Intention Communication "
    f"{forced_cells['ic'].mean_success('sampled'):.1%} at "
    f"{millions(BUDGETS['paper'].table5_env_steps)} (sampled success; the random policy: "
    f"{random10:.1%}).",
]
display(Markdown("\n".join(bullets)))
display(
    Markdown(
        f"**So what.** The measures find communication where it exists, and on a task that "
        f"silence fails ({plain['No communication']:.1%} without messages) LDC's policy "
        f"gradient formed a protocol in {formed_count(discrete)} at {millions(long_steps)} "
        f"steps, a channel that carries the receiver's gradient in {formed_count(dial)}: what "
        f"the earlier chapters' silent agents show is how their messages learn, not a blind "
        f"spot of the measures."
    )
)

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** In Section 2, why does the `zero` ablation hurt the announcer about as much
# as `shuffle`? And under `random`, does the announcer land above or below the random
# policy's level (read both from Section 2), and what does the difference say about how a
# team moves when it follows a fresh random cell every step?

# %% tags=["solution"]
difference = control_table.loc["random", "success_rate"] - random_rate
print(
    f"zero: {control_table.loc['zero', 'success_rate']:.1%}, shuffle: "
    f"{control_table.loc['shuffle', 'success_rate']:.1%}; random messages: "
    f"{control_table.loc['random', 'success_rate']:.1%} against the random policy's "
    f"{random_rate:.1%}, {points_text([difference])}"
)

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Under `zero` every agent hears the cell (0, 0) and walks to that corner: success only when
# both goals happen to be there. Under `shuffle` each heads for a cell of another episode,
# wrong in almost every episode: both lose nearly everything. Under `random` the receiver
# heads each step for a fresh uniformly random cell. That walk is not the random policy's:
# it always moves, towards targets whose average is the middle of the grid, so it is pulled to
# the centre and visits the border cells less often than the random policy, whose walk spreads
# evenly. Goals are placed uniformly, so a team pulled to the centre meets a border goal less
# often: the sign printed above measures that bias. A policy that ignores information need
# not sit on the random policy's level; where it walks decides on which side it falls.
#
# </details>
#
# **Exercise 2.** Evaluate the committed LDC agent with discrete symbols (seed 0) of Section
# 4 with `greedy` and with `greedy-actions`, with the real messages and shuffled. Which of the
# two modes can an ablation test, and why?

# %% tags=["solution"]
ldc = next(r for r in long_runs if arm(r.spec) == discrete and r.spec.seed == 0)
ldc_agent, ldc_cfg = load_run(root / ldc.run_id)
for mode in ("greedy", "greedy-actions"):
    g, gm = EVAL_MODE_FLAGS[mode]
    found = {
        a: evaluate(
            ldc_agent, ldc_cfg, budget.agent_eval_episodes, greedy=g, greedy_messages=gm, ablate=a
        )["success_rate"]
        for a in ("none", "shuffle")
    }
    print(f"{mode}: real {found['none']:.1%}, shuffled {found['shuffle']:.1%}")

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Under `greedy` a message is the argmax of its distribution, a fixed function of the sender's
# input; for an agent whose message policy is nearly uniform but tilted, that function is
# constant, every agent always sends the same symbols, and shuffling identical messages
# changes nothing whatever the receiver does with them. `greedy-actions` keeps the messages
# sampled, so the shuffle does replace them, and only there can a gap measure listening.
#
# </details>

# %% [markdown]
# **Exercise 3.** Every seed of the controls keeps its weights. Section 4 gives each seed's
# curve for Intention Communication with straight-through bits. Put each seed's greedy
# success beside its channel's measures (`results.channel_frame`): which measure orders the
# seeds as their success does? Then load the best and the worst seed and compare their
# greedy-actions success with real and with shuffled messages.

# %% tags=["solution"]
ic_runs = [r for r in long_runs if arm(r.spec) == ic_st]
per_seed = channel_frame(ic_runs).set_index("seed")
per_seed["greedy"] = per_seed["run_id"].map({r.run_id: r.success("greedy") for r in ic_runs})
shown = ["greedy", "saturation", "speaker_bits", "decoded", "listening"]
display(per_seed[shown].sort_values("greedy").round(3))
rank = per_seed[shown].corr(method="spearman")["greedy"].drop("greedy")
print("rank correlation with greedy success over seeds:", rank.round(2).to_dict())
for seed in (per_seed["greedy"].idxmin(), per_seed["greedy"].idxmax()):
    r = next(r for r in ic_runs if r.spec.seed == seed)
    seed_agent, seed_cfg = load_run(root / r.run_id)
    g, gm = EVAL_MODE_FLAGS["greedy-actions"]
    found = [
        evaluate(
            seed_agent, seed_cfg, budget.agent_eval_episodes, greedy=g, greedy_messages=gm, ablate=a
        )["success_rate"]
        for a in ("none", "shuffle")
    ]
    print(f"seed {seed}: greedy-actions {found[0]:.1%}, shuffled messages {found[1]:.1%}")

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The printed rank correlations say which measure follows success over the seeds. With five
# seeds a rank correlation is a hint, not a finding: two seeds swapping places moves it a
# lot. The ablation is the test: a seed whose success falls when the receiver hears another
# episode's messages uses them, whatever its bits say; a seed whose success does not move
# has no protocol to lose.
#
# </details>
