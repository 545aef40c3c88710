"""Playing a team on the batched core: the runner the trainer steps, and one episode recorder,
:func:`play_episodes`, that every measurement (evaluation, protocol counts, scripted policies,
probes) summarises.

A team is either a learned agent (a :class:`~plancomm.agents.common.TeamAgent`: frame stacks,
message passing, sampling and message ablations, in :class:`Runner`) or a *policy*, a callable
``policy(obs, core) -> actions`` taking the observations ``(B, 2, obs_dim)`` and the core
(scripted policies read its privileged state) and returning joint actions ``(B, 2)``; it may
have a ``reset(num_envs)`` method, called before the first step (:class:`PolicyRunner`).

:func:`play_episodes` plays exactly one episode in each of ``episodes`` copies, in lockstep, so
short episodes are not over-represented (stopping at the first N finished episodes would be
biased), and returns a :class:`Trace`. The evaluation built on it is
:mod:`plancomm.evaluation`; the random policy lives with the scripted ones.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import torch

from .agents.common import FrameStack, TeamAgent, sample_categorical
from .channels import GRADIENT_CHANNELS, channel_bits
from .config import Config
from .env.core import GridConfig, GridCore
from .names import ABLATIONS, NUM_AGENTS, SILENCE

Policy = Callable[[torch.Tensor, GridCore], torch.Tensor]
#: The default seed of evaluation episodes: apart from every training seed (0, 1, ...), so an
#: agent is never scored on the layouts it trained on.
EVAL_SEED = 12345
#: The runner's sampling generator is seeded ``seed + SAMPLING_SEED_OFFSET``, so that its
#: stream differs from the environment core's (seeded ``seed``).
SAMPLING_SEED_OFFSET = 7919


# region: transition
class Transition(NamedTuple):
    """What one joint step in ``B`` environments carries (or ``(T, B, ...)`` once stacked)."""

    stack: torch.Tensor
    """``(B, 2, F*D)``: each agent's stacked observations, the policy's input."""
    received: torch.Tensor | None
    """``(B, 2, M)``: the message each agent heard, after any ablation (None: no messages)."""
    actions: torch.Tensor
    """``(B, 2)``: the actions taken."""
    messages: torch.Tensor | None
    """``(B, 2, M)``: the messages sent (heard by the teammate next step); None if silent."""
    replay: torch.Tensor | None
    """Samples drawn inside the forward pass (Intention Communication's imagined actions)."""
    value: torch.Tensor | None
    """``(B, 2)``: the critic's V(s_t) while acting (None for scripted policies)."""
    reward: torch.Tensor
    """``(B,)``: the team reward."""
    terminated: torch.Tensor
    """``(B,)``: the episode ended in success (a true terminal state)."""
    truncated: torch.Tensor
    """``(B,)``: the episode hit ``max_cycles`` (a time-out, not a terminal state)."""
    bootstrap: torch.Tensor | None = None
    """``(B, 2)``: V(s_T), the critic's value of the state a time-out cut off, where
    ``truncated`` (0 elsewhere); None unless the config bootstraps truncations."""

    @property
    def done(self) -> torch.Tensor:
        """The episode ended, either way."""
        return self.terminated | self.truncated


def stack_transitions(steps: Sequence[Transition]) -> Transition:
    """``T`` transitions of ``(B, ...)`` into one of ``(T, B, ...)`` (None fields stay None)."""
    return Transition(
        *(None if xs[0] is None else torch.stack(xs) for xs in zip(*steps, strict=True))
    )


# endregion


class Runner:
    """Plays a team of learned agents in ``num_envs`` environments: frame stacks, message
    passing (agent i's message at t is agent j's input at t+1), sampling and message
    ablations."""

    def __init__(
        self,
        agent: TeamAgent,
        cfg: Config,
        num_envs: int,
        seed: int,
        ablate: str = "none",
        greedy: bool = False,
        greedy_messages: bool | None = None,
        training: bool = False,
    ) -> None:
        if ablate not in ABLATIONS:
            raise ValueError(f"ablate must be one of {', '.join(ABLATIONS)}, got {ablate!r}")
        if ablate == "shuffle" and num_envs < 2:
            raise ValueError(
                f"ablate='shuffle' hears another environment's message: it needs at least 2 "
                f"environments (episodes), got {num_envs}"
            )
        self.agent, self.cfg, self.ablate, self.greedy = agent, cfg, ablate, greedy
        self.greedy_messages = greedy if greedy_messages is None else greedy_messages
        # DIAL's and the straight-through channel carry float bits while training (soft ones,
        # or 0/1 with a gradient); evaluation sends discrete symbols
        self.soft_channel = training and cfg.channel in GRADIENT_CHANNELS
        # a time-out's V(s_T) is a training target only: evaluation and recording skip that
        # extra forward pass (a greedy one: it draws nothing, so no random stream moves)
        self.bootstrap = training and cfg.bootstrap_truncation
        self.num_envs = num_envs
        self.device = torch.device(cfg.device)
        self.core = GridCore(cfg.env_config(), num_envs=num_envs, device=self.device, seed=seed)
        self.generator = torch.Generator(device=self.device).manual_seed(
            seed + SAMPLING_SEED_OFFSET
        )
        self.stack = FrameStack(num_envs, self.core.config.obs_dim, cfg.frames, self.device)
        self.sent = self._silence()
        # The shuffle ablation hears another environment's (another episode's) message at the
        # same step: a fixed derangement of the environments.
        self._perm = (torch.arange(num_envs, device=self.device) + 1) % num_envs

    def reset(self) -> None:
        """Start every environment afresh: new stacks, no messages received yet."""
        self.stack.reset(self.core.reset())
        self.sent = self._silence()

    def _silence(self) -> torch.Tensor:
        silent = self.agent.silence(self.num_envs, self.device)
        return silent.float() if self.soft_channel else silent

    def received(self) -> torch.Tensor:
        """What each agent hears this step, ``(B, 2, M)``, after the ablation."""
        heard = self.sent.flip(1)  # agent 0 hears agent 1's last message and vice versa
        if self.ablate == "none":
            return heard
        if self.ablate == "zero":
            return torch.zeros_like(heard)
        if self.ablate == "one":
            return torch.ones_like(heard)
        if self.ablate == "shuffle":
            return heard[self._perm]
        high = max(self.agent.message_range, 2)
        return torch.randint(0, high, heard.shape, generator=self.generator, device=self.device)

    # region: runner-step
    @torch.no_grad()
    def step(self, autoreset: bool) -> Transition:
        """One joint step in every environment; returns the transition."""
        stack, heard = self.stack.buffer, self.received()
        out = self.agent(stack, heard, generator=self.generator, greedy=self.greedy_messages)
        actions = sample_categorical(out.action_logits, self.generator, self.greedy)
        messages = None
        if self.soft_channel:  # store the channel's noise, send what it makes of the logits
            messages, self.sent = channel_bits(out.message_logits, self.cfg, self.generator)
        elif out.message_logits is not None:
            messages = sample_categorical(out.message_logits, self.generator, self.greedy_messages)
            self.sent = messages
        reward, terminated, truncated = self.core.step(actions)
        done = terminated | truncated
        self.stack.push(self.core.observe())  # s_{t+1}: for a finished episode, its last state
        bootstrap = self._truncation_values(truncated) if self.bootstrap else None
        if autoreset and bool(done.any()):
            self.core.reset_envs(done)
            self.stack.reset(self.core.observe(), done)  # the new episodes' first frames
            self.sent = torch.where(done.view(-1, 1, 1), SILENCE, self.sent)
        talks = self.agent.talks
        return Transition(
            stack,
            heard if talks else None,
            actions,
            messages,
            out.replay,
            out.value,
            reward,
            terminated,
            truncated,
            bootstrap,
        )

    # endregion

    # region: truncation-values
    def _truncation_values(self, truncated: torch.Tensor) -> torch.Tensor:
        """V(s_T) of every truncated episode's last state (what it would have heard next
        included), ``(B, 2)``, 0 elsewhere: a time-out bootstraps from it."""
        values = torch.zeros(self.num_envs, NUM_AGENTS, device=self.device)
        idx = truncated.nonzero().squeeze(1)
        if idx.numel():
            stack, heard = self.stack.buffer[idx], self.sent.flip(1)[idx]
            values[idx] = self.agent(stack, heard, greedy=True).value  # greedy: no draws
        return values

    # endregion


class PolicyRunner:
    """Plays a policy (a callable on observations and the core, e.g. a scripted team) with the
    same interface as :class:`Runner`, so :func:`play_episodes` records both alike."""

    def __init__(
        self, policy: Policy, config: GridConfig, num_envs: int, seed: int, device: str = "cpu"
    ) -> None:
        self.policy, self.num_envs = policy, num_envs
        self.core = GridCore(config, num_envs=num_envs, device=device, seed=seed)
        self.device = self.core.device
        self.obs = torch.zeros(0)

    def reset(self) -> None:
        """Start every environment afresh (and the policy's memory, if it has one)."""
        self.obs = self.core.reset()
        if hasattr(self.policy, "reset"):
            self.policy.reset(self.num_envs)

    @torch.inference_mode()
    def step(self, autoreset: bool = False) -> Transition:
        """One joint step of the policy in every environment (no auto-reset)."""
        obs = self.obs
        actions = self.policy(obs, self.core)
        reward, terminated, truncated = self.core.step(actions)
        self.obs = self.core.observe()
        return Transition(obs, None, actions, None, None, None, reward, terminated, truncated)


# region: trace
@dataclass
class Trace:
    """``E`` episodes played in lockstep, one per environment. Per-step records are *rows*:
    one per (episode, step) that belongs to an episode, sorted by episode then step, so the
    rows of one episode are contiguous; :meth:`dense` lays a field out as ``(E, T, ...)``."""

    success: np.ndarray
    """``(E,)``: whether the episode ended in success."""
    length: np.ndarray
    """``(E,)``: steps taken (the success step, or ``max_cycles`` when truncated)."""
    ret: np.ndarray
    """``(E,)``: the undiscounted team return."""
    goals: np.ndarray
    """``(E, 2, 2)``: the (row, col) of goal 0 and goal 1 (goals never move)."""
    swap: np.ndarray
    """``(E,)``: whether agent 1 saw the goals in swapped order (its goal_a is goal 1)."""
    final_goal: np.ndarray
    """``(E, 2)``: the goal (0 or 1) agent i stood on when the episode succeeded, else -1."""
    episode: np.ndarray
    """``(N,)``: the episode of each row."""
    step: np.ndarray
    """``(N,)``: the step ``t`` of each row within its episode, 0 first."""
    steps: dict[str, np.ndarray] = field(default_factory=dict)
    """Recorded per-step fields, ``(N, ...)`` rows: any of :data:`STEP_FIELDS` asked for and
    whatever the ``observe`` callback returned."""
    grid_size: int = 0
    """X of the X x X grid."""
    partially_observable: bool = False
    """Whether observations carry the visibility flags."""

    @property
    def episodes(self) -> int:
        """E, the number of episodes."""
        return int(self.success.shape[0])

    @property
    def rows(self) -> int:
        """N, the number of recorded (episode, step) rows."""
        return int(self.episode.shape[0])

    @property
    def success_rate(self) -> float:
        """Fraction of episodes that succeeded."""
        return float(self.success.mean())

    @property
    def avg_steps(self) -> float:
        """Average length of the successful episodes (NaN when none succeeded)."""
        return float(self.length[self.success].mean()) if self.success.any() else float("nan")

    def __getitem__(self, name: str) -> np.ndarray:
        """A recorded per-step field, as rows."""
        if name not in self.steps:
            raise KeyError(f"{name!r} was not recorded: recorded are {sorted(self.steps)}")
        return self.steps[name]

    def __getattr__(self, name: str) -> np.ndarray:
        """Recorded fields read as attributes too: ``trace.actions`` is ``trace["actions"]``."""
        steps = self.__dict__.get("steps", {})
        if name in steps:
            return steps[name]
        raise AttributeError(f"Trace has no attribute or recorded field {name!r}")

    def dense(self, name: str, fill: int = -1) -> np.ndarray:
        """A recorded field as ``(E, T, ...)``, with ``fill`` at steps after an episode's end."""
        rows = self[name]
        t = int(self.length.max()) if self.episodes else 0
        out = np.full((self.episodes, t, *rows.shape[1:]), fill, dtype=rows.dtype)
        out[self.episode, self.step] = rows
        return out

    @property
    def alive(self) -> np.ndarray:
        """``(E, T)``: whether step t belongs to episode e."""
        t = int(self.length.max()) if self.episodes else 0
        return np.arange(t)[None, :] < self.length[:, None]

    def summary(self) -> dict:
        """The JSON-ready outcome: success rate, average steps to success (None when no episode
        succeeded), mean return and mean length."""
        avg = self.avg_steps
        return {
            "episodes": self.episodes,
            "success_rate": self.success_rate,
            "avg_steps": None if np.isnan(avg) else avg,
            "mean_return": float(self.ret.mean()),
            "mean_length": float(self.length.mean()),
        }


#: The per-step fields :func:`play_episodes` can record: the step's inputs and outputs and the
#: true positions before (``positions``) and after (``next_positions``) the joint move.
STEP_FIELDS = ("actions", "sent", "received", "positions", "next_positions", "obs", "value")


def play_episodes(
    team: TeamAgent | Policy,
    config: Config | GridConfig,
    episodes: int,
    seed: int = EVAL_SEED,
    greedy: bool = False,
    ablate: str = "none",
    record: Sequence[str] = (),
    observe: Callable[[], dict[str, torch.Tensor]] | None = None,
    greedy_messages: bool | None = None,
) -> Trace:
    """Play one episode in each of ``episodes`` environments of ``config`` with ``team`` (a
    learned agent, which needs a :class:`Config`, or a policy) and return the :class:`Trace`,
    with the per-step ``record`` fields and whatever ``observe()`` returns after each step
    (``(B, ...)`` tensors, e.g. a model's internals caught by forward hooks). ``greedy`` takes
    the argmax action, ``greedy_messages`` (default: the same) the argmax message. Same team,
    config, episodes and seed: the same numbers."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an int >= 1, got {episodes!r}")
    unknown = [r for r in record if r not in STEP_FIELDS]
    if unknown:
        raise ValueError(f"unknown fields to record {unknown}: choose from {STEP_FIELDS}")
    if isinstance(team, TeamAgent):
        if not isinstance(config, Config):
            raise ValueError("a learned agent plays under a Config (it sets the frame stack)")
        runner: Runner | PolicyRunner = Runner(
            team, config, episodes, seed, ablate, greedy, greedy_messages
        )
        talks = team.talks
    else:
        if ablate != "none" or greedy:
            raise ValueError("a policy has no messages to ablate and no distribution to argmax")
        env = config.env_config() if isinstance(config, Config) else config
        runner = PolicyRunner(team, env, episodes, seed, getattr(config, "device", "cpu"))
        talks = False
    if not talks and any(r in ("sent", "received") for r in record):
        raise ValueError("'sent' and 'received' need a team that talks")
    runner.reset()
    core = runner.core
    env_config = core.config
    goals = core.goals.long().clone()
    swap = core.swap.clone()
    alive = torch.ones(episodes, dtype=torch.bool, device=core.device)
    success = torch.zeros_like(alive)
    final = torch.full((episodes, NUM_AGENTS), -1, dtype=torch.long, device=core.device)
    length = torch.zeros(episodes, dtype=torch.long, device=core.device)
    ret = torch.zeros(episodes, device=core.device)
    cols: dict[str, list[torch.Tensor]] = {"episode": [], "step": []}
    for t in range(env_config.max_cycles):
        before = core.agents.long().clone()
        tr = runner.step(autoreset=False)
        idx = alive.nonzero().squeeze(1)
        available = {
            "actions": tr.actions,
            "sent": tr.messages,
            "received": tr.received,
            "positions": before,
            "next_positions": core.agents.long(),
            "value": tr.value,
            "obs": tr.stack[..., -env_config.obs_dim :],
        }
        fields = {name: available[name] for name in record}
        if observe is not None:
            fields.update(observe())
        for name, value in fields.items():
            cols.setdefault(name, []).append(value.index_select(0, idx).cpu().clone())
        cols["episode"].append(idx.cpu())
        cols["step"].append(torch.full_like(idx, t).cpu())
        won = tr.terminated & alive
        if bool(won.any()):  # which goal each agent stands on at the success step
            on = (core.agents.long().unsqueeze(2) == goals.unsqueeze(1)).all(-1)  # (E, a, g)
            final[won] = on[won].long().argmax(-1)
        ret += tr.reward * alive
        length += alive.long()
        success |= won
        alive &= ~tr.done
        if not bool(alive.any()):
            break
    flat = {k: torch.cat(v).numpy() for k, v in cols.items()}
    order = np.lexsort((flat["step"], flat["episode"]))  # by episode, then step
    flat = {k: v[order] for k, v in flat.items()}
    episode, step = flat.pop("episode"), flat.pop("step")
    return Trace(
        success=success.cpu().numpy(),
        length=length.cpu().numpy(),
        ret=ret.cpu().numpy(),
        goals=goals.cpu().numpy(),
        swap=swap.cpu().numpy(),
        final_goal=final.cpu().numpy(),
        episode=episode,
        step=step,
        steps=flat,
        grid_size=env_config.grid_size,
        partially_observable=env_config.partially_observable,
    )


# endregion
