"""``python -m plancomm``: argument parsing and error reporting only; the work is done by
functions the notebooks call too."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import types
import typing
from collections.abc import Sequence

from . import __version__

#: The settings a ``--budget`` preset fills in for ``train`` (the defaults stay Config's).
BUDGET_PRESET = ("total_env_steps", "eval_episodes")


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


def _positive_int(text: str) -> int:
    """An int >= 1, written plainly (``12000000``) or in float notation (``12e6``)."""
    try:
        number = float(text)
    except ValueError:
        number = float("nan")
    if not (number == number and number.is_integer() and number >= 1):  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be an int >= 1, got {text}")
    return int(text) if text.strip().lstrip("+").isdigit() else int(number)


def _positive_float(text: str) -> float:
    value = float(text)
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _value_parser(kind: type, optional: bool):
    """A parser of one flag's text: ``kind`` (int, float or str), and ``none`` (or ``full``,
    for a vision range) for None where the field allows it."""

    def parse(text: str):
        if optional and text.lower() in ("none", "full"):
            return None
        try:
            return kind(text)
        except ValueError:
            extra = " or 'none'" if optional else ""
            raise argparse.ArgumentTypeError(
                f"must be {'an int' if kind is int else 'a number'}{extra}, got {text!r}"
            ) from None

    parse.__name__ = kind.__name__  # argparse names the type in its messages
    return parse


def add_dataclass_arguments(
    parser: argparse.ArgumentParser, cls: type, defaults: dict | None = None
) -> None:
    """One flag per field of the dataclass ``cls`` (``--grid-size`` for ``grid_size``), with the
    field's type, choices, default (or ``defaults``' override) and docstring as its help; a
    bool field is a ``--x / --no-x`` pair. Generated, so the flags cannot drift from ``cls``."""
    from .config import CHOICES, field_docs

    docs, hints = field_docs(cls), typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        default = (defaults or {}).get(f.name, f.default)
        hint = hints[f.name]
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        optional = typing.get_origin(hint) in (typing.Union, types.UnionType)
        kind = args[0] if optional else hint
        choices = CHOICES.get(f.name)
        if typing.get_origin(kind) is typing.Literal:
            choices, kind = typing.get_args(kind), str
        flag = "--" + f.name.replace("_", "-")
        text = f"{docs.get(f.name, '')} (default: {default})".replace("%", "%%")
        if kind is bool:
            parser.add_argument(
                flag, action=argparse.BooleanOptionalAction, default=default, help=text
            )
        else:
            parser.add_argument(
                flag,
                type=_value_parser(kind, optional),
                default=default,
                choices=choices,
                help=text,
            )


def build_parser(train_defaults: dict | None = None) -> argparse.ArgumentParser:
    """The command line: ``train``, ``evaluate``, ``bench``, ``demo``, ``reproduce`` and
    ``book``; ``train``'s flags are generated from :class:`~plancomm.config.Config`."""
    from .config import Config
    from .env.core import GridConfig
    from .names import ABLATIONS
    from .rollout import EVAL_SEED

    parser = _Parser(prog="plancomm", description=__doc__)
    parser.add_argument("--version", action="version", version=f"plancomm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    board = {"grid_size": 10, "vision_range": 2}  # bench and demo: Table 5's 10 x 10 grid

    bench = sub.add_parser("bench", help="measure environment and training throughput")
    add_dataclass_arguments(bench, GridConfig, board)
    bench.add_argument("--json", action="store_true", help="end with one JSON line")
    bench.add_argument(
        "--seconds",
        type=_positive_float,
        default=None,
        help="seconds per measurement (default: the budget's bench_seconds)",
    )
    bench.add_argument("--budget", default=None, help="smoke, quick or paper")
    bench.add_argument("--device", default="cpu", help="cpu or cuda[:N] (default cpu)")
    bench.add_argument(
        "--solve",
        action="store_true",
        help="instead: time to 95%% greedy success of each model on the task it can solve",
    )
    bench.add_argument(
        "--solve-task",
        default="default",
        choices=("default", "forced-3x3"),
        help="--solve's task: default (each model where it can solve, to 95%%) or forced-3x3 "
        "(LDC and IC with the straight-through channel on the forced 3 x 3 task, to 90%%)",
    )
    bench.add_argument(
        "--solve-models",
        default="nocomm,ldc,ic",
        help="comma-separated models for --solve (default nocomm,ldc,ic)",
    )
    bench.add_argument(
        "--solve-cap",
        type=_positive_int,
        default=12_000_000,
        help="env steps after which --solve gives up (default 12M)",
    )
    bench.add_argument(
        "--solve-interval",
        type=_positive_int,
        default=100_000,
        help="env steps between --solve's greedy evaluations (default 100k)",
    )
    bench.add_argument(
        "--ops",
        action="store_true",
        help="instead: count the torch operators each model dispatches per acting step and "
        "per update of the rolling trainer (exact counts, not times)",
    )
    bench.add_argument(
        "--ops-models",
        default="nocomm,ldc,ic",
        help="comma-separated models for --ops (default nocomm,ldc,ic)",
    )
    bench.add_argument(
        "--ops-envs",
        type=_positive_int,
        default=64,
        help="environments stepped together for --ops (default 64)",
    )
    bench.add_argument(
        "--ops-steps", type=_positive_int, default=20, help="acting steps --ops counts (default 20)"
    )

    demo = sub.add_parser("demo", help="play and print one episode")
    add_dataclass_arguments(demo, GridConfig, board)
    demo.add_argument("--policy", choices=("random", "oracle"), default="oracle")
    demo.add_argument("--seed", type=_non_negative_int, default=0)
    demo.add_argument("--episodes", type=int, default=1000, help="episodes for the summary")

    train = sub.add_parser("train", help="train one agent with A2C (flags: every Config field)")
    add_dataclass_arguments(train, Config, train_defaults)
    train.add_argument(
        "--budget",
        default=None,
        help=f"smoke, quick or paper: take {' and '.join(BUDGET_PRESET)} from that budget "
        "(default: Config's)",
    )
    train.add_argument("--out", required=True, help="run directory to write")
    train.add_argument("--quiet", action="store_true", help="no progress bar")

    evaluate = sub.add_parser("evaluate", help="evaluate a trained run")
    evaluate.add_argument("--run", required=True, help="run directory written by train")
    evaluate.add_argument("--episodes", type=int, default=1000)
    evaluate.add_argument("--ablate", choices=ABLATIONS, default="none")
    evaluate.add_argument("--seed", type=_non_negative_int, default=EVAL_SEED)
    evaluate.add_argument("--device", default="cpu", help="cpu or cuda[:N] (default cpu)")

    repro = sub.add_parser("reproduce", help="run the paper's experiments, resumably")
    repro.add_argument("--budget", default="quick", help="smoke, quick or paper (default quick)")
    repro.add_argument(
        "--only",
        default=None,
        help="comma-separated tables: table1, ..., table6 (tables 1-2 come from table3's "
        "runs), baseline, table5_3M, tuning, timelimits, control, control_long (default: all)",
    )
    repro.add_argument("--seeds", type=int, default=None, help="seeds (default: the budget's)")
    repro.add_argument("--jobs", type=int, default=1, help="parallel processes")
    repro.add_argument("--out", default=None, help="results folder (default runs/<budget>)")
    repro.add_argument(
        "--device", default="cpu", help="cpu or cuda[:N] for every run (default cpu)"
    )
    repro.add_argument(
        "--executor",
        choices=("jobs", "ray"),
        default="jobs",
        help="jobs: --jobs local processes (default); ray: Ray tasks (pip install -e '.[ray]')",
    )
    repro.add_argument(
        "--address",
        default=None,
        help="with --executor ray: the Ray cluster's address (default: start "
        "a local Ray of --jobs CPUs)",
    )
    repro.add_argument(
        "--wait",
        action="store_true",
        help="if another reproduce holds --out, wait for it instead of exiting",
    )
    repro.add_argument(
        "--update-readme",
        action="store_true",
        help="write the paper-vs-ours table into README.md between its results markers",
    )
    repro.add_argument(
        "--no-train",
        action="store_true",
        help="train nothing: summarise the finished runs in --out; a run missing, damaged or "
        "made with other settings is left out (named in one line), never moved or deleted",
    )

    repro.add_argument(
        "--estimate",
        action="store_true",
        help="train nothing, write nothing: print each experiment's compute, measured for its "
        "finished runs in --out and estimated for the rest from their cost per step",
    )

    book = sub.add_parser("book", help="re-execute the book's chapters into their notebooks")
    book.add_argument("--budget", default="quick", help="smoke, quick or paper (default quick)")
    book.add_argument(
        "--only", default=None, help="comma-separated chapter numbers, e.g. 00,01 (default all)"
    )
    book.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="execute this many chapters at once, each in its own process and kernel "
        "(default 1); the longest first",
    )
    book.add_argument(
        "--check",
        action="store_true",
        help="execute nothing: list the notebooks whose outputs are not from today's sources",
    )
    book.add_argument(
        "--html",
        action="store_true",
        help="execute nothing: build the offline HTML site (Jupyter Book 1) into _build/html",
    )
    book.add_argument(
        "--student",
        default=None,
        metavar="DIR",
        help="execute nothing: write the student edition (the committed notebooks without "
        "the exercise solutions) into DIR",
    )
    return parser


