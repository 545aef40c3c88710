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
# # Chapter 9. Plans versus percepts
#
# The paper's title makes one claim: communicating *plans* scales where communicating
# *percepts* does not. In its words, "the engineered, world model-based approach shows
# superior performance, sample efficiency, and scalability as complexity increases". Chapters
# 06 and 07 found that the paper's own grids cannot test it: with a sound learner every model
# solves them without talking, so there is no message to compare. This chapter builds two
# tasks on which talking is necessary, one where the helpful message is a percept and one
# where it is a plan, makes sure a scripted team that talks does better on each than one that
# does not, and then trains LDC (percepts) and Intention Communication (plans) on both as the
# grid grows, with the same channel, the same bits and the same tuning.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# * say what task makes a message necessary, and why the helpful message on *forced* is a
#   percept and on *intention* a plan;
# * check a task with positive controls before trusting a comparison on it;
# * read a sweep cell by cell (seeds finished, seeds solved, steps to solve, whether its curves
#   took off) and say which cells answer the question and which do not yet;
# * read what a message says with a held-out decoder, beside the guess a silent message allows;
# * tell a cell's result from its learning rate's, with a second rate on the same cells;
# * state a comparison as a difference in points with an interval over seeds, and tell
#   "no difference" from "undecided".

# %% tags=["remove-input"]
import dataclasses
import tempfile
from pathlib import Path

import pandas as pd
import torch
from IPython.display import Markdown, display

from plancomm import book, plans, plans_rates, plans_text, plots
from plancomm.analysis.protocol import channel_measures
from plancomm.budgets import get_budget
from plancomm.config import Config
from plancomm.evaluation import evaluate
from plancomm.experiments import (
    PLANS_BITS,
    PLANS_FORCED,
    PLANS_INTENTION,
    SETTINGS,
    forced_setting,
    intention_deadline,
    intention_setting,
    plans_learning_rates,
    registry,
)
from plancomm.intention_task import IntentAnnouncer, intention_references
from plancomm.results import load_results, paper_results_dir
from plancomm.scripted import GoalCellAnnouncer, random_reference
from plancomm.sweep import run_all

torch.set_num_threads(1)
plots.set_style()
budget = get_budget()
display(Markdown(book.chapter_times("09_plans_versus_percepts")))

# %% [markdown]
# ## 1. Two tasks where talking is necessary
#
# Both tasks are variants of the paper's grid world (chapter 01): two agents, two goals, a
# team reward when each goal holds an agent.
#
# * **Forced** (`forced_communication=True`, fully observable): goal $i$ belongs to agent $i$
#   and each agent sees only its *teammate's* goal. Without a message an agent must guess its
#   own goal; with one, its teammate can tell it. The helpful message is a **percept**: what the
#   speaker sees and the listener does not.
# * **Intention** (`goals_visible=True`, `vision_range=0`): both agents see both goals at any
#   distance but never each other, and either agent may take either goal (their order is
#   shuffled, so "agent $i$ takes goal $i$" is no convention). The team must agree who goes
#   where; the helpful message is a **plan**: which goal I am heading for. It trains with a
#   time limit of $4X$ steps and is judged at a deadline of $X - 1$ steps, where choosing the
#   assignment well decides success most often.
#
# Every talking arm sends the same `PLANS_BITS` bits each step (2 symbols $\times$ 6 tokens),
# discrete in training too (the straight-through channel of chapter 03).

# %%
forced3 = Config(model="ldc", **SETTINGS[forced_setting(3)])
intention4 = Config(model="ldc", **SETTINGS[intention_setting(4)])
at_deadline = dataclasses.replace(intention4, max_cycles=intention_deadline(intention_setting(4)))
print(
    f"{PLANS_BITS} bits a step; forced grids {sorted(PLANS_FORCED)}, intention grids "
    f"{sorted(PLANS_INTENTION)}; intention 4 x 4 judged at {at_deadline.max_cycles} steps"
)

# %% [markdown]
# ## 2. Positive controls: a scripted team that talks must win
#
# A comparison of two ways of talking means something only on a task where talking helps, and
# a measure of what messages carry means something only if it detects a message that carries
# something. So each task gets scripted teams, measured here live:
#
# * on *forced*, the random policy and an announcer that says its teammate's goal cell
#   (`scripted.GoalCellAnnouncer`), with its own messages and with another episode's;
# * on *intention*, a convention team that never talks (agent 0 takes the goal first in reading
#   order), an announcer that says which goal it prefers and by how much
#   (`intention_task.IntentAnnouncer`), the same with another episode's messages, and an oracle
#   that sees everything.

