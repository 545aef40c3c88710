"""Throughput benchmarks: numbers a reader can reproduce with ``python -m plancomm bench``.

Time to solve (``bench --solve``) lives in :mod:`plancomm.bench_solve` and operator counts
(``bench --ops``) in :mod:`plancomm.bench_ops`; their names are importable from here too."""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable

import numpy as np
import torch

from .bench_ops import OPS_MODELS, UPDATE_PARTS, acting_ops, format_ops, run_ops
from .bench_solve import (
    SOLVE_EVAL_EPISODES,
    SOLVE_FORCED3_TARGET,
    SOLVE_TARGET,
    SOLVE_TASK_NAMES,
    SOLVE_TASKS,
    format_solve,
    run_solve,
    solve_task,
    time_to_solve,
)
from .env.core import GridConfig, GridCore
from .env.pettingzoo import GridWorldParallelEnv
from .names import NUM_ACTIONS

__all__ = [
    "BATCH_SIZES",
    "OPS_MODELS",
    "SOLVE_EVAL_EPISODES",
    "SOLVE_FORCED3_TARGET",
    "SOLVE_TARGET",
    "SOLVE_TASKS",
    "SOLVE_TASK_NAMES",
    "TRAIN_BATCH",
    "UPDATE_PARTS",
    "acting_ops",
    "bench_batched",
    "bench_pettingzoo",
    "bench_train_batched",
    "bench_train_loop",
    "format_ops",
    "format_solve",
    "format_table",
    "run_benchmarks",
    "run_ops",
    "run_solve",
    "solve_task",
    "time_to_solve",
]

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
