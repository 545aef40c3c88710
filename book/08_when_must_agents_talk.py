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
# have found the opposite. So this chapter builds a task where silence fails, checks that the
# measurements detect communication where it certainly exists, and then asks whether any of
# our learners learns to talk there:
#
# 1. the *forced-communication* variant of the grid world: goal $i$ belongs to agent $i$, and
#    each agent sees only its teammate's goal. Without a message no agent knows where to go;
# 2. a *positive control for the measures*: a scripted team that announces what it sees, and
#    the three measures we use on learned agents (the message ablations; signalling: what a
#    message says about what only the speaker sees; listening: how much a message moves the
#    receiver's action distribution, after Lowe et al. 2019, "On the Pitfalls of Measuring
#    Emergent Communication");
# 3. the learners at the paper budget, from the committed results: no-communication, LDC and
#    Intention Communication at equal bandwidth, and DIAL's differentiable channel (Foerster
#    et al. 2016) as the reference that passes gradients through the message;
# 4. the communication *ingredients* of the literature, each a setting applied to every model
#    that talks, trained live at this chapter's budget.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter, PercentFormatter

from plancomm import paper, plots
from plancomm.a2c import train
from plancomm.analysis.protocol import listening_distance, speaker_goal_information
from plancomm.budgets import BUDGETS, get_budget
from plancomm.config import Config, field_docs
from plancomm.evaluation import evaluate
from plancomm.experiments import CONTROL_CONDITIONS, CONTROL_SPACE, EXPERIMENTS, SETTINGS
from plancomm.names import EVAL_MODE_FLAGS
from plancomm.report import table5_cells
from plancomm.results import (
    binned_curves,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
    plateau,
)
from plancomm.rollout import play_episodes
from plancomm.runio import load_run
from plancomm.scripted import GoalCellAnnouncer, RandomPolicy
from plancomm.stats import mean_ci

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
K, M = CONTROL_SPACE
cfg = Config(
    model="ldc", **SETTINGS["6x6 FO forced"], scheme="rolling", message_range=K, message_count=M
)
env = cfg.env_config()
print(
    f"forced communication, {env.grid_size} x {env.grid_size}, fully observable otherwise; "
    f"message space: {M} tokens of {K} symbols"
)

# %% [markdown]
# ## 1. A task where silence fails
#
# In the forced variant each agent's observation holds its own position, its teammate's, and
# *its teammate's* goal (`goal_a`); its own goal (`goal_b`) is always hidden. Success still
# needs both agents on their own goals at once. Here is what agent 0 sees at the first step of
# one episode, beside the true state:

# %%
from plancomm.env import GridCore

core = GridCore(env, num_envs=1, seed=3)
obs = core.reset()[0, 0]
print("true positions (agent 0, agent 1, goal 0, goal 1):", core.pos[0].long().tolist())
print("agent 0 sees:", dict(zip(env.obs_fields, np.round(obs.numpy(), 2).tolist(), strict=True)))

# %% [markdown]
# A team that cannot talk can only guess, so the random policy's level is the floor every
# silent learner should sit on. We measure it on this budget's evaluation episodes:

# %%
random_rate = play_episodes(RandomPolicy(0), env, budget.eval_episodes, seed=0).success_rate
print(f"random policy: {random_rate:.1%} success over {budget.eval_episodes} episodes")

# %% [markdown]
# ## 2. A positive control for the measures
#
# `scripted.GoalCellAnnouncer` is a team that talks by construction: every step each agent
# announces its teammate's goal cell as two tokens, (row, column), and walks to the cell its
# teammate announced. We evaluate it under the same conditions as the learned agents, with
# the same code: the real messages; another episode's messages at the same step
# (`shuffle`); every token set to symbol 0 (`zero`); random symbols (`random`).

# %%
announcer = GoalCellAnnouncer(env)
rows = []
for ablate in ("none", "shuffle", "zero", "random"):
    r = evaluate(announcer, cfg, budget.eval_episodes, ablate=ablate)
    rows.append(
        {"messages": ablate, "success_rate": r["success_rate"], "avg_steps": r["avg_steps"]}
    )
