"""The ambiguity log: every point where the paper is unclear or contradicts itself, the
reading this book chose, the setting that switches it, and what we measured about it.

Chapter 07 prints this log; each ``setting`` names a real field (tested), so a reader can
try the other reading with one argument. Where an effect was measured by committed runs, its
numbers are read from those runs (``data/results/paper``) when the log is first asked for
(:func:`ambiguity_log`; importing the module reads nothing), never typed here; an effect whose
runs are absent from the checkout says so. The effects are measured in
:mod:`plancomm.ambiguity_effects`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from .ambiguity_effects import (
    greedy_messages_effect,
    length_effect,
    mode_effect,
    schedule_effect,
    shuffle_effect,
    timelimit_effect,
    tuning_effect,
)


@dataclass(frozen=True)
class Ambiguity:
    """One unclear point of the paper and what we did about it."""

    key: str
    """A short name."""
    where: str
    """Where in the paper."""
    paper: str
    """What the paper says (quoted or paraphrased)."""
    reading: str
    """The reading the book uses."""
    setting: str
    """``Config.<field>``, ``GridConfig.<field>``, or ``module.NAME``: where it is switched."""
    alternative: str
    """The other reading(s)."""
    effect: str
    """What we measured about the other reading, or why it was not measured."""
    chapter: str
    """The chapter that shows it."""


@functools.cache
def ambiguity_log() -> tuple[Ambiguity, ...]:
    """Every entry of the log, its measured effects read from the committed runs on the first
    call (importing the module reads nothing)."""
    return (
        Ambiguity(
            "observation size",
            "Sec. 5.1",
            'the observation is "a (4 x F)-dimensional vector with F=4"',
            "4 entities (self, mate, two goals) x (row, col) per frame, F = 4 frames stacked",
            "Config.frames",
            "16 numbers in all (4 x 4), which cannot hold 4 positions per frame",
            "not measured: the literal reading cannot encode the state",
            "01",
        ),
        Ambiguity(
            "visibility flags",
            "Sec. 3.1",
            "unseen entities are masked; nothing is said about telling 'unseen' from 'offset 0'",
            "three visibility flags per frame follow the masked coordinates",
            "GridConfig.vision_range",
            "masked coordinates without flags",
            "not measured: without flags 'goal on my cell' and 'goal unseen' read the same",
            "01",
        ),
        Ambiguity(
            "coordinates",
            "Appendix",
            "absolute coordinates made LDC fail to converge",
            "relative offsets for the mate and goals, the agent's own position absolute",
            "GridConfig.obs_encoding",
            "absolute coordinates for everything",
            "not measured here at the paper budget; the setting exists for the exercise",
            "01",
        ),
        Ambiguity(
            "goal-order shuffle",
            "Sec. 3.1",
            '"the order of goal coordinates ... is randomized for one agent"',
            "agent 1 sees the goals swapped with probability 1/2, drawn per episode, in both "
            "observation modes",
            "GridConfig.shuffle_goals",
            "no shuffle: 'agent i takes goal i' becomes a free convention",
            shuffle_effect(),
            "06",
        ),
        Ambiguity(
            "forced communication",
            "Appendix",
            "a variant where each agent only sees its teammate's goal",
            "implemented as an option, off in every table",
            "GridConfig.forced_communication",
            "on",
            "not used by any table of the paper; not measured",
            "01",
        ),
        Ambiguity(
            "update scheme",
            "Sec. 3.3",
            '"Updates are performed at the end of each episode"; one episode per update, '
            "lr 1e-3 (Table 7)",
            "both: `episode` (Monte-Carlo returns, 16 episodes per update, lr 3e-3) and "
            "`rolling` (64 envs x 20-step GAE(0.95), lr 1e-3), the same for every model",
            "config.SCHEME_SETTINGS",
            "the literal one episode per update with lr 1e-3",
            tuning_effect(),
            "02",
        ),
        Ambiguity(
            "training length",
            "nowhere",
            "the paper never states how long any agent was trained",
            "Table 5: a length chosen from learning curves (Budget.table5_env_steps, 12M at "
            "paper) chosen for the curves to flatten (judgement.curve_label says, per run, "
            "whether they did), the same for "
            "every model and grid; the 6 x 6 tables: a step budget per grid size",
            "budgets.BUDGETS",
            "3M steps, this book's first length (the table5_3M experiment, episode scheme)",
            length_effect(),
            "06",
        ),
        Ambiguity(
            "learning-rate floor",
            "Sec. 3.3 vs Table 7",
            "the text clips the linear decay at 1e-5; Table 7 lists 1e-4 as the final rate",
            "1e-5 (the text)",
            "Config.lr_final",
            "1e-4 (Table 7)",
            "not measured: the floor is reached only in the last 1-10% of a linear decay (the "
            "episode scheme's; the rolling scheme's rate is constant, see 'schedule horizon')",
            "02",
        ),
        Ambiguity(
            "schedule progress",
            "Sec. 3.3",
            "lr = lr_0 (1 - e / E_total), e counted in episodes",
            "progress counted in environment steps (the budget is fixed in steps)",
            "a2c.linear_lr",
            "episodes",
            "not measured",
            "02",
        ),
        Ambiguity(
            "time-outs",
            "Sec. 3, Table 7",
            'an episode "terminates upon success or after 200 timesteps"; nothing is said about '
            "whether a time-out enters the returns as a terminal state",
            "per scheme: `rolling` bootstraps a time-out with gamma V(s_T), the critic's value of "
            "the state it cut off (Pardo et al. 2018: the critic cannot see the step count); "
            "`episode` keeps the paper's reading, a time-out scored like an episode end",
            "Config.bootstrap_truncation",
            "the other reading in either scheme",
            timelimit_effect(),
            "02",
        ),
        Ambiguity(
            "schedule horizon",
            "Sec. 3.3",
            "lr = lr_0 (1 - e / E_total): the decay ends where training ends, so the (unstated) "
            "budget shapes the schedule",
            "per scheme: `episode` the paper's linear decay over the run; `rolling` a constant lr_0",
            "Config.lr_schedule",
            "the linear decay in the rolling scheme, or a decay over a fixed number of env steps "
            "that does not depend on the budget (Config.lr_decay_env_steps)",
            schedule_effect(),
            "02",
        ),
        Ambiguity(
            "actor and critic",
            "Sec. 3.3",
            '"separate networks with shared initial layers"',
            "one trunk of two hidden layers per agent, separate linear actor and critic heads",
            "Config.layers",
            "fully separate actor and critic networks",
            "not measured",
            "02",
        ),
        Ambiguity(
            "unstated A2C settings",
            "Table 7",
            "no entropy bonus, gradient clipping or advantage normalisation is mentioned",
            "entropy 0.01, global grad-norm clip 0.5, no advantage normalisation",
            "Config.entropy_coef",
            "none of them",
            "not measured",
            "02",
        ),
        Ambiguity(
            "message loss coefficient",
            "Table 7",
            'beta = 0.1, the "message loss coefficient"',
            "beta multiplies the message policy-gradient term",
            "Config.message_coef",
            "a separate auxiliary message loss",
            "not measured",
            "03",
        ),
        Ambiguity(
            "evaluation mode",
            "Sec. 4",
            "success rates are reported without saying whether actions were sampled or greedy",
            "both are measured; the headline rows use greedy actions",
            "report.table_rows(mode=...)",
            "sampled actions",
            mode_effect(),
            "03",
        ),
        Ambiguity(
            "greedy messages",
            "Sec. 4, Tables 3-4",
            "messages are sampled in training; how they are picked in evaluation, where the "
            "ablation replaces them, is not said",
            "three modes: `sampled` draws actions and messages, `greedy` takes the argmax of both "
            "(and of Intention Communication's imagined actions), `greedy-actions` the argmax "
            "action with sampled messages; under `greedy` a message is a function of the sender's "
            "input, so a message that is constant in practice leaves an ablation nothing to remove",
            "names.EVAL_MODES",
            "greedy messages in every greedy evaluation",
            greedy_messages_effect(),
            "03",
        ),
        Ambiguity(
            "Tables 1-2 labels",
            "Tables 1-2",
            "P(action | message) per message value",
            "the labelling-free mutual information between message and action is the row to "
            "read; the cell-by-cell rows are kept but ill-posed",
            "report.table_rows",
            "cell-by-cell comparison",
            "message labels are arbitrary per seed, so cells cannot match except by chance",
            "03",
        ),
        Ambiguity(
            "Table 6 duplicate row",
            "Table 6",
            "the row '0-1, 10' is printed twice, the second time in the 0-2 block",
            "the second one is '0-2, 10'",
            "paper.TABLE_6_CONVERGED",
            "drop the row",
            "affects one cell of Table 6",
            "04",
        ),
        Ambiguity(
            "Table 6 text vs table",
            "Appendix",
            "the text says '0-2, 1 token' reliably converged; the table says No",
            "we compare with the table and note the text",
            "paper.TABLE_6_NOTES",
            "compare with the text",
            "one cell's verdict flips",
            "04",
        ),
        Ambiguity(
            "converged",
            "Table 6",
            '"converged to a success rate > 1%"',
            "greedy evaluation success > 1% after training, per seed; fraction of seeds",
            "report.table_rows",
            "sampled success, or training success",
            "the random policy's own success on 6 x 6 (chapter 01) is far above 1%, so a sampled "
            "criterion cannot tell a trained policy from an untrained one",
            "04",
        ),
        Ambiguity(
            "message embedding",
            "Sec. 5.1",
            'the received message "is first embedded and flattened"',
            "one 8-dimensional embedding table per agent shared by the 8 components; a zero "
            "vector before anything is received",
            "agents.intention.Encoder",
            "one table per component",
            "not measured",
            "05",
        ),
        Ambiguity(
            "nothing received",
            "Sec. 4, Sec. 5.1",
            "an agent hears its teammate's message of the previous step; what it hears at an "
            "episode's first step, before anything was sent, is not said",
            "silence: the token names.SILENCE, which every agent turns into a zero input, for "
            "every agent that talks",
            "names.SILENCE",
            "a fixed symbol (the book's earlier reading, symbol 0: Intention Communication heard "
            "embed(symbol 0) in each of its 8 components, an LDC token of N_sym > 2 symbols the "
            "one-hot of symbol 0; "
            "for LDC's single bit the two readings are the same input)",
            "not measured",
            "05",
        ),
        Ambiguity(
            "gradient into pi_act",
            "Sec. 5.3, step 7",
            "the message term's gradient also updates the shared policy head",
            "straight-through estimator on the imagined actions (forward: the sampled one-hot; "
            "backward: the softmax)",
            "Config.straight_through",
            "no gradient through the sampled imagined actions",
            "not measured at the paper budget; the test suite checks the gradient paths",
            "05",
        ),
        Ambiguity(
            "policy head",
            "Sec. 5.1",
            'pi_act is "the same policy head" for real and imagined actions; its shape is not given',
            "one hidden layer of 64 then 5 logits (with the encoder: two hidden layers)",
            "agents.intention.PolicyHead",
            "a linear head",
            "not measured",
            "05",
        ),
        Ambiguity(
            "imagined actions",
            "Sec. 5.1",
            "a~ ~ pi_act(. | z): sampled",
            "sampled while acting (greedy under greedy evaluation) and stored, so the update "
            "recomputes exactly the plan that produced the message",
            "agents.intention.ITGM",
            "resampled at update time",
            "not measured",
            "05",
        ),
        Ambiguity(
            "plan order",
            "Sec. 5.1, step 5",
            '"the sequence tau serves as the query, key, and value inputs" of the MGN\'s '
            "self-attention; positional information is not mentioned",
            "none: self-attention without a positional encoding, then mean pooling over the plan, "
            "is invariant to the order of the plan's steps, so the message ignores their order "
            "(not changed: the paper is silent)",
            "agents.intention.MGN",
            "a positional encoding of the plan step added to tau before the attention",
            "not measured",
            "05",
        ),
    )


def __getattr__(name: str):
    """``AMBIGUITIES``, the log, built on first use (see :func:`ambiguity_log`)."""
    if name == "AMBIGUITIES":
        return list(ambiguity_log())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def by_key(key: str) -> Ambiguity:
    """The entry named ``key`` (ValueError listing the known keys otherwise)."""
    for a in ambiguity_log():
        if a.key == key:
            return a
    raise ValueError(f"unknown ambiguity {key!r}: known are {[a.key for a in ambiguity_log()]}")
