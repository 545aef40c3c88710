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
# # Chapter 0. Preface: Communicating Plans, Not Percepts, reproduced
#
# This book reproduces, chapter by chapter, the paper *Communicating Plans, Not Percepts:
# Scalable Multi-Agent Coordination with Embodied World Models* by Brennen A. Hill, Mant Koh En
# Wei and Thangavel Jishnuanandh ([Hill et al. 2025](references.md), NeurIPS 2025 workshops).
# The paper asks a question that every designer of cooperative agents meets sooner or later:
#
# > A central question in Multi-Agent Reinforcement Learning (MARL) is whether to engineer
# > communication protocols or learn them end-to-end.
#
# It answers with a small, controlled experiment: two agents on a grid must occupy two distinct
# goals, and they may talk. We rebuild that experiment from the text of the paper: the
# environment, the three kinds of agent, the trainer and every table. Each chapter quotes the
# paper next to the code that implements it, in the style of the Annotated Transformer
# ([Rush 2018](references.md)), runs the code, and compares what comes out with what the paper
# reports. Where the paper is ambiguous we say so, choose a reading, and name it.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# - state the paper's claim and the evidence it offers for it (its Table 5);
# - name the three agents and say what passes between them;
# - run any chapter at a budget, and tell its live numbers from the committed results it reads;
# - read the book's answer to Table 5 against a random policy and a scripted team.

# %% tags=["remove-input"]
from IPython.display import Markdown, display

from plancomm import book

display(Markdown(book.chapter_times("00_preface")))

# %% tags=["hide-input"]
import dataclasses
import json
import re

import jupytext
import numpy as np
import pandas as pd
import torch

from plancomm import claims, paper, plots
from plancomm.budgets import BUDGETS, get_budget
from plancomm.cli import main as plancomm_cli
from plancomm.env import GridConfig
from plancomm.experiments import SETTINGS, TABLE5_ROWS
from plancomm.names import MODELS
from plancomm.report import PROTOCOL_DROP, random_levels, table5_cells
from plancomm.results import evaluations_frame, load_results, paper_results_dir
from plancomm.rollout import play_episodes
from plancomm.runspec import grid_label
from plancomm.scripted import RandomPolicy

torch.set_num_threads(1)
plots.set_style()

budget = get_budget()
print(f"this run uses the {budget.name!r} budget: {budget.summary}")

# %% [markdown]
# ## What the paper claims
#
# > Our experiments reveal that while emergent communication is viable in simple settings, the
# > engineered, world model-based approach shows superior performance, sample efficiency, and
# > scalability as complexity increases.
#
# The evidence for "scalability" is Table 5 of the paper: success rates in partially observable
# grids of side 10 and 15, with a vision range of 2 cells and a 200-step limit, for an agent that
# does not communicate, for learned one-bit messages (LDC) and for Intention Communication. All
# numbers the book quotes from the paper live in one module, `plancomm.paper`, so that no
# chapter retypes them:

# %%
t5 = paper.table5()  # {(setting, model): success rate}
table5 = pd.DataFrame(
    [
        {"setting": grid_label(setting, "x"), "model": paper.MODEL_NAMES[m], "success_rate": rate}
        for (setting, m), rate in t5.items()
    ]
)
model_order = [paper.MODEL_NAMES[m] for m in plots.MODEL_ORDER]
table5["model"] = pd.Categorical(table5["model"], categories=model_order, ordered=True)
table5.pivot(index="model", columns="setting", values="success_rate").map("{:.1%}".format)

# %% tags=["hide-input"]
fig = plots.plot_success_bars(
    table5,
    xlabel="grid (partially observable, vision range 2)",
    ylabel="success rate reported in the paper",
    title="The paper's Table 5",
)

# %% [markdown]
# **Figure 1.** The paper's headline result (its Table 5), drawn from `plancomm.paper.table5()`:
# success rates of the three agents on partially observable $10 \times 10$ and $15 \times 15$
# grids. These are the paper's numbers, not ours; Chapter 6 measures ours and puts them next
# to these bars.
#
# Two smaller claims come first. In the fully observable $6 \times 6$ grid, LDC's messages
# carry information: the receiver's action distribution depends on the bit it receives (Tables
# 1 and 2) and replacing every message by 0 costs a little success (Table 3); under partial
# observability the gap grows (Table 4). And in the appendix, LDC converges only with the
# smallest message space (Table 6):