control_table = pd.DataFrame(rows).set_index("messages")
display(control_table)
trace = play_episodes(announcer, cfg, budget.eval_episodes, seed=1, record=("sent",))
announcer_bits = speaker_goal_information(trace)
announcer_listening = listening_distance(announcer, cfg, episodes=128, steps=10)
print(
    f"signalling: I(message; teammate's goal cell) = {announcer_bits[0]:.2f} and "
    f"{announcer_bits[1]:.2f} bits (naming one of {env.grid_size**2} cells uniformly takes "
    f"{np.log2(env.grid_size**2):.2f}); "
    f"listening: mean L1 distance of the action distribution, heard vs silence = "
    f"{announcer_listening:.2f} (at most 2)"
)

# %%
display(
    Markdown(
        f"All three measures see the protocol: the announcer succeeds in "
        f"{control_table.loc['none', 'success_rate']:.1%} of the episodes with its messages and in "
        f"{control_table.loc['shuffle', 'success_rate']:.1%} with another episode's (the random "
        f"policy: {random_rate:.1%}); a message carries {min(announcer_bits):.2f} bits or more about "
        f"the teammate's goal cell, and hearing it moves the receiver's action distribution by "
        f"{announcer_listening:.2f} in L1. The next sections read the same measures off learned "
        f"agents."
    )
)

# %% [markdown]
# ## 3. The learners at the paper budget
#
# The registry's `control` experiment trains every model on this task with the corrected
# learner (the rolling scheme: time-outs bootstrapped, constant learning rate; chapter 02)
# for the paper budget's training length, with the paper budget's seeds (both printed below):
# no-communication; LDC and Intention Communication with the same message space (2 tokens of
# 6 symbols, about 5.2 bits a step, enough for a cell of the grid); and LDC with DIAL's
# differentiable channel (8 bits sent as soft values while training, so the receiver's loss
# trains the sender through them; evaluated with discrete bits). The committed runs cover the
# 6 x 6 grid; regenerate with
# `python -m plancomm reproduce --budget paper --only control --out data/results/paper`
# (the same command runs the 10 x 10 vision 2 half of the experiment).
#
# Each run is evaluated in three modes (`names.EVAL_MODES`): `sampled` draws actions and
# messages from the policy, as in training; `greedy` takes the argmax of both, which makes
# every message a function of its input; `greedy-actions` takes the argmax action but samples
# the messages, so that an ablation still has something to remove.

# %%
root = paper_results_dir()
LDC_ARM, IC_ARM = f"LDC, {M} x {K} symbols", f"Intention Comm., {M} x {K} symbols"
MODEL_NAMES = {"nocomm": "No communication", "ldc": "LDC", "ic": "Intention Comm."}
ALL_ARMS = (
    "No communication",
    LDC_ARM,
    IC_ARM,
    "LDC, DIAL channel (8 bits)",
    "LDC, continuous channel (upper bound)",
    "Intention Comm., continuous channel (upper bound)",
    "LDC, straight-through bits (8)",
    "Intention Comm., straight-through bits (8)",
)


def arm(spec: dict) -> str:
    """A run's arm of the control: its model and message space, with the channel (and DIAL's
    noise) named."""
    settings = dict(map(tuple, spec.get("settings", [])))
    name, channel = MODEL_NAMES[spec["model"]], settings.get("channel", "discrete")
    if channel == "dial" and settings.get("channel_noise") == 0:
        # sigma = 0 sends soft values sigmoid(l) in training: not bits, an upper bound
        return f"{name}, continuous channel (upper bound)"
    if channel == "dial":
        return f"{name}, DIAL channel ({spec['message_count']} bits)"
    if channel == "straight-through":
        return f"{name}, straight-through bits ({spec['message_count']})"
    return name if spec["model"] == "nocomm" else f"{name}, {M} x {K} symbols"


