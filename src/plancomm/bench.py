"""Throughput benchmarks: numbers a reader can reproduce with ``python -m plancomm bench``."""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable

import numpy as np
import torch

from .env.core import GridConfig, GridCore
from .env.pettingzoo import GridWorldParallelEnv
from .names import NUM_ACTIONS

BATCH_SIZES = (1, 64, 1024, 8192)
TRAIN_BATCH = 256  # episodes per update of the batched-trainer benchmark


def _timed(step: Callable[[], int], seconds: float, warmup: int = 3) -> float:
    """Call ``step`` (which returns the env-steps it took) for about ``seconds``; steps/s."""
    for _ in range(warmup):
        step()
    done, start = 0, time.perf_counter()
    while True:
        done += step()
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return done / elapsed


def bench_pettingzoo(config: GridConfig, seconds: float, seed: int = 0) -> float:
    """Steps per second of the ParallelEnv, one env at a time, random actions, with resets."""
    env = GridWorldParallelEnv(**dataclasses.asdict(config))
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, NUM_ACTIONS, size=(4096, 2)).tolist()
    cursor = 0

    def chunk() -> int:
        nonlocal cursor
        for _ in range(256):
            a0, a1 = actions[cursor % 4096]
            cursor += 1
            env.step({"agent_0": a0, "agent_1": a1})
            if not env.agents:
                env.reset()
        return 256

    return _timed(chunk, seconds)


