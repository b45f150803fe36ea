"""rliable aggregates of the benchmark's per-seed scores (agents/aggregate.py): known answers on
synthetic scores, the files of a tiny benchmark.json, one-line errors for bad input."""

import json
import sys

import numpy as np
import pytest
from scipy import stats

from agents.aggregate import (METRICS, Inputs, PolicyRuns, aggregate, batched_estimates,
                              interval_estimates, main, point_estimates, read_benchmark)
from agents.user_input import UserError

TAUS = np.linspace(0.0, 1.0, 11)
IQM, MEDIAN, MEAN, GAP = range(len(METRICS))


def test_iqm_of_one_task_is_the_25_percent_trimmed_mean_and_inside_its_ci():
    x = np.array([0.1, 0.9, 0.4, 0.35, 0.8, 0.0, 0.55, 0.6])
    point, ci = interval_estimates(x[:, None], TAUS, reps=500, seed=0)
    assert point[IQM] == pytest.approx(stats.trim_mean(x, 0.25))
    assert point[MEAN] == pytest.approx(x.mean()) and point[GAP] == pytest.approx(1 - x.mean())
    assert np.all(ci[0] <= point + 1e-12) and np.all(point <= ci[1] + 1e-12)
    assert ci[1, IQM] - ci[0, IQM] > 0.1  # 8 spread runs: a real interval, not a point


def test_the_batched_statistic_the_bootstrap_resamples_equals_rliable_metrics():
    from rliable import metrics

    rng = np.random.default_rng(3)
    batch = rng.uniform(0, 1.3, size=(6, 5, 4))  # 6 matrices of 5 runs x 4 tasks
    batched = batched_estimates(batch, TAUS)
    for b, scores in enumerate(batch):
        assert np.allclose(batched[:, b], point_estimates(scores, TAUS))
        assert point_estimates(scores, TAUS)[IQM] == pytest.approx(metrics.aggregate_iqm(scores))
        assert point_estimates(scores, TAUS)[GAP] == pytest.approx(
            metrics.aggregate_optimality_gap(scores))
        assert np.allclose(batched[len(METRICS):, b], [(scores > t).mean() for t in TAUS])


def test_bootstrap_is_stratified_by_task_and_deterministic_for_a_seed():
    # task 0 always fails, task 1 always succeeds: resampling runs within each task keeps every
    # resample's mean at 0.5; pooling the runs across tasks would not
    scores = np.array([[0.0, 1.0]] * 5)
    point, ci = interval_estimates(scores, TAUS, reps=300, seed=1)
    assert point[MEAN] == 0.5 and ci[:, MEAN].tolist() == [0.5, 0.5]
    spread = np.random.default_rng(0).uniform(size=(5, 3))
    first = interval_estimates(spread, TAUS, reps=300, seed=7)[1]
    assert np.array_equal(first, interval_estimates(spread, TAUS, reps=300, seed=7)[1])
    assert not np.array_equal(first, interval_estimates(spread, TAUS, reps=300, seed=8)[1])


def test_a_perfect_policy_has_no_optimality_gap():
    point, ci = interval_estimates(np.ones((3, 4)), TAUS, reps=200, seed=0)
    assert point[GAP] == 0 and ci[:, GAP].tolist() == [0.0, 0.0]
    assert point[IQM] == 1 and point[len(METRICS):][TAUS < 1].tolist() == [1.0] * 10


def _row(policy, env, tier, per_seed, seeds=None):
    if policy.startswith("expert"):
        return {"policy": policy, "env": env, "tier": tier, "seeds": [], "success_rate": per_seed}
    return {"policy": policy, "env": env, "tier": tier,
            "seeds": list(range(len(per_seed))) if seeds is None else seeds,
            "success_rate": float(np.mean(per_seed)), "success_rate_per_seed": per_seed}


