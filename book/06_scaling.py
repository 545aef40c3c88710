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
# of $10 \times 10$ and $15 \times 15$ cells, where each agent sees the cells within distance
# 2 of itself, with 200 steps per episode:
#
# > The baseline model, without communication, fails to learn a successful policy. This is
# > expected and highlights the necessity of communication for this task. LDC achieves a 30.8%
# > success rate in the $10 \times 10$ grid, showing an emergent protocol can provide some
# > benefit. However, its performance collapses to 12.2% in the larger $15 \times 15$ grid.
#
# and Intention Communication reaches 99.9% and 96.5%. Two claims in that paragraph are about
# the *task* ("the necessity of communication") and two about the *agents*. This chapter
# separates them: scripted policies measure what the task allows, and the three agents are
# trained (live here, and for the committed results at two training lengths) and judged by
# rules fixed before the runs.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# * measure what a task allows without learning anything, with scripted policies that bound
#   what a message can add (the floor and the ceiling);
# * tell a learning curve that has *not taken off* from one that is *not converged* and from
#   one that has *converged*, and choose a training length from curves instead of guessing;
# * read Table 5 cell by cell against the paper with `plancomm.judgement`'s verdicts;
# * test whether trained agents use their messages, with ablations and a positive control.

# %% tags=["hide-input"]
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display

from plancomm import book, claims, experiments, judgement, paper, plots, report
from plancomm.budgets import BUDGETS, get_budget
from plancomm.config import SCHEME_SETTINGS
from plancomm.env import GridConfig
from plancomm.experiments import (
    SETTINGS,
    TABLE5_MODELS,
    TABLE5_ROWS,
    TABLE5_SETTINGS,
    TUNING_LRS,
    registry,
    scripted_reference_table,
    spec,
    table5_row_of,
)
from plancomm.names import talks
from plancomm.records import mean_success
from plancomm.report import PROTOCOL_DROP, TABLE_MODES, extra_rows, table5_cells, table_rows
from plancomm.results import (
    PLATEAU_TOLERANCE,
    PLATEAU_WINDOW,
    binned_curves,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
)
from plancomm.rollout import play_episodes
from plancomm.runspec import grid_label
from plancomm.scripted import random_reference
from plancomm.sweep import run_all

torch.set_num_threads(1)
plots.set_style()
budget = get_budget()
NAMES = paper.MODEL_NAMES
SHORT = {"nocomm": "no-comm", "ldc": "LDC", "ic": "Intention Communication"}  # in sentences
MODEL_ORDER = [NAMES[m] for m in plots.MODEL_ORDER]
paper_budget = BUDGETS["paper"]
SHORT_STEPS = paper_budget.train_env_steps(10)  # the table5_3M runs' length (this book's choice)
TABLE5_STEPS = paper_budget.table5_env_steps  # Table 5's length, chosen from learning curves
SEEDS = paper_budget.seeds
s10, s15 = TABLE5_SETTINGS
FORCED = f"{s10} forced"  # the variant where only a message tells an agent its goal
M = 1e6


def pct(frame: pd.DataFrame, columns, digits: int = 1) -> pd.DataFrame:
    """``frame`` with ``columns`` written as percentages."""
    return frame.assign(**{c: frame[c].map(lambda v: f"{v:.{digits}%}") for c in columns})


