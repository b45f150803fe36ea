"""``findpath leaderboard`` (agents/leaderboard.py): the committed results parsed for real, the
committed page and README table equal to what the results give, one-line errors for unknown or
malformed result files."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest

from agents.cli import main
from agents.aggregate import env_label
from agents.leaderboard import (MARK_END, MARK_START, MIN_SEEDS, pct, read_board, readme_table,
                                with_readme_table)
from agents.user_input import UserError

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
AGGREGATE = RESULTS / "aggregate" / "aggregate.json"


def _json(path: Path):
    return json.loads(path.read_text())


# ---------------------------------------------------------------------- the committed results
def test_committed_results_parse_into_the_aggregates_tasks_with_every_reports_numbers():
    board = read_board(RESULTS, AGGREGATE)
    agg = _json(AGGREGATE)
    inputs = [i["file"] for i in agg["inputs"]]
    assert [r.path for r in board.reports] == inputs
    # every benchmark.json under results/ is either on the leaderboard or listed outside it
    every = {p.relative_to(ROOT).as_posix() for p in RESULTS.rglob("benchmark.json")}
    assert {r.path for r in board.reports} | {r.path for r in board.others} == every
    assert not {r.path for r in board.reports} & {r.path for r in board.others}
    assert set(board.tasks) == set(agg["reference_success"])
    for task, rows in board.tasks.items():
        expert = [r for r in rows if r.policy == "expert"]
        assert len(expert) == 1, task
        assert expert[0].success == agg["reference_success"][task]["expert"]
    # each row is its report's row, field by field
    for rep in board.reports:
        doc = _json(ROOT / rep.path)
        for raw in doc["rows"]:
            task = f"{env_label(raw['env'], doc['budget'])}/{raw['tier']}"
            label = raw["policy"] + (f"@{Path(doc['budget']['conf_file']).stem}"
                                     if raw["seeds"] and doc["budget"].get("conf_file") else "") \
                + (f"[{raw['trained_on']}]" if raw.get("trained_on") else "")
            row = next(r for r in board.tasks[task] if r.policy == label)
            if row.source != rep.path:  # a reference row kept from an earlier report of the task
                assert not raw["seeds"]
                continue
            assert row.success == raw["success_rate"]
            assert list(row.success_ci) == raw["success_rate_ci"]
            assert (row.violation, row.trap, row.timeout) == (
                raw["violation_rate"], raw["trap_rate"], raw["timeout_rate"])
            assert row.time_to_target == raw["time_to_target"]
            assert row.model == raw["model"]
            if raw["seeds"]:
                assert len(row.seeds) >= MIN_SEEDS
                assert list(row.per_seed) == raw["success_rate_per_seed"]
                assert (ROOT / row.model).is_file(), row.model


def test_the_3_seed_probe_is_outside_the_leaderboard_and_the_steered_rows_are_a_variant():
    board = read_board(RESULTS, AGGREGATE)
    others = {r.path: r for r in board.others}
    probe = others["results/ablation_ent0/benchmark.json"]
    assert [len(r.seeds) for r in probe.rows if r.trained] == [3]
    policies = {r.policy for r in board.tasks["FindPath2Arm-v0/random-hard"]}
    assert {"residual-ppo", "residual-ppo@ppo_steered", "expert"} <= policies


def test_committed_page_and_readme_are_what_the_results_give(capsys):
    """``--check`` regenerates both from results/ and compares: the README's table and
    docs/leaderboard.md carry no number typed by hand."""
    capsys.readouterr()
    code = main(["leaderboard", "--results", str(RESULTS), "--out", str(ROOT / "docs/leaderboard.md"),
                 "--readme", str(ROOT / "README.md"), "--check"])
    assert code == 0, capsys.readouterr().err


def test_readme_table_rows_are_the_reports_numbers():
    """Independently of the page code: each README line names the expert's and the best
    residual's held-out success exactly as the benchmark.json files hold them."""
    readme = (ROOT / "README.md").read_text()
    block = readme[readme.index(MARK_START):readme.index(MARK_END)]
    docs = [_json(ROOT / i["file"]) for i in _json(AGGREGATE)["inputs"]]
    for task in _json(AGGREGATE)["reference_success"]:
        env, tier = task.split("/")
        line = next(ln for ln in block.splitlines() if ln.startswith(f"| {env} `{tier}` |"))
        rows = [(r, d) for d in docs for r in d["rows"]
                if env_label(r["env"], d.get("budget")) == env and r["tier"] == tier]
        expert = next(r for r, _ in rows if r["policy"] == "expert")
        lo, hi = expert["success_rate_ci"]
        assert line.split(" | ")[1] == f"{pct(expert['success_rate'])} % [{pct(lo)}, {pct(hi)}]"
        scratch = [r for r, _ in rows if r["policy"].split("@")[0] in ("ppo", "sac", "td3")]
        if scratch:  # any hyperparameter file's from-scratch row (ppo@ppo_fast included)
            best = max(scratch, key=lambda r: r["success_rate"])
            assert f"{pct(best['success_rate'])} % [" in line.split(" | ")[2]
        residual = max((r for r, _ in rows if r["policy"].startswith("residual-")),
                       key=lambda r: r["success_rate"])
        assert f"{pct(residual['success_rate'])} % [" in line.split(" | ")[3]
        assert residual["policy"] in line.split(" | ")[3]
        # one model on every tier of the env: a report's residual scored on several of the env's
        # tiers with one training tier (trained_on names it off that tier)
        tiers_of = {}
        for d in docs:
            for r in d["rows"]:
                if r["policy"].startswith("residual-") and env_label(r["env"], d.get("budget")) == env:
                    key = (id(d), r["policy"], r.get("trained_on") or r["tier"])
                    tiers_of.setdefault(key, set()).add(r["tier"])
        mixed = [r for r, d in rows if r["policy"].startswith("residual-")
                 and len(tiers_of[(id(d), r["policy"], r.get("trained_on") or r["tier"])]) > 1]
        if mixed:
            assert any(f"{pct(r['success_rate'])} % [" in line.split(" | ")[4] for r in mixed)
        else:
            assert line.split(" | ")[4] == "–"


