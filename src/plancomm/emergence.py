"""A protocol you can watch emerge (book chapter 3): three teams trained side by side on the
forced-communication task on 3 x 3, where each agent's goal is visible only to its teammate, so
that the team succeeds only if a message tells each agent where to go.

The three arms: the silent team (``nocomm``), LDC whose messages are trained by the message
policy gradient (the paper's channel, ``channel="discrete"``) and LDC whose bits carry the
receiver's gradient back to the sender (``channel="straight-through"``). Both LDC arms send four
bits per step (``message_range=2, message_count=4``), enough to name any of the nine cells.

:func:`arm_configs` builds the three runs, :func:`train_arms` trains them in parallel processes
and :func:`measure_arm` evaluates one trained arm (greedy, sampled, with shuffled messages, and
how much its messages tell about the teammate's goal).
"""

from __future__ import annotations

import dataclasses
import io
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context

import numpy as np
import torch

from .a2c import train
from .agents.common import TeamAgent
from .analysis.protocol import entropy_bits, speaker_goal_information
from .config import Config, make_agent
from .env import GridConfig
from .evaluation import evaluate
from .rollout import play_episodes
from .scripted import RandomPolicy

#: The task: 3 x 3, full view of the grid but not of one's own goal (forced communication).
EMERGENCE_TASK = GridConfig(
    grid_size=3, vision_range=None, forced_communication=True, max_cycles=20
)

#: The three arms, in the order of every table and figure, with their names on the page.
ARMS: dict[str, str] = {
    "nocomm": "silent team (no messages)",
    "ldc-pg": "LDC, message trained by policy gradient",
    "ldc-st": "LDC, straight-through message",
}

#: Each LDC arm's channel.
ARM_CHANNELS = {"ldc-pg": "discrete", "ldc-st": "straight-through"}

#: The LDC arms' message: four tokens of two symbols (4 bits, 16 messages for 9 cells).
MESSAGE_RANGE, MESSAGE_COUNT = 2, 4

#: The curve columns :func:`train_arms` keeps of each update's metrics row.
CURVE_COLUMNS = (
    "update",
    "env_steps",
    "episodes",
    "success_rate",
    "mean_return",
    "mean_length",
    "wall_s",
)


def arm_learning_rates() -> dict[str, float]:
    """Each arm's learning rate, from the committed tuning of the forced task (the plans sweep's
    search, :func:`plancomm.plans_registry.plans_learning_rates`): the silent arm takes the
    ``nocomm`` choice, both LDC arms the ``ldc`` choice (the straight-through channel was not
    searched; it takes LDC's rate)."""
    from .plans_registry import plans_learning_rates

    rates = plans_learning_rates()
    missing = [k for k in (("forced", "nocomm"), ("forced", "ldc")) if k not in rates]
    if missing:
        raise ValueError(f"the committed plans tuning has no learning rate for {missing}")
    ldc = rates[("forced", "ldc")]
    return {"nocomm": rates[("forced", "nocomm")], "ldc-pg": ldc, "ldc-st": ldc}


def arm_configs(
    env_steps: int, seed: int = 0, lrs: dict[str, float] | None = None
) -> dict[str, Config]:
    """The three arms' ``Config`` for ``env_steps`` environment steps and ``seed``, on
    :data:`EMERGENCE_TASK` under the rolling scheme, keyed as :data:`ARMS`. ``lrs`` (arm ->
    rate) defaults to :func:`arm_learning_rates`."""
    lrs = arm_learning_rates() if lrs is None else lrs
    task = dataclasses.asdict(EMERGENCE_TASK)
    common = {"scheme": "rolling", "total_env_steps": env_steps, "seed": seed, **task}
    out = {"nocomm": Config(model="nocomm", lr=lrs["nocomm"], **common)}
    for arm, channel in ARM_CHANNELS.items():
        out[arm] = Config(
            model="ldc",
            channel=channel,
            message_range=MESSAGE_RANGE,
            message_count=MESSAGE_COUNT,
            lr=lrs[arm],
            **common,
        )
    return out


@dataclass
class ArmRun:
    """One trained arm: its config, learning curve (one dict per update, the
    :data:`CURVE_COLUMNS`), trained weights and training time."""

    arm: str
    config: Config
    curve: list[dict]
    state: dict[str, torch.Tensor] = field(repr=False)
    wall_s: float

    @property
    def agent(self) -> TeamAgent:
        """A fresh team with the trained weights."""
        agent = make_agent(self.config)
        agent.load_state_dict(self.state)
        return agent.eval()


