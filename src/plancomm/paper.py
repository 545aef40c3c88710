"""The paper's reported numbers, once, as data. Every comparison in the book reads them here.

Source: Hill, Koh & Jishnuanandh, "Communicating Plans, Not Percepts: Scalable Multi-Agent
Coordination with Embodied World Models", NeurIPS 2025 workshops (``shared/paper``). Rates are
fractions (0.894, not 89.4%). Where the paper is inconsistent the entry says so in ``note``.
"""

from __future__ import annotations

from dataclasses import dataclass

ACTIONS_IN_PAPER_ORDER = ("stay", "left", "right", "up", "down")  # column order of Tables 1-2


@dataclass(frozen=True)
class PaperNumber:
    """One number the paper reports."""

    table: str
    """The paper's table number, "1" to "7"."""
    setting: str
    """The environment setting, e.g. "10x10 PO vision 2"."""
    model: str
    """``nocomm``, ``ldc`` or ``ic``."""
    metric: str
    """What is measured, e.g. ``success_rate``, ``avg_steps``, ``p_action_given_message``."""
    value: float
    condition: str = ""
    """The condition as the paper's table prints it, e.g. "messages", "ablated (0)" (display
    text only: comparisons read the structured fields below)."""
    note: str = ""
    ablate: str = "none"
    """The message ablation the number was measured under (``zero`` for "ablated (0)")."""
    receiver: int | None = None
    """Tables 1-2: the receiving agent (0 or 1)."""
    message: int | None = None
    """Tables 1-2: the message received."""
    action: str | None = None
    """Tables 1-2: the receiver's action (a name of :data:`ACTIONS_IN_PAPER_ORDER`)."""
    symbols: int | None = None
    """Table 6: the number of symbols K (a range 0..K-1)."""
    tokens: int | None = None
    """Table 6: the tokens per step M."""


def _conditional(table: str, receiver: int, rows: dict[int, tuple[float, ...]]) -> list:
    out = []
    for message, probs in rows.items():
        for action, p in zip(ACTIONS_IN_PAPER_ORDER, probs, strict=True):
            out.append(
                PaperNumber(
                    table,
                    "6x6 FO",
                    "ldc",
                    "p_action_given_message",
                    p / 100,
                    condition=f"agent {receiver + 1} receives {message}, action {action}",
                    receiver=receiver,
                    message=message,
                    action=action,
                )
            )
    return out


# Tables 1-2: P(action of the receiver | message it received), LDC, fully observable 6x6.
TABLE_1 = _conditional(
    "1",
    0,
    {0: (31.47, 16.98, 19.21, 13.54, 18.80), 1: (33.95, 22.86, 14.76, 4.53, 23.90)},
)
TABLE_2 = _conditional(
    "2",
    1,
    {0: (13.04, 21.61, 38.08, 22.83, 4.44), 1: (13.81, 24.55, 29.18, 24.75, 7.71)},
)

TABLE_3 = [
    PaperNumber("3", "6x6 FO", "ldc", "success_rate", 0.894, "messages"),
    PaperNumber("3", "6x6 FO", "ldc", "avg_steps", 4.39, "messages"),
    PaperNumber("3", "6x6 FO", "ldc", "success_rate", 0.886, "ablated (0)", ablate="zero"),
    PaperNumber("3", "6x6 FO", "ldc", "avg_steps", 4.43, "ablated (0)", ablate="zero"),
]
TABLE_4 = [
    PaperNumber("4", "6x6 PO vision 3", "ldc", "success_rate", 0.3189, "messages"),
    PaperNumber(
        "4", "6x6 PO vision 3", "ldc", "success_rate", 0.3026, "ablated (0)", ablate="zero"
    ),
]
TABLE_5 = [
    PaperNumber("5", "10x10 PO vision 2", "nocomm", "success_rate", 0.000),
    PaperNumber("5", "10x10 PO vision 2", "ldc", "success_rate", 0.308),
    PaperNumber("5", "10x10 PO vision 2", "ic", "success_rate", 0.999),
    PaperNumber("5", "15x15 PO vision 2", "nocomm", "success_rate", 0.000),
    PaperNumber("5", "15x15 PO vision 2", "ldc", "success_rate", 0.122),
    PaperNumber("5", "15x15 PO vision 2", "ic", "success_rate", 0.965),
]