# %%
ablations = paper.numbers("3") + paper.numbers("4")
display(pd.DataFrame([dataclasses.asdict(n) for n in ablations]).drop(columns=["note"]))
converged = [k for k, ok in paper.TABLE_6_CONVERGED.items() if ok]
print(
    f"Table 6: {len(converged)} of {len(paper.TABLE_6_CONVERGED)} message configurations "
    "converged to more than 1% success: "
    + ", ".join(f"range 0-{k - 1} with {m} token(s)" for k, m in converged)
)

# %% [markdown]
# ## The three agents
#
# The paper trains all three the same way, with advantage actor-critic (A2C), and all three read
# the same observation: the last four frames of what they see. The agents differ only in what
# passes between them.
#
# **The baseline without communication.** Each agent maps its stacked observations to an action
# through a small multilayer perceptron, and nothing else. Under partial observability an agent
# that cannot see a goal must search for it, and cannot know which goal its teammate is heading
# for. It is the control: whatever the other agents achieve beyond it is due to their messages.
# (Chapter 2.)
#
# **Learned Direct Communication (LDC).** The emergent protocol. Each policy outputs an action
# *and* a message, and conditions on the message its teammate sent one step earlier:
#
# > $\pi_{\theta_i}(a_t^{(i)}, m_t^{(i)} | o_t^{(i)}, m_{t-1}^{(j)})$ ... We keep the message
# > space minimal to facilitate learning: a single binary value, $m_t^{(i)} \in \{0, 1\}$.
#
# Nothing says what a 0 or a 1 means; the meaning must emerge from the team reward alone.
# (Chapters 3 and 4.)
#
# **Intention Communication.** The engineered protocol. Each agent carries a small learned world
# model, the *Imagined Trajectory Generation Module* (ITGM), which rolls the agent's own policy
# forward for $H$ imagined steps through a learned latent transition. The *Message Generation
# Network* (MGN) summarises that imagined plan with self-attention and emits a message of
# $N_{comp}$ discrete symbols. The agent tells its teammate not what it sees but what it is about
# to do:
#
# > An agent first generates an internal mental simulation of its future trajectory, and then
# > compresses this plan into a message for its teammate.
#
# (Chapter 5, and the scaling experiment of Chapter 6.) The paper's Table 7 fixes the sizes; the
# [notation](notation.md) page gives every symbol the book uses:

# %%
pd.Series(paper.HYPERPARAMETERS, name="value").rename_axis("hyperparameter").to_frame()

# %% [markdown]
# ## How the book is organised
#
# The chapters follow the paper's order, and two go beyond it. Each quotes the section it
# implements, builds or calls the code, runs an experiment at the chosen budget, compares the
# result with the paper's number, and ends with what it found and exercises. Reusable code lives
# in the `plancomm` package (the environment in `plancomm.env`, figures in `plancomm.plots`, the
# paper's numbers in `plancomm.paper`), so the notebooks stay short and every piece of logic is
# tested once; its trainers aim at the readability of single-file implementations
# ([Huang et al. 2022](references.md)). The roadmap reads each chapter's title and exercises
# from its source:

# %% tags=["hide-input"]
REPRODUCES = {  # what part of the paper each chapter reproduces
    "00": "Abstract, Table 5",
    "01": "Section 3, Figure 1",
    "02": "Section 3.3, Table 5 (baseline)",
    "03": "Section 4, Tables 1-4",
    "04": "Appendix, Table 6",
    "05": "Section 5",
    "06": "Section 6, Table 5",
    "07": "all tables",
    "08": "beyond the paper: a task where silence fails",
    "09": "beyond the paper: the title claim, on a forced and an intention task as the grid grows",
}
roadmap = pd.DataFrame(
    [
        {
            "chapter": path.name[:2],
            "title": re.sub(r"^Chapter \d+\. ", "", book.chapter_title(nb := jupytext.read(path))),
            "reproduces": REPRODUCES[path.name[:2]],
            "exercises": sum(
                "**Exercise" in c.source for c in nb.cells if c.cell_type == "markdown"
            ),
        }
        for path in book.chapters()
    ]
).set_index("chapter")
with pd.option_context("display.max_colwidth", None):
    display(roadmap)

