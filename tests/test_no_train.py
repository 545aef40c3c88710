"""``reproduce --no-train``: the summary of the finished runs, nothing trained, moved or deleted."""

import json
import shutil

import pytest

from plancomm.budgets import get_budget
from plancomm.cli import main
from plancomm.experiments import registry
from plancomm.report import README_END, README_START
from plancomm.reproduce import reproduce

pytestmark = pytest.mark.slow  # smoke sweeps summarised

ARGS = ["reproduce", "--budget", "smoke", "--only", "table4", "--seeds", "3"]


def _stamps(root):
    """Every run file's modification time (not the lock's or the summary's)."""
    return {
        p: p.stat().st_mtime_ns
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.name.startswith((".reproduce", "summary."))
    }


def test_no_train_summarises_the_finished_runs_and_lists_the_others(tmp_path, capsys):
    out = tmp_path / "results"
    assert main([*ARGS, "--out", str(out)]) == 0
    full = json.loads((out / "summary.json").read_text())
    specs = {(s.scheme, s.seed): s for s in registry(get_budget("smoke"), ["table4"], seeds=3)}
    missing = specs[("rolling", 1)].run_id
    shutil.rmtree(out / missing)
    damaged = out / specs[("episode", 1)].run_id
    (damaged / "result.json").write_text("{")
    stale = out / specs[("episode", 2)].run_id
    config = json.loads((stale / "config.json").read_text())
    (stale / "config.json").write_text(json.dumps({**config, "gamma": 0.9}))
    before = _stamps(out)
    capsys.readouterr()

    assert main([*ARGS, "--out", str(out), "--no-train"]) == 0
    printed = capsys.readouterr().out.splitlines()
    left_out = [line for line in printed if line.startswith("left out ")]
    assert len(left_out) == 3  # one line each
    assert any(missing in line and "missing" in line for line in left_out)
    assert any(
        str(damaged.relative_to(out)) in line and "damaged (result.json" in line
        for line in left_out
    )
    assert any(
        str(stale.relative_to(out)) in line and "other settings" in line and "gamma" in line
        for line in left_out
    )
    assert _stamps(out) == before  # nothing trained, moved, rewritten or deleted
    assert not (out / "damaged").exists() and not (out / "superseded").exists()
    assert not (out / missing).exists()

    summary = json.loads((out / "summary.json").read_text())
    assert summary["compute"]["runs"] == 3 and summary["compute"]["runs_skipped"] == 3
    assert {s["run_id"] for s in summary["skipped"]} == {
        missing,
        str(damaged.relative_to(out)),
        str(stale.relative_to(out)),
    }
    rows = {(r["scheme"], r["condition"]): r for r in summary["rows"]}
    reference = {(r["scheme"], r["condition"]): r for r in full["rows"]}
    assert set(rows) == set(reference)  # every row of the table, from the runs left
    for key, row in rows.items():
        kept = [0] if key[0] == "episode" else [0, 2]  # the seeds whose runs are whole
        assert row["per_seed"] == [reference[key]["per_seed"][s] for s in kept]
    md = (out / "summary.md").read_text()
    assert "--only table4 --no-train" in md and "## Runs not summarised" in md
    assert f"`{missing}`: missing" in md


def test_no_train_writes_the_readme_table_and_an_empty_folder_is_a_summary_of_nothing(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"head\n{README_START}\nold\n{README_END}\ntail\n")
    lines = []
    report = reproduce(
        "smoke",
        ["table4"],
        seeds=1,
        out=tmp_path / "empty",
        readme=readme,
        train=False,
        report=lines.append,
    )
    assert report["rows"] == [] and len(lines) == 2 and all("missing" in x for x in lines)
    assert not list((tmp_path / "empty").glob("table4"))  # nothing was trained
    text = readme.read_text()
    assert text.startswith("head\n") and "old" not in text and "| table |" in text


def test_an_only_call_keeps_the_other_tables_in_the_folders_summary(tmp_path):
    out = tmp_path / "results"
    first = reproduce("smoke", ["table4"], seeds=1, out=out, progress=False)
    table4 = [r for r in first["rows"] if r["table"] == "4"]
    assert table4
    second = reproduce("smoke", ["baseline"], seeds=1, out=out, progress=False)
    # not dropped (compared as JSON text: a single seed's CI bounds are NaN, and NaN != NaN)
    kept = [r for r in second["rows"] if r["table"] == "4"]
    assert json.dumps(kept, sort_keys=True) == json.dumps(table4, sort_keys=True)
    assert second["compute"]["runs"] == len(registry(get_budget("smoke"), ["baseline"], seeds=1))
    # an outdated run of another table is named, not summarised
    spec = registry(get_budget("smoke"), ["table4"], seeds=1)[0]
    config = json.loads((out / spec.run_id / "config.json").read_text())
    (out / spec.run_id / "config.json").write_text(json.dumps({**config, "gamma": 0.9}))
    third = reproduce("smoke", ["baseline"], seeds=1, out=out, progress=False)
    assert [s["run_id"] for s in third["skipped"]] == [spec.run_id]
    assert all(spec.scheme != r["scheme"] for r in third["rows"] if r["table"] == "4")