def control_runs(
    experiment: str, setting: str = "6x6 FO forced"
) -> tuple[list[dict], pd.DataFrame, list[str]]:
    """The committed runs of a control experiment on one grid, their evaluations with each
    run's arm and condition, and the arms present (in the book's order)."""
    found = [r for r in load_results(root, experiment) if r["spec"]["setting"] == setting]
    if not found:
        return [], pd.DataFrame(columns=["arm", "condition", "success_rate", "run_id"]), []
    frame = evaluations_frame(found)
    frame["arm"] = [arm(r["spec"]) for r in found for _ in r["evaluations"]]
    frame["condition"] = frame["mode"] + " / " + frame["ablate"]
    return found, frame, [a for a in ALL_ARMS if a in set(frame["arm"])]


def millions(steps: float) -> str:
    """A number of environment steps in millions, as the text writes it (3M, 12M, 1.5M)."""
    return f"{round(steps / 1e6, 1):g}M"


runs, ev, ARMS = control_runs("control")
seeds_per_arm = ev.drop_duplicates("run_id")["arm"].value_counts()
steps_3m = sorted({r["env_steps"] for r in runs})
print(
    f"{len(runs)} committed control runs on the 6 x 6 grid, "
    f"{', '.join(f'{n:,}' for n in steps_3m)} env steps each: "
    + ", ".join(f"{a} ({seeds_per_arm[a]} seeds)" for a in ARMS)
)


def ci_cell(values) -> str:
    ci = mean_ci(list(values))
    return f"{ci.estimate:.1%} [{ci.low:.1%}, {ci.high:.1%}]"


table = ev.pivot_table(
    index="arm", columns="condition", values="success_rate", aggfunc=ci_cell
).reindex(ARMS)
display(table)

# %%
RANDOM_STYLE = {"color": "0.3", "ls": ":", "lw": 1.4}  # the levels of Figures 1 to 3
ANNOUNCER_STYLE = {"color": "0.3", "ls": "--", "lw": 1.2}
ANNOUNCER = "scripted announcer"
conds = [f"{m} / {a}" for m, a in CONTROL_CONDITIONS]
announcer_rows = pd.DataFrame(  # the scripted team, under the conditions it was evaluated in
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
    palette="deep",
    errorbar=("ci", 95),
    ax=ax,
)
ax.axhline(random_rate, zorder=1, **RANDOM_STYLE)
ax.set_ylim(0, 1.05)
ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
seed_text = (
    f"{seeds_per_arm.min()}"
    if seeds_per_arm.min() == seeds_per_arm.max()
    else f"{seeds_per_arm.min()} to {seeds_per_arm.max()}"
)
ax.set_xlabel(
    f"team (the learners: {seed_text} seeds, {'/'.join(millions(n) for n in steps_3m)} env steps)"
)
ax.set_ylabel("success rate")
handles, labels = ax.get_legend_handles_labels()
ax.legend(
    [*handles, Line2D([], [], **RANDOM_STYLE)],
    [*labels, "random policy"],
    title="mode / messages",
    bbox_to_anchor=(1.01, 1),
    loc="upper left",
    fontsize="small",
    frameon=False,
)
plots.wrap_xticklabels(fig)
plt.show()

# %% [markdown]
# **Figure 1.** The positive control at the paper budget on the forced $6 \times 6$ grid:
# success rate under each evaluation condition (colour: the evaluation mode, then what the
# receiver hears), for the scripted announcer (left; sampled evaluation, one team, no
# interval) and for each learner (the mean over its seeds, with a 95% bootstrap interval over
# seeds as the black bar). `greedy-actions` takes the most probable action and samples the
# messages. The dotted line is the random policy's level measured above. A team that uses its
# messages loses success when the receiver hears another episode's messages (`shuffle`) or
# only zeros (`zero`), as the announcer does; the table above gives every number.


# %%
def arm_model(a: str) -> str:
    """The model an arm trains (its colour in every figure of the book)."""
    return next(m for m, name in MODEL_NAMES.items() if a.startswith(name))