# %% [markdown]
# ## How to run it
#
# Everything runs on a CPU. From the root of the repository:
#
# ```bash
# python -m pip install -r environment.txt      # everything, the plancomm package included
# PLANCOMM_BUDGET=quick jupyter lab             # then open book/00_preface.ipynb
# ```
#
# The committed notebooks already carry the outputs of a `quick` run, so you can read them
# without running anything. Every chapter reads a **budget** with `get_budget()`, from the
# environment variable `PLANCOMM_BUDGET` (default `quick`). The budget decides how many seeds
# are trained and for how long, how many episodes are evaluated and how long benchmarks run:

# %%
pd.DataFrame([dataclasses.asdict(b) for b in BUDGETS.values()]).set_index("name")

# %% [markdown]
# `smoke` exists so that the tests can execute every notebook quickly; its numbers are not meant
# to be read. `quick` is the classroom setting: a few minutes per chapter. Its live runs show the
# machinery at work and, where minutes are enough, an effect; the paper's comparisons need far
# longer training, and those findings come from the committed `paper`-budget results under
# `data/results/paper`, which every chapter reads. Each chapter says which of its numbers are
# live and which are committed.
#
# The command line calls the same functions the notebooks call:
#
# ```bash
# python -m plancomm book --budget quick     # re-execute every chapter into its .ipynb
# python -m plancomm book --only 00,01       # ... or only some chapters
# python -m plancomm book --student DIR      # the student edition, solutions removed
# python -m pytest                           # the unit tests, plus every notebook at smoke
# python -m plancomm demo                    # play one episode and print it as text
# ```
#
# Each chapter is a pair of files: `book/NN_name.py` (the source, in jupytext's percent format,
# which diffs and reviews well) and `book/NN_name.ipynb` (the same chapter with its outputs).
# Here is `demo` on a $6 \times 6$ grid, called from Python instead of the shell:

# %%
status = plancomm_cli(["demo", "--grid-size", "6", "--vision-range", "none", "--episodes", "64"])
print("exit status:", status)

# %% [markdown]
# ## Teaching from the book
#
# The [teacher's kit](README.md) holds the course plan, sized from each chapter's measured
# reading and running time, with discussion questions and answers for every chapter and the
# pitfalls of teaching this material. Each chapter opens with its objectives and its times, and
# ends with exercises whose solutions fold under a *Solution* marker (the student edition
# removes them). Students need Python with NumPy and pandas, enough PyTorch to read a module and
# a training step, and the basics of reinforcement learning (returns, policy gradients, a
# critic) ([Zhang et al. 2023](references.md) covers all three); and the paper itself, which is
# short.
#
# A first question to carry through the book is how much of a result is the idea and how much
# is the setup: the reward, the observation, the learner, the budget
# ([Henderson et al. 2018](references.md)). It takes one cell to ask it: a policy that moves at
# random, on the same $10 \times 10$ grid with vision 2, against the paper's trained baseline.

# %%
random_episodes = max(budget.eval_episodes, 8192)  # cheap, and a level of a few percent
random_stats = play_episodes(
    RandomPolicy(seed=0), GridConfig(grid_size=10, vision_range=2), random_episodes, seed=0
)
print(
    f"random actions, 10x10, vision 2: {random_stats.success_rate:.2%} success over "
    f"{random_episodes:,} episodes; the paper's trained no-communication baseline: "
    f"{t5[('10x10 PO vision 2', 'nocomm')]:.1%}"
)

# %% [markdown]
# Why a policy trained to succeed could end up below chance, and whether ours does, is the
# question Chapter 2 answers.
#
# ## Our Table 5
#
# The committed `paper`-budget results, every row of Table 5: the paper's cells (trained from
# scratch, goal order shuffled, the corrected learner of Chapter 2), the variant where a message
# is the only way to learn the goal (forced communication), a curriculum, the goal order fixed,
# and the paper's literal learner, greedy success averaged over the seeds, with the paper's
# numbers beside them (Chapter 6 gives the details).

# %% tags=["remove-input"]
root, paper_budget = paper_results_dir(), BUDGETS["paper"]
cells = table5_cells(load_results(root, "table5"), paper_budget)  # (row, model) -> cell


