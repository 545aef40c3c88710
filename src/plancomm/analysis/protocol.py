"""What an emergent protocol says: play evaluation episodes of a talking team, recording per
step and per agent the message it sent, the message it received, the action it took and where
it stood (a :class:`~plancomm.rollout.Trace`, with which goal each agent finally stood on);
then measure, in bits, how much a message tells about the sender's plan (its eventual goal),
about its actions and about its teammate's next action.

Mutual information is the right yardstick for an emergent protocol because it does not care
what the symbols are called: a protocol and its relabelling (0 and 1 swapped) carry the same
information and are equally useful, so two seeds can agree on how much a message says while
disagreeing on every cell of a table of ``P(action | message)``.

Only the first token of each message is analysed (LDC sends one): :func:`first_tokens`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import torch
from torch import nn

from ..agents.common import AgentOutput, TeamAgent
from ..config import Config
from ..evaluation import protocol_counts
from ..names import NUM_ACTIONS, NUM_AGENTS
from ..regression import episode_split, probe_lookup
from ..rollout import EVAL_SEED, Runner, Trace, play_episodes
from ..stats import independence

#: What :func:`record_episodes` records at every step.
RECORDED = ("sent", "received", "actions", "positions")

#: Names of the categories of the targets of :func:`goal_targets`, by target.
TARGET_CATEGORIES: dict[str, tuple[str, ...]] = {
    "goal slot": ("goal_a", "goal_b"),
    "goal index": ("goal 0", "goal 1"),
    "goal side from teammate (horizontal)": ("left", "same column", "right"),
    "goal side from teammate (vertical)": ("above", "same row", "below"),
    "goal nearer to sender": ("farther", "as near", "nearer"),
}


@torch.no_grad()
def record_episodes(
    agent: TeamAgent,
    cfg: Config,
    episodes: int = 1000,
    seed: int = EVAL_SEED,
    greedy: bool = False,
    ablate: str = "none",
) -> Trace:
    """Play one episode in each of ``episodes`` environments of ``cfg`` with a talking
    ``agent`` (:func:`~plancomm.rollout.play_episodes`, the recorder every measurement shares)
    and keep the :data:`RECORDED` fields the analyses of this module read."""
    if not getattr(agent, "talks", False):
        raise ValueError(
            f"record_episodes needs an agent that sends messages, got a {type(agent).__name__} "
            "that does not talk"
        )
    return play_episodes(agent, cfg, episodes, seed, greedy, ablate, record=RECORDED)


def first_tokens(trace: Trace, name: str = "sent") -> np.ndarray:
    """``(E, T, 2)``: the first token of each agent's message ``name`` (``sent`` or
    ``received``) at each step, -1 after an episode's end."""
    return trace.dense(name)[..., 0]


def _sign(x: np.ndarray) -> np.ndarray:
    return (np.sign(x) + 1).astype(int)  # 0 negative, 1 zero, 2 positive