def bench_batched(
    config: GridConfig, num_envs: int, seconds: float, seed: int = 0, device: str = "cpu"
) -> float:
    """Env-steps per second of the batched core: random actions, auto-reset, observations."""
    core = GridCore(config, num_envs=num_envs, seed=seed, device=device)
    core.reset()
    gen = torch.Generator(device=device).manual_seed(seed)
    steps = max(1, 16384 // num_envs)

    @torch.inference_mode()
    def chunk() -> int:
        for _ in range(steps):
            actions = torch.randint(0, NUM_ACTIONS, (num_envs, 2), generator=gen, device=device)
            core.step_autoreset(actions)
        return steps * num_envs

    return _timed(chunk, seconds)


def run_benchmarks(
    config: GridConfig,
    seconds: float = 1.5,
    batch_sizes: tuple[int, ...] = BATCH_SIZES,
    device: str = "cpu",
) -> dict:
    """All environment benchmarks, measured in one run, with the machine they ran on. The
    batched core and trainer run on ``device``; the PettingZoo loop is a CPU loop by nature."""
    torch.set_num_threads(1)
    loop = bench_train_loop(config, seconds)
    batched = bench_train_batched(config, seconds, num_envs=TRAIN_BATCH, device=device)
    batched_ic = bench_train_batched(
        config, seconds, num_envs=TRAIN_BATCH, model="ic", device=device
    )
    return {
        "env_pettingzoo_steps_per_s": round(bench_pettingzoo(config, seconds)),
        "env_batched_steps_per_s": {
            str(b): round(bench_batched(config, b, seconds, device=device)) for b in batch_sizes
        },
        # Agent-steps: one agent acting once; a joint env step is two agent-steps.
        "train_loop_agent_steps_per_s": round(2 * loop),
        "train_batched_agent_steps_per_s": round(2 * batched),
        "train_batched_over_loop": round(batched / loop, 1),
        "train_batched_num_envs": TRAIN_BATCH,
        "train_batched_agent_steps_per_s_ic": round(2 * batched_ic),
        "train_batched_ldc_over_ic": round(batched / batched_ic, 2),
        "env": {
            "grid_size": config.grid_size,
            "vision_range": config.vision_range,
            "obs_encoding": config.obs_encoding,
        },
        "seconds_per_measurement": seconds,
        "device": device,
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch_version": torch.__version__,
        "machine": platform.machine(),
        "python": platform.python_version(),
    }


def format_table(result: dict) -> str:
    """A readable table of :func:`run_benchmarks`'s result."""
    env = result["env"]
    view = "full view" if env["vision_range"] is None else f"vision range {env['vision_range']}"
    lines = [
        f"plancomm bench: {env['grid_size']}x{env['grid_size']} grid, {view}, "
        f"{env['obs_encoding']} observations; {result['cpu_count']} cores, "
        f"{result['torch_threads']} torch thread(s), torch {result['torch_version']}",
        f"{'what':<44}{'env-steps/s':>14}",
        f"{'PettingZoo ParallelEnv, one env at a time':<44}"
        f"{result['env_pettingzoo_steps_per_s']:>14,}",
    ]
    for b, rate in result["env_batched_steps_per_s"].items():
        lines.append(f"{f'batched core, B = {b}':<44}{rate:>14,}")
    lines += [
        f"{'what':<44}{'agent-steps/s':>14}",
        f"{'LDC training, PettingZoo loop, batch 1':<44}"
        f"{result['train_loop_agent_steps_per_s']:>14,}",
        f"{'LDC training, batched core, B = ' + str(result['train_batched_num_envs']):<44}"
        f"{result['train_batched_agent_steps_per_s']:>14,}",
        f"{'IC training, batched core, B = ' + str(result['train_batched_num_envs']):<44}"
        f"{result['train_batched_agent_steps_per_s_ic']:>14,}",
        f"batched trainer / loop trainer: {result['train_batched_over_loop']}x",
        f"LDC / IC training throughput: {result['train_batched_ldc_over_ic']}x",
    ]
    return "\n".join(lines)


def _train_config(config: GridConfig, num_envs: int, model: str = "ldc", device: str = "cpu"):
    from .config import Config

    return Config(
        **dataclasses.asdict(config),
        model=model,
        scheme="episode",
        num_envs=num_envs,
        device=device,
    )


def bench_train_loop(config: GridConfig, seconds: float, seed: int = 0) -> float:
    """Agent-steps per second of LDC trained the way a PettingZoo tutorial would: the
    ParallelEnv stepped one environment at a time, batch-1 forward passes, and the paper's
    update at the end of every episode (the same loss as the batched trainer)."""
    from .a2c import Batch, a2c_loss, discounted_returns
    from .agents.common import FrameStack, sample_categorical
    from .config import make_agent
    from .rollout import Transition, stack_transitions

    cfg = _train_config(config, 1)
    torch.manual_seed(seed)
    agent = make_agent(cfg)
    opt = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    env = GridWorldParallelEnv(**dataclasses.asdict(config))
    gen = torch.Generator().manual_seed(seed)
    episode_seed = seed

    def one_episode() -> int:
        nonlocal episode_seed
        episode_seed += 1
        obs, _ = env.reset(seed=episode_seed)
        stack = FrameStack(1, config.obs_dim, cfg.frames, torch.device("cpu"))
        stack.reset(torch.as_tensor(np.stack([obs["agent_0"], obs["agent_1"]]))[None])
        heard = torch.zeros(1, 2, 1, dtype=torch.long)
        records: list[Transition] = []
        while env.agents:
            with torch.no_grad():
                out = agent(stack.buffer, heard)
                actions = sample_categorical(out.action_logits, gen)
                messages = sample_categorical(out.message_logits, gen)
            obs, rewards, _, _, _ = env.step(
                {"agent_0": int(actions[0, 0]), "agent_1": int(actions[0, 1])}
            )
            records.append(
                Transition(
                    stack.buffer,
                    heard,
                    actions,
                    messages,
                    None,
                    out.value,
                    torch.tensor([rewards["agent_0"]]),
                    torch.zeros(1, dtype=torch.bool),
                    torch.zeros(1, dtype=torch.bool),
                )
            )
            stack.push(torch.as_tensor(np.stack([obs["agent_0"], obs["agent_1"]]))[None])
            heard = messages.flip(1)
        steps = stack_transitions(records)
        valid = torch.ones(len(records), 1, dtype=torch.bool)
        returns = discounted_returns(steps.reward, valid.float(), cfg.gamma)
        batch = Batch(steps, valid, returns.unsqueeze(-1).expand(-1, -1, 2))
        loss, _, _ = a2c_loss(agent, batch, cfg)
        opt.zero_grad()
        loss.backward()
        opt.step()
        return len(records)

    return _timed(one_episode, seconds, warmup=1)


def bench_train_batched(
    config: GridConfig,
    seconds: float,
    num_envs: int = 4096,
    seed: int = 0,
    model: str = "ldc",
    device: str = "cpu",
) -> float:
    """Env-steps per second of the same agent and update on the batched core: ``num_envs``
    episodes in lockstep per update (the ``episode`` scheme), updates included. ``model``
    is ``ldc`` (1 bit) or ``ic`` (Intention Communication, 8 x 8 symbols)."""
    from .a2c import a2c_loss, collect_episodes
    from .config import make_agent
    from .rollout import Runner

    cfg = _train_config(config, num_envs, model, device)
    torch.manual_seed(seed)
    agent = make_agent(cfg).to(device)
    opt = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    runner = Runner(agent, cfg, num_envs, seed=seed)

    def one_update() -> int:
        batch = collect_episodes(runner)
        loss, _, _ = a2c_loss(agent, batch, cfg)
        opt.zero_grad()
        loss.backward()
        opt.step()
        return int(batch.valid.sum())

    return _timed(one_update, seconds, warmup=1)


# region: solve
#: Time to solve, the headline benchmark: each model on the task where the book's learner can
#: solve it (no-comm on Table 5's 10 x 10 vision 2 grid; the talking models on the forced-
#: communication control, with the 8-bit channel that made communication emerge there), all
#: under the corrected (rolling) learner.
SOLVE_TASKS: dict[str, tuple[str, dict]] = {
    "nocomm": ("10x10 PO vision 2", {}),
    "ldc": (
        "6x6 FO forced",
        {"message_range": 2, "message_count": 8, "channel": "dial", "channel_noise": 0.0},
    ),
    "ic": (
        "6x6 FO forced",
        {"message_range": 2, "message_count": 8, "channel": "dial", "channel_noise": 0.0},
    ),
}
SOLVE_TARGET = 0.95
"""Greedy success (greedy actions and messages) that counts as solved."""
#: ``bench --solve --solve-task forced-3x3``: the smallest forced task of the plans sweep (goal
#: i is agent i's, each sees only its teammate's goal, 20 steps), LDC and Intention
#: Communication with the straight-through channel at the sweep's bits and learning rates,
#: to 90% greedy success.
SOLVE_FORCED3_TARGET = 0.9
SOLVE_TASK_NAMES = ("default", "forced-3x3")


def solve_task(model: str, task: str = "default") -> tuple[str, dict, float]:
    """``(setting, config fields, target)`` of ``model`` on a ``bench --solve`` task."""
    if task not in SOLVE_TASK_NAMES:
        raise ValueError(f"task must be one of {', '.join(SOLVE_TASK_NAMES)}, got {task!r}")
    if task == "default":
        if model not in SOLVE_TASKS:
            raise ValueError(f"model must be one of {', '.join(SOLVE_TASKS)}, got {model!r}")
        return (*SOLVE_TASKS[model], SOLVE_TARGET)
    from .experiments import PLANS_ARMS, forced_setting, plans_learning_rates

    if model not in ("ldc", "ic"):
        raise ValueError(f"the forced-3x3 task times the talking models ldc and ic, got {model!r}")
    lrs = plans_learning_rates()
    if ("forced", model) not in lrs:
        raise ValueError(
            f"the forced-3x3 task needs {model}'s learning rate from the plans "
            "search (reproduce --budget paper --only plans_tuning)"
        )
    _, (k, m), extra = PLANS_ARMS[model]
    fields = {"message_range": k, "message_count": m, "lr": lrs[("forced", model)], **dict(extra)}
    return forced_setting(3), fields, SOLVE_FORCED3_TARGET


SOLVE_EVAL_EPISODES = 1000


def time_to_solve(
    model: str,
    cap_env_steps: int,
    interval: int = 100_000,
    episodes: int = SOLVE_EVAL_EPISODES,
    seed: int = 0,
    device: str = "cpu",
    progress: bool = True,
    task: str = "default",
) -> dict:
    """Train ``model`` on its ``task`` (:func:`solve_task`: by default its :data:`SOLVE_TASKS`
    task), evaluating greedy success on ``episodes`` episodes every ``interval`` env steps,
    until it first reaches the task's target or ``cap_env_steps``. ``solve_wall_s`` is
    training time only (the evaluations are timed apart); both solve keys are None where the
    cap came first."""
    from .a2c import train
    from .config import Config
    from .experiments import SETTINGS
    from .solve import SolveWatch

    setting, extra, target = solve_task(model, task)
    for name, value in (
        ("cap_env_steps", cap_env_steps),
        ("interval", interval),
        ("episodes", episodes),
    ):
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value!r}")
    cfg = Config(
        model=model,
        scheme="rolling",
        total_env_steps=cap_env_steps,
        seed=seed,
        device=device,
        **SETTINGS[setting],
        **extra,
    )
    watch = SolveWatch(cfg, target, interval, episodes, extend=1.0)
    train(cfg, progress=progress, on_update=watch)
    found = watch.record()
    return {
        "model": model,
        "setting": setting,
        "settings": extra,
        "target": target,
        "task": task,
        "solve_env_steps": found["solve_env_steps"],
        "solve_wall_s": found["solve_wall_s"],
        "cap_env_steps": cap_env_steps,
        "interval": interval,
        "eval_episodes": episodes,
        "eval_wall_s": round(found["eval_wall_s"], 1),
        "best_greedy_success": found["best_greedy_success"],
        "curve": [tuple(c) for c in found["curve"]],
    }