rows = []
for row in TABLE5_ROWS:
    if row.is_paper_cell:
        grid = grid_label(row.setting)
        rows.append(
            {"row": f"{grid}: reported by the paper"}
            | {paper.MODEL_NAMES[m]: f"{t5[(row.setting, m)]:.1%}" for m in MODELS}
        )
    rows.append(
        {"row": row.name}
        | {
            paper.MODEL_NAMES[m]: f"{cells[(row, m)].mean_success():.1%}"
            if m in row.models
            else "–"
            for m in MODELS
        }
    )
print(
    f"greedy success at {paper_budget.table5_env_steps:,} environment steps per run, "
    f"{paper_budget.seeds} seeds per cell"
)
with pd.option_context("display.max_colwidth", None):
    display(pd.DataFrame(rows).set_index("row"))

# %% [markdown]
# ## What we found

# %% tags=["remove-input"]
SHORT = {"nocomm": "no-comm", "ldc": "LDC", "ic": "Intention Comm."}
paper_rows = [row for row in TABLE5_ROWS if row.is_paper_cell]
grid10, forced = (
    paper_rows[0],
    next(r for r in TABLE5_ROWS if SETTINGS[r.setting].get("forced_communication")),
)
scripted = json.loads((root / "summary.json").read_text())["references"][grid10.setting]
literal = evaluations_frame(load_results(root, "table5_3M"))
literal = literal[literal["ablate"] == "none"].groupby(["mode", "model", "setting"])
literal_rate = literal["success_rate"].mean()
timelimits = load_results(root, "timelimits")
tl = evaluations_frame(timelimits)
settings = {r.run_id: dict(r.spec.settings) for r in timelimits}
tl["learner"] = tl["run_id"].map(
    {i: (s["bootstrap_truncation"], s["lr_schedule"]) for i, s in settings.items()}
)
tl = tl[(tl["mode"] == "sampled") & (tl["ablate"] == "none")]
tl_rate = tl.groupby("learner")["success_rate"].mean()
paper_reading, corrected = tl_rate[(False, "linear")], tl_rate[(True, "constant")]
literal_steps = load_results(root, "table5_3M")[0].spec.env_steps


def points(gap: float) -> str:
    """A difference of two rates in percentage points, signed (no negative zero)."""
    return f"{round(100 * gap, 1) + 0.0:+.1f} points"


def versus(row) -> str:
    """'no-comm 97.0% (paper 0.0%), ...' for one of the paper's cells."""
    return ", ".join(
        f"{SHORT[m]} {cells[(row, m)].mean_success():.1%} (paper {t5[(row.setting, m)]:.1%})"
        for m in MODELS
    )


def grid_math(row) -> str:
    """'10x10 PO vision 2' -> '$10 \\times 10$'."""
    return "$" + grid_label(row.setting, " \\times ") + "$"


def shuffle_gap(cell) -> float:
    """Greedy-action success with another episode's messages minus with the teammate's."""
    return cell.mean_success("greedy-actions", "shuffle") - cell.mean_success("greedy-actions")


def formed(cell) -> int:
    """How many seeds formed a protocol (``claims.formed``: another episode's messages cost
    their sampled success PROTOCOL_DROP or more)."""
    gaps = claims.paired_gaps(cell.success("sampled", "shuffle"), cell.success("sampled"))
    return sum(claims.formed(gaps, PROTOCOL_DROP))


