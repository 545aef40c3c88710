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
# # Communicating Plans, Not Percepts: a reproduction book
#
# ## Preface
#
# This book reproduces, chapter by chapter, the paper *Communicating Plans, Not Percepts:
# Scalable Multi-Agent Coordination with Embodied World Models* by Brennen A. Hill, Mant Koh En
# Wei and Thangavel Jishnuanandh (NeurIPS 2025 workshops). The paper asks a question that
# every designer of cooperative agents meets sooner or later:
#
# > A central question in Multi-Agent Reinforcement Learning (MARL) is whether to engineer
# > communication protocols or learn them end-to-end.
#
# It answers it with a small, carefully controlled experiment: two agents on a grid must
# occupy two distinct goals, and they may talk. We rebuild that experiment from the text of
# the paper: the environment, the three kinds of agent, the trainer and every table. Each
# chapter is a notebook that quotes the paper next to the code implementing it, runs the code,
# and compares what comes out with what the paper reports. Where the paper is ambiguous we say
# so, choose a reading, and name it.
#
# This preface says what the paper claims, introduces its three agents, explains how the book
# is organised and how to run it, and suggests how to teach from it.

# %%
import dataclasses
import json
import re

import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display

from plancomm import paper, plots
from plancomm.book import chapters
from plancomm.budgets import BUDGETS, get_budget
from plancomm.cli import main as plancomm_cli
from plancomm.env import GridConfig
from plancomm.experiments import TABLE5_ROWS, TABLE5_SETTINGS
from plancomm.names import MODELS
from plancomm.report import PROTOCOL_DROP, table5_cells
from plancomm.results import evaluations_frame, load_results, paper_results_dir
from plancomm.rollout import play_episodes
from plancomm.scripted import RandomPolicy

torch.set_num_threads(1)
plots.set_style()

budget = get_budget()
print(f"this run uses the {budget.name!r} budget: {budget.summary}")

# %% [markdown]
# ## What the paper claims
#
# The abstract states the result in one sentence:
#
# > Our experiments reveal that while emergent communication is viable in simple settings, the
# > engineered, world model-based approach shows superior performance, sample efficiency, and
# > scalability as complexity increases.
#
# The evidence for "scalability" is Table 5 of the paper: success rates in partially observable
# grids of side 10 and 15, with a vision range of 2 cells and a 200-step limit, for an agent that
# does not communicate, for learned one-bit messages (LDC) and for Intention Communication. All
# numbers the book quotes from the paper live in one module, `plancomm.paper`, so that no
# chapter retypes them. Here is Table 5 as data, and as a picture.

# %%
MODEL_ORDER = [paper.MODEL_NAMES[m] for m in plots.MODEL_ORDER]  # the book's one model order
table5 = pd.DataFrame(
    [
        {
            "setting": setting.split(" ")[0],
            "model": paper.MODEL_NAMES[model],
            "success_rate": rate,
        }
        for (setting, model), rate in paper.table5().items()
    ]
)
# an ordered category, so that every figure shows (and colours) the models in the book's order
table5["model"] = pd.Categorical(table5["model"], categories=MODEL_ORDER, ordered=True)
table5.pivot(index="model", columns="setting", values="success_rate").map("{:.1%}".format)

# %%
fig = plots.plot_success_bars(
    table5,
    xlabel="grid (partially observable, vision range 2)",
    ylabel="success rate reported in the paper",
    title="The paper's Table 5",
)

# %% [markdown]
# **Figure 1.** The paper's headline result (its Table 5), drawn from `plancomm.paper.table5()`:
# success rates of the three agents on partially observable $10 \times 10$ and $15 \times 15$
# grids. These are the paper's numbers, not ours yet; Chapter 6 measures our own and puts them
# next to these bars. Intention Communication stays near the top as the grid grows, the
# one-bit protocol falls, and the agent without messages never succeeds.