# %%
episodes = budget.eval_episodes
announcer = GoalCellAnnouncer.from_config(forced3)
forced_refs = {
    "random policy": random_reference(forced3.env_config(), episodes)["success_rate"],
    "announcer": evaluate(announcer, forced3, episodes, greedy=True)["success_rate"],
    "announcer, shuffled": evaluate(announcer, forced3, episodes, greedy=True, ablate="shuffle")[
        "success_rate"
    ],
}
intention_refs = intention_references(at_deadline, episodes)
at_deadline6 = dataclasses.replace(
    Config(model="ldc", **SETTINGS[intention_setting(6)]),
    max_cycles=intention_deadline(intention_setting(6)),
)
intention6_refs = intention_references(at_deadline6, episodes)  # the larger grid's control
announcer_channel = channel_measures(announcer, forced3, 500)
announcer_bits = announcer_channel["speaker_bits"]
intent_channel = channel_measures(IntentAnnouncer.from_config(at_deadline), at_deadline, 500)
intent_bits = intent_channel["speaker_bits"]

# %% tags=["remove-input"]
refs = pd.DataFrame(
    [("forced 3 x 3", k, v) for k, v in forced_refs.items()]
    + [
        (f"intention {x} x {x}, at the deadline", k, v["success_rate"])
        for x, table in ((4, intention_refs), (6, intention6_refs))
        for k, v in table.items()
    ],
    columns=["task", "team", "success"],
)
display(refs.assign(success=refs["success"].map("{:.1%}".format)).set_index(["task", "team"]))
gap, gap6 = (
    100 * (t["announcer"]["success_rate"] - t["convention"]["success_rate"])
    for t in (intention_refs, intention6_refs)
)
display(
    Markdown(
        f"On *forced*, the announcer succeeds in {forced_refs['announcer']:.1%} of {episodes:,} "
        f"episodes and in {forced_refs['announcer, shuffled']:.1%} with another episode's messages "
        f"(the random policy: {forced_refs['random policy']:.1%}); each of its messages carries "
        f"{min(announcer_bits):.2f}-{max(announcer_bits):.2f} bits about the teammate's goal, and "
        f"a decoder fitted on other episodes names that goal from them at "
        f"{min(announcer_channel['decoded']):.1%} of steps. On "
        f"*intention*, announcing beats the convention by {gap:+.1f} points at the deadline "
        f"({intention_refs['announcer']['success_rate']:.1%} against "
        f"{intention_refs['convention']['success_rate']:.1%}; the oracle "
        f"{intention_refs['oracle']['success_rate']:.1%}, another episode's messages "
        f"{intention_refs['announcer_shuffled']['success_rate']:.1%}), and its messages carry "
        f"{min(intent_bits):.2f}-{max(intent_bits):.2f} bits about the goal it ends on (the "
        f"decoder names that goal at {min(intent_channel['decoded']):.1%} of steps or more, "
        f"guessing at {max(intent_channel['decoded_majority']):.1%} or less); on 6 x 6 "
        f"(judged at {at_deadline6.max_cycles} steps) the margin is {gap6:+.1f} points "
        f"({intention6_refs['announcer']['success_rate']:.1%} against "
        f"{intention6_refs['convention']['success_rate']:.1%}). Both tasks reward talking, and "
        "the information measure detects a message that carries something."
    )
)

# %% [markdown]
# ## 3. The arms and their tuning
#
# | arm | model | channel | what it sends |
# |---|---|---|---|
# | `nocomm` | no communication | none | nothing (the silent floor) |
# | `ldc` | LDC | straight-through | a learned code of what it sees |
# | `ic` | Intention Communication | straight-through | a code of its imagined trajectory |
# | `ic-h1` | Intention Communication, one-step plan | straight-through | the "no plan" ablation |
# | `ldc-dial`, `ic-dial` | LDC, IC | DIAL with its noise ($\sigma_{ch} = 2$) | the faithful DIAL, on forced 4 x 4 |
#
# Every arm gets the same learning-rate search: rates $\{10^{-3}, 3 \times 10^{-3}\}$, two seeds,
# on the smallest grid of each task, and one rule picks (`judgement.pick_learning_rate`: the
# best greedy success where the task is judged, at the time limit on the forced task and at
# the deadline on the intention task, ties within 2 points broken by fewer steps to 90%). The
# committed search:

# %%
tuning = plans.runs_frame(load_results(paper_results_dir(), "plans_tuning"))
chosen = plans_learning_rates()