def _budget_preset(argv: Sequence[str]) -> dict:
    """``train --budget NAME``'s defaults: the budget's training length (for the grid given)
    and evaluation episodes; without ``--budget``, none (Config's defaults stand)."""
    if not argv or argv[0] != "train":
        return {}
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--budget", default=None)
    pre.add_argument("--grid-size", type=int, default=None)
    known, _ = pre.parse_known_args(argv[1:])
    if known.budget is None:
        return {}
    from .budgets import get_budget
    from .config import Config

    budget = get_budget(known.budget)
    grid = known.grid_size if known.grid_size is not None else Config.grid_size
    return {
        "total_env_steps": budget.train_env_steps(grid),
        "eval_episodes": budget.agent_eval_episodes,
    }


def _last_run_seconds(source) -> float:
    """How long a chapter's committed notebook took to execute (its stamp), 0 if unknown."""
    import nbformat

    notebook = source.with_suffix(".ipynb")
    if not notebook.is_file():
        return 0.0
    return float(
        nbformat.read(notebook, as_version=4).metadata.get("plancomm", {}).get("seconds", 0)
    )


def _book(args: argparse.Namespace) -> None:
    from pathlib import Path

    from tqdm import tqdm

    from .book import chapters, execute_chapter, stale_chapters
    from .budgets import get_budget

    if args.html:
        from .book import build_html

        print(f"the book's site: {build_html() / 'index.html'}")
        return
    if args.student is not None:
        from .book import write_student_edition

        removed = write_student_edition(Path(args.student))
        print(
            f"student edition in {args.student}: {sum(removed.values())} solutions removed "
            f"from the {sum(1 for n in removed.values() if n)} chapters with exercises "
            f"({len(removed)} chapters written)"
        )
        return
    if args.check:
        problems = stale_chapters()
        for line in problems:
            print(line)
        if problems:
            raise ValueError(f"{len(problems)} notebooks are stale (listed above)")
        print("every notebook comes from today's sources")
        return
    get_budget(args.budget)
    selected = chapters()
    if args.only:
        wanted = [w.strip() for w in args.only.split(",") if w.strip()]
        known = {p.name[:2] for p in selected}
        unknown = [w for w in wanted if w not in known]
        if unknown:
            raise ValueError(f"--only names unknown chapters {unknown}: known are {sorted(known)}")
        selected = [p for p in selected if p.name[:2] in wanted]
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    if args.jobs == 1:
        for source in tqdm(selected, desc=f"book at budget {args.budget}", unit="chapter"):
            seconds = execute_chapter(source, args.budget)
            tqdm.write(f"{source.name}: {seconds:.0f} s")
    else:  # chapters in processes, the longest (by their last run) first
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        order = sorted(selected, key=lambda p: -_last_run_seconds(p))
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=args.jobs, mp_context=ctx) as pool:
            running = {pool.submit(execute_chapter, p, args.budget): p for p in order}
            bar = tqdm(total=len(order), desc=f"book at budget {args.budget}", unit="chapter")
            for done in as_completed(running):
                tqdm.write(f"{running[done].name}: {done.result():.0f} s")
                bar.update()
            bar.close()
    from .book import update_runtimes
    from .course import update_course_plan
    from .paths import repo_root

    update_runtimes(repo_root() / "book" / "README.md")  # the teacher's kit's run times
    update_course_plan(repo_root() / "book" / "README.md")  # ... and its plan, sized by them


