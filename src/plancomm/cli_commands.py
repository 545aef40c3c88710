"""The commands of ``python -m plancomm`` (:mod:`plancomm.cli` parses their arguments): each
reads the parsed flags, calls the functions the notebooks call too, and prints; bad input is a
ValueError, which the command line reports in one line."""

from __future__ import annotations

import argparse
import dataclasses
import json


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
        summarise=not args.no_summary,
    )
    c = report["compute"]
    where = args.out or "runs/" + report["budget"]
    if args.no_summary:
        print(
            f"{c['runs']} runs in {where} ({c['this_call_wall_s']:.0f} s this call; redone: "
            f"{c['damaged_runs_redone']} damaged, {c['superseded_runs_redone']} made with other "
            "settings); no summary written (reproduce --no-train writes it)"
        )
        return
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


#: Each subcommand's implementation, by the name :func:`plancomm.cli.main` dispatches on.
COMMANDS = {
    "bench": _bench,
    "demo": _demo,
    "book": _book,
    "train": _train,
    "evaluate": _evaluate,
    "reproduce": _reproduce,
}