# %%
t5 = paper.table5()
for grid in ("10x10", "15x15"):
    setting = f"{grid} PO vision 2"
    print(
        f"{grid}: no communication {t5[(setting, 'nocomm')]:.1%}, "
        f"LDC {t5[(setting, 'ldc')]:.1%}, Intention Communication {t5[(setting, 'ic')]:.1%}"
    )

# %% [markdown]
# Two smaller claims come before it. In the fully observable $6 \times 6$ grid, LDC's messages
# carry information: the receiver's action distribution depends on the bit it receives (Tables
# 1 and 2) and replacing every message by 0 costs a little success (Table 3); under partial
# observability the gap grows (Table 4). And in the appendix, LDC converges only with the
# smallest message space (Table 6). The ablation numbers, from the same module:

# %%
pd.DataFrame([dataclasses.asdict(n) for n in paper.numbers("3") + paper.numbers("4")]).drop(
    columns=["note"]
)

# %%
converged = [k for k, ok in paper.TABLE_6_CONVERGED.items() if ok]
print(
    f"Table 6: {len(converged)} of {len(paper.TABLE_6_CONVERGED)} message configurations "
    f"converged to more than 1% success: "
    + ", ".join(f"range 0-{k - 1} with {m} token(s)" for k, m in converged)
)
print("Where the paper disagrees with itself:", paper.TABLE_6_NOTES)

# %% [markdown]
# ## The three agents
#
# The paper trains all three the same way, with advantage actor-critic (A2C) updated at the end
# of every episode, and all three read the same observation: the last four frames of what they
# see. The book trains each of them under two update schemes, the paper's end-of-episode
# updates and a rolling A2C, with the same settings for every model (Chapter 2). The agents
# differ only in what passes between them.
#
# **The baseline without communication.** Each agent maps its stacked observations to an action
# through a small multilayer perceptron (sizes in the table below), and nothing else. Under partial
# observability an agent that cannot see a goal must search for it, and it cannot know which
# goal its teammate is heading for. The paper reports that it "fails to learn a successful
# policy".
# It is the control: whatever the other agents achieve beyond it is due to their messages.
# (Chapter 2.)
#
# **Learned Direct Communication (LDC).** The emergent protocol. Each policy outputs an action
# *and* a message, and conditions on the message its teammate sent one step earlier:
#
# > $\pi_{\theta_i}(a_t^{(i)}, m_t^{(i)} | o_t^{(i)}, m_{t-1}^{(j)})$ ... We keep the message
# > space minimal to facilitate learning: a single binary value, $m_t^{(i)} \in \{0, 1\}$.
#
# Nothing says what a 0 or a 1 means; the meaning must emerge from the team reward alone. The
# hope is a convention such as "0: I am taking the first goal". (Chapters 3 and 4.)
#
# **Intention Communication.** The engineered protocol. Each agent carries a small learned world
# model, the *Imagined Trajectory Generation Module* (ITGM): from a latent encoding of its
# observation and the last message it received, it rolls its own policy forward for a few
# imagined steps through a learned latent transition. The *Message Generation Network* (MGN)
# then summarises that imagined plan with self-attention and emits a message of several discrete
# symbols. The agent tells its teammate not what it sees but what it is about to do:
#
# > An agent first generates an internal mental simulation of its future trajectory, and then
# > compresses this plan into a message for its teammate.
#
# (Chapter 5, which also measures whether the imagined plan forecasts anything and what the
# messages carry, and the scaling experiment in Chapter 6.) The paper's hyperparameters (its
# Table 7) fix the sizes:

# %%
pd.Series(paper.HYPERPARAMETERS, name="value").rename_axis("hyperparameter").to_frame()