def _train(args: argparse.Namespace) -> None:
    from pathlib import Path

    import torch

    from .a2c import train
    from .config import Config
    from .evaluation import evaluate
    from .runio import save_run

    torch.set_num_threads(1)
    cfg = Config(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Config)})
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
    from .config import check_device
    from .evaluation import evaluate
    from .names import EVAL_MODE_FLAGS, EVAL_MODES
    from .runio import load_run

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    device = check_device(args.device)
    agent, cfg = load_run(args.run)
    agent, cfg = agent.to(device), dataclasses.replace(cfg, device=args.device)
    modes = EVAL_MODES if agent.talks else ("sampled", "greedy")  # a silent team: two modes
    out = {}
    for mode in modes:
        greedy, greedy_messages = EVAL_MODE_FLAGS[mode]
        out[mode] = evaluate(
            agent,
            cfg,
            args.episodes,
            seed=args.seed,
            greedy=greedy,
            ablate=args.ablate,
            greedy_messages=greedy_messages,
        )
    for mode, r in out.items():
        print(
            f"{mode:>14}: success {r['success_rate']:.1%}, average steps to success "
            f"{r['avg_steps'] or float('nan'):.2f}, mean return {r['mean_return']:+.3f} "
            f"({r['episodes']} episodes, ablate={r['ablate']})"
        )
    print(json.dumps(out))