def test_the_page_has_every_task_the_expert_row_figures_and_commands():
    text = (ROOT / "docs/leaderboard.md").read_text()
    board = read_board(RESULTS, AGGREGATE)
    for task in board.tasks:
        env, tier = task.split("/")
        assert f"## {env}, {tier}" in text
    assert text.count("\n| expert | ") == len(board.tasks)
    for fig in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (ROOT / fig).is_file(), fig
    for model in re.findall(r"\]\((results/[^)]+\.zip)\)", text):
        assert (ROOT / model).is_file(), model
        assert f"findpath eval --policy {model}" in text


# ---------------------------------------------------------------------- bad files
def _tree(tmp_path: Path, edit=None, edit_aggregate=None) -> Path:
    """A results/ tree of one real report (the point hard tier's) and its aggregate."""
    results = tmp_path / "results"
    (results / "hard").mkdir(parents=True)
    doc = _json(RESULTS / "residual_hard" / "benchmark.json")
    name = "results/hard/benchmark.json"
    agg = {"provenance": {"command": "python -m agents.aggregate results/hard/benchmark.json"},
           "inputs": [{"file": name}], "aggregates": {},
           "per_seed": [{"policy": r["policy"], "env": r["env"], "tier": r["tier"],
                         "success_rate_per_seed": r["success_rate_per_seed"]}
                        for r in doc["rows"] if r["seeds"]]}
    if edit:
        edited = copy.deepcopy(doc)
        returned = edit(edited)
        doc = edited if returned is None else returned
    if edit_aggregate:
        agg = edit_aggregate(agg) or agg
    text = doc if isinstance(doc, str) else json.dumps(doc)
    (results / "hard" / "benchmark.json").write_text(text)
    (results / "aggregate").mkdir()
    (results / "aggregate" / "aggregate.json").write_text(json.dumps(agg))
    return results


