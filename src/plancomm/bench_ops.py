"""Operator counts (``python -m plancomm bench --ops``): the torch operators each model's
rolling trainer dispatches per acting step and per update; exact counts, not times, so they
are the same on every machine (apart from :mod:`plancomm.bench`, which measures time)."""

from __future__ import annotations

import platform
from collections.abc import Callable

import torch

#: The models :func:`acting_ops` counts (``bench --ops``), in the book's order.
OPS_MODELS = ("nocomm", "ldc", "ic")
#: The parts of one update, in the order ``train`` runs them.
UPDATE_PARTS = ("loss forward", "zero_grad", "backward", "clip", "adam")


def _op_counter():
    """A :class:`~torch.utils._python_dispatch.TorchDispatchMode` that counts every operator
    dispatched while it is active (forward, backward and optimiser alike) by ``(part, op)``,
    ``part`` being the innermost label on ``counter.parts``: counts, not times, so the same
    code on the same inputs gives the same numbers on every machine and every call."""
    from collections import Counter

    from torch.utils._python_dispatch import TorchDispatchMode

    class OpCounter(TorchDispatchMode):
        def __init__(self) -> None:
            super().__init__()
            self.counts: Counter[tuple[str, str]] = Counter()
            self.parts: list[str] = ["runner"]

        def __torch_dispatch__(self, func, types, args=(), kwargs=None):
            if func.namespace != "profiler":  # record_function markers are not operators
                self.counts[self.parts[-1], func.overloadpacket._qualified_op_name] += 1
            return func(*args, **(kwargs or {}))

        def labelled(self, part: str, fn: Callable) -> Callable:
            """``fn``, with the ops it dispatches counted under ``part``."""

            def call(*args, **kwargs):
                self.parts.append(part)
                try:
                    return fn(*args, **kwargs)
                finally:
                    self.parts.pop()

            return call

        def label_modules(self, agent: torch.nn.Module) -> list:
            """Count the agent's forward passes under ``forward.<child>`` for each child
            module it calls (what a child calls of another, e.g. Intention Communication's
            ITGM calling the policy head, stays with the caller) and ``forward`` for its own
            ops; returns the hooks' handles."""

            def enter(name: str):
                def hook(module, args) -> None:
                    top = self.parts[-1]
                    self.parts.append(name if module is agent or top == "forward" else top)

                return hook

            def leave(module, args, out) -> None:  # returns None: the output is kept
                self.parts.pop()

            handles = [agent.register_forward_pre_hook(enter("forward"))]
            handles += [
                child.register_forward_pre_hook(enter(f"forward.{name}"))
                for name, child in agent.named_children()
            ]
            return handles + [m.register_forward_hook(leave) for m in (agent, *agent.children())]

    return OpCounter()


def _by(counts, index: int) -> dict[str, int]:
    """``(part, op)`` counts summed by part (``index`` 0) or by op (1), largest first."""
    from collections import Counter

    out: Counter[str] = Counter()
    for key, n in counts.items():
        out[key[index]] += n
    return dict(sorted(out.items(), key=lambda kv: (-kv[1], kv[0])))


