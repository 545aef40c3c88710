"""The paper's A2C (Section 3.3 and Table 7), on the batched core, in one readable file.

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
Truncation at ``max_cycles`` is treated like an episode end in both schemes (no bootstrap
beyond it), so both learn the same finite-horizon objective.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import random
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from torch import nn

from .agents.common import FrameStack, log_prob_entropy, sample_categorical
from .agents.intention import IntentionAgent
from .agents.ldc import LDCAgent
from .agents.nocomm import NoCommAgent
from .env.core import GridConfig, GridCore

MODELS = ("nocomm", "ldc", "ic")
SCHEMES = ("episode", "rolling")
ABLATIONS = ("none", "zero", "one", "shuffle", "random")


@dataclass
class Config:
    """Every setting of a training run. Defaults are the paper's where it states one."""

    model: Literal["nocomm", "ldc", "ic"] = "ldc"
    """Which agent: ``nocomm``, ``ldc`` (emergent messages) or ``ic`` (Intention Comm.)."""
    grid_size: int = 6
    """X of the X x X grid."""
    vision_range: int | None = None
    """None: fully observable; an int: partial observability with that Chebyshev radius."""
    max_cycles: int = 200
    """Episode step limit (Table 7's T_max)."""
    obs_encoding: Literal["relative", "absolute"] = "relative"
    """Observation coordinates; the appendix says absolute coordinates failed for LDC."""
    shuffle_goals: bool = True
    """The paper's symmetry-breaking goal-order shuffle for agent 1."""
    forced_communication: bool = False
    """The appendix's variant where each agent sees only its teammate's goal."""
    scheme: Literal["episode", "rolling"] = "episode"
    """``episode``: Monte-Carlo returns per finished batch of episodes (the paper's);
    ``rolling``: T-step bootstrapped GAE returns (modern A2C)."""
    num_envs: int = 1
    """Environments stepped together (B). With ``episode``, episodes per update: 1 is the
    paper's regime (the book uses ``experiments.SCHEME_SETTINGS``: 16, and 64 for rolling)."""
    total_env_steps: int = 2_000_000
    """Training length in environment steps (one step = one joint action in one env)."""
    rollout_steps: int = 20
    """T, steps per update of the ``rolling`` scheme."""
    gae_lambda: float = 0.95
    """GAE's lambda (``rolling`` only)."""
    gamma: float = 0.99
    """Discount factor (Table 7)."""
    lr: float = 1e-3
    """Initial learning rate lr_0 (Table 7)."""
    lr_final: float = 1e-5
    """Floor of the linear decay: the text's clip at 1e-5 (Table 7 prints 1e-4 as final)."""
    critic_coef: float = 0.5
    """c_v, critic loss coefficient (Table 7)."""
    message_coef: float = 0.1
    """beta, multiplies the message policy-gradient term (Table 7)."""
    entropy_coef: float = 0.01
    """c_H, entropy bonus on the action policy (not stated in the paper)."""
    message_entropy_coef: float = 0.0
    """Entropy bonus on the message policy (not stated in the paper)."""
    max_grad_norm: float | None = 0.5
    """Global gradient-norm clip; None disables it (not stated in the paper)."""
    normalize_advantages: bool = False
    """Standardise advantages per batch (not stated in the paper)."""
    frames: int = 4
    """F, observations stacked as the policy input (Table 7)."""
    hidden: int = 64
    """Width of the hidden layers (Table 7)."""
    layers: int = 2
    """Number of hidden layers (Table 7)."""
    message_range: int = 2
    """K, symbols per message token (LDC: 2, a single bit)."""
    message_count: int = 1
    """M, message tokens per step (LDC: 1)."""
    horizon: int = 3
    """H, the ITGM's imagined steps (Intention Communication only; Table 7)."""
    straight_through: bool = True
    """Intention Communication: let the message loss reach pi_act through the imagined
    actions (straight-through estimator), as the paper's step 7 says."""
    seed: int = 0
    """Seeds the weights, the environments and every sample."""
    eval_episodes: int = 1000
    """Episodes of the final evaluation written to eval.json."""
    device: str = "cpu"
    """Torch device for the environments and the networks."""
    extra: dict = field(default_factory=dict)
    """Model-specific settings (used by later models), kept in config.json."""

    def __post_init__(self) -> None:
        checks = {
            "model": (self.model in MODELS, "one of nocomm, ldc, ic"),
            "horizon": (self.horizon >= 1, ">= 1"),
            "scheme": (self.scheme in SCHEMES, "'episode' or 'rolling'"),
            "num_envs": (isinstance(self.num_envs, int) and self.num_envs >= 1, "an int >= 1"),
            "total_env_steps": (self.total_env_steps >= 1, ">= 1"),
            "rollout_steps": (self.rollout_steps >= 1, ">= 1"),
            "gamma": (0.0 <= self.gamma <= 1.0, "in [0, 1]"),
            "gae_lambda": (0.0 <= self.gae_lambda <= 1.0, "in [0, 1]"),
            "lr": (self.lr > 0, "> 0"),
            "lr_final": (0 <= self.lr_final <= self.lr, "in [0, lr]"),
            "frames": (self.frames >= 1, ">= 1"),
            "hidden": (self.hidden >= 1, ">= 1"),
            "layers": (self.layers >= 1, ">= 1"),
            "max_grad_norm": (self.max_grad_norm is None or self.max_grad_norm > 0, "None or > 0"),
            "message_range": (self.message_range >= 2, ">= 2"),
            "message_count": (self.message_count >= 1, ">= 1"),
            "eval_episodes": (self.eval_episodes >= 1, ">= 1"),
        }
        for name, (ok, allowed) in checks.items():
            if not ok:
                raise ValueError(f"{name} must be {allowed}, got {getattr(self, name)!r}")
        self.env_config()  # validates the environment arguments

    def env_config(self) -> GridConfig:
        """The environment this run trains on."""
        return GridConfig(
            grid_size=self.grid_size,
            vision_range=self.vision_range,
            max_cycles=self.max_cycles,
            obs_encoding=self.obs_encoding,
            shuffle_goals=self.shuffle_goals,
            forced_communication=self.forced_communication,
        )

    def to_dict(self) -> dict:
        """A JSON-ready dict of every field."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Config:
        """Inverse of :meth:`to_dict`; unknown keys are a ValueError."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown config keys {sorted(unknown)}")
        return cls(**data)