def in_model_order(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows sorted by the book's model order (then setting, scheme, seed where present)."""
    keys = ["_order"] + [c for c in ("setting", "scheme", "seed") if c in frame]
    order = frame["model"].map(MODEL_ORDER.index)
    return frame.assign(_order=order).sort_values(keys).drop(columns="_order")


# %% tags=["remove-input"]
display(Markdown(book.chapter_times("06_scaling")))

# %% [markdown]
# ## 1. The floor and the ceiling: scripted policies
#
# Before training anything we ask what the task allows. `plancomm.scripted` holds hand-written
# policies, run on the same environment (goal order shuffled, vision 2, 200 steps):
#
# * **scripted no-comm**: each agent sweeps the grid in lanes as wide as its window, remembers
#   every goal it has seen, and claims the nearest known goal that it does not see its
#   teammate standing on. It uses nothing its own observations did not show.
# * **scripted perfect-comm**: the same sweep, but the two agents pool every goal either has
#   seen (perfect communication of percepts) and then go to the optimal assignment.
# * **oracle**: sees everything from the first step and walks the optimal assignment.
#
# > **Key equations.** With $\mathcal{G}_i$ the goals agent $i$ has seen so far (no-comm) or
# > $\mathcal{G}_1 \cup \mathcal{G}_2$ (perfect-comm), and $d$ the grid distance, agent $i$
# > heads for $\arg\min_{\gamma \in \mathcal{G}_i \setminus \{\text{goals its teammate is seen
# > on}\}} d(\text{pos}_i, \gamma)$, and sweeps its next lane while that set is empty.
# >
# > **Pseudocode.**
# > ```
# > for t = 0 .. T_max - 1:
# >     for each agent i:
# >         add the goals in o_t^(i) to G_i          # perfect-comm: to the shared G
# >         free = G_i minus goals the teammate is seen standing on
# >                (both on one goal: agent 0 keeps it, agent 1 leaves)
# >         if free is empty: step along the sweep lane (width 2 * vision + 1)
# >         else:             step towards the nearest goal in free
# >     stop when both goals are held (success)
# > ```
# >
# > **Quick facts.** No learning and no messages (no-comm); its success is what a silent team
# > *can* reach, its steps what a channel could save; the random policy is the level of an
# > untrained agent.
#
# The random policy is cheap to play, so it gets at least `experiments.RANDOM_EPISODES`
# episodes per grid whatever the budget.

# %%
references = scripted_reference_table(budget)  # {setting: {policy: summary}}
random_level = report.random_levels(references)  # the random policy's success per setting
RANDOM_EPISODES = max(budget.eval_episodes, experiments.RANDOM_EPISODES)


def ref(setting: str, name: str, key: str = "success_rate") -> float:
    """One number of the scripted references."""
    return references[setting][name][key]


# %% tags=["hide-input"]
scripted = pd.DataFrame(
    [
        {
            "setting": s,
            "policy": name.replace("_", " "),
            **{k: r[k] for k in ("success_rate", "avg_steps", "episodes")},
        }
        for s, refs in references.items()
        for name, r in refs.items()
    ]
)
display(
    pct(scripted, ["success_rate"])
    .pivot(index="policy", columns="setting", values=["success_rate", "avg_steps", "episodes"])
    .round(1)
)
plots.plot_scripted_references(
    scripted, ["random", "scripted nocomm", "scripted perfectcomm", "oracle"]
)
plt.show()

# %% [markdown]
# **Figure 1.** Success rate (left) and average steps of the successful episodes (right) of
# the random policy, the scripted no-communication and perfect-communication teams and the
# oracle, on the partially observable $10 \times 10$ and $15 \times 15$ grids (vision 2, 200
# steps); the episodes per policy are in the table above.

# %% tags=["remove-input"]
saved = {
    s: ref(s, "scripted_nocomm", "avg_steps") - ref(s, "scripted_perfectcomm", "avg_steps")
    for s in TABLE5_SETTINGS
}
display(
    Markdown(
        f"Without any communication the scripted team succeeds in **{ref(s10, 'scripted_nocomm'):.1%}**"
        f" of the $10 \\times 10$ episodes and **{ref(s15, 'scripted_nocomm'):.1%}** of the "
        f"$15 \\times 15$ ones. Perfect communication of percepts succeeds in "
        f"{ref(s10, 'scripted_perfectcomm'):.1%} / {ref(s15, 'scripted_perfectcomm'):.1%} and "
        f"saves {saved[s10]:.1f} / {saved[s15]:.1f} steps per episode; the oracle needs "
        f"{ref(s10, 'oracle', 'avg_steps'):.1f} / {ref(s15, 'oracle', 'avg_steps'):.1f} steps. "
        f"The random policy succeeds in {random_level[s10]:.2%} / {random_level[s15]:.2%}. So "
        f'the paper\'s "necessity of communication" is a claim the task answers by itself: what '
        f"a channel can buy here is a few steps, and a learned no-comm agent at 0% is a statement "
        f"about the learner, not about the task."
    )
)

# %% [markdown]
# ## 2. The experiment, live
#
# Each Table 5 run is one `RunSpec` of the registry: model x grid x update scheme x seed, with
# the same settings for every model (`config.SCHEME_SETTINGS`). The `episode` scheme is the
# paper's reading (updates at the end of each episode, a time-out scored as the end of the
# task, the learning rate decayed over the run); the `rolling` scheme is Chapter 2's corrected
# learner (rolling GAE updates over parallel environments, time-outs bootstrapped, a constant
# learning rate). Here the three models train on the $10 \times 10$ grid with the rolling
# scheme, one seed, for Table 5's length at this chapter's budget.

# %%
live_steps = budget.table5_env_steps
live_specs = [spec("table5", model, s10, "rolling", 0, live_steps) for model in TABLE5_MODELS]
live_root = Path(tempfile.mkdtemp(prefix="plancomm-ch06-"))
live = run_all(live_specs, budget, live_root, jobs=1).results
live_eval = evaluations_frame(live).assign(model=lambda f: f["model"].map(NAMES))
live_table = live_eval.pivot_table(
    index="model", columns=["mode", "ablate"], values="success_rate"
).reindex(MODEL_ORDER)
display(live_table.apply(lambda col: col.map(lambda v: "-" if pd.isna(v) else f"{v:.1%}")))

# %% tags=["hide-input"]
live_cfg = live_specs[0].config(budget)
first_timeout = live_cfg.num_envs * live_cfg.env_config().max_cycles  # no time-out before it
live_curves = binned_curves(curves_frame(live_root, live), bins=30, by=("model",))
live_curves = live_curves[live_curves["env_steps"] > first_timeout]  # see the caption
live_curves = in_model_order(live_curves.assign(model=live_curves["model"].map(NAMES), grid=s10))
LEVELS = {
    s: {
        "random policy": random_level[s],
        "scripted team (no communication)": ref(s, "scripted_nocomm"),
    }
    for s in TABLE5_SETTINGS
}
plots.plot_training_curves(live_curves, panel="grid", levels=LEVELS)
plt.show()

# %% [markdown]
# **Figure 2.** Training success rate (episodes finished in each bin of environment steps) of
# the three models trained live at this budget on the $10 \times 10$ grid, rolling scheme,
# one seed, with the random policy's level and the scripted no-communication team's. Bins
# before the first time-out can happen (the rolling scheme's environments times the 200-step
# limit) are left out: there only a success can end an episode, so they would read near 100%.

# %% tags=["remove-input"]
live_sampled = live_table[("sampled", "none")]
display(
    Markdown(
        f"After {live_steps:,} steps ({live_steps / TABLE5_STEPS:.1%} of Table 5's "
        f"{TABLE5_STEPS:,}) the live runs succeed in {live_sampled.min():.1%} to "
        f"{live_sampled.max():.1%} of episodes with sampled actions, against the random "
        f"policy's {random_level[s10]:.1%}, and in at most "
        f"{live_table[('greedy', 'none')].max():.1%} with greedy ones; the runs took "
        + ", ".join(f"{r.train_wall_s:.0f} s ({SHORT[r.spec.model]})" for r in live)
        + ". They show the machinery; the numbers that answer Table 5 come from the committed "
        "runs that follow."
    )
)

# %% [markdown]
# ## 3. Table 5 at a length this book chose
#
# The paper never states how long its agents trained. All it says of the length is that
# "these results were achieved under significant computational constraints (Google Colab),
# limiting training time and batch sizes", and its learning-rate schedule runs over
# "$E_{\text{total}}$ [...] the total number of training episodes", a number it does not give
# (the ambiguity log of Chapter 7, `ambiguities.py`, lists it as "training length"). The book's
# `paper` budget picks a length of its own, `Budget.train_env_steps` (printed below; the same
# length it gives the paper's other tables), and the experiment `table5_3M` trains every cell
# of Table 5 for that length with the paper's learner (the `episode` scheme):
#
# ```
# python -m plancomm reproduce --budget paper --only table5_3M --jobs 2 --out data/results/paper
# ```
#
# For each number of the paper's Table 5 the table gives the mean over seeds of the greedy
# evaluation success with its Student-t 95% CI over seeds, the same with sampled actions, the
# random policy's success, and the verdict of `judgement.success_verdict`: *reproduced* when
# the paper's number lies within our CI widened by the tolerance (on the logit scale,
# `judgement.LOGIT_TOLERANCE`), *partly* within twice that; and no verdict for a cell whose
# sampled success has not covered a tenth (`judgement.TAKEOFF_SHARE`) of the way from the
# random policy's success to 100%: a run that never took off answers nothing.

# %%
root = paper_results_dir()
results_3m = load_results(root, "table5_3M")
results = load_results(root, "table5")
PAPER = paper.table5()  # {(setting, model): the paper's success rate}
expected = {s.run_id for s in registry(paper_budget, ["table5", "table5_3M"])}
absent = expected - {r.run_id for r in results + results_3m}
assert not absent, f"{len(absent)} Table 5 runs are not committed under {root}"
print(f"table5_3M: {len(results_3m)} runs of {SHORT_STEPS:,} environment steps each")


# %% tags=["hide-input"]
def find_row(rows: list[dict], **match) -> dict | None:
    """The first report row whose fields equal ``match``, or None."""
    return next((r for r in rows if all(r[k] == v for k, v in match.items())), None)


def ci_text(row: dict, digits: int = 1) -> str:
    """A report row's mean [95% CI] and its number of seeds."""
    lo, hi = row["ci_low"], row["ci_high"]
    return f"{row['mean']:.{digits}%} [{lo:.{digits}%}, {hi:.{digits}%}] ({row['n_seeds']} seeds)"


extras_3m = {mode: extra_rows(results_3m, mode) for mode in TABLE_MODES}


def row_3m(setting: str, model: str, mode: str = "greedy") -> dict:
    """The report row of one table5_3M cell (success, evaluated in ``mode``)."""
    return find_row(
        extras_3m[mode],
        table="5 at 3M",
        setting=setting,
        model=model,
        metric="success_rate",
        condition="goal order shuffled",
        evaluation=mode,
    )


# each table5_3M cell's verdict (greedy, with the take-off rule read from its sampled twin)
verdicts_3m = {
    (s, m): judgement.row_verdict(
        row_3m(s, m), PAPER[(s, m)], row_3m(s, m, "sampled"), random_level[s]
    )
    for s in TABLE5_SETTINGS
    for m in TABLE5_MODELS
}

t3 = pd.DataFrame(
    [
        {
            "grid": s,
            "model": NAMES[m],
            "paper": f"{PAPER[(s, m)]:.1%}",
            "ours, greedy": ci_text(row_3m(s, m), 2),
            "ours, sampled": ci_text(row_3m(s, m, "sampled"), 2),
            "random policy": f"{random_level[s]:.2%}",
            "verdict": verdicts_3m[(s, m)],
        }
        for s in TABLE5_SETTINGS
        for m in TABLE5_MODELS
    ]
).set_index(["grid", "model"])
display(t3)

# %% tags=["remove-input"]
cells_3m = [
    (s, m, row_3m(s, m), row_3m(s, m, "sampled")) for s in TABLE5_SETTINGS for m in TABLE5_MODELS
]
gap_3m = max(abs(sm["mean"] - random_level[s]) for s, _, _, sm in cells_3m)
grounded = sum(v == judgement.NO_TAKEOFF for v in verdicts_3m.values())
matched = [
    f"{SHORT[m]} on {grid_label(s, 'x')}"
    for s, m, g, _ in cells_3m
    if judgement.row_verdict(g, PAPER[(s, m)]) == "reproduced"
]
display(
    Markdown(
        f"At {SHORT_STEPS / M:g}M steps with the paper's learner every cell sits at the random "
        f"policy's level: mean sampled success {min(c[3]['mean'] for c in cells_3m):.2%} to "
        f"{max(c[3]['mean'] for c in cells_3m):.2%}, no cell more than **{100 * gap_3m:.1f} "
        f"points** from the random policy on its grid, and mean greedy success at most "
        f"{max(c[2]['mean'] for c in cells_3m):.2%}, below the random level (an argmax policy "
        f"that has learned nothing repeats itself; Exercise 2 looks at such loops). "
        f"{grounded} of the {len(cells_3m)} cells get no verdict. Compared regardless, the cells "
        f"that would match the paper ({', '.join(matched) or 'none'}) are its 0.0% for the "
        f"silent baseline, matched by agents that have learned nothing."
    )
)

# %% [markdown]
# ### Why nothing is learned at that length: the learner
#
# Chapter 2 traced this to the learner rather than to the length: scoring a time-out as the
# end of the task, and decaying the learning rate over the run, are each enough to hold the
# no-communication agent near the random level on this grid. Its $2 \times 2$ study
# (`timelimits`: no-comm, $10 \times 10$, rolling updates, the same length) is committed; the cell
# with both corrections is the learner of every rolling row of Table 5 below.

# %% tags=["remove-input"]
CORRECTIONS = {
    (False, "linear"): "neither (the paper's reading)",
    (True, "linear"): "time-outs bootstrapped only",
    (False, "constant"): "constant lr only",
    (True, "constant"): "both (Table 5's learner)",
}
tl_runs = load_results(root, "timelimits")
learner_of = {
    r.run_id: CORRECTIONS[
        tuple(dict(r.spec.settings)[k] for k in ("bootstrap_truncation", "lr_schedule"))
    ]
    for r in tl_runs
}
tl = evaluations_frame(tl_runs).assign(learner=lambda f: f["run_id"].map(learner_of))
tl_table = (
    tl[tl["ablate"] == "none"]
    .pivot_table(index="learner", columns="mode", values="success_rate", aggfunc="mean")
    .reindex(list(CORRECTIONS.values()))
)
tl_table["seeds"] = tl[tl["mode"] == "greedy"].groupby("learner")["seed"].nunique()
display(pct(tl_table, ["greedy", "sampled"]))
fixed_nc, paper_reading = (
    tl_table.loc[CORRECTIONS[(True, "constant")]],
    tl_table.loc[CORRECTIONS[(False, "linear")]],
)
display(
    Markdown(
        f"With both corrections the no-communication agent succeeds in **{fixed_nc['sampled']:.1%}** "
        f"of episodes with sampled actions and {fixed_nc['greedy']:.1%} with greedy ones after "
        f"{SHORT_STEPS / M:g}M steps; with neither it stays at {paper_reading['sampled']:.1%} / "
        f"{paper_reading['greedy']:.1%}, beside the random policy's {random_level[s10]:.1%}. The "
        f"zeros at {SHORT_STEPS / M:g}M steps say more about how time-outs and the learning "
        f"rate were handled than about "
        f"what the agents can learn."
    )
)

# %% [markdown]
# ### One other learning rate, for the paper's learner
#
# The episode scheme starts at $\text{lr}_0 = 3 \times 10^{-3}$ (Chapter 2), not the paper's
# $10^{-3}$ (Table 7). The registry's `tuning` experiment (`experiments.TUNING_LRS`) trains each
# model once more with the paper's rate, on $10 \times 10$, seed 0, for the same length; beside it
# stands `table5_3M`'s own seed 0. One seed per value can show a large difference, not a small
# one.

# %% tags=["remove-input"]
base = [
    r
    for r in results_3m
    if r.spec.seed == 0 and r.spec.setting == s10 and r.spec.scheme in TUNING_LRS
]
t = in_model_order(
    pd.DataFrame(
        [
            {
                "scheme": r.spec.scheme,
                "model": NAMES[r.spec.model],
                "lr_0": f"{r.spec.lr or SCHEME_SETTINGS[r.spec.scheme]['lr']:g}",
                "greedy": r.success("greedy"),
                "sampled": r.success("sampled"),
            }
            for r in load_results(root, "tuning") + base
        ]
    )
)
display(pct(t, ["greedy", "sampled"], digits=2).set_index(["scheme", "model", "lr_0"]))
display(
    Markdown(
        f"All {len(t)} runs end between {t['sampled'].min():.1%} and {t['sampled'].max():.1%} "
        f"sampled success (the random policy: {random_level[s10]:.1%}) and at most "
        f"{t['greedy'].max():.2%} greedy: neither learning rate takes any model off the random "
        f"level in {SHORT_STEPS / M:g}M steps, so this search cannot prefer one."
    )
)

# %% [markdown]
# ## 4. Choosing the length by evidence
#
# A curve that stops rising says either that training was too short for this learner or that
# the model has learned what it can; and a curve that never left the random level says
# nothing at all. So Table 5 is trained again with the corrected learner (the rolling scheme)
# for a length `Budget.table5_env_steps` fixed in advance, and every run's curve is labelled by
# the rule of `plancomm.judgement`:
#
# > **Key equations.** With $\bar{s}(u)$ the training success (sampled actions, episodes
# > finished) over the tenth of the run ending at fraction $u$, $s_{rand}$ the random policy's
# > success and $s_{max} = 1$ the oracle's, a run has *taken off* when
# > $\bar{s}(1) \ge s_{rand} + \kappa\,(s_{max} - s_{rand})$ with $\kappa$ =
# > `TAKEOFF_SHARE`, and has *converged* when, moreover,
# > $|\bar{s}(1) - \bar{s}(0.8)| < \epsilon$ and $\bar{s}(1) - \bar{s}(0.6) < 2\epsilon$ with
# > $\epsilon$ = `results.PLATEAU_TOLERANCE`.
# >
# > **Pseudocode.**
# > ```
# > def curve_label(curve, s_rand, s_max):
# >     s06, s08, s1 = success over the tenths ending at 60%, 80%, 100% of the run
# >     if s1 < s_rand + TAKEOFF_SHARE * (s_max - s_rand):
# >         return "not taken off"
# >     if abs(s1 - s08) < eps and s1 - s06 < 2 * eps:
# >         return "converged"
# >     return "not converged"                    # still rising (or falling)
# > cell: "converged" if every seed is; "not taken off" if none took off; else "not converged"
# > ```
# >
# > **Quick facts.** `judgement.curve_label` per run, `judgement.cell_label` per cell. A
# > curve flat at the random level is *not taken off*, never *converged*. The length is long
# > enough when the best model of every row has converged.
#
# The experiment `table5` has six rows, each with `Budget.seeds` seeds per model: the paper's
# two cells (from scratch, goal order shuffled); the paper's learner (`episode` scheme) on
# $10 \times 10$ at the same length, to separate "more steps" from "the corrected learner"; a
# curriculum, where each $15 \times 15$ run starts from the same model and seed's
# $10 \times 10$ weights (`RunSpec.warm_start`); the forced variant of Chapter 8, where goal
# $i$ belongs to agent $i$ and each agent sees only its teammate's goal, so that only a message
# can say where to go; and the goal order fixed (no-comm and Intention Communication), where
# "agent $i$ takes goal $i$" solves the assignment without a word.


# %% tags=["hide-input"]
def table5_row(setting: str, scheme: str = "rolling", shuffle: bool = True, warm: bool = False):
    """The registry's Table 5 row with these settings (``warm``: a curriculum row)."""
    return next(
        r
        for r in TABLE5_ROWS
        if (r.setting, r.scheme, r.shuffle, r.source is not None)
        == (setting, scheme, shuffle, warm)
    )


ROW_PARTS = {  # Table 5's rows in the order the tables show them: grid and variant
    table5_row(s10): ("10 x 10", "from scratch"),
    table5_row(s15): ("15 x 15", "from scratch"),
    table5_row(s10, "episode"): ("10 x 10", "the paper's learner"),
    table5_row(s15, warm=True): ("15 x 15", "curriculum from 10 x 10"),
    table5_row(FORCED): ("10 x 10", "forced communication"),
    table5_row(s10, shuffle=False): ("10 x 10", "goal order fixed"),
}
ROW_LABELS = {row: f"{grid}, {what}" for row, (grid, what) in ROW_PARTS.items()}  # short labels
ROW_VARIANT = {ROW_LABELS[row]: what for row, (_, what) in ROW_PARTS.items()}
assert set(ROW_LABELS) == set(TABLE5_ROWS), "the chapter's rows must be the registry's"
ROW_ORDER = list(ROW_LABELS.values())
ROW_KEY = {label: row for row, label in ROW_LABELS.items()}
ROW_SETTING = {label: row.setting for row, label in ROW_LABELS.items()}
ROW_GRID = {label: (s if s in TABLE5_SETTINGS else None) for label, s in ROW_SETTING.items()}
SCRATCH = {s10: ROW_ORDER[0], s15: ROW_ORDER[1]}  # the paper's cells, by grid
FORCED_ROW = ROW_LABELS[table5_row(FORCED)]
random_level[FORCED] = random_reference(GridConfig(**SETTINGS[FORCED]), RANDOM_EPISODES)[
    "success_rate"
]


def row_of(result) -> str:
    """The label of a Table 5 run's row."""
    return ROW_LABELS[table5_row_of(result.spec)]


by_cell = {
    (ROW_LABELS[row], m): list(c.runs)
    for (row, m), c in table5_cells(results, paper_budget).items()
}
CELLS = [(row, m) for row in ROW_ORDER for m in TABLE5_MODELS if (row, m) in by_cell]

# %% [markdown]
# The measurement: each committed run's learning curve, and its label.

# %%
curves = curves_frame(root, results)  # one row per update of every run
curves["row"] = curves["run_id"].map({r.run_id: row_of(r) for r in results})
label = {
    run_id: judgement.curve_label(curve, random_level[ROW_SETTING[curve["row"].iloc[0]]], 1.0)
    for run_id, curve in curves.groupby("run_id")
}
cell_label = {
    cell: judgement.cell_label([label[r.run_id] for r in runs]) for cell, runs in by_cell.items()
}

# %% tags=["hide-input"]
per_run = binned_curves(curves, bins=60, by=("model", "row"))
per_run = in_model_order(per_run.assign(model=per_run["model"].map(NAMES)))
LEVELS[FORCED] = {"random policy": random_level[FORCED]}  # no scripted team for this task
SHORT_LINE = f"{SHORT_STEPS / M:g}M steps (table5_3M: this book's length, not the paper's)"
plots.plot_training_curves(
    per_run,
    panel="row",
    levels={row: LEVELS[ROW_SETTING[row]] for row in ROW_ORDER},
    lengths={SHORT_LINE: SHORT_STEPS},
    panel_order=ROW_ORDER,
)
plt.show()

# %% [markdown]
# **Figure 3.** Training success rate against environment steps of the committed Table 5
# runs, one panel per row, one colour per model: mean over the seeds with a bootstrap 95% band
# (each run's curve averaged in bins of environment steps). Horizontal lines: the random
# policy's level on the panel's grid and the scripted no-communication team's (the forced task
# has none); the vertical line marks the length of the `table5_3M` runs (Section 3: a length
# this book chose; the paper states none). The curves end at Table 5's length.

# %% tags=["remove-input"]
label_table = pd.DataFrame(
    [
        {
            "row": row,
            "model": NAMES[m],
            "final sampled success": mean_success(runs, "sampled"),
            "seeds": ", ".join(
                f"{sum(label[r.run_id] == k for r in runs)} {k}"
                for k in judgement.PLATEAU_LABELS
                if any(label[r.run_id] == k for r in runs)
            ),
            "cell": cell_label[(row, m)],
        }
        for (row, m), runs in ((c, by_cell[c]) for c in CELLS)
    ]
).set_index(["row", "model"])
display(pct(label_table, ["final sampled success"]))
best = {
    row: max(
        (c for c in CELLS if c[0] == row),
        key=lambda c: label_table.loc[(row, NAMES[c[1]]), "final sampled success"],
    )
    for row in ROW_ORDER
}
long_enough = all(cell_label[c] == judgement.CONVERGED for c in best.values())
unconverged = [
    f"{SHORT[m]} ({row})" for row, m in CELLS if cell_label[(row, m)] == judgement.NOT_CONVERGED
]
grounded_rows = [
    row
    for row in ROW_ORDER
    if all(cell_label[c] == judgement.NOT_TAKEN_OFF for c in CELLS if c[0] == row)
]
display(
    Markdown(
        f"With $\\epsilon$ = {100 * PLATEAU_TOLERANCE:.0f} points and windows of "
        f"{PLATEAU_WINDOW:.0%} of the run, {TABLE5_STEPS / M:g}M steps are "
        f"**{'long enough' if long_enough else 'not long enough'}**. The best model of each row "
        f"(the highest final sampled success) is: "
        + "; ".join(
            f'"{row}": {SHORT[m]}, *{cell_label[(row, m)]}*' for row, (_, m) in best.items()
        )
        + f". Cells *not converged*: {len(unconverged)} of {len(CELLS)} "
        f"({', '.join(unconverged) or 'none'}). Rows where no model took off: "
        + (", ".join(f'"{row}"' for row in grounded_rows) or "none")
        + "."
    )
)

# %% [markdown]
# The curves also say how fast each model learns: per cell, the environment steps at which a
# run's binned training success first reaches 50% and 90%, the median over the seeds that reach
# it, and how many do.

# %% tags=["remove-input"]
reach = {}
for level in (0.5, 0.9):
    hit = per_run[per_run["success_rate"] >= level].groupby("run_id")["env_steps"].min()
    reach[level] = (
        per_run.groupby("run_id")[["row", "model"]].first().assign(steps=hit).reset_index()
    )
speed = pd.DataFrame(
    {
        f"steps to {level:.0%}": frame.groupby(["row", "model"])["steps"].agg(
            lambda s: (
                "never"
                if s.isna().all()
                else f"{s.median() / M:.2f}M ({s.notna().sum()} of {len(s)})"
            )
        )
        for level, frame in reach.items()
    }
)
display(speed.reindex([(row, NAMES[m]) for row, m in CELLS]))

# %% [markdown]
# ## 5. Table 5 at that length
#
# One table per evaluation, one row per Table 5 row, one column group per model: the mean over
# seeds of the evaluation success with its Student-t 95% CI over seeds; beside it the paper's
# number for the row's grid and the verdict (`judgement.success_verdict`, as in Section 3; the
# forced variant is a task the paper did not report). A cell whose label is *not converged*
# says so.

# %% tags=["hide-input"]
report_rows = {mode: table_rows(results, mode, random_level) for mode in TABLE_MODES}
report_extras = {mode: extra_rows(results, mode) for mode in TABLE_MODES}


def cell_row(row: str, model: str, mode: str = "greedy") -> dict:
    """The report row of one Table 5 cell's success, evaluated in ``mode``."""
    key = ROW_KEY[row]
    match = dict(
        table="5", setting=key.setting, model=model, scheme=key.scheme, metric="success_rate"
    )
    if key.paper_grid:
        return find_row(report_rows[mode], **match)
    return find_row(report_extras[mode], **match, condition=key.condition, evaluation=mode)


# every cell's verdict as the tables print it (``judgement.cell_verdict``), per evaluation
verdicts = {
    (row, m, mode): judgement.cell_verdict(
        cell_row(row, m, mode),
        PAPER.get((ROW_GRID[row], m)),
        cell_row(row, m, "sampled"),
        random_level[ROW_SETTING[row]],
        cell_label[(row, m)],
    )
    for row, m in by_cell
    for mode in TABLE_MODES
}


def table5_frame(mode: str) -> pd.DataFrame:
    """Table 5 at Table 5's length, evaluated in ``mode``."""
    out = {}
    for m in TABLE5_MODELS:
        for row in ROW_ORDER:
            inside, p = (row, m) in by_cell, PAPER.get((ROW_GRID[row], m))
            out[(NAMES[m], "ours", row)] = ci_text(cell_row(row, m, mode)) if inside else "-"
            out[(NAMES[m], "paper", row)] = f"{p:.1%}" if inside and p is not None else "-"
            out[(NAMES[m], "verdict", row)] = verdicts[(row, m, mode)] if inside else "-"
    frame = pd.Series(out).unstack([0, 1]).reindex(ROW_ORDER)
    return frame.rename_axis("row").reindex(
        columns=pd.MultiIndex.from_tuples(list(dict.fromkeys(k[:2] for k in out)))
    )


# %% [markdown]
# One cell judged in the open: the paper's 99.9% for Intention Communication on $10 \times 10$,
# against our runs from scratch. Every entry of the tables below is this call.

# %%
ours = cell_row(SCRATCH[s10], "ic")  # greedy: mean, Student-t CI over seeds
ours_sampled = cell_row(SCRATCH[s10], "ic", "sampled")  # for the take-off rule
print(f"ours {ci_text(ours)}; the paper {PAPER[(s10, 'ic')]:.1%}")
judgement.success_verdict(
    PAPER[(s10, "ic")], ours["ci_low"], ours["ci_high"], ours_sampled["mean"], random_level[s10]
)

# %% tags=["remove-input"]
print(f"greedy evaluation, {TABLE5_STEPS:,} environment steps per run")
display(table5_frame("greedy"))
print("sampled evaluation (each action drawn from the policy, as in training)")
display(table5_frame("sampled"))

# %% tags=["hide-input"]
HUE = {
    ROW_ORDER[0]: "from scratch",
    ROW_ORDER[1]: "from scratch",
    ROW_ORDER[2]: "the paper's learner",
    ROW_ORDER[3]: "curriculum from 10 x 10",
    ROW_ORDER[5]: "goal order fixed",
}
dots = pd.DataFrame(
    [
        {
            "setting": ROW_GRID[row_of(r)],
            "model": NAMES[r.spec.model],
            "training": f"{TABLE5_STEPS / M:g}M, {HUE[row_of(r)]}",
            "success_rate": r.success("greedy"),
        }
        for r in results
        if row_of(r) in HUE
    ]
    + [
        {
            "setting": r.spec.setting,
            "model": NAMES[r.spec.model],
            "training": f"{SHORT_STEPS / M:g}M, the paper's learner",
            "success_rate": r.success("greedy"),
        }
        for r in results_3m
    ]
)
hue_rank = {h: i for i, h in enumerate(dict.fromkeys(dots["training"]))}
dots = dots.assign(
    _grid=dots["setting"].map(TABLE5_SETTINGS.index), _hue=dots["training"].map(hue_rank)
)
dots = dots.sort_values(["_hue", "_grid"])
paper_df = pd.DataFrame(
    [
        {"setting": n.setting, "model": NAMES[n.model], "success_rate": n.value}
        for n in paper.TABLE_5
    ]
)
plots.plot_table5_against_paper(dots, paper_df, LEVELS, MODEL_ORDER)
plt.show()

# %% [markdown]
# **Figure 4.** Table 5 beside the paper: the paper's success rates (grey bars) and ours, one
# dot per seed (greedy evaluation), coloured by how the run was trained, on the
# $10 \times 10$ (left) and $15 \times 15$ (right) grids, with the random policy's level and the
# scripted no-communication team's. The forced variant is left out: the paper reports no number
# for it.

# %% [markdown]
# ## 6. Do the messages matter?
#
# A talking team that succeeds may succeed without its messages. Two ablations ask whether the
# receiver uses them: `shuffle` replaces every received message by the message sent at the
# same step in *another* episode (the channel keeps its statistics but loses everything about
# this episode), and `zero` by the all-zero message. Each is evaluated with sampled actions and
# with greedy actions and sampled messages (`greedy-actions`: a greedy message is constant). A
# seed "formed a protocol" when the shuffle costs it at least `report.PROTOCOL_DROP` of sampled
# success. Silence is a possible answer only if the measurement could have found the opposite:
# the forced row is that check, since there a team whose messages carried nothing could not
# succeed.

# %%
talk_runs = [r for r in results if talks(r.spec.model)]
ev_talk = evaluations_frame(talk_runs)  # one row per run x (mode, ablation)
ev_talk["row"] = ev_talk["run_id"].map({r.run_id: row_of(r) for r in talk_runs})
plain = ev_talk[ev_talk["ablate"] == "none"].set_index(["run_id", "mode"])["success_rate"]
effect = ev_talk[ev_talk["ablate"] != "none"].copy()
before = plain.loc[list(zip(effect["run_id"], effect["mode"], strict=True))].to_numpy()
effect["change (points)"] = 100 * (effect["success_rate"].to_numpy() - before)
effect["ablation"] = effect["mode"] + ", " + effect["ablate"]


# %% tags=["remove-input"]
def formed(row: str, model: str) -> list[bool]:
    """Per seed of a cell, whether it formed a protocol (``report.extra_rows``)."""
    key = ROW_KEY[row]
    found = find_row(
        report_extras["greedy"],
        table="5",
        setting=key.setting,
        model=model,
        scheme=key.scheme,
        metric="formed_protocol",
        condition=key.condition,
    )
    return [bool(v) for v in found["per_seed"]]


talk_cells = [c for c in CELLS if talks(c[1])]
heard = effect.pivot_table(
    index=["row", "model"], columns="ablation", values="change (points)", aggfunc="mean"
)
heard = heard.reindex(talk_cells).map(lambda v: f"{round(v, 1) + 0.0:+.1f}")
heard["formed a protocol"] = [f"{sum(formed(*c))} of {len(formed(*c))}" for c in talk_cells]
heard.index = pd.MultiIndex.from_tuples(
    [(row, NAMES[m]) for row, m in talk_cells], names=["row", "model"]
)
print("mean change in success (points) under each ablation")
display(heard)

# %% tags=["hide-input"]
TICKS = dict(
    zip(
        ROW_ORDER,
        [
            "10 x 10 scratch",
            "15 x 15 scratch",
            "10 x 10 paper's learner",
            "15 x 15 curriculum",
            "10 x 10 forced",
            "10 x 10 order fixed",
        ],
        strict=True,
    )
)
shown = effect.assign(
    _m=effect["model"].map(plots.MODEL_ORDER.index),
    _row=effect["row"].map(ROW_ORDER.index),
    row=effect["row"].map(TICKS),
    model=effect["model"].map(NAMES),
).sort_values(["_m", "_row", "ablation", "seed"])
plots.plot_ablation_effects(shown, threshold=-100 * PROTOCOL_DROP)
plt.show()

# %% [markdown]
# **Figure 5.** What the message ablations cost each talking model, per Table 5 row: the
# success with the received messages shuffled across episodes or zeroed, minus the success
# without ablation, in points, under greedy actions with sampled messages and under sampled
# actions; one dot per seed, diamonds the mean with a bootstrap 95% interval over the seeds.
# The dashed line is the formed-protocol threshold `report.PROTOCOL_DROP`, which applies to the
# sampled, shuffled condition.


# %% tags=["remove-input"]
forced = {m: by_cell[(FORCED_ROW, m)] for m in TABLE5_MODELS if (FORCED_ROW, m) in by_cell}
talking = [m for m in forced if talks(m)]
outside = effect[effect["row"] != FORCED_ROW]
free = outside.groupby(["row", "model", "ablation"])["change (points)"].mean()
k_formed = sum(sum(formed(*c)) for c in talk_cells if c[0] != FORCED_ROW)
n_formed = sum(len(formed(*c)) for c in talk_cells if c[0] != FORCED_ROW)
found_forced = [m for m in talking if claims.most_of(formed(FORCED_ROW, m))]
forced_text = (
    "In the forced row, where only a message can tell an agent its goal, sampled success is "
    + ", ".join(f"{mean_success(runs, 'sampled'):.1%} ({SHORT[m]})" for m, runs in forced.items())
    + f" (the random policy: {random_level[FORCED]:.1%}), and "
    + ", ".join(
        f"{sum(formed(FORCED_ROW, m))} of {len(formed(FORCED_ROW, m))} {SHORT[m]} seeds"
        for m in talking
    )
    + " formed a protocol. "
    + (
        "So the shuffle finds a message that matters where one is used "
        f"({' and '.join(SHORT[m] for m in found_forced)})."
        if found_forced
        else f"Within {TABLE5_STEPS / M:g}M steps no talking model learned to talk even where it must, so "
        "this row cannot show that the ablations would detect a message that matters; Chapter 8's "
        "positive controls (a scripted announcer, and a channel that passes the receiver's gradient "
        "to the sender) show that they do."
    )
)
display(
    Markdown(
        f"Outside the forced row the mean change an ablation makes ranges from "
        f"{free.min():+.1f} to {free.max():+.1f} points, and {k_formed} of {n_formed} "
        f"talking seeds formed a protocol (a loss of {100 * PROTOCOL_DROP:.0f} points or more of "
        f"sampled success when the messages are shuffled). " + forced_text
    )
)

# %% [markdown]
# ## 7. Wall-clock
#
# Each run trains in one process with one torch thread on the CPU, two runs side by side
# (`--jobs 2`), so a run's time includes sharing the machine with its neighbour. Intention
# Communication evaluates the policy head $H + 1$ times and the attention once per agent and
# step, so its steps cost more.

# %% tags=["remove-input"]
wall = pd.DataFrame(
    [
        {
            "row": row_of(r)
            if r in results
            else f"{SHORT_STEPS / M:g}M, the paper's learner, {grid_label(r.spec.setting, 'x')}",
            "model": NAMES[r.spec.model],
            "train wall per run (min)": r.train_wall_s / 60,
            "env steps per second": r.env_steps / r.train_wall_s,
            "run_wall_s": r.wall_s,
        }
        for r in results + results_3m
    ]
)
wall = wall.assign(
    _row=wall["row"].map(lambda row: ROW_ORDER.index(row) if row in ROW_ORDER else len(ROW_ORDER)),
    _m=wall["model"].map(MODEL_ORDER.index),
).sort_values(["_row", "row", "_m"])
per_cell = wall.groupby(["row", "model"], sort=False)[
    ["train wall per run (min)", "env steps per second"]
].mean()
display(per_cell.round(1))
per_model = (
    wall[wall["row"].isin(ROW_ORDER)]
    .groupby("model")["env steps per second"]
    .mean()
    .reindex(MODEL_ORDER)
)
display(
    Markdown(
        f"Mean environment steps per second over the {len(results)} runs of Table 5's length: "
        + ", ".join(f"{m} {v:,.0f}" for m, v in per_model.items())
        + f"; one {TABLE5_STEPS / M:g}M-step run takes "
        + ", ".join(f"{TABLE5_STEPS / v / 60:.0f} min ({m})" for m, v in per_model.items())
        + f". All {len(wall)} committed runs of this chapter took {wall['run_wall_s'].sum() / 3600:.1f} h "
        f"of single-thread time, evaluations included."
    )
)

# %% [markdown]
# ## What we found


# %% tags=["remove-input"]
# the paper's number under every other row compared with it (curriculum, fixed order, the
# paper's learner at both lengths), and where it stands (``judgement.status``)
others = {
    (m, s): {
        f"{ROW_VARIANT[row]} at {TABLE5_STEPS / M:g}M steps": verdicts[(row, m, "greedy")]
        for row in ROW_ORDER
        if ROW_GRID[row] == s and row != SCRATCH[s] and (row, m) in by_cell
    }
    | {f"the paper's learner at {SHORT_STEPS / M:g}M steps": verdicts_3m[(s, m)]}
    for s in TABLE5_SETTINGS
    for m in TABLE5_MODELS
}
standing = {
    key: judgement.status(verdicts[(SCRATCH[key[1]], key[0], "greedy")], found)
    for key, found in others.items()
}


def standing_text(model: str, setting: str) -> str:
    """Where the paper's number stands, with our greedy success beside it."""
    ours = cell_row(SCRATCH[setting], model)["mean"]
    return f"*{standing[(model, setting)]}* (ours {ours:.1%} greedy)"


def to_90(model: str, setting: str) -> float:
    """Median steps to 90% training success of a paper cell's runs (NaN: none reached it)."""
    frame = reach[0.9]
    return float(
        frame[(frame["row"] == SCRATCH[setting]) & (frame["model"] == NAMES[model])][
            "steps"
        ].median()
    )


efficiency = {s: {m: to_90(m, s) for m in TABLE5_MODELS} for s in TABLE5_SETTINGS}
reproduced = [
    (s, m)
    for s in TABLE5_SETTINGS
    for m in TABLE5_MODELS
    if judgement.row_verdict(
        cell_row(SCRATCH[s], m), PAPER[(s, m)], cell_row(SCRATCH[s], m, "sampled"), random_level[s]
    )
    == "reproduced"
]
bullets = [
    f"- **The task.** A scripted team that never communicates solves {ref(s10, 'scripted_nocomm'):.1%} "
    f"and {ref(s15, 'scripted_nocomm'):.1%} of the episodes; perfect communication saves "
    f"{saved[s10]:.1f} and {saved[s15]:.1f} steps per episode.",
    f"- **At {SHORT_STEPS / M:g}M steps (a length this book chose) with the paper's learner** "
    f"every model, talking or not, is "
    f"within {100 * gap_3m:.1f} points of the random policy ({grounded} of {len(cells_3m)} cells get "
    f"no verdict); Chapter 2's corrections alone take no-comm to {fixed_nc['sampled']:.1%} sampled "
    f"success at the same length.",
    *(
        f"- **{SHORT[m][0].upper() + SHORT[m][1:]}** (the paper: {PAPER[(s10, m)]:.1%} and "
        f"{PAPER[(s15, m)]:.1%}), from scratch at {TABLE5_STEPS / M:g}M steps: "
        f"{standing_text(m, s10)} on $10 \\times 10$, {standing_text(m, s15)} on $15 \\times 15$."
        for m in TABLE5_MODELS
    ),
    f"- **Speed and messages.** That Intention Communication learns fastest is "
    f"*{judgement.sample_efficiency_verdict(efficiency, 'ic')}*: median steps to 90% training "
    f"success from scratch, "
    + "; ".join(
        f"{grid_label(s, 'x')} "
        + ", ".join(
            f"{SHORT[m]} {v / M:.1f}M" if not np.isnan(v) else f"{SHORT[m]} never"
            for m, v in e.items()
        )
        for s, e in efficiency.items()
    )
    + f". {k_formed} of {n_formed} talking seeds outside the forced row formed a protocol.",
]
display(Markdown("\n".join(bullets)))
display(
    Markdown(
        f"**So what.** Of the paper's {len(PAPER)} Table 5 numbers, {len(reproduced)} are "
        f"reproduced from scratch at {TABLE5_STEPS / M:g}M steps: on this task silence is enough, "
        f"and what decides a cell is the learner and how long it trains, not the message."
    )
)

# %% [markdown]
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** Section 1 says that what a channel can buy on this
# task is a few steps. Put a number on it: with the reward of Chapter 1 (each step costs 0.01,
# each step on a shared goal 0.10 more, success pays 1.0), how much more return per episode
# does the perfect-comm team collect than the scripted no-comm team, on each grid? Compare it
# with what Table 5's no-communication agent (10 x 10, from scratch, seed 0) leaves on the
# table against the scripted no-comm team, with greedy and with sampled actions.

# %% tags=["solution"]
from plancomm.scripted import ScriptedNoCommPolicy, ScriptedPerfectCommPolicy

g = {}
for setting in TABLE5_SETTINGS:
    teams = {"no-comm": ScriptedNoCommPolicy(seed=0), "perfect-comm": ScriptedPerfectCommPolicy()}
    cfg = GridConfig(**SETTINGS[setting])
    g[setting] = {
        name: play_episodes(policy, cfg, budget.eval_episodes, seed=0).summary()["mean_return"]
        for name, policy in teams.items()
    }
    print(
        f"{setting}: mean return no-comm {g[setting]['no-comm']:.3f}, perfect-comm "
        f"{g[setting]['perfect-comm']:.3f}: a perfect channel adds "
        f"{g[setting]['perfect-comm'] - g[setting]['no-comm']:+.3f}"
    )
learned = table5_cells(results, paper_budget)[(TABLE5_ROWS[0], "nocomm")].runs[0]
for mode in ("greedy", "sampled"):
    e = learned.evaluation(mode)
    print(
        f"Table 5's no-comm agent, {mode}: success {e.success_rate:.1%}, "
        f"{e.avg_steps:.1f} steps, mean return {e.mean_return:+.3f}, "
        f"{e.mean_return - g[s10]['no-comm']:+.3f} against the scripted team"
    )

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Both scripted teams succeed in (almost) every episode, so success pays both the same 1.0
# and the difference is in the costs: $\Delta G = 0.01\,\Delta L + 0.10\,\Delta k$, with
# $\Delta L$ the steps saved (Section 1) and $\Delta k$ the steps on a shared goal saved (the
# scripted no-comm team sometimes steps onto the goal its teammate already holds before it
# sees it there). The code prints the sum: a few hundredths of return per episode, the whole
# value of a perfect channel here. The learned agent leaves several times more on the table:
# with greedy actions each failure is an episode of 200 steps at $-0.01$, about $-2$, against
# a return near $+0.85$ for a quick success; with sampled actions it almost never fails but
# takes more steps than the scripted team to finish. What the learner has not learned of the
# search is worth far more than any message.
#
# </details>

# %% [markdown]
# **Exercise 2 (greedy against sampled).** Table 5's agents succeed more often with sampled
# actions than with greedy ones (Section 5). A greedy policy is the more confident one; why
# does it fail more? Load Table 5's no-communication agent (10 x 10, from scratch, seed 0) with
# `plancomm.runio.load_run`, play `budget.agent_eval_episodes` episodes greedy and as many
# sampled (`play_episodes(..., record=("positions",))`), and look at how the failures end: how
# many cells each agent visits in the last 50 steps of a failed episode, and whether both
# agents stand on the same goal.

# %% tags=["solution"]
from plancomm.runio import load_run

ex_agent, ex_cfg = load_run(root / learned.run_id)
for greedy in (True, False):
    tr = play_episodes(
        ex_agent, ex_cfg, budget.agent_eval_episodes, seed=1, greedy=greedy, record=("positions",)
    )
    failed = ~tr.success
    last = tr.dense("positions")[failed, -50:]  # (failures, 50, agent, (row, col))
    cells = np.array([[len({tuple(p) for p in ep[:, a]}) for a in (0, 1)] for ep in last])
    on = (last[:, -1, :, None, :] == tr.goals[failed][:, None, :, :]).all(-1)
    how = (
        f"in the {int(failed.sum())} that fail, {(cells <= 2).mean():.0%} of the agents visit at "
        f"most 2 cells in the last 50 steps, and {(on[:, 0] & on[:, 1]).any(-1).mean():.0%} of "
        f"the failures end with both agents on one goal"
        if failed.any()
        else "none fails"
    )
    mode = "greedy" if greedy else "sampled"
    print(f"{mode} actions: {tr.success_rate:.1%} of {len(failed)} episodes succeed; {how}.")

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Greedy failures are mostly loops, not collisions. The agent sees only its $5 \times 5$
# window and the last four frames, and a greedy policy maps the same input to the same action
# every time. Where no goal is in view, the argmax action can walk the agent into a wall and
# keep it there, or step it back and forth between two cells; the frame stack then repeats,
# and so does the action, until the 200 steps run out. Sampling leaves such a loop by chance
# within a few steps, which is why the sampled agent almost always finishes. The printout
# shows the share of failed greedy agents confined to one or two cells over their last 50
# steps, and almost no failure with both agents on one goal: the agents do not fight over a
# goal, they stop searching. The paper's 0.0% for its baseline, below the random policy's
# level, is what greedy evaluation of a policy that has not learned the search looks like;
# Section 3's greedy scores below the random level are the same effect.
#
# </details>

# %% [markdown]
# **Exercise 3 (what a verdict says).** At the length of Section 3 the no-communication cells get
# no verdict, yet their greedy success matches the paper's 0.0% on both grids, and
# `judgement.verdict` alone would call them *reproduced*. Would such a match support the
# paper's reading, that the task needs communication? Answer from three numbers this chapter
# computes.

# %% tags=["solution"]
print(t3.xs(NAMES["nocomm"], level="model"))
print(
    "judgement.verdict alone:",
    {s: judgement.row_verdict(row_3m(s, "nocomm"), PAPER[(s, "nocomm")]) for s in TABLE5_SETTINGS},
)
print("scripted no-comm:", {s: f"{ref(s, 'scripted_nocomm'):.1%}" for s in TABLE5_SETTINGS})
print(
    "Table 5, from scratch:", {s: ci_text(cell_row(SCRATCH[s], "nocomm")) for s in TABLE5_SETTINGS}
)

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# No. The verdict compares success rates, and a success rate near zero is what any learner
# that has not left the random level scores under greedy evaluation: the LDC and Intention
# Communication runs of `table5_3M` score as little, and would be *not reproduced* only because the
# paper's numbers for them are high; that is why cells that never took off get no verdict.
# The three numbers: the scripted no-comm team's success (the task can be solved without a
# word), the `table5_3M` no-comm cell's sampled success beside the random policy's (the learner has
# learned nothing, so its near-zero greedy score says nothing about communication), and the
# success of Table 5's no-comm agent trained from scratch with the corrected learner for
# Table 5's length (the same agent without any channel learns the task). A *reproduced*
# verdict is a statement about two numbers agreeing, not about the reason the paper gives for
# its number.
#
# </details>