def arm_style(a: str) -> str:
    """An arm's line style: its channel (discrete, DIAL with or without noise, straight-through)."""
    if "DIAL" in a:
        return "-." if "continuous" in a else "--"
    return (0, (1, 1.2)) if "straight-through" in a else "-"


def plot_curves(found: list[dict], arms: list[str], title: str, bins: int) -> pd.DataFrame:
    """Binned training success per arm (mean over seeds, 95% CI), coloured by model and styled
    by channel, with the random policy's level, the scripted announcer's and, where the runs go
    beyond it, the end of the paper budget's training; returns the binned curves."""
    curves = curves_frame(root, found)
    curves["arm"] = curves["run_id"].map({r["run_id"]: arm(r["spec"]) for r in found})
    binned = binned_curves(curves, bins=bins, by=("arm",))
    _, ax = plt.subplots(figsize=(10.0, 3.8), layout="constrained")
    for a in arms:
        sns.lineplot(
            data=binned[binned["arm"] == a],
            x="env_steps",
            y="success_rate",
            color=plots.MODEL_COLORS[arm_model(a)],
            linestyle=arm_style(a),
            lw=1.8,
            errorbar=("ci", 95),
            seed=0,
            ax=ax,
            label=a,
        )
    ax.axhline(random_rate, zorder=1, label="random policy", **RANDOM_STYLE)
    ax.axhline(
        control_table.loc["none", "success_rate"],
        zorder=1,
        label="scripted announcer (evaluation)",
        **ANNOUNCER_STYLE,
    )
    paper_steps = BUDGETS["paper"].train_env_steps(env.grid_size)
    if binned["env_steps"].max() > paper_steps:
        ax.axvline(
            paper_steps,
            color="tab:red",
            ls="-",
            lw=1.0,
            label=f"the paper budget's length ({millions(paper_steps)} steps)",
        )
    ax.set_ylim(-0.02, 1.05)
    ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
    ax.xaxis.set_major_formatter(EngFormatter(sep=""))
    ax.set_xlabel("environment steps")
    ax.set_ylabel("training success rate (sampled)")
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="small", bbox_to_anchor=(1.01, 1), loc="upper left", frameon=False)
    plt.show()
    return binned


_ = plot_curves(runs, ARMS, "The control's learners on the forced 6 x 6 grid", bins=30)

# %% [markdown]
# **Figure 2.** Training success rate (sampled actions and messages, the episodes finished in
# each of 30 bins of environment steps) of the control's learners on the forced $6 \times 6$
# grid, up to the end of their training at the paper budget: the mean over each arm's seeds
# with a 95% bootstrap band. Colour is the model (the book's colours), line style the channel
# (solid: discrete messages; dashed: DIAL's channel with its noise; dash-dotted: the
# continuous channel, without the noise, an upper bound; dotted: straight-through bits). The grey dotted line is the random policy's level, the
# grey dashed line the scripted announcer's evaluation success, the level a team that talks
# reaches.
#
# The same experiment runs on the $10 \times 10$ grid with vision 2 (Table 5's board, goals
# forced the same way): each agent sees its teammate's goal wherever it is (the forced variant
# shows it at any distance, whatever the vision range), but its teammate and everything else
# only within two cells. A message must then name one of 100 cells, and a receiver hears only
# the latest one: 2 tokens of 6 symbols (36 values) can at best narrow its goal to about three
# cells, and Table 5's one bit to half the grid. The 10 x 10 rows are limited by the channel's
# capacity by construction; they cannot be read as a verdict on whether a team learns to talk.

# %%
big = "10x10 PO vision 2 forced"
runs10, ev10, ARMS10 = control_runs("control", big)
random10 = play_episodes(
    RandomPolicy(0), Config(**SETTINGS[big]).env_config(), budget.eval_episodes, seed=0
).success_rate
print(
    f"{len(runs10)} committed control runs on the 10 x 10 grid; the random policy there: "
    f"{random10:.1%}"
)
if runs10:
    display(
        ev10.pivot_table(
            index="arm", columns="condition", values="success_rate", aggfunc=ci_cell
        ).reindex(ARMS10)
    )

