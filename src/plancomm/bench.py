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
    config: GridConfig, seconds: float = 1.5, batch_sizes: tuple[int, ...] = BATCH_SIZES,
    device: str = "cpu",
) -> dict:
    """All environment benchmarks, measured in one run, with the machine they ran on. The
    batched core and trainer run on ``device``; the PettingZoo loop is a CPU loop by nature."""
    torch.set_num_threads(1)
    loop = bench_train_loop(config, seconds)
    batched = bench_train_batched(config, seconds, num_envs=TRAIN_BATCH, device=device)
    batched_ic = bench_train_batched(config, seconds, num_envs=TRAIN_BATCH, model="ic",
                                     device=device)  # fmt: skip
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

    return Config(**dataclasses.asdict(config), model=model, scheme="episode", num_envs=num_envs,
                  device=device)  # fmt: skip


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
            records.append(Transition(
                stack.buffer, heard, actions, messages, None, out.value,
                torch.tensor([rewards["agent_0"]]), torch.zeros(1, dtype=torch.bool),
                torch.zeros(1, dtype=torch.bool),
            ))  # fmt: skip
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
    config: GridConfig, seconds: float, num_envs: int = 4096, seed: int = 0, model: str = "ldc",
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
    "ldc": ("6x6 FO forced", {"message_range": 2, "message_count": 8, "channel": "dial",
                              "channel_noise": 0.0}),
    "ic": ("6x6 FO forced", {"message_range": 2, "message_count": 8, "channel": "dial",
                             "channel_noise": 0.0}),
}  # fmt: skip
SOLVE_TARGET = 0.95
"""Greedy success (greedy actions and messages) that counts as solved."""
SOLVE_EVAL_EPISODES = 1000


def time_to_solve(
    model: str, cap_env_steps: int, interval: int = 100_000, episodes: int = SOLVE_EVAL_EPISODES,
    seed: int = 0, device: str = "cpu", progress: bool = True,
) -> dict:
    """Train ``model`` on its :data:`SOLVE_TASKS` task, evaluating greedy success on
    ``episodes`` episodes every ``interval`` env steps, until it first reaches
    :data:`SOLVE_TARGET` or ``cap_env_steps``. ``solve_wall_s`` is training time only (the
    evaluations are timed apart); both solve keys are None where the cap came first."""
    from .a2c import train
    from .config import Config
    from .experiments import SETTINGS
    from .rollout import evaluate

    if model not in SOLVE_TASKS:
        raise ValueError(f"model must be one of {', '.join(SOLVE_TASKS)}, got {model!r}")
    for name, value in (("cap_env_steps", cap_env_steps), ("interval", interval),
                        ("episodes", episodes)):  # fmt: skip
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value!r}")
    setting, extra = SOLVE_TASKS[model]
    cfg = Config(model=model, scheme="rolling", total_env_steps=cap_env_steps, seed=seed,
                 device=device, **SETTINGS[setting], **extra)  # fmt: skip
    curve: list[tuple[int, float]] = []
    state = {"next": interval, "eval_s": 0.0, "solved": None}

    def check(row: dict, agent) -> bool:
        if row["env_steps"] < state["next"] and row["env_steps"] < cap_env_steps:
            return False
        state["next"] += interval
        trained_s = row["wall_s"] - state["eval_s"]  # the row's clock ran through past evals
        start = time.perf_counter()
        success = evaluate(agent, cfg, episodes, greedy=True)["success_rate"]
        state["eval_s"] += time.perf_counter() - start
        curve.append((int(row["env_steps"]), float(success)))
        if success >= SOLVE_TARGET:
            state["solved"] = (int(row["env_steps"]), trained_s)
            return True
        return False

    train(cfg, progress=progress, on_update=check)
    steps, wall = state["solved"] or (None, None)
    return {
        "model": model, "setting": setting, "settings": extra, "target": SOLVE_TARGET,
        "solve_env_steps": steps, "solve_wall_s": None if wall is None else round(wall, 3),
        "cap_env_steps": cap_env_steps, "interval": interval, "eval_episodes": episodes,
        "eval_wall_s": round(state["eval_s"], 1),
        "best_greedy_success": max((s for _, s in curve), default=None), "curve": curve,
    }


def run_solve(
    models: tuple[str, ...], cap_env_steps: int, interval: int = 100_000, seed: int = 0,
    device: str = "cpu",
) -> dict:
    """:func:`time_to_solve` for each of ``models``, with the machine it ran on; the JSON
    line of ``bench --solve`` (keys ``solve_env_steps`` and ``solve_wall_s`` per model)."""
    torch.set_num_threads(1)
    runs = {m: time_to_solve(m, cap_env_steps, interval, seed=seed, device=device)
            for m in models}  # fmt: skip
    return {
        "solve_env_steps": {m: r["solve_env_steps"] for m, r in runs.items()},
        "solve_wall_s": {m: r["solve_wall_s"] for m, r in runs.items()},
        "solve": runs, "device": device, "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(), "torch_version": torch.__version__,
        "machine": platform.machine(), "python": platform.python_version(),
    }


def format_solve(result: dict) -> str:
    """``bench --solve``'s table: one line per model."""
    lines = [f"time to {SOLVE_TARGET:.0%} greedy success ({result['device']}, "
             f"{result['cpu_count']} cores, {result['torch_threads']} torch thread)"]  # fmt: skip
    for model, r in result["solve"].items():
        where = f"{model:>6} on {r['setting']:<18}"
        if r["solve_env_steps"] is None:
            best = r["best_greedy_success"]
            lines.append(f"{where} not solved within {r['cap_env_steps']:,} env steps (best "
                         f"greedy success {best:.1%})")  # fmt: skip
        else:
            lines.append(f"{where} {r['solve_env_steps']:>10,} env steps, "
                         f"{r['solve_wall_s']:7.1f} s of training")  # fmt: skip
    return "\n".join(lines)


# endregion