def seed_everything(seed: int) -> None:
    """The one seeding function: Python, NumPy and torch's global generators."""
    random.seed(seed)
    np.random.seed(seed % (2**32))  # noqa: NPY002 - seeds legacy global users too
    torch.manual_seed(seed)


def make_agent(cfg: Config) -> nn.Module:
    """The agent ``cfg.model`` names, sized for ``cfg``'s environment."""
    obs_dim = cfg.env_config().obs_dim
    if cfg.model == "nocomm":
        return NoCommAgent(obs_dim, cfg.frames, cfg.hidden, cfg.layers)
    if cfg.model == "ldc":
        return LDCAgent(
            obs_dim, cfg.frames, cfg.hidden, cfg.layers, cfg.message_range, cfg.message_count
        )
    return IntentionAgent.from_config(cfg)


def linear_lr(cfg: Config, progress: float) -> float:
    """The paper's schedule ``lr_0 (1 - progress)`` clipped below at ``lr_final``; progress is
    the fraction of the training budget (env steps) spent."""
    return max(cfg.lr * (1.0 - progress), cfg.lr_final)


def discounted_returns(rewards: torch.Tensor, valid: torch.Tensor, gamma: float) -> torch.Tensor:
    """Monte-Carlo returns ``G_t = r_t + gamma G_{t+1}`` for ``(T, B)`` rewards of whole
    episodes; ``valid`` marks the steps of each episode (a prefix of each column)."""
    returns = torch.zeros_like(rewards)
    running = torch.zeros_like(rewards[0])
    for t in range(rewards.shape[0] - 1, -1, -1):
        running = (rewards[t] + gamma * running) * valid[t]
        returns[t] = running
    return returns


def gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float,
    lam: float,
) -> torch.Tensor:
    """Generalised advantage estimates for ``(T, B, agents)`` values and ``(T, B)`` rewards and
    dones (an episode ending at step t does not bootstrap beyond it)."""
    adv = torch.zeros_like(values)
    running = torch.zeros_like(values[0])
    next_value = last_value
    for t in range(rewards.shape[0] - 1, -1, -1):
        cont = (1.0 - dones[t].float()).unsqueeze(-1)
        delta = rewards[t].unsqueeze(-1) + gamma * next_value * cont - values[t]
        running = delta + gamma * lam * cont * running
        adv[t] = running
        next_value = values[t]
    return adv


