"""``python -m plancomm``: argument parsing and error reporting only; the work is done by
functions the notebooks call too."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from . import __version__


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        """Report a usage error in one line."""
        self.exit(2, f"{self.prog}: error: {message}\n")


def _non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _vision(text: str) -> int | None:
    if text.lower() in ("none", "full"):
        return None
    try:
        return _non_negative_int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be an int >= 0 or 'none' (fully observable), got {text!r}"
        ) from None


def _positive_float(text: str) -> float:
    value = float(text)
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command line: ``train``, ``evaluate``, ``bench``, ``demo`` and ``book``."""
    parser = _Parser(prog="plancomm", description=__doc__)
    parser.add_argument("--version", action="version", version=f"plancomm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def env_args(grid_size: int, vision_range: int | None) -> argparse.ArgumentParser:
        # A fresh parent per command: argparse shares a parent's actions between the
        # commands that use it, so one command's defaults would leak into another's.
        parent = _Parser(add_help=False)
        parent.add_argument("--grid-size", type=int, default=grid_size, help="X of the X x X grid")
        parent.add_argument(
            "--vision-range", type=_vision, default=vision_range,
            help="int >= 0, or 'none' for full view",
        )  # fmt: skip
        return parent

    bench = sub.add_parser(
        "bench", parents=[env_args(10, 2)], help="measure environment throughput"
    )
    bench.add_argument("--json", action="store_true", help="end with one JSON line")
    bench.add_argument(
        "--seconds", type=_positive_float, default=None,
        help="seconds per measurement (default: the budget's bench_seconds)",
    )  # fmt: skip
    bench.add_argument("--budget", default=None, help="smoke, quick or paper")

    demo = sub.add_parser("demo", parents=[env_args(10, 2)], help="play and print one episode")
    demo.add_argument("--policy", choices=("random", "oracle"), default="oracle")
    demo.add_argument("--seed", type=_non_negative_int, default=0)
    demo.add_argument("--episodes", type=int, default=1000, help="episodes for the summary")
    train = sub.add_parser("train", parents=[env_args(6, None)], help="train one agent with A2C")
    train.add_argument("--model", required=True, choices=("nocomm", "ldc", "ic"))
    train.add_argument("--budget", default=None, help="smoke, quick or paper (default quick)")
    train.add_argument("--seed", type=_non_negative_int, default=0)
    train.add_argument(
        "--num-envs", type=int, default=None,
        help="B, environments per step (default: the scheme's setting in the book)",
    )  # fmt: skip
    train.add_argument("--scheme", choices=("episode", "rolling"), default="rolling")
    train.add_argument("--steps", type=int, default=None, help="env steps (default: budget's)")
    train.add_argument(
        "--message-range", type=int, default=None,
        help="K symbols per token (default: 2 for ldc, 8 for ic)",
    )  # fmt: skip
    train.add_argument(
        "--message-count", type=int, default=None,
        help="M tokens per step (default: 1 for ldc, 8 for ic)",
    )  # fmt: skip
    train.add_argument("--obs-encoding", choices=("relative", "absolute"), default="relative")
    train.add_argument("--no-shuffle-goals", action="store_true", help="fixed goal order")
    train.add_argument("--out", required=True, help="run directory to write")
    train.add_argument("--quiet", action="store_true", help="no progress bar")

    evaluate = sub.add_parser("evaluate", help="evaluate a trained run")
    evaluate.add_argument("--run", required=True, help="run directory written by train")
    evaluate.add_argument("--episodes", type=int, default=1000)
    evaluate.add_argument("--ablate", choices=("none", "zero", "one", "shuffle", "random"),
                          default="none")  # fmt: skip
    evaluate.add_argument("--seed", type=_non_negative_int, default=12345)

    repro = sub.add_parser("reproduce", help="run the paper's experiments, resumably")
    repro.add_argument("--budget", default="quick", help="smoke, quick or paper (default quick)")
    repro.add_argument(
        "--only", default=None,
        help="comma-separated tables: table1, ..., table6 (tables 1-2 come from table3's "
        "runs) and baseline (default: all)",
    )  # fmt: skip
    repro.add_argument("--seeds", type=int, default=None, help="seeds (default: the budget's)")
    repro.add_argument("--jobs", type=int, default=1, help="parallel processes")
    repro.add_argument("--out", default=None, help="results folder (default runs/<budget>)")
    repro.add_argument(
        "--update-readme", action="store_true",
        help="write the paper-vs-ours table into README.md between its results markers",
    )  # fmt: skip

    book = sub.add_parser("book", help="re-execute the book's chapters into their notebooks")
    book.add_argument("--budget", default="quick", help="smoke, quick or paper (default quick)")
    book.add_argument(
        "--only", default=None, help="comma-separated chapter numbers, e.g. 00,01 (default all)"
    )
    return parser


def _book(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from .book import chapters, execute_chapter
    from .budgets import get_budget

    get_budget(args.budget)
    selected = chapters()
    if args.only:
        wanted = [w.strip() for w in args.only.split(",") if w.strip()]
        known = {p.name[:2] for p in selected}
        unknown = [w for w in wanted if w not in known]
        if unknown:
            raise ValueError(f"--only names unknown chapters {unknown}: known are {sorted(known)}")
        selected = [p for p in selected if p.name[:2] in wanted]
    for source in tqdm(selected, desc=f"book at budget {args.budget}", unit="chapter"):
        seconds = execute_chapter(source, args.budget)
        tqdm.write(f"{source.name}: {seconds:.0f} s")


def _train(args: argparse.Namespace) -> None:
    from pathlib import Path

    import torch

    from .budgets import get_budget
    from .experiments import SCHEME_SETTINGS
    from .train import Config, evaluate, save_run, train

    budget = get_budget(args.budget)
    torch.set_num_threads(1)
    scheme = dict(SCHEME_SETTINGS[args.scheme])  # the book's settings for this scheme
    if args.num_envs is not None:
        scheme["num_envs"] = args.num_envs
    cfg = Config(
        model=args.model,
        grid_size=args.grid_size,
        vision_range=args.vision_range,
        obs_encoding=args.obs_encoding,
        shuffle_goals=not args.no_shuffle_goals,
        scheme=args.scheme,
        total_env_steps=args.steps
        if args.steps is not None
        else budget.train_env_steps(args.grid_size),
        message_range=(8 if args.model == "ic" else 2)
        if args.message_range is None
        else args.message_range,
        message_count=(8 if args.model == "ic" else 1)
        if args.message_count is None
        else args.message_count,
        seed=args.seed,
        eval_episodes=budget.agent_eval_episodes,
        **scheme,
    )
    result = train(cfg, progress=not args.quiet)
    evaluation = {
        "sampled": evaluate(result.agent, cfg, cfg.eval_episodes),
        "greedy": evaluate(result.agent, cfg, cfg.eval_episodes, greedy=True),
        "train_wall_s": result.wall_s,
    }
    save_run(result, Path(args.out), evaluation)
    s, g = evaluation["sampled"], evaluation["greedy"]
    print(
        f"{cfg.model} trained {result.metrics[-1]['env_steps']:,} env steps in "
        f"{result.wall_s:.0f} s; success {s['success_rate']:.1%} sampled, "
        f"{g['success_rate']:.1%} greedy; wrote {args.out}"
    )


def _evaluate(args: argparse.Namespace) -> None:
    from .train import evaluate, load_run

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    agent, cfg = load_run(args.run)
    out = {
        mode: evaluate(agent, cfg, args.episodes, seed=args.seed, greedy=mode == "greedy",
                       ablate=args.ablate)
        for mode in ("sampled", "greedy")
    }  # fmt: skip
    for mode, r in out.items():
        print(
            f"{mode:>8}: success {r['success_rate']:.1%}, average steps to success "
            f"{r['avg_steps'] or float('nan'):.2f}, mean return {r['mean_return']:+.3f} "
            f"({r['episodes']} episodes, ablate={r['ablate']})"
        )
    print(json.dumps(out))


def _reproduce(args: argparse.Namespace) -> None:
    from .reproduce import reproduce

    names = [o.strip() for o in args.only.split(",") if o.strip()] if args.only else None
    readme = None
    if args.update_readme:
        from .paths import repo_root

        readme = repo_root() / "README.md"
    report = reproduce(args.budget, names, args.seeds, args.jobs, args.out, readme)
    c = report["compute"]
    print(f"{c['runs']} runs in {args.out or 'runs/' + report['budget']} "
          f"({c['this_call_wall_s']:.0f} s this call)")  # fmt: skip
    for r in report["rows"]:
        print(
            f"table {r['table']:>2} {r['scheme']:>8} {r['setting']:<17} {r['model']:<6} "
            f"{r['metric']:<24} {r['condition']:<30} paper {r['paper']:7.3f}  ours "
            f"{r['mean']:7.3f} [{r['ci_low']:.3f}, {r['ci_high']:.3f}]  {r['verdict']}"
        )


def _bench(args: argparse.Namespace) -> None:
    from .bench import format_table, run_benchmarks
    from .budgets import get_budget
    from .env.core import GridConfig

    config = GridConfig(grid_size=args.grid_size, vision_range=args.vision_range)
    seconds = args.seconds if args.seconds is not None else get_budget(args.budget).bench_seconds
    result = run_benchmarks(config, seconds=seconds)
    print(format_table(result))
    if args.json:
        print(json.dumps(result))


def _demo(args: argparse.Namespace) -> None:
    from .env import parallel_env
    from .env.core import GridConfig
    from .rollout import RandomPolicy, run_episodes
    from .scripted import OraclePolicy

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    config = GridConfig(grid_size=args.grid_size, vision_range=args.vision_range)
    make_policy = {"random": lambda: RandomPolicy(args.seed), "oracle": OraclePolicy}[args.policy]
    env = parallel_env(grid_size=args.grid_size, vision_range=args.vision_range, render_mode="ansi")
    env.reset(seed=args.seed)
    policy = make_policy()
    print(f"step 0\n{env.render()}\n")
    step, reward = 0, 0.0
    while env.agents:
        a = policy(None, env.core)[0]  # scripted policies read the (one-copy) core
        _, rewards, _, _, _ = env.step({"agent_0": int(a[0]), "agent_1": int(a[1])})
        step += 1
        reward += rewards["agent_0"]
        if step <= 30 or not env.agents:
            print(f"step {step}, reward {rewards['agent_0']:+.2f}\n{env.render()}\n")
    stats = run_episodes(make_policy(), config, args.episodes, seed=args.seed)
    print(
        f"{args.policy} policy over {args.episodes} episodes: success rate "
        f"{stats.success_rate:.1%}, mean steps to success {stats.mean_steps_to_success:.2f}, "
        f"mean return {stats.ret.mean():+.3f}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        {
            "bench": _bench,
            "demo": _demo,
            "book": _book,
            "train": _train,
            "evaluate": _evaluate,
            "reproduce": _reproduce,
        }[args.command](args)
    except ValueError as err:
        print(f"plancomm {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