# %% tags=["remove-input"]
table = (
    tuning.groupby(["task", "arm", "lr"])
    .agg(greedy=("greedy", "mean"), deadline=("deadline_greedy", "mean"), seeds=("seed", "size"))
    .reset_index()
)
table["chosen"] = [
    chosen.get((t, a)) == lr
    for t, a, lr in zip(table["task"], table["arm"], table["lr"], strict=True)
]
picked = table[table["chosen"] & (table["task"] == "intention")]
display(
    table.assign(
        greedy=table["greedy"].map("{:.1%}".format),
        deadline=table["deadline"].map(lambda v: "–" if v != v else f"{v:.1%}"),
    ).set_index(["task", "arm", "lr"])
)
display(
    Markdown(
        "On the intention task every run reaches "
        f"{tuning[tuning['task'] == 'intention']['greedy'].min():.1%} greedy success or more at "
        "the training time limit, so the rule ranks the rates by success at the deadline, where the task is judged. There "
        "the chosen rates "
        f"give {picked['deadline'].min():.1%}-{picked['deadline'].max():.1%} "
        f"greedy success, against {intention_refs['convention']['success_rate']:.1%} for the "
        "scripted convention that never talks."
    )
)

# %% [markdown]
# ## 4. The smallest cell, live
#
# The runs below are this budget's share of the sweep: one seed of each main arm on forced
# $3 \times 3$, trained by the same runner as the committed runs (`sweep.run_all`, two
# processes), each recording its greedy checks, steps to 90% and what its channel carries.

# %%
live_root = Path(tempfile.mkdtemp(prefix="plans-"))
live_specs = registry(budget, ["plans"])
run_all(live_specs, budget, live_root, jobs=2)
live = plans.runs_frame(load_results(live_root, "plans"))

# %% tags=["remove-input"]
show = [
    "arm",
    "trained_steps",
    "solve_steps",
    "greedy",
    "sampled",
    "greedy_shuffled",
    "speaker_bits",
    "decoded",
]
display(
    live[show]
    .set_index("arm")
    .style.format(
        {
            "trained_steps": "{:,.0f}",
            "solve_steps": lambda v: plans_text.steps_to_solve_text(v),
            "greedy": "{:.1%}",
            "sampled": "{:.1%}",
            "greedy_shuffled": "{:.1%}",
            "speaker_bits": "{:.2f}",
            "decoded": "{:.1%}",
        }
    )
)
best = live.loc[live["greedy"].idxmax()]
display(
    Markdown(
        f"At this budget ({int(live['cap'].max()):,} steps per run) the best arm here is "
        f"`{best['arm']}` with {best['greedy']:.1%} greedy success; another episode's messages "
        f"take it to {best['greedy_shuffled']:.1%}. The committed runs below train each cell for "
        "longer and over five seeds."
    )
)

# %% [markdown]
# ## 5. The sweep, cell by cell
#
# The committed sweep (`data/results/paper/plans`) trains 5 seeds per cell: forced on
# $3 \times 3$ to $6 \times 6$ with time limit $10(X-1)$ and step caps that grow with the grid,
# intention on $4 \times 4$ and $6 \times 6$. A forced run stops at 1.5 times the step at which
# its greedy success first reached 90%, so "steps to solve" is the sample-efficiency measure
# and a run that never solved within its cap is marked so. Regenerate it with
# `python -m plancomm reproduce --budget paper --only plans --jobs 2 --out data/results/paper`.

# %%
records = load_results(paper_results_dir(), "plans")
random_level = plans.random_levels(episodes)  # what each training curve must leave
runs = plans.runs_frame(records, random_level)
cells = plans.cells_frame(runs)