def goal_targets(trace: Trace) -> dict[str, np.ndarray]:
    """What a sender's message might be about, as ``(E, T, 2)`` integer arrays (-1 where it is
    undefined: steps outside the episode, and goals of episodes that did not succeed).

    * ``goal slot``: the sender's eventual goal as the sender sees it, 0 = ``goal_a``,
      1 = ``goal_b`` (agent 1's slots are swapped where ``swap``);
    * ``goal index``: the eventual goal's index in the state (goal 0 or 1), the same as the slot
      for agent 0 and independent of agent 1's view;
    * ``goal side from teammate (horizontal|vertical)``: where the eventual goal lies seen from
      the teammate's cell at that step (left / same column / right, above / same row / below);
    * ``goal nearer to sender``: whether the eventual goal is the nearer of the two goals to the
      sender at that step (0 farther, 1 as near, 2 nearer, in Manhattan distance);
    * ``own action``: the action the sender took at the same step as the message;
    * ``own next action``: the sender's action at the next step;
    * ``teammate's next action``: the receiver's action at the next step, when it hears it.

    Needs ``actions`` and ``positions`` recorded (:func:`record_episodes` does).
    """
    alive = trace.alive
    e, t = alive.shape
    actions, me = trace.dense("actions"), trace.dense("positions")  # (E, T, 2), (E, T, 2, 2)
    valid_goal = (trace.success[:, None] & alive)[:, :, None]  # (E, T, 1)
    goal = np.broadcast_to(trace.final_goal[:, None, :], (e, t, 2))
    flip = np.stack((np.zeros_like(trace.swap), trace.swap), axis=1).astype(int)  # (E, 2)
    slot = goal ^ flip[:, None, :]
    safe_goal = np.clip(goal, 0, 1)
    eidx = np.arange(e)[:, None, None]
    cell = trace.goals[eidx, safe_goal]  # (E, T, 2, 2): each sender's eventual goal
    other = trace.goals[eidx, 1 - safe_goal]
    offset = cell - me[:, :, ::-1]  # seen from the teammate's cell
    d_goal = np.abs(cell - me).sum(-1)
    d_other = np.abs(other - me).sum(-1)

    def defined(x: np.ndarray) -> np.ndarray:
        return np.where(valid_goal, x, -1)

    nxt = np.full_like(actions, -1)
    nxt[:, :-1] = actions[:, 1:]
    return {
        "goal slot": defined(slot),
        "goal index": defined(goal),
        "goal side from teammate (horizontal)": defined(_sign(offset[..., 1])),
        "goal side from teammate (vertical)": defined(_sign(offset[..., 0])),
        "goal nearer to sender": defined(_sign(d_other - d_goal)),
        "own action": actions,
        "own next action": nxt,
        "teammate's next action": nxt[:, :, ::-1],
    }


