"""``python -m plancomm``: argument parsing and error reporting only; the work is done by
functions the notebooks call too."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import types
import typing
from collections.abc import Sequence

from . import __version__
from .cli_commands import COMMANDS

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
        "runs), baseline, table5_3M, tuning, timelimits, control, control_long, plans_tuning, "
        "plans, plans_rates (default: all)",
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
        "--no-summary",
        action="store_true",
        help="train the unfinished runs and write nothing else (no summary files): for a long "
        "sweep in the background; --no-train summarises afterwards",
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
        COMMANDS[args.command](args)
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