levels = random_levels(json.loads((root / "summary.json").read_text())["references"])
converged = {
    row: sum(cells[(row, m)].seeds_converged(levels[row.setting]) for m in MODELS)
    for row in paper_rows
}
n_runs = {row: sum(len(cells[(row, m)].runs) for m in MODELS) for row in paper_rows}
bullets = [
    f"- **The floor.** On $10 \\times 10$ with vision 2, random actions succeed in "
    f"{random_stats.success_rate:.1%} of episodes and a scripted team that never talks in "
    f"{scripted['scripted_nocomm']['success_rate']:.1%} of "
    f"{scripted['scripted_nocomm']['episodes']:,}, where the paper's trained baseline reports "
    f"{t5[(grid10.setting, 'nocomm')]:.1%} (Chapters 1 and 6).",
    f"- **The paper's learner.** Updated at the end of each episode for "
    f"{literal_steps:,} steps, every model ends on both grids with sampled "
    f"success between {literal_rate['sampled'].min():.1%} and {literal_rate['sampled'].max():.1%}"
    f" and greedy success of at most {literal_rate['greedy'].max():.1%}, where the paper reports "
    f"up to {max(t5.values()):.1%} (Chapter 6).",
    *[
        f"- **The corrected learner, {grid_math(r)}**, at Table 5's "
        f"{paper_budget.table5_env_steps:,} steps: greedy success {versus(r)}; {converged[r]} of "
        f"{n_runs[r]} runs had converged by the end (Chapter 6 labels every run)."
        for r in paper_rows
    ],
    "- **The messages.** On $10 \\times 10$, another episode's messages change greedy-action "
    "success by "
    + " and ".join(f"{points(shuffle_gap(cells[(grid10, m)]))} ({SHORT[m]})" for m in ("ldc", "ic"))
    + "; on the forced task, where a message is the only way to learn the goal, "
    + " and ".join(
        f"{formed(cells[(forced, m)])} of {len(cells[(forced, m)].runs)} {SHORT[m]} seeds"
        for m in ("ldc", "ic")
    )
    + f" lose {100 * PROTOCOL_DROP:.0f} points or more of sampled success with them "
    "(Chapters 5, 6 and 8).",
    f"- **The correction alone.** Bootstrapping time-outs and holding the learning rate "
    f"constant takes the no-communication agent on $10 \\times 10$ from {paper_reading:.1%} "
    f"to {corrected:.1%} sampled success in {timelimits[0].spec.env_steps:,} "
    "steps (Chapter 2).",
    "",
    f"**So what.** The same silent agent moves by {points(corrected - paper_reading)} when only "
    f"its learner changes, against the paper's "
    f"{points(t5[(grid10.setting, 'ic')] - t5[(grid10.setting, 'nocomm')])} between Intention "
    "Communication and no communication on $10 \\times 10$: the book therefore compares models "
    "under one learner, always beside the random floor and a scripted team.",
]
display(Markdown("\n".join(bullets)))

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Using `plancomm.paper` and the random policy above, how many points from the
# random policy's success is the paper's no-communication agent on $10 \times 10$ (Figure 1)?
# How many episodes must an evaluation play for a success rate of a few percent to have a
# standard error of half a point?

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The gap is the paper's rate minus the random rate, in points (the code prints it). A success
# rate $p$ over $n$ episodes has standard error $\sqrt{p(1-p)/n}$; for it to be half a point,
# $n = p(1-p) / 0.005^2$, which the code computes for the random rate, with the budget's
# evaluation episodes beside it.
#
# </details>

# %% tags=["solution"]
p = random_stats.success_rate
print(f"paper's baseline minus random: {points(t5[('10x10 PO vision 2', 'nocomm')] - p)}")
print(f"episodes for a standard error of 0.5 points at p = {p:.2%}: {p * (1 - p) / 0.005**2:,.0f}")
print(f"this budget evaluates {budget.eval_episodes:,} episodes per setting")

# %% [markdown]
# **Exercise 2.** The paper's Table 3 reports LDC's success with messages and with every message
# set to 0 on the fully observable $6 \times 6$ grid (the table above). Give the difference in
# points. Is it
# evidence that the messages carry information? What would you need to know to decide?

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The code reads both numbers from `plancomm.paper` and prints the difference. Whether it is
# evidence depends on its uncertainty: the paper states neither the number of evaluation
# episodes nor of seeds. The code also prints the standard error of one rate over an assumed
# thousand episodes, which is as large as the gap itself; and with one seed, seed-to-seed
# variation is not even measured. One also needs a positive control: an ablation that is known
# to hurt a team that does use its messages, so that "no change" means something (Chapters 3
# and 8).
#
# </details>

# %% tags=["solution"]
t3 = {(n.metric, n.condition): n.value for n in paper.TABLE_3}
with_m, without = t3[("success_rate", "messages")], t3[("success_rate", "ablated (0)")]
print(f"Table 3: {with_m:.1%} with messages, {without:.1%} ablated: {points(with_m - without)}")
se = np.sqrt(with_m * (1 - with_m) / 1000)
print(f"standard error of one rate over 1,000 episodes: {100 * se:.1f} points")