# %% tags=["remove-input"]
view = cells.assign(
    score=[
        f"{m:.1f} [{lo:.1f}, {hi:.1f}]" if n > 1 else f"{m:.1f}"
        for m, lo, hi, n in zip(
            cells["score"], cells["score_low"], cells["score_high"], cells["seeds"], strict=True
        )
    ],
    solved=[f"{s} of {n}" for s, n in zip(cells["solved"], cells["seeds"], strict=True)],
    steps=cells["median_solve_steps"].map(plans_text.steps_to_solve_text),
    decoded=[
        "–" if d != d else f"{d:.0%} ({m:.0%})"
        for d, m in zip(cells["decoded"], cells["decoded_majority"], strict=True)
    ],
)
display(
    view[
        [
            "task",
            "grid",
            "arm",
            "seeds",
            "score",
            "solved",
            "steps",
            "curve",
            "shuffle_drop_points",
            "speaker_bits",
            "decoded",
        ]
    ].set_index(["task", "grid", "arm"])
)
display(
    Markdown(
        f"{int(cells['complete'].sum())} of {len(cells)} cells with runs have all "
        f"{plans.PLANS_SEEDS} seeds. *score*: greedy success in percent (at the deadline on the "
        "intention task), mean over seeds [95% t-interval]; *solved*: seeds that reached 90% "
        "greedy success; *steps*: their median steps to get there; *curve*: the training curves "
        "by `judgement.cell_label` (converged, not converged, or not taken off from the random "
        "policy's level); *shuffle_drop_points*: what "
        "another episode's messages cost; *speaker_bits*: what a message says about what the "
        "listener needs; *decoded*: how often a held-out decoder names it from the message "
        "(guessing the commonest answer in brackets; see below)."
    )
)

# %% tags=["hide-input"]
curves = plans.solve_curves(records)
fig = plots.plot_solve_curves(curves, list(plans.MAIN_ARMS), plans.ARM_NAMES, random_level)

# %% [markdown]
# *Figure 1. Greedy success (500 episodes) checked while each committed run of the main arms
# trained, one panel per task and grid, one line per seed, one colour per model; the dotted line
# is the random policy on that grid.*

# %% [markdown]
# How the cost of solving grows with the grid is the paper's scaling question in one picture:
# each seed's steps to 90% greedy success, per task, with the seeds that never got there
# drawn at their step cap.

# %% tags=["hide-input"]
fig = plots.plot_steps_to_solve(runs, list(plans.MAIN_ARMS), plans.ARM_NAMES)

# %% [markdown]
# *Figure 2. Environment steps each committed seed of the main arms took to reach 90% greedy
# success (500 episodes), against the grid's side, one panel per task, one colour per model;
# the line joins the medians of the seeds that solved, an open marker is a seed that had not
# solved when it reached its step cap (a lower bound, not a result).*

# %% [markdown]
# ### What do the messages say?
#
# Bits say how much a message tells, but the plug-in estimate grows with the alphabet
# (64 messages here) even for messages that tell nothing. A decoder is easier to trust: from
# the message alone, name what the listener needs, the teammate's goal cell on *forced* and
# the goal the speaker ends on on *intention*. For a discrete message the best decoder is a
# lookup table, the label each message came with most often (`regression.probe_lookup`).
# Fitted on some episodes and scored on others, it can only gain over guessing the commonest
# label what the messages really say; the scripted announcer of Section 2 is its positive
# control.
#
# > **Pseudocode (the held-out lookup decoder).**
# > 1. Split the episodes 70 / 30 (whole episodes: steps of one episode are alike).
# > 2. For each message $m$ sent in the 70%: $\mathrm{table}[m]$ = its most common label there.
# > 3. For each step of the 30%: answer $\mathrm{table}[m]$, or the commonest label if $m$ is new.
# > 4. Accuracy = the share of those steps answered right; guessing = the share whose label is
# >    the commonest one.

# %% tags=["hide-input"]
fig = plots.plot_decoding(runs, ["ldc", "ic"], plans.ARM_NAMES)

# %% [markdown]
# *Figure 3. Held-out decoding accuracy of each committed seed's messages (the goal the listener
# needs, from the message alone, on 30% of 500 sampled episodes), against the grid's side, one
# panel per task, one colour per model; the line joins the seeds' means, the grey bar beside
# each group is guessing the commonest answer.*

# %% tags=["remove-input"]
control = (
    sum(announcer_channel["decoded"]) / 2,
    sum(announcer_channel["decoded_majority"]) / 2,
)
display(Markdown(plans_text.decoding_sentence(cells, control)))

# %% [markdown]
# ### The intention task against its scripted teams
#
# On the intention task a team that never talks can still agree by convention, so the scripted
# teams of Section 2 bracket what talking can add: a learned team that talks usefully should
# score above the silent convention, and at best reach the announcer. Each arm's interval over
# seeds is placed between the two (`judgement.reference_band`).

# %% tags=["hide-input"]
scripted = {
    x: {"convention": t["convention"]["success_rate"], "announcer": t["announcer"]["success_rate"]}
    for x, t in ((4, intention_refs), (6, intention6_refs))
}
fig = plots.plot_deadline_scores(runs, list(plans.MAIN_ARMS), plans.ARM_NAMES, scripted)