def test_a_tiny_tree_writes_a_page_and_a_readme_table(tmp_path, capsys):
    results = _tree(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{MARK_START}\nold\n{MARK_END}\nend\n")
    out = tmp_path / "docs" / "leaderboard.md"
    out.parent.mkdir()
    assert main(["leaderboard", "--results", str(results), "--out", str(out),
                 "--readme", str(readme)]) == 0
    page, text = out.read_text(), readme.read_text()
    assert "## FindPath2Point-v0, random-hard" in page and "\n| expert | 56.2 % [51.8, 60.6] |" in page
    assert text.startswith("intro\n") and text.endswith(f"{MARK_END}\nend\n") and "old" not in text
    assert "| FindPath2Point-v0 `random-hard` | 56.2 % [51.8, 60.6] |" in text
    # the same call again: up to date; an edited page: out of date
    assert main(["leaderboard", "--results", str(results), "--out", str(out), "--readme",
                 str(readme), "--check"]) == 0
    out.write_text(page.replace("56.2 %", "57.2 %"))
    capsys.readouterr()
    assert main(["leaderboard", "--results", str(results), "--out", str(out), "--readme",
                 str(readme), "--check"]) == 2
    assert "differ from the results" in capsys.readouterr().err


def _drop(key):
    def edit(doc):
        del doc["rows"][3][key]
    return edit


def _set(key, value):
    def edit(doc):
        doc["rows"][3][key] = value
    return edit


@pytest.mark.parametrize("edit, match", [
    (lambda d: "{not json", r"results/hard/benchmark\.json: not JSON"),
    (lambda d: {"provenance": {}}, r"results/hard/benchmark\.json: no 'rows' list"),
    (_drop("success_rate_ci"), r"rows\[3\] \(residual-ppo FindPath2Point-v0 random-hard\): no 'success_rate_ci'"),
    (_set("trap_rate", 1.5), r"rows\[3\] .*'trap_rate' must be a number in \[0, 1\], got 1\.5"),
    (_set("success_rate_per_seed", [1.0]), r"rows\[3\] .*'success_rate_per_seed' must be a list with one value per"),
    (_set("seeds", [0, 1, 2]), r"'success_rate_per_seed' must be a list"),
    (lambda d: d.pop("budget") and None, r"results/hard/benchmark\.json: no 'budget'"),
])
def test_malformed_reports_get_one_line_naming_file_row_and_field(tmp_path, capsys, edit, match):
    results = _tree(tmp_path, edit=edit)
    capsys.readouterr()
    assert main(["leaderboard", "--results", str(results), "--out", str(tmp_path / "x.md"),
                 "--readme", "none"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("findpath leaderboard: error: ")
    assert re.search(match, err), err
    assert not (tmp_path / "x.md").exists()


def test_too_few_seeds_a_stale_or_foreign_aggregate_and_a_readme_without_markers(tmp_path):
    def three_seeds(doc):
        for r in doc["rows"]:
            if r["seeds"]:
                r["seeds"], r["success_rate_per_seed"] = r["seeds"][:3], r["success_rate_per_seed"][:3]
    with pytest.raises(UserError, match=r"has 3 seeds; a leaderboard row needs at least 5"):
        read_board(_tree(tmp_path / "a", edit=three_seeds, edit_aggregate=lambda a: a.update(per_seed=[])),
                   tmp_path / "a/results/aggregate/aggregate.json")

    def stale(agg):
        agg["per_seed"][0]["success_rate_per_seed"] = [0.0] * 5
    with pytest.raises(UserError, match=r"per_seed\[0\]: ppo on FindPath2Point-v0/random-hard differs "
                                        r"from results/hard/benchmark\.json's per-seed success; the aggregate is stale"):
        read_board(_tree(tmp_path / "b", edit_aggregate=stale), tmp_path / "b/results/aggregate/aggregate.json")

    def missing_input(agg):
        agg["inputs"].append({"file": "results/gone/benchmark.json"})
    with pytest.raises(UserError, match=r"its input results/gone/benchmark\.json is not under results/"):
        read_board(_tree(tmp_path / "c", edit_aggregate=missing_input),
                   tmp_path / "c/results/aggregate/aggregate.json")

    with pytest.raises(UserError, match=r"aggregate\.json: no 'per_seed'"):
        read_board(_tree(tmp_path / "d", edit_aggregate=lambda a: a.pop("per_seed") and None),
                   tmp_path / "d/results/aggregate/aggregate.json")

    board = read_board(_tree(tmp_path / "e"), tmp_path / "e/results/aggregate/aggregate.json")
    with pytest.raises(UserError, match=r"README\.md: no <!-- leaderboard:start --> \.\.\. "):
        with_readme_table("# a README without the block\n", readme_table(board), "README.md")


def test_a_report_outside_the_aggregate_is_listed_not_ranked(tmp_path):
    results = _tree(tmp_path)
    probe = results / "probe"
    probe.mkdir()
    doc = _json(RESULTS / "ablation_ent0" / "benchmark.json")
    (probe / "benchmark.json").write_text(json.dumps(doc))
    (probe / "README.md").write_text("# A 3-seed probe\n\nwhat it is\n")
    board = read_board(results, results / "aggregate" / "aggregate.json")
    assert [r.path for r in board.others] == ["results/probe/benchmark.json"]
    assert "FindPath2Point-v0/random" not in board.tasks  # its rows are not on the board
    from agents.leaderboard import page
    assert "| [results/probe](results/probe/README.md) | A 3-seed probe | ppo on FindPath2Point-v0/random (3) |" in page(board)