# %% [markdown]
# Table 5's forced row (Chapter 6) is the same grid trained for Table 5's length (printed
# below, against the paper budget's length above), with each model's Table 5 message space (LDC one bit, Intention Communication 8
# symbols of 8) and the discrete channel:

# %%
paper_budget = BUDGETS["paper"]
forced_cells = {
    m: c
    for (row, m), c in table5_cells(load_results(root, "table5"), paper_budget).items()
    if row.setting == big
}
forced_words = [
    f"{paper.MODEL_NAMES[m]}: {np.mean(c.success('sampled/none')):.1%} sampled "
    f"success ({len(c.runs)} of {len(c.planned)} seeds)"
    for m, c in forced_cells.items()
    if c.runs
]
print(
    f"Table 5's forced row, {paper_budget.table5_env_steps:,} env steps per run: "
    + ("; ".join(forced_words) if forced_words else "not trained yet")
    + f" (the random policy: {random10:.1%})"
)

# %% [markdown]
# ## 4. At the long runs' length
#
# A curve that has not left the floor when the budget ends answers nothing, so the registry
# has the same control at the long runs' length (`Budget.long_env_steps`, printed below)
# (`python -m plancomm reproduce --budget paper --only control_long --out data/results/paper`),
# on the 6 x 6 grid, with the paper budget's seeds per arm:
#
# * no communication, at the same length, to show the floor does not move;
# * LDC with 2 tokens of 6 symbols, whose discrete messages learn through the policy gradient
#   alone;
# * DIAL's differentiable channel (`channel="dial"`), for LDC with the noise DIAL trains with
#   (each bit sent as sigmoid(l + N(0, 2^2)), the noise that makes it robust to being made
#   discrete); without the noise (sigma = 0) the channel sends soft values sigmoid(l) while
#   training, not bits: a *continuous channel*, an upper bound, for LDC and for Intention
#   Communication (which hears x as (1 - x) embed(0) + x embed(1)). Evaluated, every arm sends
#   bits, and a code that never saturated in training loses what it carried;
# * the straight-through channel (`channel="straight-through"`) for LDC: each bit is drawn
#   from the message policy and sent as exactly 0 or 1, as in evaluation, while the
#   receiver's loss reaches the sender through the relaxation sigmoid(l + logistic noise).
#   It is a discrete channel with a gradient.
#
# Every arm is evaluated with discrete messages. The gradient channels are applied the same
# way to both talking models (`a2c.dial_terms` replays a rollout step by step, and each
# agent hears what its teammate's network sends now); Intention Communication's
# straight-through arm is a setting away (`--channel straight-through`) but not among the
# committed runs: an IC run of this length costs about twenty CPU-minutes.

# %%
long_runs, long_ev, LONG_ARMS = control_runs("control_long")
print(
    f"{len(long_runs)} committed runs at {long_runs[0]['env_steps'] if long_runs else 0:,} "
    f"env steps: "
    + ", ".join(f"{a} ({(long_ev.drop_duplicates('run_id')['arm'] == a).sum()})" for a in LONG_ARMS)
)
display(
    long_ev.pivot_table(
        index="arm", columns="condition", values="success_rate", aggfunc=ci_cell
    ).reindex(LONG_ARMS)
)

# %%
long_steps = max((r["env_steps"] for r in long_runs), default=0)
per_run = plot_curves(long_runs, LONG_ARMS, f"The control at {millions(long_steps)} steps", bins=40)

# %% [markdown]
# **Figure 3.** As Figure 2, for the runs at the long runs' length (40 bins); the red vertical
# line marks where the paper budget's training, the length of Figure 2's runs, ends.