# %% [markdown]
# *Figure 4. Greedy success at the deadline on the intention task, each committed seed of the
# main arms (dots) with the arm's mean and 95% t-interval (diamond), one panel per grid; the
# lines are the scripted teams of Section 2 on that grid: the convention that never talks and
# the announcer.*

# %% tags=["remove-input"]
display(
    Markdown(
        "\n".join(
            f"* {plans_text.reference_sentence(cells, x, v['convention'], v['announcer'])}"
            for x, v in scripted.items()
        )
    )
)

# %% [markdown]
# ### Is it the learning rate?
#
# Each arm's rate was chosen on the smallest grid of its task, and a rate that suits the
# smallest grid need not suit a larger one. So each straight-through talking arm also trains
# on every larger grid of each task at the rate its search did not choose (5 seeds,
# `reproduce --only plans_rates`), compared with its sweep cell as Section 6 compares the arms:
# the difference in points with Welch's interval, on the score that decides the task.

# %%
rate_records = load_results(paper_results_dir(), "plans_rates")
both_rates = plans.runs_frame([*records, *rate_records], random_level)
rates = plans_rates.rate_check(both_rates)

# %% tags=["remove-input"]
display(Markdown("\n".join(f"* {plans_rates.rate_sentence(r)}" for _, r in rates.iterrows())))

# %% [markdown]
# ## 6. The answer, per task and grid
#
# For each cell the comparison is Intention Communication's score minus LDC's, in points, with
# Welch's 95% interval over the seeds (`stats.difference_ci`, kept within $\pm$100 points, the
# most two rates can differ). `plans.compare` reads it: *plans
# ahead* or *percepts ahead* when the interval excludes 0, *no difference* when it lies within
# $\pm$5 points, *undecided* otherwise, and *not measured* while a cell lacks seeds. A cell
# where no seed of either arm left the random level is *neither took off* (`plans.answer`),
# however close the two means: two curves that never started answer nothing.
#
# > **Key equations.** With per-seed scores $a_1..a_n$ (IC) and $b_1..b_m$ (LDC),
# > $\hat\Delta = \bar a - \bar b$, $\mathrm{se} = \sqrt{s_a^2/n + s_b^2/m}$ and the interval
# > $\hat\Delta \pm t_{0.975,\nu}\,\mathrm{se}$ with Welch's $\nu$.
# >
# > **Quick facts.** Five seeds per arm; the score is greedy success (forced) or greedy success
# > at the deadline (intention); a difference is in points, never percent.

# %%
grids = {"forced": sorted(PLANS_FORCED), "intention": sorted(PLANS_INTENTION)}
answer = plans.answer(runs, grids)

# %% tags=["remove-input"]
display(Markdown("\n".join(f"* {plans_text.answer_sentence(r)}" for _, r in answer.iterrows())))

# %% [markdown]
# Either way of talking can only win where talking pays at all, so each talking arm is also
# measured against the silent arm on the same cells (`plans.against_silence`), with the same
# interval and the verdicts *talking ahead*, *silence ahead*, *no difference* or *undecided*.

# %%
silence = plans.against_silence(runs, grids)

# %% tags=["remove-input"]
display(Markdown("\n".join(f"* {plans_text.silence_sentence(silence, t)}" for t in grids)))

# %% [markdown]
# The rate check gives every talking arm a second rate on the larger grids, so the same
# comparison can also be read at each arm's better rate on each grid
# (`plans_rates.best_rate_runs`: of the rates with every seed, the one with the higher mean).
# That rate is picked after the fact, on the same seeds, for every arm alike: it flatters both
# arms, and where the two readings disagree, the search's choice of rate decided the
# comparison, not the way of talking (`plans_rates.robust_answer` then says "depends on the
# rate").

# %%
best_answer = plans.answer(plans_rates.best_rate_runs(both_rates), grids)
robust = plans_rates.robust_answer(answer, best_answer)  # a verdict only where both agree

# %% tags=["remove-input"]
display(
    Markdown("\n".join(f"* {plans_text.answer_sentence(r)}" for _, r in best_answer.iterrows()))
)

# %% [markdown]
# ## What we found

