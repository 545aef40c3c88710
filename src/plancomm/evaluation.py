"""Evaluating a team: success and steps over a fixed set of episodes, sampled or greedy, with
or without a message ablation (:func:`evaluate`), and the (message received, action) counts of
Tables 1-2 (:func:`protocol_counts`), both read off :func:`~plancomm.rollout.play_episodes`'
one recorder."""

from __future__ import annotations

import numpy as np
import torch

from .agents.common import TeamAgent
from .config import Config
from .names import NUM_ACTIONS, NUM_AGENTS, SILENCE
from .rollout import EVAL_SEED, Trace, play_episodes


def protocol_counts(trace: Trace, skip_first: bool = True) -> np.ndarray:
    """Counts of (message received, action) per receiving agent, ``(2, K, NUM_ACTIONS)``, from
    the first token of every step: Tables 1-2's raw material. ``skip_first`` drops each
    episode's first step, where nothing has been received yet and the input is the silent
    message by construction (as the tables do). Needs ``record=("received", "actions")``."""
    keep = trace.step > 0 if skip_first else np.ones_like(trace.step, dtype=bool)
    heard = trace["received"][keep][:, :, 0]
    acts = trace["actions"][keep]
    k = max(int(heard.max()) + 1 if heard.size else 2, 2)
    counts = np.zeros((NUM_AGENTS, k, NUM_ACTIONS), dtype=np.int64)
    for i in range(NUM_AGENTS):
        said = heard[:, i] != SILENCE  # nothing heard yet: no message to count
        np.add.at(counts[i], (heard[said, i], acts[said, i]), 1)
    return counts


@torch.no_grad()
def evaluate(
    agent: TeamAgent,
    cfg: Config,
    episodes: int = 1000,
    seed: int = EVAL_SEED,
    greedy: bool = False,
    ablate: str = "none",
    record_protocol: bool = False,
    greedy_messages: bool | None = None,
) -> dict:
    """Success rate and average steps to success over ``episodes`` episodes, with sampled or
    greedy actions and messages (``greedy_messages``, default: as ``greedy``; see
    ``names.EVAL_MODES``), and optionally a message ablation; with ``record_protocol`` (and an
    agent that talks) also :func:`protocol_counts`, for Tables 1-2."""
    protocol = record_protocol and agent.talks
    record = ("received", "actions") if protocol else ()
    greedy_messages = greedy if greedy_messages is None else greedy_messages
    trace = play_episodes(
        agent, cfg, episodes, seed, greedy, ablate, record, greedy_messages=greedy_messages
    )
    out = {
        "greedy": greedy,
        "greedy_messages": greedy_messages,
        "ablate": ablate,
        **trace.summary(),
    }
    if protocol:
        counts = protocol_counts(trace)
        k = max(agent.message_range, 2)
        padded = np.zeros((NUM_AGENTS, k, NUM_ACTIONS), dtype=np.int64)
        padded[:, : counts.shape[1]] = counts[:, :k]
        out["protocol_counts"] = padded.tolist()
    return out