# %%
take_off = (
    per_run[per_run["success_rate"] > 0.5]
    .groupby(["arm", "seed"])["env_steps"]
    .min()
    .unstack("seed")
    / 1e6
).round(2)
display(take_off.reindex([a for a in LONG_ARMS if a in take_off.index]))
print(
    "take-off, in millions of env steps: the first of 40 equal env-step bins whose training "
    "success passes 50%, per seed (an arm without a row never took off)"
)

# %% [markdown]
# Has the long runs' length been long enough? A run has flattened when its training success
# changes by less than two points over its last fifth (`results.plateau`: the success of the
# last tenth of its steps against that of the tenth ending at 80%):

# %%
flat = plateau(curves_frame(root, long_runs))
flat["arm"] = flat["run_id"].map({r["run_id"]: arm(r["spec"]) for r in long_runs})
flat_by_arm = (
    flat.groupby("arm")
    .agg(
        runs=("flattened", "size"),
        flattened=("flattened", "sum"),
        success_at_80pct=("success_before", "mean"),
        success_at_end=("success_last", "mean"),
    )
    .reindex([a for a in LONG_ARMS if a in set(flat["arm"])])
)
display(flat_by_arm)

# %% [markdown]
# The take-off table above gives, per seed, the first bin whose training success passes 50%.
#
# ## 5. What the learned messages carry, and whether anyone listens
#
# The same two measures as for the announcer, on the seed-0 agent of each talking arm (the
# one whose weights the results keep), at both lengths:

# %%
rows = []
for r in runs + long_runs:
    spec = r["spec"]
    if spec["seed"] != 0 or spec["model"] == "nocomm":
        continue
    agent, run_cfg = load_run(root / r["run_id"])
    tr = play_episodes(agent, run_cfg, budget.eval_episodes, seed=1, record=("sent",))
    bits = speaker_goal_information(tr)
    rows.append(
        {
            "arm": f"{arm(spec)}, {r['env_steps'] / 1e6:.0f}M steps",
            "signalling bits (agent 0, 1)": f"{bits[0]:.3f}, {bits[1]:.3f}",
            "listening L1": listening_distance(agent, run_cfg, episodes=128, steps=10),
        }
    )
PAPER_LEN = BUDGETS["paper"].train_env_steps(env.grid_size)  # Figure 2's runs' length
short = [row for row in rows if row["arm"].endswith(f" {PAPER_LEN / 1e6:.0f}M steps")]
learned_bits = max(
    (float(b) for row in short for b in row["signalling bits (agent 0, 1)"].split(", ")),
    default=float("nan"),
)
learned_listening = max((row["listening L1"] for row in short), default=float("nan"))
rows.append(
    {
        "arm": "scripted announcer",
        "signalling bits (agent 0, 1)": f"{announcer_bits[0]:.3f}, {announcer_bits[1]:.3f}",
        "listening L1": announcer_listening,
    }
)
measures = pd.DataFrame(rows).set_index("arm")
display(measures)

# %% [markdown]
# ## 6. The ingredients, trained live
#
# The literature offers loss terms that help a protocol start. Each is a `Config` setting,
# applied the same way to every model that talks (`a2c.ingredient_terms`):

# %%
docs = field_docs(Config)
for name in (
    "message_entropy_coef",
    "signalling_coef",
    "listening_coef",
    "autoencoder_coef",
    "channel",
):
    print(f"{name}: {docs[name]}")

# %% [markdown]
# We train LDC (2 tokens of 6 symbols) with each ingredient on its own, for this budget's
# training length on the 6 x 6 grid, one seed, and evaluate sampled success with the real
# messages and with another episode's. At the `quick` budget each run is 1M steps, a third of
# the paper budget's; at `smoke` the runs are too short to mean anything.

# %%
arms = {
    "plain": {},
    "message entropy 0.01": {"message_entropy_coef": 0.01},
    "positive signalling 0.1": {"signalling_coef": 0.1},
    "positive listening 0.1": {"listening_coef": 0.1},
    "autoencoder 1.0": {"autoencoder_coef": 1.0},
}
steps = budget.train_env_steps(env.grid_size)
live = []
for name, extra in arms.items():
    run_cfg = Config(**{**cfg.to_dict(), "total_env_steps": steps, **extra})
    agent = train(run_cfg, progress=False).agent
    for ablate in ("none", "shuffle"):
        live.append(
            {
                "ingredient": name,
                "messages": ablate,
                "success_rate": evaluate(agent, run_cfg, budget.agent_eval_episodes, ablate=ablate)[
                    "success_rate"
                ],
            }
        )