@pytest.fixture
def fake_benchmark(tmp_path):
    rows = [_row("expert", "P", "random", 1.0), _row("expert-zoh", "P", "random", 0.98),
            _row("ppo", "P", "random", [1.0, 0.9, 0.8]),
            _row("bc", "P", "random", [0.3]),  # one seed: listed, not aggregated
            _row("expert", "P", "hard", 0.5),
            _row("ppo", "P", "hard", [0.6, 0.5, 0.7, 0.9], seeds=[0, 1, 2, 3])]
    path = tmp_path / "benchmark.json"
    path.write_text(json.dumps({"provenance": {"command": "x"}, "rows": rows,
                                "learning_curves": {"ppo/P/hard": {"timesteps": [1], "mean": [0.5],
                                                                   "lo": [0.4], "hi": [0.6]}}}))
    return path


def test_files_of_a_tiny_benchmark(fake_benchmark, tmp_path, capsys):
    out = tmp_path / "agg"
    assert main([str(fake_benchmark), "--out", str(out), "--reps", "300"]) == 0
    doc = json.loads((out / "aggregate.json").read_text())
    ppo = doc["aggregates"]["success"]["groups"]["all tasks"]["ppo"]
    # seed 3 exists on the hard tier only: the matrix keeps seeds 0-2 of both tasks
    assert ppo["tasks"] == ["P/random", "P/hard"] and ppo["seeds"] == [0, 1, 2]
    assert ppo["scores"] == [[1.0, 0.9, 0.8], [0.6, 0.5, 0.7]]
    assert any("seeds [3]" in note for note in ppo["left_out"])
    assert ppo["IQM"] == pytest.approx(stats.trim_mean([1.0, 0.9, 0.8, 0.6, 0.5, 0.7], 0.25))
    normalised = doc["aggregates"]["expert-normalised"]["groups"]["hard"]["ppo"]
    assert normalised["scores"] == [[1.2, 1.0, 1.4, 1.8]]  # success / the expert's 0.5
    assert normalised["mean"] == pytest.approx(1.35) and normalised["optimality gap"] == 0
    bc = doc["aggregates"]["success"]["groups"]["all tasks"]["bc"]
    assert "IQM" not in bc and "1 seed" in bc["left_out"][0]
    assert {r["policy"]: r["success_rate_per_seed"] for r in doc["per_seed"]}["bc"] == [0.3]
    assert doc["reference_success"]["P/hard"] == {"expert": 0.5}
    assert doc["learning_curves"]["ppo/P/hard"]["mean"] == [0.5]
    md = (out / "aggregate.md").read_text()
    assert "| ppo | 2 | 3 | " in md and "0.600, 0.500, 0.700, 0.900" in md and "1 seed" in md
    assert (out / "aggregate.png").read_bytes()[:4] == b"\x89PNG"
    assert not list(out.glob(".*.tmp*"))
    assert main([str(fake_benchmark), "--out", str(tmp_path / "again"), "--reps", "300"]) == 0
    again = json.loads((tmp_path / "again" / "aggregate.json").read_text())
    assert again["aggregates"] == doc["aggregates"]