class Runner:
    """Plays a team of agents in ``num_envs`` environments: frame stacks, message passing
    (agent i's message at t is agent j's input at t+1), sampling and message ablations."""

    def __init__(
        self,
        agent: nn.Module,
        cfg: Config,
        num_envs: int,
        seed: int,
        ablate: str = "none",
        greedy: bool = False,
    ) -> None:
        if ablate not in ABLATIONS:
            raise ValueError(f"ablate must be one of {', '.join(ABLATIONS)}, got {ablate!r}")
        if ablate == "shuffle" and num_envs < 2:
            raise ValueError(
                f"ablate='shuffle' hears another environment's message: it needs at least 2 "
                f"environments (episodes), got {num_envs}"
            )
        self.agent, self.cfg, self.ablate, self.greedy = agent, cfg, ablate, greedy
        self.device = torch.device(cfg.device)
        self.core = GridCore(cfg.env_config(), num_envs=num_envs, device=self.device, seed=seed)
        self.generator = torch.Generator(device=self.device).manual_seed(seed + 7919)
        self.num_envs = num_envs
        self.talks = getattr(agent, "message_count", 0) > 0
        self.m_count = max(getattr(agent, "message_count", 0), 1)
        self.m_range = max(getattr(agent, "message_range", 0), 2)
        self.stack = FrameStack(num_envs, self.core.config.obs_dim, cfg.frames, self.device)
        self.sent = torch.zeros(num_envs, 2, self.m_count, dtype=torch.long, device=self.device)
        # The shuffle ablation hears another environment's (another episode's) message at the
        # same step: a fixed derangement of the environments.
        self._perm = (torch.arange(num_envs, device=self.device) + 1) % num_envs

    def reset(self) -> None:
        """Start every environment afresh: new stacks, no messages received yet."""
        self.stack.reset(self.core.reset())
        self.sent.zero_()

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
        return torch.randint(
            0, self.m_range, heard.shape, generator=self.generator, device=self.device
        )

    @torch.no_grad()
    def step(self, autoreset: bool) -> dict[str, torch.Tensor]:
        """One joint step in every environment; returns the transition's tensors."""
        stack, heard = self.stack.buffer, self.received()
        out = self.agent(stack, heard, generator=self.generator, greedy=self.greedy)
        actions = sample_categorical(out.action_logits, self.generator, self.greedy)
        reward, terminated, truncated = self.core.step(actions)
        done = terminated | truncated
        record = {
            "stack": stack,
            "received": heard,
            "actions": actions,
            "reward": reward,
            "terminated": terminated,
            "done": done,
            "value": out.value,
        }
        for key, value in (out.replay or {}).items():
            record[f"replay_{key}"] = value
        if out.message_logits is not None:
            messages = sample_categorical(out.message_logits, self.generator, self.greedy)
            record["messages"] = messages
            self.sent = messages
        obs = self.core.observe()
        if autoreset and bool(done.any()):
            self.core.reset_envs(done)
            obs = self.core.observe()  # the new episodes' first frames where done
            self.stack.push(obs)
            self.stack.reset(obs, done)
            self.sent = torch.where(done.view(-1, 1, 1), 0, self.sent)
        else:
            self.stack.push(obs)
        return record


# ---------------------------------------------------------------------------- one update
def collect_episodes(runner: Runner) -> dict[str, torch.Tensor]:
    """``episode`` scheme: play one episode in every environment, in lockstep, to its end.

    Returns the stacked transitions ``(T, B, ...)`` with ``valid`` marking each episode's steps
    and Monte-Carlo ``returns``."""
    runner.reset()
    steps, alive = [], torch.ones(runner.num_envs, dtype=torch.bool, device=runner.device)
    for _ in range(runner.cfg.max_cycles):
        record = runner.step(autoreset=False)
        record["valid"] = alive.clone()
        steps.append(record)
        alive &= ~record["done"]
        if not bool(alive.any()):
            break
    batch = {k: torch.stack([s[k] for s in steps]) for k in steps[0]}
    batch["returns"] = discounted_returns(
        batch["reward"], batch["valid"].float(), runner.cfg.gamma
    ).unsqueeze(-1).expand_as(batch["value"])  # fmt: skip
    return batch


def collect_rollout(runner: Runner) -> dict[str, torch.Tensor]:
    """``rolling`` scheme: ``rollout_steps`` steps in every environment (auto-reset), with
    GAE advantages bootstrapped from the value of the state after the last step."""
    steps = [runner.step(autoreset=True) for _ in range(runner.cfg.rollout_steps)]
    batch = {k: torch.stack([s[k] for s in steps]) for k in steps[0]}
    with torch.no_grad():
        last_value = runner.agent(
            runner.stack.buffer, runner.received(), generator=runner.generator
        ).value
    adv = gae(
        batch["reward"], batch["value"], batch["done"], last_value,
        runner.cfg.gamma, runner.cfg.gae_lambda,
    )  # fmt: skip
    batch["returns"] = adv + batch["value"]
    batch["valid"] = torch.ones_like(batch["done"])
    return batch


