"""Every setting of a training run, in one frozen dataclass that also drives the command line.

``Config`` extends the environment's :class:`~plancomm.env.core.GridConfig` with the learner's
settings, so each environment argument is defined (and documented) once. A field whose default
is ``None`` takes the model's or the update scheme's setting (``MESSAGE_SPACE``,
``SCHEME_SETTINGS``) when the config is built: ``Config(model="ic", scheme="rolling")`` is the
book's Intention Communication under the rolling scheme, and ``plancomm train --model ic
--scheme rolling`` builds exactly that config, because the command line's flags and defaults
are generated from these fields (:func:`field_docs` gives their help).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import itertools
import random
import textwrap
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from .env.core import GridConfig
from .names import CHANNELS, GRADIENT_CHANNELS, MESSAGE_SPACE, MODELS, SCHEMES, SOFT_BIT_MODELS

#: The settings each update scheme fills in where a field is left at None: the same for every
#: model (book chapter 02 measures why these and not the paper's one episode per update).
#: ``episode`` keeps the paper's reading of time-outs and of the schedule; ``rolling`` is the
#: corrected learner: a time-out bootstrapped with V(s_T) and a constant learning rate.
SCHEME_SETTINGS: dict[str, dict[str, float | int | bool | str]] = {
    "episode": {"num_envs": 16, "lr": 3e-3, "bootstrap_truncation": False, "lr_schedule": "linear"},
    "rolling": {
        "num_envs": 64,
        "lr": 1e-3,
        "bootstrap_truncation": True,
        "lr_schedule": "constant",
    },
}
#: The communication ingredients: loss terms that help messages mean something and receivers
#: listen, the same for every model that talks (each 0, off, by default).
INGREDIENTS = ("signalling_coef", "listening_coef", "autoencoder_coef")
#: Learning-rate schedules: the paper's linear decay, or none.
LR_SCHEDULES = ("linear", "constant")
#: Fields that take one of a fixed list of values (the command line offers them as choices).
CHOICES: dict[str, tuple[str, ...]] = {
    "model": MODELS,
    "scheme": SCHEMES,
    "lr_schedule": LR_SCHEDULES,
    "channel": CHANNELS,
}


# region: config
@dataclass(frozen=True)
class Config(GridConfig):
    """Every setting of a training run: the environment's (inherited) and the learner's.
    Defaults are the paper's where it states one; None means the model's or scheme's setting."""

    model: str = "ldc"
    """Which agent: ``nocomm``, ``ldc`` (emergent messages) or ``ic`` (Intention Comm.)."""
    scheme: str = "episode"
    """``episode``: Monte-Carlo returns per finished batch of episodes (the paper's);
    ``rolling``: T-step bootstrapped GAE returns (modern A2C)."""
    num_envs: int | None = None
    """Environments stepped together (B); with ``episode``, episodes per update (1 is the
    paper's regime). None: the scheme's setting (``SCHEME_SETTINGS``: 16 or 64)."""
    total_env_steps: int = 2_000_000
    """Training length in environment steps (one step = one joint action in one env)."""
    rollout_steps: int = 20
    """T, steps per update of the ``rolling`` scheme."""
    gae_lambda: float = 0.95
    """GAE's lambda (``rolling`` only)."""
    gamma: float = 0.99
    """Discount factor (Table 7)."""
    lr: float | None = None
    """Initial learning rate lr_0. None: the scheme's setting (1e-3 rolling, the paper's
    Table 7 value; 3e-3 episode)."""
    lr_final: float = 1e-5
    """Floor of the linear decay: the text's clip at 1e-5 (Table 7 prints 1e-4 as final)."""
    lr_schedule: str | None = None
    """``linear``: the paper's ``lr_0 (1 - e / E_total)`` decay to ``lr_final``; ``constant``:
    lr_0 throughout. None: the scheme's (episode linear, rolling constant)."""
    lr_decay_env_steps: int | None = None
    """Horizon of the linear decay in env steps. None: the whole run (the paper's, so a longer
    budget also slows the early learning); an int: a shape that does not depend on the budget
    (the floor is held after it)."""
    bootstrap_truncation: bool | None = None
    """A time-out is not a terminal state: at a truncation add gamma V(s_T) to the return
    (Pardo et al. 2018). None: the scheme's (rolling True; episode False, the paper's reading,
    which scores a time-out like an episode end)."""
    critic_coef: float = 0.5
    """c_v, critic loss coefficient (Table 7)."""
    message_coef: float = 0.1
    """beta, multiplies the message policy-gradient term (Table 7)."""
    entropy_coef: float = 0.01
    """c_H, entropy bonus on the action policy (not stated in the paper)."""
    message_entropy_coef: float = 0.0
    """Entropy bonus on the message policy (not stated in the paper)."""
    signalling_coef: float = 0.0
    """Positive signalling (Eccles et al. 2019): reward the batch estimate of the mutual
    information between a sender's message and its input, H(mean pi_msg) - mean H(pi_msg)."""
    listening_coef: float = 0.0
    """Positive listening (Eccles et al. 2019): reward the L1 distance between a receiver's
    action distribution given the message it heard and given silence."""
    autoencoder_coef: float = 0.0
    """Grounding (Lin et al. 2021): a decoder reconstructs the sender's newest observation frame
    from its message distribution; the squared error, times this, joins the loss."""
    channel: str = "discrete"
    """``discrete``: symbols trained by the message policy gradient (the paper's); ``dial``:
    DIAL's differentiable channel, the upper reference; ``straight-through``: discrete bits
    with the straight-through gradient (both: bits, rolling scheme, every talking model)."""
    channel_noise: float = 2.0
    """sigma of DIAL's discretise/regularise unit: a bit is sent as sigmoid(l + N(0, sigma^2))
    while training; evaluated, bits are discrete: drawn with P(1) = sigmoid(l) (sampled) or
    1[l > 0] (greedy, DIAL's own test-time rule)."""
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
    message_range: int | None = None
    """K, symbols per message token. None: the model's (LDC 2, a single bit; IC 8)."""
    message_count: int | None = None
    """M, message tokens per step. None: the model's (LDC 1; IC 8)."""
    horizon: int = 3
    """H, the ITGM's imagined steps (Intention Communication only; Table 7)."""
    straight_through: bool = True
    """Intention Communication: let the message loss reach pi_act through the imagined
    actions (straight-through estimator), as the paper's step 7 says."""
    seed: int = 0
    """Seeds the weights, the environments and every sample."""
    eval_episodes: int = 1000
    """Episodes of each final evaluation (``train``'s eval.json, ``reproduce``'s result.json)."""
    device: str = "cpu"
    """Torch device for the environments and the networks."""

    def __post_init__(self) -> None:
        super().__post_init__()  # the environment's arguments
        for name, allowed in CHOICES.items():  # the scheme before the fields it fills in
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"{name} must be one of {', '.join(allowed)}, got {getattr(self, name)!r}"
                )
            if name == "scheme":
                for field_name, value in SCHEME_SETTINGS[self.scheme].items():
                    if getattr(self, field_name) is None:
                        object.__setattr__(self, field_name, value)
        space = MESSAGE_SPACE[self.model]
        for name, value in zip(
            ("message_range", "message_count"), space or (None, None), strict=True
        ):
            if space is None and getattr(self, name) is not None:
                raise ValueError(
                    f"{name}={getattr(self, name)!r} is set, but model {self.model!r} sends no "
                    "messages: leave it unset (None)"
                )
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        talking = space is not None
        for name in ("message_entropy_coef", *INGREDIENTS):
            if not talking and getattr(self, name) != 0:
                raise ValueError(
                    f"{name}={getattr(self, name)!r} needs a model that talks, but "
                    f"{self.model!r} sends no messages: leave it at 0"
                )
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.channel in GRADIENT_CHANNELS:
            soft = self.model in SOFT_BIT_MODELS
            if not soft or self.message_range != 2 or self.scheme != "rolling":
                raise ValueError(
                    f"channel={self.channel!r} carries the receiver's gradient through bits: "
                    f"it needs a model that talks (ldc, ic) with message_range 2 under the "
                    f"rolling scheme, got model {self.model!r}, message_range "
                    f"{self.message_range!r}, scheme {self.scheme!r}"
                )
            for name in ("message_entropy_coef", *INGREDIENTS):
                if getattr(self, name) != 0:
                    raise ValueError(
                        f"{name}={getattr(self, name)!r} is a term of the discrete channel's "
                        f"message policy; channel={self.channel!r} trains messages by the "
                        f"receiver's gradient alone: leave it at 0"
                    )
        if self.channel != "dial" and self.channel_noise != 2.0:
            raise ValueError(
                f"channel_noise={self.channel_noise!r} is the noise of DIAL's channel; channel "
                f"{self.channel!r} has none of its own: leave it at 2.0 or use channel='dial'"
            )
        checks = {
            "horizon": (self.horizon >= 1, ">= 1"),
            "channel_noise": (self.channel_noise >= 0, ">= 0"),
            "num_envs": (_is_int(self.num_envs) and self.num_envs >= 1, "an int >= 1"),
            "total_env_steps": (
                _is_int(self.total_env_steps) and self.total_env_steps >= 1,
                "an int >= 1",
            ),
            "rollout_steps": (self.rollout_steps >= 1, ">= 1"),
            "gamma": (0.0 <= self.gamma <= 1.0, "in [0, 1]"),
            "gae_lambda": (0.0 <= self.gae_lambda <= 1.0, "in [0, 1]"),
            "lr": (self.lr > 0, "> 0"),
            "lr_final": (0 <= self.lr_final <= self.lr, "in [0, lr]"),
            "lr_decay_env_steps": (
                self.lr_decay_env_steps is None
                or (_is_int(self.lr_decay_env_steps) and self.lr_decay_env_steps >= 1),
                "None or an int >= 1",
            ),
            "frames": (self.frames >= 1, ">= 1"),
            "hidden": (self.hidden >= 1, ">= 1"),
            "layers": (self.layers >= 1, ">= 1"),
            "max_grad_norm": (self.max_grad_norm is None or self.max_grad_norm > 0, "None or > 0"),
            "message_range": (not talking or self.message_range >= 2, ">= 2"),
            "message_count": (not talking or self.message_count >= 1, ">= 1"),
            "eval_episodes": (self.eval_episodes >= 1, ">= 1"),
            "device": (_is_device_name(self.device), "'cpu', 'cuda' or 'cuda:N'"),
        }
        for name, (ok, allowed) in checks.items():
            if not ok:
                raise ValueError(f"{name} must be {allowed}, got {getattr(self, name)!r}")

    @property
    def talks(self) -> bool:
        """Whether this run's agents send messages."""
        return MESSAGE_SPACE[self.model] is not None

    def env_config(self) -> GridConfig:
        """The environment this run trains on (the inherited fields, as a ``GridConfig``)."""
        names = [f.name for f in dataclasses.fields(GridConfig)]
        return GridConfig(**{name: getattr(self, name) for name in names})

    def to_dict(self) -> dict:
        """A JSON-ready dict of every field."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Config:
        """Inverse of :meth:`to_dict`; unknown keys are a ValueError that names them."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown config keys {sorted(unknown)}: known are {sorted(known)}")
        return cls(**data)