def run_solve(
    models: tuple[str, ...],
    cap_env_steps: int,
    interval: int = 100_000,
    seed: int = 0,
    device: str = "cpu",
    task: str = "default",
) -> dict:
    """:func:`time_to_solve` for each of ``models`` on ``task``, with the machine it ran on;
    the JSON line of ``bench --solve`` (keys ``solve_env_steps`` and ``solve_wall_s`` per
    model)."""
    torch.set_num_threads(1)
    runs = {
        m: time_to_solve(m, cap_env_steps, interval, seed=seed, device=device, task=task)
        for m in models
    }
    return {
        "solve_env_steps": {m: r["solve_env_steps"] for m, r in runs.items()},
        "solve_wall_s": {m: r["solve_wall_s"] for m, r in runs.items()},
        "solve": runs,
        "device": device,
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch_version": torch.__version__,
        "machine": platform.machine(),
        "python": platform.python_version(),
    }


def format_solve(result: dict) -> str:
    """``bench --solve``'s table: one line per model."""
    targets = sorted({r["target"] for r in result["solve"].values()})
    lines = [
        f"time to {' / '.join(f'{t:.0%}' for t in targets)} greedy success ({result['device']}, "
        f"{result['cpu_count']} cores, {result['torch_threads']} torch thread)"
    ]
    for model, r in result["solve"].items():
        where = f"{model:>6} on {r['setting']:<18}"
        if r["solve_env_steps"] is None:
            best = r["best_greedy_success"]
            lines.append(
                f"{where} not solved within {r['cap_env_steps']:,} env steps (best "
                f"greedy success {best:.1%})"
            )
        else:
            lines.append(
                f"{where} {r['solve_env_steps']:>10,} env steps, "
                f"{r['solve_wall_s']:7.1f} s of training"
            )
    return "\n".join(lines)


# endregion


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
