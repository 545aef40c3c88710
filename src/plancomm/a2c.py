"""The paper's A2C (Section 3.3 and Table 7), on the batched core, readable top to bottom:
returns, the two collectors, the loss, the training loop.

Two update schemes share everything but how returns are formed:

* ``episode`` (the paper's: "Updates are performed at the end of each episode"): ``num_envs``
  episodes are played to their end in lockstep; Monte-Carlo discounted returns
  ``G_t = r_t + gamma G_{t+1}``; one update averages every step of every episode of the batch.
  With ``num_envs = 1`` this is the paper's one-episode-per-update regime exactly.
* ``rolling`` (the usual modern A2C): every ``rollout_steps`` steps, ``T``-step bootstrapped
  returns with GAE(lambda); episodes reset as they end.

The loss of one update, averaged over the valid (step, agent) entries of the batch:

    L = - A_t log pi(a_t)  - beta A_t sum_k log pi_msg(m_t^k)  + c_v (G_t - V(s_t))^2  - c_H H[pi]

with ``A_t = G_t - V(s_t)`` (detached in the actor terms), ``c_v = 0.5`` (Table 7), ``beta = 0.1``
(Table 7's "message loss coefficient": we read it as multiplying the message policy-gradient
term) and the entropy bonus ``c_H`` a named setting (the paper does not mention one).
A time-out at ``max_cycles`` is not a terminal state: with ``Config.bootstrap_truncation`` (the
``rolling`` scheme's default) the return of a truncated episode adds ``gamma V(s_T)``, the
critic's value of the state the time-out cut off (Pardo et al. 2018, "Time Limits in
Reinforcement Learning"); without it (the ``episode`` scheme's default, the paper's reading) a
time-out is scored like an episode end, and the critic, which cannot see the step count, must
explain a return that drops to nothing at an invisible deadline.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import torch
from torch import nn

from .agents.common import TeamAgent, log_prob_entropy
from .channels import GRADIENT_CHANNELS, channel_bits
from .config import Config, check_device, make_agent, seed_everything
from .names import SILENCE
from .rollout import Runner, Transition, stack_transitions


# region: linear-lr
def linear_lr(cfg: Config, progress: float) -> float:
    """The paper's schedule ``lr_0 (1 - progress)`` clipped below at ``lr_final``; progress is
    the fraction of the training budget (env steps) spent."""
    return max(cfg.lr * (1.0 - progress), cfg.lr_final)


def learning_rate(cfg: Config, env_steps: int) -> float:
    """The learning rate after ``env_steps``: constant, or the linear decay over the run or
    over ``cfg.lr_decay_env_steps`` (a shape that does not depend on the budget)."""
    if cfg.lr_schedule == "constant":
        return cfg.lr
    horizon = cfg.lr_decay_env_steps or cfg.total_env_steps
    return linear_lr(cfg, min(env_steps / horizon, 1.0))


# endregion


# region: returns
def discounted_returns(
    rewards: torch.Tensor,
    valid: torch.Tensor,
    gamma: float,
    bootstrap: torch.Tensor | None = None,
) -> torch.Tensor:
    """Monte-Carlo returns ``G_t = r_t + gamma G_{t+1}`` for ``(T, B)`` rewards of whole
    episodes; ``valid`` marks the steps of each episode (a prefix of each column). With
    ``bootstrap`` (``(T, B, ...)``, V(s_T) at a truncated episode's last step, else 0) the
    return there is ``r_T + gamma V(s_T)`` and the result takes its trailing shape."""
    shape = rewards.shape if bootstrap is None else bootstrap.shape
    extra = (1,) * (len(shape) - rewards.dim())
    r, v = rewards.view(*rewards.shape, *extra), valid.view(*valid.shape, *extra)
    returns = torch.zeros(shape, dtype=rewards.dtype, device=rewards.device)
    running = torch.zeros(shape[1:], dtype=rewards.dtype, device=rewards.device)
    for t in range(rewards.shape[0] - 1, -1, -1):
        tail = running if bootstrap is None else running + bootstrap[t]
        running = (r[t] + gamma * tail) * v[t]
        returns[t] = running
    return returns


# endregion


# region: gae
def gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float,
    lam: float,
    bootstrap: torch.Tensor | None = None,
) -> torch.Tensor:
    """Generalised advantage estimates for ``(T, B, agents)`` values and ``(T, B)`` rewards and
    dones: an episode ending at step t does not bootstrap from the next state (another
    episode's), but a truncated one adds ``gamma V(s_T)`` from ``bootstrap`` ``(T, B,
    agents)``, the value of the state the time-out cut off (0 elsewhere)."""
    adv = torch.zeros_like(values)
    running = torch.zeros_like(values[0])
    next_value = last_value
    for t in range(rewards.shape[0] - 1, -1, -1):
        cont = (1.0 - dones[t].float()).unsqueeze(-1)
        ahead = next_value * cont if bootstrap is None else next_value * cont + bootstrap[t]
        delta = rewards[t].unsqueeze(-1) + gamma * ahead - values[t]
        running = delta + gamma * lam * cont * running
        adv[t] = running
        next_value = values[t]
    return adv


# endregion


class Batch(NamedTuple):
    """One update's data: the stacked transitions ``(T, B, ...)``, which of their entries
    count, and the return targets ``G_t`` per agent."""

    steps: Transition
    """The transitions, ``(T, B, ...)``."""
    valid: torch.Tensor
    """``(T, B)``: the entries that belong to an episode (all of them under ``rolling``)."""
    returns: torch.Tensor
    """``(T, B, 2)``: the return each agent's critic regresses on and its advantage uses."""


# region: collect-episodes
def collect_episodes(runner: Runner) -> Batch:
    """``episode`` scheme: play one episode in every environment, in lockstep, to its end;
    Monte-Carlo returns over each episode's steps."""
    runner.reset()
    steps, valid = [], []
    alive = torch.ones(runner.num_envs, dtype=torch.bool, device=runner.device)
    for _ in range(runner.cfg.max_cycles):
        tr = runner.step(autoreset=False)
        steps.append(tr)
        valid.append(alive.clone())
        alive &= ~tr.done
        if not bool(alive.any()):
            break
    batch, mask = stack_transitions(steps), torch.stack(valid)
    if batch.bootstrap is None:
        returns = discounted_returns(batch.reward, mask.float(), runner.cfg.gamma)
        return Batch(batch, mask, returns.unsqueeze(-1).expand_as(batch.value))
    returns = discounted_returns(batch.reward, mask.float(), runner.cfg.gamma, batch.bootstrap)
    return Batch(batch, mask, returns)


# endregion


# region: collect-rollout
def collect_rollout(runner: Runner) -> Batch:
    """``rolling`` scheme: ``rollout_steps`` steps in every environment (auto-reset), with
    GAE advantages bootstrapped from the value of the state after the last step."""
    batch = stack_transitions(
        [runner.step(autoreset=True) for _ in range(runner.cfg.rollout_steps)]
    )
    with torch.no_grad():
        last_value = runner.agent(
            runner.stack.buffer, runner.received(), generator=runner.generator
        ).value
    adv = gae(
        batch.reward,
        batch.value,
        batch.done,
        last_value,
        runner.cfg.gamma,
        runner.cfg.gae_lambda,
        batch.bootstrap,
    )
    return Batch(batch, torch.ones_like(batch.done), adv + batch.value)


# endregion


def a2c_terms(agent: TeamAgent, batch: Batch, cfg: Config) -> tuple[dict[str, torch.Tensor], int]:
    """The terms of the A2C loss of one batch, as tensors that keep their gradients (the
    actor, critic, entropy and, for agents that talk, message terms), and the entries used."""
    if cfg.channel in GRADIENT_CHANNELS:
        return dial_terms(agent, batch, cfg)
    idx = batch.valid.reshape(-1).nonzero().squeeze(1)

    def flat(x: torch.Tensor | None) -> torch.Tensor | None:
        return None if x is None else x.reshape(-1, *x.shape[2:]).index_select(0, idx)

    s = batch.steps
    ev = agent.evaluate_actions(
        flat(s.stack), flat(s.received), flat(s.actions), flat(s.messages), flat(s.replay)
    )
    returns = flat(batch.returns)
    advantage = returns - ev.value.detach()
    if cfg.normalize_advantages and advantage.numel() > 1:
        advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
    terms = {
        "actor_loss": -(advantage * ev.log_prob).mean(),
        "critic_loss": (returns - ev.value).pow(2).mean(),
        "entropy": ev.entropy.mean(),
    }
    # region: message-terms
    if ev.message_log_prob is not None:  # a team that talks: the message policy's terms
        terms["message_loss"] = -(advantage * ev.message_log_prob).mean()
        terms["message_entropy"] = ev.message_entropy.mean()
        terms |= ingredient_terms(  # the communication ingredients that are switched on
            agent, cfg, ev, flat(s.stack), flat(s.actions), flat(s.messages), flat(s.replay)
        )
    # endregion
    return terms, int(idx.numel())


# region: dial
def dial_terms(agent: TeamAgent, batch: Batch, cfg: Config) -> tuple[dict[str, torch.Tensor], int]:
    """DIAL's update (the differentiable-channel reference; the straight-through channel's
    too): the rollout is replayed step by step, each agent hearing the bits its teammate's
    network sends *now* (the stored channel noise and imagined actions replayed), so the
    receiver's actor and critic losses reach the sender through the channel (back-propagation
    through the rollout's T steps; the message has no policy-gradient term of its own)."""
    s = batch.steps
    heard = s.received[0]  # what the first step heard: sent in the previous rollout (fixed)
    logits, values = [], []
    for t in range(s.reward.shape[0]):
        out = agent(s.stack[t], heard, replay=None if s.replay is None else s.replay[t])
        _, sent = channel_bits(out.message_logits, cfg, noise=s.messages[t])
        heard = torch.where(s.done[t].view(-1, 1, 1), SILENCE, sent.flip(1))  # a new episode
        logits.append(out.action_logits)
        values.append(out.value)
    action_logits, value = torch.stack(logits), torch.stack(values)
    logp, entropy = log_prob_entropy(action_logits, s.actions)
    advantage = batch.returns - value.detach()
    terms = {
        "actor_loss": -(advantage * logp).mean(),
        "critic_loss": (batch.returns - value).pow(2).mean(),
        "entropy": entropy.mean(),
    }
    return terms, int(batch.valid.sum())


# endregion


# region: ingredients
def ingredient_terms(agent: TeamAgent, cfg: Config, ev, stack, actions, messages, replay):
    """The communication ingredients' terms (only those switched on): positive signalling and
    positive listening (Eccles et al. 2019), and grounding by autoencoding (Lin et al. 2021)."""
    terms: dict[str, torch.Tensor] = {}
    probs = torch.softmax(ev.message_logits, dim=-1)  # (N, 2, M, K)
    if cfg.signalling_coef > 0:  # I(m; input) ~ H(mean pi_msg) - mean H(pi_msg), per token
        mean = probs.mean(0)
        h_mean = -(mean * mean.clamp_min(1e-12).log()).sum(-1)
        terms["signalling"] = h_mean.mean() - ev.message_entropy.mean()
    if cfg.listening_coef > 0:  # how far hearing the message moves the action distribution
        silent = agent.silence(stack.shape[0], stack.device)
        alone = agent.evaluate_actions(stack, silent, actions, messages, replay).action_logits
        moved = torch.softmax(ev.action_logits, -1) - torch.softmax(alone, -1).detach()
        terms["listening"] = moved.abs().sum(-1).mean()
    if cfg.autoencoder_coef > 0:  # the message must say what the sender sees
        frame = stack[..., -agent.decoder.out.out_features :]
        terms["autoencoder"] = (agent.decoder(probs.flatten(-2)) - frame).pow(2).mean()
    return terms


# endregion


def a2c_loss(
    agent: TeamAgent, batch: Batch, cfg: Config
) -> tuple[torch.Tensor, dict[str, float], int]:
    """The A2C loss of one batch, its parts (for logging) and the entries used."""
    parts, used = a2c_terms(agent, batch, cfg)
    loss = (
        parts["actor_loss"]
        + cfg.critic_coef * parts["critic_loss"]
        - cfg.entropy_coef * parts["entropy"]
    )
    # region: message-loss
    if "message_loss" in parts:
        loss = (
            loss
            + cfg.message_coef * parts["message_loss"]
            - cfg.message_entropy_coef * parts["message_entropy"]
        )
    # endregion
    for name, sign, coef in (
        ("signalling", -1, cfg.signalling_coef),
        ("listening", -1, cfg.listening_coef),
        ("autoencoder", 1, cfg.autoencoder_coef),
    ):
        if name in parts:  # the communication ingredients that are switched on
            loss = loss + sign * coef * parts[name]
    parts["loss"] = loss
    return loss, {k: float(v.detach()) for k, v in parts.items()}, used


# region: train-update
def update(
    agent: TeamAgent, optimizer: torch.optim.Optimizer, batch: Batch, cfg: Config, lr: float
) -> tuple[dict[str, float], int]:
    """One update at learning rate ``lr``: the A2C loss of ``batch``, its gradient, the
    gradient-norm clip, one Adam step. Returns the loss's parts and the entries used."""
    for group in optimizer.param_groups:
        group["lr"] = lr
    loss, parts, used = a2c_loss(agent, batch, cfg)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    if cfg.max_grad_norm is not None:
        nn.utils.clip_grad_norm_(agent.parameters(), cfg.max_grad_norm)
    optimizer.step()
    return parts, used


# endregion


@dataclass
class TrainResult:
    """A trained agent and its learning curve (one dict per update)."""

    agent: TeamAgent
    metrics: list[dict]
    config: Config
    wall_s: float


class _EpisodeTally:
    """Success, return and length of the episodes each update finished (``rolling`` episodes
    span updates, so their running sums are kept across batches)."""

    def __init__(self, num_envs: int, device: torch.device) -> None:
        self.ret = torch.zeros(num_envs, device=device)
        self.length = torch.zeros(num_envs, device=device)

    def finished(self, batch: Batch) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(success, return, length)`` of every episode that ended in ``batch``."""
        s = batch.steps
        valid = batch.valid.float()
        succ, rets, lens = [], [], []
        for t in range(s.reward.shape[0]):
            self.ret += s.reward[t] * valid[t]
            self.length += valid[t]
            done = s.done[t] & batch.valid[t]
            if bool(done.any()):
                succ.append(s.terminated[t][done].float())
                rets.append(self.ret[done].clone())
                lens.append(self.length[done].clone())
                self.ret[done] = 0.0
                self.length[done] = 0.0
        cat = lambda xs: torch.cat(xs) if xs else torch.zeros(0)  # noqa: E731
        return cat(succ), cat(rets), cat(lens)


def train(
    cfg: Config,
    progress: bool = True,
    agent: TeamAgent | None = None,
    on_update: Callable[[dict, TeamAgent], bool] | None = None,
    agent_factory: Callable[[Config], TeamAgent] | None = None,
) -> TrainResult:
    """Train ``cfg.model`` with A2C for ``cfg.total_env_steps`` environment steps (or train a
    given ``agent``, e.g. a modified network for an experiment). ``on_update(row, agent)``,
    if given, sees each update's metrics row and stops training early by returning True.
    ``agent_factory(cfg)``, if given, builds the agent in place of :func:`make_agent`, after
    the same seeding (so a variant class starts from the weights its seed gives it)."""
    from tqdm import tqdm  # text bars: no widget state saved into the notebooks

    if agent is not None and agent_factory is not None:
        raise ValueError("train takes an agent or an agent_factory, not both")
    device = check_device(cfg.device)
    seed_everything(cfg.seed)
    agent = ((agent_factory or make_agent)(cfg) if agent is None else agent).to(device)
    # region: train-optimizer
    optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    # endregion
    runner = Runner(agent, cfg, cfg.num_envs, seed=cfg.seed, training=True)
    collect = {"episode": collect_episodes, "rolling": collect_rollout}[cfg.scheme]
    runner.reset()
    tally = _EpisodeTally(cfg.num_envs, runner.device)
    metrics: list[dict] = []
    env_steps = episodes = 0
    start = time.perf_counter()
    bar = tqdm(
        total=cfg.total_env_steps,
        disable=not progress,
        unit="step",
        unit_scale=True,
        desc=f"{cfg.model} {cfg.grid_size}x{cfg.grid_size} seed {cfg.seed}",
        leave=False,
        mininterval=2.0,  # few refreshes: notebooks store every one of them
    )
    # region: train-schedule
    while env_steps < cfg.total_env_steps:
        lr = learning_rate(cfg, env_steps)
        batch = collect(runner)
        parts, new_steps = update(agent, optimizer, batch, cfg, lr)
        successes, rets, lens = tally.finished(batch)
        env_steps += new_steps
        episodes += int(successes.numel())
        row = {
            "update": len(metrics) + 1,
            "env_steps": env_steps,
            "episodes": episodes,
            "success_rate": float(successes.mean()) if successes.numel() else float("nan"),
            "mean_return": float(rets.mean()) if rets.numel() else float("nan"),
            "mean_length": float(lens.mean()) if lens.numel() else float("nan"),
            "lr": lr,
            "wall_s": round(time.perf_counter() - start, 3),
            **parts,
        }
        metrics.append(row)
        bar.update(new_steps)
        if len(metrics) % 20 == 0:
            bar.set_postfix(success=f"{row['success_rate']:.2f}")
        if on_update is not None and on_update(row, agent):
            break
    # endregion
    bar.close()
    return TrainResult(agent, metrics, cfg, time.perf_counter() - start)