# %% [markdown]
# ## How the book is organised
#
# The chapters follow the paper's order, and one goes beyond it. Each quotes the section it
# implements, builds or calls the code, runs an experiment at the chosen budget, compares the
# result with the paper's number, and (all but this preface and the report of Chapter 7) ends
# with exercises. Reusable code lives in the `plancomm` package (the environment in
# `plancomm.env`, figures in `plancomm.plots`, the paper's numbers in `plancomm.paper`), so
# the notebooks stay short and every piece of logic is tested once. The roadmap below reads
# each chapter's title from its source, is checked against the chapter files of this
# checkout, and counts each chapter's exercises.

# %%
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
}
written = {path.name[:2]: path for path in chapters()}
assert sorted(written) == sorted(REPRODUCES), (
    f"the roadmap lists {sorted(REPRODUCES)}, the checkout has {sorted(written)}"
)


def title(path) -> str:
    """A chapter's title: the first '# ' heading of its source."""
    heading = next(line for line in path.read_text().splitlines() if line.startswith("# # "))
    return re.sub(r"^Chapter \d+\. ", "", heading[4:])


roadmap = pd.DataFrame(
    [
        {
            "chapter": number,
            "title": "Preface" if number == "00" else title(written[number]),
            "reproduces": REPRODUCES[number],
            "file": written[number].name,
            "exercises": len(re.findall(r"\*\*Exercise \d", written[number].read_text())),
        }
        for number in sorted(written)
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
# without running anything. Every chapter reads a **budget** with `get_budget()`, which looks
# at the environment variable `PLANCOMM_BUDGET` (default `quick`). The budget decides how many
# seeds are trained and for how many environment steps, how many episodes are evaluated, how
# long animations are and how long benchmarks run. There are three:

# %%
pd.DataFrame([dataclasses.asdict(b) for b in BUDGETS.values()]).set_index("name")

# %% [markdown]
# `smoke` exists so that the tests can execute every notebook quickly; its numbers are not
# meant to be read. `quick` is the classroom setting: a few minutes per chapter. Its live runs
# show the machinery at work and, where minutes are enough (the corrected learner on the
# no-communication baseline, the scripted teams, the message measures), an effect; most of
# the paper's comparisons need far longer training, and those findings come from the
# committed `paper`-budget results under `data/results/paper`, which every chapter reads.
# Each chapter says which of its numbers are live and which are committed. `paper` is the
# full reproduction at the paper's settings.
#
# The command line does the rest; it calls the same functions the notebooks call:
#
# ```bash
# python -m plancomm book --budget quick     # re-execute every chapter into its .ipynb
# python -m plancomm book --only 00,01       # ... or only some chapters
# python -m pytest                           # the unit tests, plus every notebook at smoke
# python -m plancomm bench                   # environment throughput (steps per second)
# python -m plancomm demo                    # play one episode and print it as text
# ```
#
# Each chapter is a pair of files: `book/NN_name.py` (the source, in jupytext's percent format,
# which diffs and reviews well) and `book/NN_name.ipynb` (the same chapter with its outputs).
# Edit either in Jupyter and jupytext keeps the other in sync. Here is what `demo` prints for
# a $6 \times 6$ grid, called from Python instead of the shell:

# %%
status = plancomm_cli(
    ["demo", "--grid-size", "6", "--vision-range", "none", "--episodes", str(budget.eval_episodes)]
)
print("exit status:", status)

# %% [markdown]
# ## How to teach from it
#
# The book was written to be taught from. A course of five sessions of about 90 minutes each
# could run like this:
#
# | Session | Chapters | Topic | In class |
# |---|---|---|---|
# | 1 | 00, 01 | Dec-POMDPs; the environment; floor and ceiling | Run Chapter 1 live; Exercises 1-3 |
# | 2 | 02 | Actor-critic, the two update schemes, time-outs and the learning-rate schedule, the baseline | Train the baseline at `quick` under both schemes; why does one learn and the other not? |
# | 3 | 03, 04 | Emergent communication; reading a protocol; ablations | Compare conditional tables with the paper's |
# | 4 | 05 | World models: the ITGM and the MGN, equation by equation | Trace one forward pass by hand |
# | 5 | 06, 07, 08 | Scaling; what a reproduction can and cannot show; a task where silence fails | Discuss the report; plan a follow-up experiment |
#
# **Exercises.** Each chapter from 01 on, except the report of Chapter 7, ends with exercises
# (the roadmap counts them). Each has a solution folded under a "Solution" marker; ask students
# to commit to an answer before they unfold it. The exercises are of three kinds: a small
# computation by hand checked in code, a measurement that tests an explanation, and a short
# piece of code (a policy, an ablation) whose result has to be explained.
#
# **What students need.** Python with NumPy and pandas; enough PyTorch to read a module and a
# training step; the basics of reinforcement learning (returns, policy gradients, the idea of a
# baseline or critic); and the paper itself, which is short. A laptop is enough: the `quick`
# budget keeps every chapter within minutes on a CPU. The `paper` budget is for homework or an
# overnight run, and the results it produces are what the reproduction report compares with
# the paper.
#
# **A suggestion for discussion.** The paper's argument is that structure (a world model, a
# plan) beats emergence when coordination gets hard. A reproduction lets students ask how much
# of a result is the idea and how much is the setup: the reward, the observation encoding, the
# budget. Chapter 1 gives a first example, which takes one line to check: a policy that moves
# at random, on the same $10 \times 10$ grid with vision 2, against the paper's trained
# baseline.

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
# Why a policy trained to succeed could end up below chance, and whether ours does, is a good
# question to carry into Chapter 2.
#
# ## What we found
#
# The book's answer to the paper, computed from the committed `paper`-budget results under
# `data/results/paper` (the chapters named in it show where each number comes from) and from
# the random policy just played. First our Table 5, every row of it: the paper's cells (trained
# from scratch, goal order shuffled, the rolling scheme with the corrected learner of Chapter
# 2), the variant where a message is the only way to learn the goal (forced communication), a
# curriculum, the goal order fixed, and the paper's literal learner (the episode scheme), all
# at Table 5's length of the paper budget, greedy success averaged over the committed seeds,
# with the paper's numbers beside them. A cell with fewer seeds than the budget's says how
# many it has, and how many of them had not flattened by the end of training (the plateau
# check recorded with every run, Chapter 6); a cell with none is not trained yet.

# %%
root = paper_results_dir()
paper_budget = BUDGETS["paper"]
T5_COMMAND = (
    "python -m plancomm reproduce --budget paper --only table5 --jobs 2 --out data/results/paper"
)
t5_cells = table5_cells(load_results(root, "table5"), paper_budget)  # (row, model) -> cell


def grid_words(setting: str) -> str:
    """'10x10 PO vision 2 forced' -> '10 x 10'."""
    return setting.split(" ")[0].replace("x", " x ")


def grid_math(setting: str) -> str:
    """'10x10 PO vision 2' -> '$10 \\times 10$'."""
    return "$" + setting.split(" ")[0].replace("x", " \\times ") + "$"


def success(runs: list[dict], condition: str = "greedy/none") -> float:
    """Mean success of ``runs`` under one evaluation condition."""
    return float(np.mean([r["evaluations"][condition]["success_rate"] for r in runs]))


def seeds(n: int) -> str:
    """'1 seed', '2 seeds'."""
    return f"{n} seed" + ("" if n == 1 else "s")


def points(gap: float) -> str:
    """A difference of two rates in percentage points, signed (no negative zero)."""
    return f"{round(100 * gap, 1) + 0.0:+.1f} points"


def cell_text(cell, condition: str = "greedy/none") -> str:
    """A cell's mean success, with its number of seeds when not all are committed and the
    number of seeds whose learning curve had not flattened (``result["plateau"]``)."""
    if not cell.runs:
        return "not trained yet"
    notes = [] if cell.complete else [f"{len(cell.runs)} of {len(cell.planned)} seeds"]
    if cell.seeds_flattened < len(cell.runs):
        notes.append(f"{len(cell.runs) - cell.seeds_flattened} not flattened")
    return f"{success(list(cell.runs), condition):.1%}" + (
        f" ({'; '.join(notes)})" if notes else ""
    )


t5_paper = paper.table5()
t5_rows = []
for row in TABLE5_ROWS:
    if row.is_paper_cell:
        t5_rows.append(
            {
                "row": f"{grid_words(row.setting)}: reported by the paper",
                **{paper.MODEL_NAMES[m]: f"{t5_paper[(row.setting, m)]:.1%}" for m in MODELS},
            }
        )
    t5_rows.append(
        {
            "row": row.name,
            **{
                paper.MODEL_NAMES[m]: cell_text(t5_cells[(row, m)]) if m in row.models else "–"
                for m in MODELS
            },
        }
    )
ours_t5 = pd.DataFrame(t5_rows).set_index("row")
print(
    f"Table 5 at {paper_budget.table5_env_steps:,} environment steps per run, "
    f"{paper_budget.seeds} seeds per cell at the paper budget; greedy success:"
)
with pd.option_context("display.max_colwidth", None):
    display(ours_t5)
missing = int((ours_t5 == "not trained yet").to_numpy().sum())
if missing:
    print(f"{missing} cells are not trained yet: `{T5_COMMAND}` trains them (resumably)")

# %%
summary_path = root / "summary.json"
scripted = (
    json.loads(summary_path.read_text()).get("references", {}) if summary_path.is_file() else {}
)
SHORT = {"nocomm": "no-comm", "ldc": "LDC", "ic": "Intention Communication"}
GRID10 = TABLE5_SETTINGS[0]
paper_rows = {row.setting: row for row in TABLE5_ROWS if row.is_paper_cell}
forced_row = next(row for row in TABLE5_ROWS if row.setting.endswith("forced"))
parts = [
    f"On Table 5's $10 \\times 10$ grid with vision 2, random actions succeed in "
    f"{random_stats.success_rate:.1%} of episodes, "
    f"{'more' if random_stats.success_rate > t5[(GRID10, 'nocomm')] else 'no more'} than the "
    f"paper's trained baseline ({t5[(GRID10, 'nocomm')]:.1%})"
]
if GRID10 in scripted:
    silent_team = scripted[GRID10]["scripted_nocomm"]
    parts[-1] += (
        f", and a scripted team that never communicates succeeds in "
        f"{silent_team['success_rate']:.1%} of {silent_team['episodes']:,} episodes "
        f"(Chapters 1 and 6)"
    )
parts[-1] += "."

# Table 5 at the paper budget's earlier length, with the paper's literal learner
short = load_results(root, "table5_3M")
if short:
    short_ev = evaluations_frame(short)
    short_cells = (
        short_ev[short_ev["ablate"] == "none"]
        .groupby(["mode", "model", "setting"])["success_rate"]
        .mean()
    )
    parts.append(
        f"Trained with the paper's literal learner (an update at the end of each episode) for "
        f"{short[0]['spec']['env_steps']:,} environment steps, every model ends on both grids "
        f"with sampled success between {short_cells['sampled'].min():.1%} and "
        f"{short_cells['sampled'].max():.1%} and greedy success of at most "
        f"{short_cells['greedy'].max():.1%}, where the paper reports up to "
        f"{max(t5_paper.values()):.1%} (Chapter 6)."
    )
else:
    parts.append(
        "Table 5 at the paper budget's earlier length with the paper's literal "
        "learner (the `table5_3M` runs) is not committed in this checkout."
    )

# Table 5 at its own length, the corrected learner, the paper's cells
measured = []
for grid, row in paper_rows.items():
    if any(t5_cells[(row, m)].runs for m in MODELS):
        cells = ", ".join(
            f"{SHORT[m]} {cell_text(t5_cells[(row, m)])} against the paper's {t5[(grid, m)]:.1%}"
            for m in MODELS
        )
    else:
        cells = "not trained yet for any model"
    measured.append(f"on {grid_math(grid)} {cells}")
parts.append(
    f"With the corrected learner and {paper_budget.table5_env_steps:,} steps, Table 5's length, "
    f"greedy success is " + "; ".join(measured) + " (Chapter 6)."
)

# Do the talking models use what they hear? The shuffle ablation, and its positive control
heard, control, found = [], [], []
for m in ("ldc", "ic"):
    runs = list(t5_cells[(paper_rows[GRID10], m)].runs)
    if runs:
        gap = success(runs, "greedy-actions/shuffle") - success(runs, "greedy-actions/none")
        heard.append(f"{points(gap)} ({SHORT[m]}, {seeds(len(runs))})")
    runs = list(t5_cells[(forced_row, m)].runs)
    if runs:
        gap = success(runs, "greedy-actions/shuffle") - success(runs, "greedy-actions/none")
        control.append(
            f"{success(runs, 'sampled/none'):.1%} sampled success, "
            f"{points(gap)} under greedy actions with another episode's messages "
            f"({SHORT[m]}, {seeds(len(runs))})"
        )
        formed = [
            r["evaluations"]["sampled/none"]["success_rate"]
            - r["evaluations"]["sampled/shuffle"]["success_rate"]
            >= PROTOCOL_DROP
            for r in runs
        ]  # the shuffle costs a seed PROTOCOL_DROP of sampled success
        if 2 * sum(formed) > len(formed):
            found.append(SHORT[m])
if heard:
    parts.append(
        "On $10 \\times 10$, hearing another episode's messages instead of the teammate's "
        "changes greedy-action success by " + " and ".join(heard) + " (Chapters 5 and 6)."
    )
if control:
    silent_runs = list(t5_cells[(forced_row, "nocomm")].runs)
    silent = (
        f" (without a channel: {success(silent_runs, 'sampled/none'):.1%})" if silent_runs else ""
    )
    parts.append(
        "Where a message is the only way to learn the goal (Table 5's forced-communication "
        "row), the same models reach "
        + "; ".join(control)
        + silent
        + ": "
        + (
            f"most seeds of {' and '.join(found)} lose {PROTOCOL_DROP:.0%} of sampled "
            f"success or more with another episode's messages, so they talk where they must."
            if found
            else f"no model's seeds lose {PROTOCOL_DROP:.0%} of sampled success with another "
            f"episode's messages; with Table 5's discrete channels neither model learns to "
            f"talk even where it must (Chapter 8 shows a channel with which one does)."
        )
    )
else:
    parts.append(
        "Table 5's forced-communication row, where a message is the only way to "
        "learn the goal, so that a team that succeeds must use its messages, is not "
        f"trained yet (`{T5_COMMAND}`)."
    )

timelimits = load_results(root, "timelimits")
if timelimits:
    tl_ev = evaluations_frame(timelimits)
    tl_ev["learner"] = tl_ev["run_id"].map(
        {
            r["run_id"]: tuple(sorted(dict(map(tuple, r["spec"]["settings"])).items()))
            for r in timelimits
        }
    )
    tl_sampled = tl_ev[(tl_ev["mode"] == "sampled")].groupby("learner")["success_rate"].mean()
    paper_reading = (("bootstrap_truncation", False), ("lr_schedule", "linear"))
    corrected = (("bootstrap_truncation", True), ("lr_schedule", "constant"))
    parts.append(
        f"The correction of the learner, in how it scores a time-out and decays its learning "
        f"rate, alone takes the no-communication agent on $10 \\times 10$ from "
        f"{tl_sampled[paper_reading]:.1%} to {tl_sampled[corrected]:.1%} sampled success in "
        f"{timelimits[0]['spec']['env_steps']:,} steps (Chapter 2)."
    )
display(Markdown(" ".join(parts)))