live = pd.DataFrame(live).pivot(index="ingredient", columns="messages", values="success_rate")
display(live.reindex(arms))
print(f"trained {steps:,} env steps each; the random policy: {random_rate:.1%}")

# %% [markdown]
# ## What we found


# %%
def mean_success(frame: pd.DataFrame, condition: str) -> pd.Series:
    """Mean success over seeds per arm under one evaluation condition."""
    return frame[frame["condition"] == condition].groupby("arm")["success_rate"].mean()


plain, shuffled = mean_success(ev, "sampled / none"), mean_success(ev, "sampled / shuffle")
best = plain.drop(index="No communication", errors="ignore").idxmax()  # the best talker
long_greedy = mean_success(long_ev, "greedy / none")
long_sampled = mean_success(long_ev, "sampled / none")
long_actions = mean_success(long_ev, "greedy-actions / none")
long_shuffled = mean_success(long_ev, "greedy-actions / shuffle")
seeds = long_ev.drop_duplicates("run_id")["arm"].value_counts()


def greedy_cell(a: str) -> str:
    """An arm's greedy success at the long runs' length: mean over seeds [95% CI] (n seeds)."""
    values = long_ev[(long_ev["arm"] == a) & (long_ev["condition"] == "greedy / none")]
    return f"{ci_cell(values['success_rate'])} ({len(values)} seeds)"


nocomm = "No communication"
gradient_arms = [
    a for a in LONG_ARMS if "DIAL" in a or "straight-through" in a or "continuous" in a
]
top = max(gradient_arms, key=lambda a: long_greedy[a]) if gradient_arms else None
ic_dial = next((a for a in gradient_arms if a.startswith("Intention") and "continuous" in a), None)
ldc_dial = "LDC, continuous channel (upper bound)"
st = next((a for a in gradient_arms if a.startswith("LDC, straight")), None)
found = [
    f"The measures can fail: the scripted announcer succeeds in "
    f"{control_table.loc['none', 'success_rate']:.1%} of the episodes and in "
    f"{control_table.loc['shuffle', 'success_rate']:.1%} with another episode's messages, and "
    f"its messages carry {min(announcer_bits):.2f} bits about the teammate's goal (Section 2).",
    f"At the paper budget's {millions(PAPER_LEN)} steps no learner talks: the best talking "
    f"arm, {best}, succeeds in {plain[best]:.1%} of the episodes (sampled; "
    f"{shuffled[best]:.1%} with shuffled messages), beside "
    f"{plain.get(nocomm, float('nan')):.1%} without communication and "
    f"{random_rate:.1%} for the random policy, and its messages carry at most "
    f"{learned_bits:.3f} bits (Sections 3 and 5)"
    + (
        f"; at {millions(long_steps)} steps no communication stays on the floor "
        f"({long_sampled[nocomm]:.1%} sampled, {long_greedy[nocomm]:.1%} greedy), and so does "
        f"LDC's discrete channel trained by the policy gradient ({LDC_ARM}: "
        f"{long_greedy.get(LDC_ARM, float('nan')):.1%} greedy)."
        if nocomm in long_greedy.index
        else "."
    ),
]
if top is not None:
    found.append(
        f"A channel that carries the receiver's gradient to the sender changes that: "
        f"{top} reaches {greedy_cell(top)} greedy success; with greedy actions and sampled "
        f"messages it succeeds in {long_actions[top]:.1%} of the episodes, and in "
        f"{long_shuffled[top]:.1%} when the receiver hears another episode's messages: a "
        f"protocol the ablation sees."
    )