def a2c_terms(agent: nn.Module, batch: dict[str, torch.Tensor], cfg: Config):
    """The terms of the A2C loss of one batch, as tensors that keep their gradients (the
    actor, critic, entropy and, for agents that talk, message terms), and the entries used."""
    valid = batch["valid"].reshape(-1)
    idx = valid.nonzero().squeeze(1)

    def flat(name: str) -> torch.Tensor:
        x = batch[name]
        return x.reshape(-1, *x.shape[2:]).index_select(0, idx)

    replay = {k[len("replay_") :]: flat(k) for k in batch if k.startswith("replay_")}
    out = agent(flat("stack"), flat("received"), **replay)
    returns = flat("returns")
    logp, entropy = log_prob_entropy(out.action_logits, flat("actions"))
    advantage = returns - out.value.detach()
    if cfg.normalize_advantages and advantage.numel() > 1:
        advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
    terms = {
        "actor_loss": -(advantage * logp).mean(),
        "critic_loss": (returns - out.value).pow(2).mean(),
        "entropy": entropy.mean(),
    }
    if out.message_logits is not None:
        m_logp, m_entropy = log_prob_entropy(
            out.message_logits, flat("messages"), via_logsumexp=cfg.model == "ic"
        )
        terms["message_loss"] = -(advantage * m_logp.sum(-1)).mean()
        terms["message_entropy"] = m_entropy.mean()
    return terms, int(idx.numel())


def a2c_loss(agent: nn.Module, batch: dict[str, torch.Tensor], cfg: Config):
    """The A2C loss of one batch and its parts (for logging)."""
    parts, used = a2c_terms(agent, batch, cfg)
    loss = (
        parts["actor_loss"] + cfg.critic_coef * parts["critic_loss"]
        - cfg.entropy_coef * parts["entropy"]
    )  # fmt: skip
    if "message_loss" in parts:
        loss = (
            loss + cfg.message_coef * parts["message_loss"]
            - cfg.message_entropy_coef * parts["message_entropy"]
        )  # fmt: skip
    parts["loss"] = loss
    return loss, {k: float(v.detach()) for k, v in parts.items()}, used


# ---------------------------------------------------------------------------- the loop
@dataclass
class TrainResult:
    """A trained agent and its learning curve (one dict per update)."""

    agent: nn.Module
    metrics: list[dict]
    config: Config
    wall_s: float


def train(cfg: Config, progress: bool = True, agent: nn.Module | None = None) -> TrainResult:
    """Train ``cfg.model`` with A2C for ``cfg.total_env_steps`` environment steps (or train a
    given ``agent``, e.g. a modified network for an experiment)."""
    from tqdm import tqdm  # text bars: no widget state saved into the notebooks

    seed_everything(cfg.seed)
    agent = (make_agent(cfg) if agent is None else agent).to(cfg.device)
    optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    runner = Runner(agent, cfg, cfg.num_envs, seed=cfg.seed)
    collect = collect_episodes if cfg.scheme == "episode" else collect_rollout
    if cfg.scheme == "rolling":
        runner.reset()
    metrics: list[dict] = []
    env_steps = episodes = 0
    start = time.perf_counter()
    bar = tqdm(
        total=cfg.total_env_steps, disable=not progress, unit="step", unit_scale=True,
        desc=f"{cfg.model} {cfg.grid_size}x{cfg.grid_size} seed {cfg.seed}", leave=False,
        mininterval=2.0,  # few refreshes: notebooks store every one of them
    )  # fmt: skip
    ep_return = torch.zeros(cfg.num_envs, device=runner.device)
    ep_length = torch.zeros(cfg.num_envs, device=runner.device)
    while env_steps < cfg.total_env_steps:
        lr = linear_lr(cfg, env_steps / cfg.total_env_steps)
        for group in optimizer.param_groups:
            group["lr"] = lr
        batch = collect(runner)
        loss, parts, _ = a2c_loss(agent, batch, cfg)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(agent.parameters(), cfg.max_grad_norm)
        optimizer.step()
        # episode statistics of this update
        valid = batch["valid"].float()
        if cfg.scheme == "episode":
            finished_success = (batch["terminated"] & batch["valid"]).any(0).float()
            returns = (batch["reward"] * valid).sum(0)
            lengths = valid.sum(0)
            successes, rets, lens = finished_success, returns, lengths
            new_steps = int(valid.sum())
        else:
            succ_list, ret_list, len_list = [], [], []
            for t in range(batch["reward"].shape[0]):
                ep_return += batch["reward"][t]
                ep_length += 1
                done = batch["done"][t]
                if bool(done.any()):
                    succ_list.append(batch["terminated"][t][done].float())
                    ret_list.append(ep_return[done].clone())
                    len_list.append(ep_length[done].clone())
                    ep_return[done] = 0.0
                    ep_length[done] = 0.0
            cat = lambda xs: torch.cat(xs) if xs else torch.zeros(0)  # noqa: E731
            successes, rets, lens = cat(succ_list), cat(ret_list), cat(len_list)
            new_steps = batch["reward"].numel()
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
    bar.close()
    return TrainResult(agent, metrics, cfg, time.perf_counter() - start)