def _reproduce(args: argparse.Namespace) -> None:
    from .budgets import get_budget
    from .reproduce import BUDGET_READING, reproduce

    names = [o.strip() for o in args.only.split(",") if o.strip()] if args.only else None
    if args.estimate:
        _estimate(args, names)
        return
    default = get_budget(args.budget).default_experiments
    if names is None and default:
        print(
            f"the {args.budget} budget trains {', '.join(default)} (the paper budget trains "
            "every experiment; --only chooses)"
        )
    readme = None
    if args.update_readme:
        from .paths import repo_root

        readme = repo_root() / "README.md"
    report = reproduce(
        args.budget,
        names,
        args.seeds,
        args.jobs,
        args.out,
        readme,
        wait=args.wait,
        executor=args.executor,
        address=args.address,
        device=args.device,
        train=not args.no_train,
    )
    c = report["compute"]
    where = args.out or "runs/" + report["budget"]
    if args.no_train:
        print(
            f"summarised {c['runs']} finished runs in {where}, trained none; left out "
            f"{c['runs_skipped']} (listed above)"
        )
    else:
        print(
            f"{c['runs']} runs in {where} "
            f"({c['this_call_wall_s']:.0f} s this call; redone: {c['damaged_runs_redone']} "
            f"damaged, {c['superseded_runs_redone']} made with other settings)"
        )
    for r in report["rows"]:
        print(
            f"table {r['table']:>2} {r['scheme']:>8} {r['setting']:<17} {r['model']:<6} "
            f"{r['metric']:<24} {r['condition']:<30} paper {r['paper']:7.3f}  ours "
            f"{r['mean']:7.3f} [{r['ci_low']:.3f}, {r['ci_high']:.3f}]  "
            f"{r['verdict'] or 'not comparable'} ({r['evaluation']})"
        )
    if report["budget"] in BUDGET_READING:
        print(BUDGET_READING[report["budget"]])


def _estimate(args: argparse.Namespace, names: list[str] | None) -> None:
    from .reproduce import estimate

    e = estimate(args.budget, names, args.seeds, args.out, args.jobs)
    print(f"{'experiment':<14} {'runs':>5} {'done':>5} {'measured h':>11} {'to go h (est.)':>15}")
    for name, r in e["experiments"].items():
        notes = [f"{r['unknown']} runs of unknown cost"] if r["unknown"] else []
        if r["priced_from_committed"]:
            notes.append(f"{r['priced_from_committed']} priced from the committed paper runs")
        unknown = f"  ({'; '.join(notes)})" if notes else ""
        print(
            f"{name:<14} {r['runs']:>5} {r['finished']:>5} {r['measured_s'] / 3600:>11.2f} "
            f"{r['estimated_s'] / 3600:>15.2f}{unknown}"
        )
    t = e["total"]
    print(
        f"{'all':<14} {t['runs']:>5} {t['finished']:>5} {t['measured_s'] / 3600:>11.2f} "
        f"{t['estimated_s'] / 3600:>15.2f}"
    )
    print(
        f"single-thread hours in all (measured + estimated) / --jobs {e['jobs']}: "
        f"{t['wall_s_at_jobs'] / 3600:.1f} h of wall-clock; run times were measured with other "
        "work on the machine, so this is an estimate, not a benchmark"
    )
    if t["priced_from_committed"]:
        print(
            f"{t['priced_from_committed']} unfinished runs are priced at the committed paper runs' "
            "seconds per step; short runs spend relatively more on evaluation, so read those "
            "hours as a lower bound"
        )