def test_estimate_measures_the_finished_runs_and_prices_the_rest(tmp_path, capsys):
    from plancomm.reproduce import estimate

    out = tmp_path / "results"
    reproduce("smoke", ["table4"], seeds=1, out=out, progress=False)
    before = _stamps(out)
    e = estimate("smoke", ["table4", "table5"], seeds=2, out=out, jobs=2)
    t4, t5 = e["experiments"]["table4"], e["experiments"]["table5"]
    assert (t4["runs"], t4["finished"], t4["unknown"]) == (4, 2, 0)
    assert t4["measured_s"] > 0 and t4["estimated_s"] > 0  # seed 1 priced from seed 0
    # LDC has a price from this folder (table4); no-comm and IC were never run here, so they
    # are priced from the committed paper runs, and said to be
    n_ldc = sum(s.model == "ldc" for s in registry(get_budget("smoke"), ["table5"], seeds=2))
    assert t5["finished"] == 0 and t5["unknown"] == 0 and t5["estimated_s"] > 0
    assert t5["priced_from_committed"] == t5["runs"] - n_ldc
    total = e["total"]
    assert total["wall_s_at_jobs"] == (total["measured_s"] + total["estimated_s"]) / 2
    assert _stamps(out) == before  # read only
    assert (
        main(
            ["reproduce", "--budget", "smoke", "--only", "table4", "--out", str(out), "--estimate"]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "table4" in printed and "estimate" in printed


def test_no_summary_trains_the_runs_and_writes_nothing_else(tmp_path, capsys):
    out = tmp_path / "results"
    assert main([*ARGS, "--seeds", "1", "--out", str(out), "--no-summary"]) == 0
    specs = registry(get_budget("smoke"), ["table4"], seeds=1)
    assert all((out / s.run_id / "result.json").is_file() for s in specs)
    assert not list(out.glob("summary.*"))  # the files the chapters read are left alone
    assert "no summary written" in capsys.readouterr().out
    # afterwards --no-train summarises the same runs without training again
    before = _stamps(out)
    assert main([*ARGS, "--seeds", "1", "--out", str(out), "--no-train"]) == 0
    assert (out / "summary.json").is_file() and _stamps(out) == before


@pytest.mark.parametrize("other", ["--no-train", "--update-readme"])
def test_no_summary_refuses_what_would_write_or_need_a_summary(tmp_path, capsys, other):
    code = main([*ARGS, "--out", str(tmp_path / "r"), "--no-summary", other])
    err = capsys.readouterr().err
    assert (
        code == 2 and len(err.strip().splitlines()) == 1 and "--no-summary" in err and other in err
    )
    assert not (tmp_path / "r").exists()


def test_no_train_writes_the_plans_answer_into_its_readme_line(tmp_path):
    from plancomm import plans_rates
    from plancomm.report_render import PLANS_END, PLANS_START
    from plancomm.results import load_results, paper_results_dir

    out = tmp_path / "paper"
    for name in ("plans", "plans_rates"):
        shutil.copytree(paper_results_dir() / name, out / name)
    readme = tmp_path / "README.md"
    readme.write_text(
        f"{README_START}\n{README_END}\n- **Plans** (chapter 09): {PLANS_START}old{PLANS_END}.\n"
    )
    reproduce("paper", ["plans", "plans_rates"], out=out, readme=readme, train=False)
    records = load_results(out, "plans") + load_results(out, "plans_rates")
    line = plans_rates.verdicts_line(plans_rates.answer_from_records(records))
    assert f"(chapter 09): {PLANS_START}{line}{PLANS_END}.\n" in readme.read_text()
    assert line.startswith("IC ahead in ") and ": forced 3x3 " in line and "; intention 4x4" in line


def test_update_readme_puts_a_table_on_lines_of_its_own_and_a_sentence_inline(tmp_path):
    from plancomm.report_render import PLANS_END, PLANS_START, update_readme

    readme = tmp_path / "README.md"
    readme.write_text(f"a\n{README_START}\nold\n{README_END}\nsee {PLANS_START}x{PLANS_END}.\n")
    update_readme(readme, "| t |")
    update_readme(readme, "y", (PLANS_START, PLANS_END), inline=True)
    assert readme.read_text() == (
        f"a\n{README_START}\n| t |\n{README_END}\nsee {PLANS_START}y{PLANS_END}.\n"
    )
    readme.write_text("no markers\n")
    with pytest.raises(ValueError, match=r"no .* markers"):
        update_readme(readme, "y", (PLANS_START, PLANS_END), inline=True)
    assert readme.read_text() == "no markers\n"