def contingency(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Counts of the pairs ``(x, y)`` of two equal-shaped integer arrays, ignoring entries where
    either is negative (undefined); rows are values of ``x``, columns values of ``y``."""
    x, y = np.asarray(x).ravel(), np.asarray(y).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same number of entries, got {x.size}, {y.size}")
    keep = (x >= 0) & (y >= 0)
    x, y = x[keep].astype(int), y[keep].astype(int)
    if x.size == 0:
        return np.zeros((1, 1), dtype=int)
    table = np.zeros((x.max() + 1, y.max() + 1), dtype=int)
    np.add.at(table, (x, y), 1)
    return table


def entropy_bits(x: np.ndarray) -> float:
    """Plug-in entropy, in bits, of the non-negative entries of an integer array."""
    x = np.asarray(x).ravel()
    counts = np.bincount(x[x >= 0].astype(int))
    p = counts[counts > 0] / max(counts.sum(), 1)
    return float(-(p * np.log2(p)).sum()) if p.size else 0.0


def mutual_information(x: np.ndarray, y: np.ndarray) -> float:
    """Plug-in mutual information, in bits, between two integer arrays (negative = undefined).

    The plug-in estimate is biased upwards by about ``(|X|-1)(|Y|-1) / (2 N ln 2)`` bits."""
    return independence(contingency(x, y)).mutual_information_bits


def plugin_bias_bits(counts: np.ndarray) -> float:
    """The first-order upward bias of the plug-in mutual information of a table of ``N``
    independent counts, ``(rows - 1)(columns - 1) / (2 N ln 2)`` bits, over the non-empty rows
    and columns (NaN for an empty table): the level a measured value must clear."""
    table = np.asarray(counts)
    n = table.sum()
    if n == 0:
        return math.nan
    r, c = int((table.sum(1) > 0).sum()), int((table.sum(0) > 0).sum())
    return (r - 1) * (c - 1) / (2 * n * math.log(2))


def message_information(
    trace: Trace, first_step_only: bool = False, targets: list[str] | None = None
) -> pd.DataFrame:
    """For each sender and target of :func:`goal_targets`: the samples, the entropies of the
    message and of the target, their mutual information (bits), its plug-in bias for that many
    independent samples, and the chi-square test of independence. ``first_step_only`` keeps
    only each episode's first message (one sample per episode: independent samples, so the
    test's p-value is valid; pooled steps of one episode are correlated and make it
    overconfident)."""
    all_targets = goal_targets(trace)
    names = list(all_targets) if targets is None else targets
    sent = first_tokens(trace, "sent")
    rows = []
    for sender in range(NUM_AGENTS):
        message = sent[:, :, sender]
        if first_step_only:
            message = message[:, :1]
        for name in names:
            target = all_targets[name][:, :, sender]
            if first_step_only:
                target = target[:, :1]
            keep = (message >= 0) & (target >= 0)
            table = contingency(message, target)
            test = independence(table)
            h_m, h_t = entropy_bits(message[keep]), entropy_bits(target[keep])
            rows.append(
                {
                    "sender": f"agent {sender}",
                    "target": name,
                    "samples": int(keep.sum()),
                    "H(message) bits": h_m,
                    "H(target) bits": h_t,
                    "MI bits": test.mutual_information_bits,
                    "MI / H(message)": test.mutual_information_bits / h_m if h_m > 0 else math.nan,
                    "plug-in bias bits": plugin_bias_bits(table),
                    "chi2": test.chi2,
                    "dof": test.dof,
                    "p": test.p_value,
                }
            )
    return pd.DataFrame(rows)


def action_given_received(trace: Trace, receiver: int, skip_first: bool = False) -> np.ndarray:
    """Counts of (message received, action) of agent ``receiver``, rows message 0..K-1 (K at
    least 2, the same for both receivers) and columns our action order: the counts behind
    ``P(action | message)``, from :func:`~plancomm.evaluation.protocol_counts` (the one counter,
    which ``evaluate(..., record_protocol=True)`` reports). ``skip_first`` drops each
    episode's first step, where nothing has been received yet and the input is the silent
    message by construction (as ``evaluate`` does)."""
    if receiver not in range(NUM_AGENTS):
        raise ValueError(f"receiver must be 0 or 1, got {receiver!r}")
    return protocol_counts(trace, skip_first)[receiver]


class GoalAnnouncer(TeamAgent):
    """A scripted talking team, to calibrate the measurements: with full observation and
    relative coordinates, agent 0 walks to the goal nearer to itself (ties: the goal with the
    smaller (row, col)), agent 1 works out agent 0's choice from the same geometry and walks to
    the other goal, rows first. With ``announce`` each message is the slot (0 ``goal_a``,
    1 ``goal_b``, in the sender's own view) of the goal it heads for; without, a fair coin. The
    convention needs no messages: they are said, never used."""

    talks = True
    message_range, message_count = 2, 1

    def __init__(self, grid_size: int, announce: bool = True) -> None:
        super().__init__()
        self.grid_size, self.announce = grid_size, announce
        self._unused = nn.Parameter(torch.zeros(()))  # so that .parameters() is not empty

    def forward(
        self,
        obs_stack: torch.Tensor,
        received: torch.Tensor,
        replay: torch.Tensor | None = None,
        generator: torch.Generator | None = None,
        greedy: bool = False,
    ) -> AgentOutput:
        """Deterministic actions and messages from the newest frame of ``obs_stack`` (nothing
        is sampled inside, so ``replay``, ``generator`` and ``greedy`` change nothing)."""
        frame = torch.round(obs_stack[..., -8:] * (self.grid_size - 1))  # raw cells, exact
        own, mate, ga, gb = frame[..., 0:2], frame[..., 2:4], frame[..., 4:6], frame[..., 6:8]
        from_agent0 = torch.stack((torch.zeros_like(mate[:, 0]), mate[:, 1]), 1)  # (N, 2, 2)
        key = [  # agent 0's preference, which both agents compute the same way
            100 * (g - from_agent0).abs().sum(-1) + 10 * (own + g)[..., 0] + (own + g)[..., 1]
            for g in (ga, gb)
        ]
        agent0_takes = (key[1] < key[0]).long()  # (N, 2): that goal's slot in each one's view
        pick = torch.stack((agent0_takes[:, 0], 1 - agent0_takes[:, 1]), -1)  # (N, 2)
        target = torch.where(pick.unsqueeze(-1).bool(), gb, ga)  # offset to the chosen goal
        dr, dc = target[..., 0], target[..., 1]
        action = torch.where(dc > 0, 4, torch.where(dc < 0, 3, 0))
        action = torch.where(dr > 0, 2, torch.where(dr < 0, 1, action))
        action_logits = 50.0 * torch.nn.functional.one_hot(action, NUM_ACTIONS).float()
        zeros = torch.zeros(pick.shape, device=obs_stack.device)
        bit = torch.where(pick.bool(), 50.0, -50.0) if self.announce else zeros
        message_logits = torch.stack((torch.zeros_like(bit), bit), -1).unsqueeze(-2)
        return AgentOutput(action_logits, zeros, message_logits)


# region: lowe-measures
def _labels(goals: np.ndarray, grid_size: int) -> np.ndarray:
    """Per episode, whether goal 1 comes before goal 0 in reading order, ``(E,)``: with it a
    goal's index becomes a label both agents can compute from what they see."""
    cells = goals[..., 0] * grid_size + goals[..., 1]
    return (cells[:, 1] < cells[:, 0]).astype(np.int64)


def speaker_samples(trace: Trace, task: str) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per speaker, what its message should tell, over the recorded steps: its message (all
    tokens as one symbol), the label and each step's episode. ``task`` ``"forced"``: the cell
    of the teammate's goal, the one thing the teammate cannot see, at every step;
    ``"intention"``: the goal the speaker ends the episode on (in reading order, the labels
    both agents can agree on), at the steps of successful episodes. Needs ``record=("sent",)``."""
    if task not in ("forced", "intention"):
        raise ValueError(f"task must be 'forced' or 'intention', got {task!r}")
    if task == "forced":
        keep = np.ones(len(trace.episode), dtype=bool)
        cells = trace.goals[:, ::-1]  # agent i's teammate's goal is goal 1 - i
        label = cells[..., 0] * trace.grid_size + cells[..., 1]  # (E, 2)
    else:
        keep = trace.success[trace.episode]
        label = trace.final_goal ^ _labels(trace.goals, trace.grid_size)[:, None]  # (E, 2)
    e, t = trace.episode[keep], trace.sent[keep]
    k = int(t.max()) + 1 if t.size else 1
    out = []
    for speaker in range(NUM_AGENTS):
        symbol = np.zeros(len(t), dtype=np.int64)
        for j in range(t.shape[-1]):
            symbol = symbol * k + t[:, speaker, j]
        out.append((symbol, label[e, speaker], e))
    return out


def speaker_goal_information(trace: Trace) -> list[float]:
    """Signalling, for the forced-communication variant (Lowe et al. 2019's question "does the
    message say something about what only the speaker sees?"): per speaker, the mutual
    information in bits between its message and the cell of its teammate's goal
    (:func:`speaker_samples`). Positive for a protocol, near the plug-in bias for babble."""
    return [mutual_information(s, y) for s, y, _ in speaker_samples(trace, "forced")]


def speaker_decoding(trace: Trace, task: str) -> list[dict[str, float]]:
    """Per speaker, how well the best decoder of its message names what the listener needs
    (:func:`speaker_samples`), fitted on 70% of the episodes and scored on the rest
    (:func:`plancomm.regression.probe_lookup`: ``accuracy`` beside the ``majority`` answer's);
    NaN where fewer than two episodes count. Unlike the plug-in information it is not biased
    upwards by a large alphabet: held out, a code that only names its episode decodes nothing."""
    out = []
    for symbol, label, episode in speaker_samples(trace, task):
        if len(np.unique(episode)) < 2:
            out.append({"accuracy": math.nan, "majority": math.nan, "n_test": 0})
            continue
        out.append(probe_lookup(symbol, label, episode_split(episode)))
    return out


@torch.no_grad()
def listening_distance(
    agent: TeamAgent, cfg: Config, episodes: int = 256, steps: int = 30, seed: int = EVAL_SEED
) -> float:
    """Listening (Lowe et al. 2019's causal influence of communication): the mean L1 distance,
    over the steps of ``episodes`` sampled episodes, between a receiver's action distribution
    given the message it heard and given silence (0: the message changes nothing it does; at
    most 2). The runner's own steps give the inputs; episodes restart as they end."""
    runner = Runner(agent, cfg, episodes, seed)
    runner.reset()
    total, count = 0.0, 0
    for _ in range(steps):
        stack, heard = runner.stack.buffer, runner.received()
        said = (heard >= 0).all(-1).all(-1)  # skip the first steps: nothing heard yet
        if bool(said.any()):
            real = torch.softmax(agent(stack[said], heard[said]).action_logits, -1)
            alone = agent(stack[said], agent.silence(int(said.sum()), stack.device))
            total += float((real - torch.softmax(alone.action_logits, -1)).abs().sum(-1).sum())
            count += int(said.sum()) * NUM_AGENTS
        runner.step(autoreset=True)
    return total / max(count, 1)


# endregion


# region: channel-measures
#: A token is saturated when its most likely symbol has at least this probability (for a bit:
#: P(1) outside (0.05, 0.95)): such a code survives being rounded to discrete symbols.
SATURATION = 0.95


@torch.no_grad()
def message_saturation(
    agent: TeamAgent, cfg: Config, episodes: int = 500, seed: int = EVAL_SEED
) -> float:
    """The fraction of sent tokens, over every step of ``episodes`` sampled evaluation
    episodes, whose most likely symbol has probability at least :data:`SATURATION`: near 1, the
    code is discrete (argmax messages say what sampled ones say); near 0 it is analog, and
    rounding it to symbols loses what it carried."""
    caught: list[torch.Tensor] = []
    hook = agent.register_forward_hook(
        lambda module, args, out: caught.append(torch.softmax(out.message_logits, -1).amax(-1))
    )
    try:
        trace = play_episodes(agent, cfg, episodes, seed, observe=lambda: {"top": caught[-1]})
    finally:
        hook.remove()
    return float((trace["top"] >= SATURATION).mean())


#: Sampled episodes a run's record measures its channel on (fewer where its budget evaluates
#: fewer).
CHANNEL_EPISODES = 500


def channel_episodes(cfg: Config) -> int:
    """How many sampled episodes a run trained with ``cfg`` measures its channel on."""
    return min(cfg.eval_episodes, CHANNEL_EPISODES)


def channel_measures(
    agent: TeamAgent, cfg: Config, episodes: int = 500, seed: int = EVAL_SEED
) -> dict:
    """What a trained talking team's messages are, on ``episodes`` sampled episodes: their
    saturation, each speaker's information about what its teammate needs (the teammate's goal
    cell on the forced variant, the speaker's own final goal on the intention variant, None on
    other tasks) in bits and as a held-out decoder's accuracy beside the majority answer's
    (:func:`speaker_decoding`), and how much hearing a message moves the receiver's actions
    (listening)."""
    trace = play_episodes(agent, cfg, episodes, seed, record=("sent",))
    task = "forced" if cfg.forced_communication else "intention" if cfg.goals_visible else None
    speaker = decoded = None
    if task is not None:
        speaker = [mutual_information(s, y) for s, y, _ in speaker_samples(trace, task)]
        decoded = speaker_decoding(trace, task)
    return {
        "saturation": message_saturation(agent, cfg, episodes, seed),
        "speaker_bits": speaker,
        "decoded": None if decoded is None else [d["accuracy"] for d in decoded],
        "decoded_majority": None if decoded is None else [d["majority"] for d in decoded],
        "listening": listening_distance(agent, cfg, episodes=min(episodes, 256), seed=seed),
        "episodes": episodes,
    }


# endregion