def _bench(args: argparse.Namespace) -> None:
    from .bench import (
        OPS_MODELS,
        SOLVE_TASKS,
        format_ops,
        format_solve,
        format_table,
        run_benchmarks,
        run_ops,
        run_solve,
    )
    from .budgets import get_budget
    from .config import check_device
    from .env.core import GridConfig

    check_device(args.device)
    if args.ops and args.solve:
        raise ValueError("--ops and --solve are two benchmarks: choose one")
    if args.ops:
        models = tuple(m.strip() for m in args.ops_models.split(",") if m.strip())
        unknown = [m for m in models if m not in OPS_MODELS]
        if unknown or not models:
            raise ValueError(
                f"--ops-models names {unknown or 'no model'}: known are {', '.join(OPS_MODELS)}"
            )
        env = {f.name: getattr(args, f.name) for f in dataclasses.fields(GridConfig)}
        result = run_ops(
            models, num_envs=args.ops_envs, steps=args.ops_steps, device=args.device, **env
        )
        print(format_ops(result))
        if args.json:
            print(json.dumps(result))
        return
    if args.solve:
        models = tuple(m.strip() for m in args.solve_models.split(",") if m.strip())
        if args.solve_task != "default" and args.solve_models == "nocomm,ldc,ic":
            models = ("ldc", "ic")  # the forced task: only the talking models
        known = SOLVE_TASKS if args.solve_task == "default" else ("ldc", "ic")
        unknown = [m for m in models if m not in known]
        if unknown or not models:
            raise ValueError(
                f"--solve-models names {unknown or 'no model'}: known for --solve-task "
                f"{args.solve_task} are {', '.join(known)}"
            )
        result = run_solve(
            models, args.solve_cap, args.solve_interval, device=args.device, task=args.solve_task
        )
        print(format_solve(result))
        if args.json:
            print(json.dumps(result))
        return
    config = GridConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(GridConfig)})
    seconds = args.seconds if args.seconds is not None else get_budget(args.budget).bench_seconds
    result = run_benchmarks(config, seconds=seconds, device=args.device)
    print(format_table(result))
    if args.json:
        print(json.dumps(result))


def _demo(args: argparse.Namespace) -> None:
    from .env import parallel_env
    from .env.core import GridConfig
    from .rollout import play_episodes
    from .scripted import OraclePolicy, RandomPolicy

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    config = GridConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(GridConfig)})
    make_policy = {"random": lambda: RandomPolicy(args.seed), "oracle": OraclePolicy}[args.policy]
    env = parallel_env(**dataclasses.asdict(config), render_mode="ansi")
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
    trace = play_episodes(make_policy(), config, args.episodes, seed=args.seed)
    print(
        f"{args.policy} policy over {args.episodes} episodes: success rate "
        f"{trace.success_rate:.1%}, mean steps to success {trace.avg_steps:.2f}, "
        f"mean return {trace.ret.mean():+.3f}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        preset = _budget_preset(argv)
    except ValueError as err:
        print(f"plancomm {argv[0]}: error: {err}", file=sys.stderr)
        return 2
    args = build_parser(preset).parse_args(argv)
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
    except OSError as err:  # a write that failed mid-way: finished runs are kept
        where = f" ({err.filename})" if err.filename else ""
        print(
            f"plancomm {args.command}: error: {err.strerror or err}{where}; finished runs "
            "are kept, run the same command again to resume",
            file=sys.stderr,
        )
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