if ic_dial is not None and ldc_dial in long_greedy.index:
    found.append(
        f"With the same continuous channel (8 soft values a step while training, sigmoid(l) "
        f"with no noise: an upper bound, not 8 bits; discrete bits when evaluated), Intention "
        f"Communication reaches {long_actions[ic_dial]:.1%} with greedy actions and sampled messages and "
        f"{greedy_cell(ic_dial)} fully greedy, beside LDC's {long_actions[ldc_dial]:.1%} and "
        f"{long_greedy[ldc_dial]:.1%}."
    )
if st is not None:
    st_greedy = long_ev[(long_ev["arm"] == st) & (long_ev["condition"] == "greedy / none")]
    st_flat = flat[flat["arm"] == st]
    found.append(
        f"The straight-through channel, whose messages stay discrete in training as in "
        f"evaluation, reaches {greedy_cell(st)} greedy success for LDC: "
        f"{int((st_greedy['success_rate'] >= 0.9).sum())} of {len(st_greedy)} seeds above 90%, "
        f"and {int(st_flat['flattened'].sum())} of {len(st_flat)} runs flattened by "
        f"{millions(long_steps)} steps (the criterion above)"
        + (
            f": for this arm {millions(long_steps)} steps is not yet a converged budget."
            if st_flat["flattened"].sum() < len(st_flat)
            else "."
        )
    )
if runs10:
    plain10 = mean_success(ev10, "sampled / none")
    longer = [
        f"{paper.MODEL_NAMES[m]} {np.mean(c.success('sampled/none')):.1%}"
        for m, c in forced_cells.items()
        if c.runs and m != "nocomm"
    ]
    found.append(
        f"On the 10 x 10 grid with vision 2 at {millions(PAPER_LEN)} steps every arm's sampled "
        f"success lies between {plain10.min():.1%} and {plain10.max():.1%} (random policy "
        f"{random10:.1%})"
        + (
            f", and at Table 5's {millions(paper_budget.table5_env_steps)} steps the talking "
            f"models of its forced row are still near the random level ({', '.join(longer)})"
            if longer
            else ""
        )
        + "."
    )
display(Markdown(" ".join(found)))

# %% [markdown]
#
# ## Exercises
#
# **Exercise 1.** Why does the `zero` ablation hurt the announcer as much as `shuffle`, while
# `random` leaves it slightly above the random policy?
#
# <details><summary>Solution</summary>
#
# Under `zero` every agent hears the cell (0, 0) and walks there: success only where both goals
# happen to be reachable that way, almost never. Under `random` each step names a fresh random
# cell, so the agents wander like a random policy with a drift, and a wandering team sometimes
# lands on both goals by chance, as the random policy does.
#
# </details>
#
# **Exercise 2.** Evaluate the committed LDC agent of Section 4 with `greedy` and with
# `greedy-actions`. Which of the two can an ablation test, and why?
#
# <details><summary>Solution</summary>
#
# ```python
# ldc = next(r for r in runs if r["spec"]["model"] == "ldc" and r["spec"]["seed"] == 0
#            and not r["spec"]["settings"])
# agent, run_cfg = load_run(root / ldc["run_id"])
# for mode in ("greedy", "greedy-actions"):
#     g, gm = EVAL_MODE_FLAGS[mode]
#     for ablate in ("none", "shuffle"):
#         print(mode, ablate, evaluate(agent, run_cfg, 500, greedy=g, greedy_messages=gm,
#                                      ablate=ablate)["success_rate"])
# ```
#
# Under `greedy` a message is the argmax of its distribution, a fixed function of the sender's
# input; if that function is constant (as it is for an agent whose message policy is nearly
# uniform but tilted), every agent always sends the same symbol, and shuffling identical
# messages changes nothing whatever the receiver does with them. `greedy-actions` keeps the
# messages sampled, so the shuffle does replace them.
#
# </details>

# %%
print("evaluation modes:", EVAL_MODE_FLAGS)
print("control experiment:", EXPERIMENTS["control"].summary)