# ---------------------------------------------------------------------------- evaluation
@torch.no_grad()
def evaluate(
    agent: nn.Module,
    cfg: Config,
    episodes: int = 1000,
    seed: int = 12345,
    greedy: bool = False,
    ablate: str = "none",
    record_protocol: bool = False,
) -> dict:
    """Success rate and average steps to success over ``episodes`` episodes (one per
    environment, in lockstep), with sampled or greedy actions and messages, and optionally a
    message ablation. With ``record_protocol`` also the counts of (received message, action)
    per agent, for Tables 1-2, over every step but each episode's first (where nothing has
    been received yet and the input is the all-zero message by construction)."""
    runner = Runner(agent, cfg, episodes, seed=seed, ablate=ablate, greedy=greedy)
    runner.reset()
    alive = torch.ones(episodes, dtype=torch.bool, device=runner.device)
    success = torch.zeros_like(alive)
    length = torch.zeros(episodes, dtype=torch.long, device=runner.device)
    ret = torch.zeros(episodes, device=runner.device)
    counts = torch.zeros(2, runner.m_range, 5, dtype=torch.long)  # agent, message, action
    for t in range(cfg.max_cycles):
        rec = runner.step(autoreset=False)
        if record_protocol and runner.talks and t > 0:  # at t = 0 nothing was received yet
            heard = rec["received"][alive][:, :, 0].cpu()  # first token
            acts = rec["actions"][alive].cpu()
            for i in range(2):
                flat = heard[:, i] * 5 + acts[:, i]
                counts[i] += torch.bincount(flat, minlength=runner.m_range * 5).view(-1, 5)
        ret += rec["reward"] * alive
        length += alive.long()
        success |= rec["terminated"] & alive
        alive &= ~rec["done"]
        if not bool(alive.any()):
            break
    s = success.cpu().numpy()
    out = {
        "episodes": episodes,
        "greedy": greedy,
        "ablate": ablate,
        "success_rate": float(s.mean()),
        "avg_steps": float(length.cpu().numpy()[s].mean()) if s.any() else None,
        "mean_return": float(ret.mean()),
        "mean_length": float(length.float().mean()),
    }
    if record_protocol and runner.talks:
        out["protocol_counts"] = counts.tolist()
    return out


# ---------------------------------------------------------------------------- run folders
def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def save_run(
    result: TrainResult, out_dir: Path, evaluation: dict | None = None, checkpoint: bool = True
) -> None:
    """Write ``config.json``, ``metrics.csv``, ``checkpoint.pt`` (unless ``checkpoint`` is
    False) and ``eval.json`` into ``out_dir``, each atomically."""
    out_dir.mkdir(parents=True, exist_ok=True)
    _atomic_write(out_dir / "config.json", json.dumps(result.config.to_dict(), indent=2))
    if result.metrics:
        import io

        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(result.metrics[0]))
        writer.writeheader()
        writer.writerows(  # 6 significant digits: plenty for curves, a third of the size
            {k: f"{v:.6g}" if isinstance(v, float) else v for k, v in row.items()}
            for row in result.metrics
        )
        _atomic_write(out_dir / "metrics.csv", buf.getvalue())
    if checkpoint:
        fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".checkpoint.pt.")
        os.close(fd)
        blob = {"state_dict": result.agent.state_dict(), "config": result.config.to_dict()}
        torch.save(blob, tmp)
        os.replace(tmp, out_dir / "checkpoint.pt")
    if evaluation is not None:
        _atomic_write(out_dir / "eval.json", json.dumps(evaluation, indent=2))


def load_run(run_dir: Path) -> tuple[nn.Module, Config]:
    """The agent and config saved in ``run_dir`` (``torch.load`` with ``weights_only=True``)."""
    path = Path(run_dir) / "checkpoint.pt"
    if not path.is_file():
        raise ValueError(f"no checkpoint.pt in run directory {str(run_dir)!r}")
    blob = torch.load(path, weights_only=True, map_location="cpu")
    cfg = Config.from_dict(blob["config"])
    agent = make_agent(cfg)
    agent.load_state_dict(blob["state_dict"])
    return agent, cfg