def _train_one(arm: str, cfg_dict: dict) -> tuple[str, list[dict], bytes, float]:
    """Train one arm in a worker process: one thread, seeded inside the process before the
    agent is built (``train`` seeds and builds it). The weights come back serialised."""
    torch.set_num_threads(1)
    cfg = Config.from_dict(cfg_dict)
    result = train(cfg, progress=False)
    buf = io.BytesIO()
    torch.save(result.agent.state_dict(), buf)
    curve = [{k: row[k] for k in CURVE_COLUMNS} for row in result.metrics]
    return arm, curve, buf.getvalue(), result.wall_s


def train_arms(
    configs: dict[str, Config], jobs: int = 2, start_method: str = "spawn"
) -> dict[str, ArmRun]:
    """Train every config of ``configs`` (arm -> Config, e.g. :func:`arm_configs`) in up to
    ``jobs`` processes at once (``spawn`` or ``fork``), each on one thread; returns arm ->
    :class:`ArmRun` in the order of ``configs``. The weights are rebuilt in this process with
    ``torch.load(weights_only=True)``. Same configs: the same curves and weights."""
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs!r}")
    ctx = get_context(start_method)
    # the gradient channels replay each rollout step by step, the slowest runs: started first
    first = sorted(configs, key=lambda arm: configs[arm].channel == "discrete")
    with ProcessPoolExecutor(max_workers=min(jobs, len(configs)), mp_context=ctx) as pool:
        futures = {arm: pool.submit(_train_one, arm, configs[arm].to_dict()) for arm in first}
        done = {arm: futures[arm].result() for arm in configs}
    out = {}
    for arm, (_, curve, blob, wall) in done.items():
        state = torch.load(io.BytesIO(blob), weights_only=True)
        out[arm] = ArmRun(arm, configs[arm], curve, state, wall)
    return out


def random_level(episodes: int, seed: int = 300) -> float:
    """The success rate of the uniformly random policy on :data:`EMERGENCE_TASK`."""
    return play_episodes(RandomPolicy(0), EMERGENCE_TASK, episodes, seed=seed).success_rate


def measure_arm(agent: TeamAgent, cfg: Config, episodes: int) -> dict:
    """One trained arm, on ``episodes`` evaluation episodes: greedy and sampled success, greedy
    success when each agent hears the messages of another episode (``shuffle``), and, for a
    team that talks, the bits its greedy messages carry about the teammate's goal cell
    (:func:`~plancomm.analysis.protocol.speaker_goal_information`, the mean of the two
    speakers) beside the most they could carry (the entropy of that cell). The silent team has
    no messages: its shuffled success, bits and ceiling are None."""
    greedy = evaluate(agent, cfg, episodes, greedy=True)["success_rate"]
    out = {
        "greedy": greedy,
        "sampled": evaluate(agent, cfg, episodes)["success_rate"],
        "greedy, shuffled messages": None,
        "goal bits": None,
        "goal entropy bits": None,
    }
    if agent.talks:
        out["greedy, shuffled messages"] = evaluate(
            agent, cfg, episodes, greedy=True, ablate="shuffle"
        )["success_rate"]
        trace = play_episodes(agent, cfg, episodes, greedy=True, record=("sent",))
        out["goal bits"] = float(np.mean(speaker_goal_information(trace)))
        cells = trace.goals[trace.episode, 1]  # agent 0's teammate's goal, per row
        out["goal entropy bits"] = entropy_bits(cells[:, 0] * trace.grid_size + cells[:, 1])
    return out


#: The labels of :func:`arm_verdict`.
SOLVED, ABOVE_RANDOM, AT_RANDOM = "solved", "above the random level", "at the random level"


def arm_verdict(greedy_success: float, random_success: float) -> str:
    """What one arm's greedy success says: :data:`SOLVED` at
    :data:`plancomm.plans_registry.PLANS_SOLVED` or more (the plans sweep's solving target),
    :data:`ABOVE_RANDOM` if it has taken off from the random policy's success
    (:func:`plancomm.judgement.took_off`), else :data:`AT_RANDOM`."""
    from .judgement import took_off
    from .plans_registry import PLANS_SOLVED

    if greedy_success >= PLANS_SOLVED:
        return SOLVED
    return ABOVE_RANDOM if took_off(greedy_success, random_success) else AT_RANDOM