# %% tags=["remove-input"]
done = answer[answer["measured"]]
bullets = [
    f"Both tasks reward talking: a scripted announcer succeeds in {forced_refs['announcer']:.1%} "
    f"of forced 3 x 3 episodes ({forced_refs['announcer, shuffled']:.1%} with another episode's "
    f"messages) and beats a silent convention on intention 4 x 4 and 6 x 6 by {gap:+.1f} and "
    f"{gap6:+.1f} points at the "
    "deadline.",
    plans_text.trend_paragraph(cells, "forced"),
    plans_text.trend_paragraph(cells, "intention"),
    *(plans_text.silence_sentence(silence, t) for t in grids),
    plans_text.information_sentence(cells, min(announcer_bits)),
    plans_text.decoding_sentence(cells, control),
    *(
        plans_text.reference_sentence(cells, x, v["convention"], v["announcer"])
        for x, v in scripted.items()
    ),
    *(plans_rates.rate_sentence(r) for _, r in rates[rates["measured"]].iterrows()),
    plans_text.coverage_sentence(answer),
] + [f"{plans_text.answer_sentence(r)}" for _, r in done.iterrows()]
bullets += [
    f"At each arm's better rate, {plans_text.answer_sentence(r)}"
    for _, r in best_answer[best_answer["measured"]].iterrows()
]
display(Markdown("\n".join(f"* {b}" for b in bullets)))

# %% tags=["remove-input"]
display(
    Markdown(
        f"**So what.** Read at the rates the search chose and at each arm's better rate, a cell "
        f"keeps its verdict only where both readings agree. {plans_text.tally_sentence(robust)} The "
        "paper's claim is about scaling, so it is answered only where both ways of talking were "
        "trained to the end on the larger grids."
    )
)

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** The intention task is judged at a deadline of $X - 1$ steps but trained with a
# limit of $4X$. What would a run trained at the deadline itself learn, and why does the random
# policy tell you?

# %% tags=["solution"]
# <details><summary>Solution</summary>
#
# Trained at $T_{max} = X - 1$, an episode almost never ends in success (see the random policy's row
# of the table in Section 2), so the reward that would teach the assignment almost never
# arrives: the learner sees a constant signal and its curve stays at the random level; it has
# not taken off, which says nothing about whether the task can be learned. Trained at $4X$
# every agent reaches its goal often, learns to walk and to split the goals, and the deadline
# then measures how well it chose.
#
# </details>

# %% [markdown]
# **Exercise 2.** Section 5's *shuffle_drop_points* and *speaker_bits* both measure whether the
# messages matter. Which one can be large while the other is near zero, and what would that
# mean?

# %% tags=["solution"]
# <details><summary>Solution</summary>
#
# *speaker_bits* can be large while the drop is near zero: the speaker's messages depend on what
# the listener needs, but the listener ignores them (it acts the same on any message). The
# opposite (a large drop, near-zero bits) means the listener reacts to messages that carry
# nothing about the goal but something else it uses, for example where the speaker stands.
# A protocol is in use only when both are large, as for the scripted announcer of Section 2.
#
# </details>

# %% [markdown]
# **Exercise 3.** `plans_rates.best_rate_runs` keeps, for each arm and grid, the rate with the higher
# mean over the same five seeds it then reports. Why does that flatter every arm, and how would
# you estimate an arm's success at its better rate without the flattery?

# %% tags=["solution"]
# <details><summary>Solution</summary>
#
# The larger of two noisy means is biased upwards (the winner's curse): even if both rates were
# equally good, picking the higher sample mean reports a number above the true one. The bias is
# largest where seeds disagree most, which on these tasks is where an arm solves some seeds and
# not others. An honest estimate separates choosing from measuring: choose the rate on some
# seeds (as the search does, on seeds 0 and 1) and report it on fresh seeds, or on the larger
# grid itself, choose on two seeds and measure on five others. Because the same rule is applied
# to every arm, the comparison between arms is flattered alike, which is why the chapter shows
# both readings and calls a cell decided only where they agree.
#
# </details>

# %% [markdown]
# **Exercise 4.** Compare a talking cell's *score* with its *decoded* column in Section 5: a team
# can solve the forced task while a decoder names the teammate's goal cell from the message at
# far fewer steps. How can a message help without naming the cell, and what would you decode
# instead to see what it says?

# %% tags=["solution"]
# <details><summary>Solution</summary>
#
# On *forced* the speaker sees the whole grid, its teammate included, so it can send the way
# rather than the place: "go up" or "the goal is two cells left of you". Such a message names
# the cell only together with where the listener stands, which the listener knows and the
# decoder does not. Decode the goal's offset from the listener (row and column differences), or
# the listener's next move, from the message; or give the decoder the listener's position
# too, as the pair (message, listener's cell). Chapter 05's linear probes ask the same of
# Intention Communication's messages on the paper's grids.
#
# </details>