# endregion


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def field_docs(cls: type = Config) -> dict[str, str]:
    """Each dataclass field's docstring (the string literal under it), read from the source of
    ``cls`` and its bases, so the command line's help and the book quote the same text."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        body = ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body
        for node, after in itertools.pairwise(body):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)
            ):
                docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def seed_everything(seed: int) -> None:
    """The one seeding function: Python, NumPy and torch's global generators."""
    random.seed(seed)
    np.random.seed(seed % (2**32))  # noqa: NPY002 - seeds legacy global users too
    torch.manual_seed(seed)


def _is_device_name(device: object) -> bool:
    if not isinstance(device, str):
        return False
    kind, _, index = device.partition(":")
    return (kind == "cpu" and not index) or (kind == "cuda" and (not index or index.isdigit()))


def check_device(device: str) -> torch.device:
    """The torch device ``device`` names, if this machine has it: a ValueError naming the
    device and what is available otherwise (checked where work starts, not in Config, so a
    run trained on a GPU still reads back on a laptop)."""
    if not _is_device_name(device):
        raise ValueError(f"device must be 'cpu', 'cuda' or 'cuda:N', got {device!r}")
    if device.startswith("cuda"):
        if not torch.cuda.is_available():
            raise ValueError(
                f"device={device!r} needs CUDA, but this torch ({torch.__version__}) sees no "
                "CUDA device on this machine: use device 'cpu'"
            )
        index = int(device.partition(":")[2] or 0)
        if index >= torch.cuda.device_count():
            raise ValueError(
                f"device={device!r}: this machine has {torch.cuda.device_count()} CUDA devices"
            )
    return torch.device(device)


def make_agent(cfg: Config) -> nn.Module:
    """The agent ``cfg.model`` names, sized for ``cfg``'s environment (each agent class builds
    itself from the config)."""
    from .agents import AGENT_CLASSES
    from .agents.common import MessageDecoder

    agent = AGENT_CLASSES[cfg.model].from_config(cfg)
    if cfg.autoencoder_coef > 0:  # the grounding ingredient's decoder, part of the agent
        agent.decoder = MessageDecoder(
            cfg.message_count * cfg.message_range, cfg.hidden, cfg.env_config().obs_dim
        )
    return agent