@pytest.mark.parametrize("doc, match", [
    ({"provenance": {}}, "no 'rows' list"),
    ({"rows": [{"policy": "ppo", "env": "P", "tier": "random", "seeds": [0, 1],
                "success_rate": 0.5}]}, "rows[0] (ppo P random): no 'success_rate_per_seed'"),
    ({"rows": [{"policy": "ppo", "env": "P", "seeds": [0]}]}, "rows[0]: no 'tier'"),
    ({"rows": [_row("ppo", "P", "random", [0.5, 0.4], seeds=[0])]},
     "'success_rate_per_seed' must be a list with one value per entry of 'seeds'"),
    ({"rows": [_row("ppo", "P", "random", [0.5, 1.5])]}, "must be success rates in [0, 1], got 1.5"),
    ({"rows": [_row("expert", "P", "random", None)]}, "rows[0] (expert P random): 'success_rate'"),
    ({"rows": [{**_row("ppo", "P", "random", [0.5, 0.4]), "success_rate_per_seed": ["0.5", 0.4]}]},
     "got '0.5'"),
])
def test_bad_benchmark_files_get_one_line_naming_the_field(tmp_path, capsys, doc, match):
    path = tmp_path / "benchmark.json"
    path.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main([str(path), "--out", str(tmp_path / "agg")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err and str(path) in err, err
    assert not (tmp_path / "agg" / "aggregate.json").exists()


def test_a_run_in_two_files_and_bad_flags_are_refused(fake_benchmark, tmp_path, capsys):
    capsys.readouterr()
    assert main([str(fake_benchmark), str(fake_benchmark), "--out", str(tmp_path / "a")]) == 2
    assert "ppo on P/random is also in" in capsys.readouterr().err
    assert main([str(fake_benchmark), "--reps", "5", "--out", str(tmp_path / "a")]) == 2
    assert "--reps must be >= 100" in capsys.readouterr().err
    assert main([str(tmp_path / "missing.json"), "--out", str(tmp_path / "a")]) == 2
    assert "cannot read it" in capsys.readouterr().err


def test_a_reference_repeated_with_another_value_keeps_the_first_and_says_so():
    inputs = Inputs()
    read_benchmark({"rows": [_row("expert", "P", "random", 1.0)]}, "a.json", inputs)
    read_benchmark({"rows": [_row("expert", "P", "random", 0.9)]}, "b.json", inputs)
    assert inputs.reference["P/random"]["expert"] == 1.0 and "b.json" in inputs.notes[0]
    with pytest.raises(UserError, match="--reps"):
        aggregate(Inputs(runs=[PolicyRuns("ppo", "P", "random", (0, 1), (0.5, 0.6), "a")]), reps=10)


def test_rows_of_another_hyperparameter_file_are_another_policy(fake_benchmark, tmp_path):
    """A benchmark trained with ``--conf-file`` aggregates beside the packaged rows of the same
    algorithm under ``<policy>@<file stem>``, with its own learning curve."""
    doc = json.loads(fake_benchmark.read_text())
    steered = {"budget": {"conf_file": "configs/hyperparams/ppo_steered.yml"},
               "rows": [_row("expert", "P", "hard", 0.5),
                        _row("ppo", "P", "hard", [0.9, 0.8, 0.7])],
               "learning_curves": {"ppo/P/hard": {"timesteps": [1], "mean": [0.8], "lo": [0.7],
                                                  "hi": [0.9]}}}
    inputs = read_benchmark(doc, "packaged.json")
    read_benchmark(steered, "steered.json", inputs)
    by_label = {(r.policy, r.task): r.scores for r in inputs.runs}
    assert by_label[("ppo", "P/hard")] == (0.6, 0.5, 0.7, 0.9)
    assert by_label[("ppo@ppo_steered", "P/hard")] == (0.9, 0.8, 0.7)
    assert inputs.curves["ppo@ppo_steered/P/hard"]["mean"] == [0.8]
    assert inputs.curves["ppo/P/hard"]["mean"] == [0.5]
    # the packaged files leave the label alone
    assert {r.policy for r in read_benchmark({**doc, "budget": {"conf_file": None}}, "b").runs} \
        == {"ppo", "bc"}


def test_without_the_sweep_extra_one_line_names_it(fake_benchmark, tmp_path, capsys, monkeypatch):
    """A wheel installed without 'findpath[sweep]' has no rliable (nor scipy): the aggregate says
    what to install instead of a traceback, and writes nothing."""
    monkeypatch.setitem(sys.modules, "rliable", None)  # import rliable -> ImportError
    capsys.readouterr()
    assert main([str(fake_benchmark), "--out", str(tmp_path / "agg")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rliable is missing: pip install 'findpath[sweep]'" in err, err
    assert not (tmp_path / "agg").exists()