#: Table 6: (number of symbols K, i.e. range 0..K-1; tokens per step) -> converged to > 1% success. The paper lists the
#: row "0-1, 10" twice (the second time inside the 0-2 block, where "0-2, 10" was presumably
#: meant) and its text says 0-2 with one token "reliably converged" while the table says No.
TABLE_6_CONVERGED: dict[tuple[int, int], bool] = {
    (2, 1): True,
    (2, 2): False,
    (2, 4): False,
    (2, 10): False,
    (3, 1): False,
    (3, 2): False,
    (3, 4): False,
    (3, 10): False,  # printed as "0-1, 10"
    (5, 1): False,
    (5, 2): False,
    (5, 4): False,
    (10, 1): False,
    (10, 2): False,
    (10, 4): False,
    (100, 1): False,
    (100, 2): False,
    (100, 4): False,
}
TABLE_6_NOTES = (
    "The table prints the row '0-1, 10' twice, the second time in the 0-2 block; we read it "
    "as '0-2, 10' (No). The text says 'only configurations with ... a single token with a "
    "range of 0-1 or 0-2 reliably converged', but the table's '0-2, 1' row says No."
)
TABLE_6 = [
    PaperNumber(
        "6",
        "6x6 FO",
        "ldc",
        "converged",
        float(v),
        condition=f"range 0-{k - 1}, {m} token(s)",
        note=TABLE_6_NOTES if (k, m) in ((3, 1), (3, 10)) else "",
        symbols=k,
        tokens=m,
    )
    for (k, m), v in TABLE_6_CONVERGED.items()
]

#: Table 7: training and architectural hyperparameters, as printed.
HYPERPARAMETERS: dict[str, float | int | str] = {
    "lr_initial": 1e-3,
    "lr_final": 1e-4,  # the text says the schedule is clipped at 1e-5 instead
    "gamma": 0.99,
    "optimizer": "Adam",
    "critic_coef": 0.5,
    "max_episode_length": 200,
    "frame_stack": 4,
    "hidden_dim": 64,
    "hidden_layers": 2,
    "message_coef": 0.1,
    "itgm_horizon": 3,
    "attention_heads": 1,
    "message_components": 8,
    "symbol_vocabulary": 8,
}

ALL_NUMBERS: list[PaperNumber] = TABLE_1 + TABLE_2 + TABLE_3 + TABLE_4 + TABLE_5 + TABLE_6
MODEL_NAMES = {"nocomm": "No communication", "ldc": "LDC (1-bit emergent)", "ic": "Intention Comm."}


def conditional_table(table: str) -> list[list[float]]:
    """Table 1 or 2 as ``[message][action]`` probabilities, actions in the paper's order."""
    rows = {"1": TABLE_1, "2": TABLE_2}[table]
    out = [[0.0] * 5 for _ in range(2)]
    for n in rows:
        out[n.message][ACTIONS_IN_PAPER_ORDER.index(n.action)] = n.value
    return out


def implied_mutual_information(table: str) -> float:
    """Mutual information (bits) between message and action implied by Table 1 or 2 *if* the
    two messages were received equally often (the paper does not give their frequencies)."""
    import math

    cond = conditional_table(table)
    marginal = [0.5 * (cond[0][a] + cond[1][a]) for a in range(5)]
    return sum(
        0.5 * p * math.log2(p / marginal[a]) for row in cond for a, p in enumerate(row) if p > 0
    )


def numbers(table: str | None = None) -> list[PaperNumber]:
    """The paper's numbers, optionally of one table ("1" to "6")."""
    if table is not None and table not in {n.table for n in ALL_NUMBERS}:
        raise ValueError(f"unknown table {table!r}: the paper's tables with results are 1-6")
    return [n for n in ALL_NUMBERS if table is None or n.table == table]


def table5() -> dict[tuple[str, str], float]:
    """Table 5 as ``{(setting, model): success_rate}``."""
    return {(n.setting, n.model): n.value for n in TABLE_5}