def acting_ops(
    model: str,
    num_envs: int = 64,
    grid_size: int = 10,
    vision_range: int | None = 2,
    steps: int = 20,
    seed: int = 0,
    **settings,
) -> dict:
    """The torch (aten) operators the batched trainer of ``model`` dispatches, under the
    ``rolling`` scheme with the model's default message space (``settings``: any further
    :class:`~plancomm.config.Config` fields), counted with a ``TorchDispatchMode``: exact,
    and the same on every call with the same arguments (the counts do not depend on
    ``num_envs``). An operator is counted as the program dispatches it, after autograd and
    after composite operators are decomposed (``matmul`` counts as the ``expand``, ``view``
    and ``bmm`` it runs), not the operators a kernel calls inside itself.

    Acting is ``Runner.step`` as ``train`` runs it (training runner, auto-reset, under
    ``torch.no_grad``), counted over ``steps`` steps after a reset: the forward pass, the
    sampling of actions and messages, frame stacks and message passing, and the environment
    core (``step``, ``observe``, ``reset_envs``), which ``ops_per_step_env`` counts apart.
    ``ops_per_step_acting`` (with ``parts``, where its ops go, and ``top_ops``, the ten most
    dispatched operators) is a step that ends no episode, the cheapest measured: a step that
    ends episodes also resets them (``ops_per_step_acting_mean`` averages every step measured).

    An update is what ``train`` does with one rollout: the loss's forward pass, ``zero_grad``,
    the backward pass, the gradient clip and Adam's step (``update_parts``), counted on the
    second update (the first one creates Adam's state); ``ops_per_update_returns`` is the
    rollout's own work outside its acting steps (stacking the ``rollout_steps`` transitions,
    the value of the last state and GAE)."""
    from . import rollout
    from .a2c import a2c_loss, collect_rollout
    from .config import Config, make_agent, seed_everything

    if model not in OPS_MODELS:
        raise ValueError(f"model must be one of {', '.join(OPS_MODELS)}, got {model!r}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    cfg = Config(
        model=model,
        scheme="rolling",
        grid_size=grid_size,
        vision_range=vision_range,
        num_envs=num_envs,
        seed=seed,
        **settings,
    )
    seed_everything(cfg.seed)
    agent = make_agent(cfg).to(cfg.device)
    optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    runner = rollout.Runner(agent, cfg, cfg.num_envs, seed=cfg.seed, training=True)
    counter = _op_counter()
    for name in ("step", "observe", "reset_envs"):  # this runner's core only
        setattr(runner.core, name, counter.labelled("env", getattr(runner.core, name)))

    # region: ops-acting
    per_step, ended = [], 0
    hooks = counter.label_modules(agent)
    sample = rollout.sample_categorical  # the runner's draws (the ITGM's stay in the forward)
    rollout.sample_categorical = counter.labelled("sampling", sample)
    try:
        runner.reset()
        for _ in range(steps):
            before = counter.counts.copy()
            with counter:
                tr = runner.step(autoreset=True)
            per_step.append(counter.counts - before)
            ended += bool(tr.done.any())
    finally:
        rollout.sample_categorical = sample
        for hook in hooks:
            hook.remove()
    steady = min(per_step, key=lambda c: c.total())
    parts = _by(steady, 0)
    # endregion

    # region: ops-update
    def update(batch) -> None:  # train()'s update of one batch
        loss, _, _ = counter.labelled("loss forward", a2c_loss)(agent, batch, cfg)
        counter.labelled("zero_grad", optimizer.zero_grad)(set_to_none=True)
        counter.labelled("backward", loss.backward)()
        if cfg.max_grad_norm is not None:
            clip = counter.labelled("clip", torch.nn.utils.clip_grad_norm_)
            clip(agent.parameters(), cfg.max_grad_norm)
        counter.labelled("adam", optimizer.step)()

    runner.step = counter.labelled("acting", runner.step)  # counted above
    update(collect_rollout(runner))  # the warm-up: Adam's state
    counter.counts.clear()
    with counter:
        update(counter.labelled("returns", collect_rollout)(runner))
    spent = _by(counter.counts, 0)
    update_parts = {p: spent[p] for p in UPDATE_PARTS if p in spent}
    # endregion
    return {
        "model": model,
        "ops_per_step_acting": steady.total(),
        "ops_per_step_env": parts.get("env", 0),
        "ops_per_update": sum(update_parts.values()),
        "top_ops": list(_by(steady, 1).items())[:10],
        "parts": parts,
        "update_parts": update_parts,
        "ops_per_update_returns": spent.get("returns", 0),
        "ops_per_step_acting_mean": round(sum(c.total() for c in per_step) / steps, 2),
        "steps_ending_episodes": ended,
        "num_envs": cfg.num_envs,
        "steps": steps,
        "rollout_steps": cfg.rollout_steps,
        "grid_size": cfg.grid_size,
        "vision_range": cfg.vision_range,
        "message_space": [cfg.message_range, cfg.message_count] if cfg.talks else None,
        "seed": seed,
        "device": cfg.device,
    }


def run_ops(
    models: tuple[str, ...] = OPS_MODELS,
    num_envs: int = 64,
    steps: int = 20,
    seed: int = 0,
    **settings,
) -> dict:
    """:func:`acting_ops` for each of ``models`` (one torch thread), with the machine it ran
    on; the JSON line of ``bench --ops`` (``ops_per_step_acting``, ``ops_per_step_env`` and
    ``ops_per_update`` per model, and every model's full result under ``ops``)."""
    torch.set_num_threads(1)  # counts do not depend on it; the wall time on a busy CPU does
    runs = {m: acting_ops(m, num_envs=num_envs, steps=steps, seed=seed, **settings) for m in models}
    return {
        **{
            key: {m: r[key] for m, r in runs.items()}
            for key in ("ops_per_step_acting", "ops_per_step_env", "ops_per_update")
        },
        "ops": runs,
        "torch_version": torch.__version__,
        "machine": platform.machine(),
        "python": platform.python_version(),
    }


def format_ops(result: dict) -> str:
    """``bench --ops``'s table: one line per model."""
    first = next(iter(result["ops"].values()))
    view = "full view" if first["vision_range"] is None else f"vision {first['vision_range']}"
    lines = [
        f"torch operators dispatched by the rolling trainer ({first['grid_size']}x"
        f"{first['grid_size']} {view}, B = {first['num_envs']}; counts, torch "
        f"{result['torch_version']})",
        f"{'model':>6}{'acting/step':>13}{'env/step':>10}{'update':>9}   most dispatched per step",
    ]
    for model, r in result["ops"].items():
        top = ", ".join(f"{op.removeprefix('aten::')} {n}" for op, n in r["top_ops"][:4])
        lines.append(
            f"{model:>6}{r['ops_per_step_acting']:>13,}{r['ops_per_step_env']:>10,}"
            f"{r['ops_per_update']:>9,}   {top}"
        )
    return "\n".join(lines)
