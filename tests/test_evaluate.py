"""findpath eval on the native vector env: exact episode counts, determinism, the expert."""

import json

import numpy as np
import pytest

from agents.cli import main
from agents.evaluate import evaluate, load_table, run_episodes, save_table
from agents.metrics import SUCCESS
from agents.residual import residual_env_kwargs
from agents.vec_adapter import make_vector
from findpath_env.integrate import get_stepper
from findpath_env.scenario import load_scenario


def test_expert_json_has_the_headline_rates(capsys):
    # example1: its bound never clips the expert, so the closed loop keeps dL/dt <= 0 (the random
    # tiers' measured bound clips it, docs: "Saturation breaks dL/dt <= 0")
    assert main(["eval", "--policy", "expert", "--env", "FindPath2Point-v0", "--episodes", "6",
                 "--scenario", "example1", "--seed", "3", "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1  # one JSON object
    result = json.loads(out)
    for key in ("success_rate", "collision_rate", "trap_rate", "timeout_rate", "time_to_target",
                "path_ratio", "min_clearance", "control_effort", "liapunov_increase_share"):
        assert key in result and f"{key}_ci" in result
    assert result["episodes"] == 6 and result["success_rate"] == 1.0
    assert result["liapunov_increase_share"] == 0.0  # closed loop, no saturation: dL/dt <= 0


def test_progress_bar_counts_episodes_on_stderr_only(capsys, monkeypatch):
    import agents.progress

    monkeypatch.setattr(agents.progress, "SHOW_AFTER", 0.0)  # this run may be faster than that
    assert main(["eval", "--policy", "expert", "--env", "FindPath2Point-v0", "--episodes", "3",
                 "--n-envs", "2", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["episodes"] == 3  # stdout stays one JSON object
    assert "3/3" in captured.err and "episode" in captured.err
    assert main(["eval", "--policy", "expert", "--env", "FindPath2Point-v0", "--episodes", "3",
                 "--json", "--no-progress-bar"]) == 0
    assert capsys.readouterr().err == ""


def test_same_seed_same_result_and_uneven_quotas():
    a, ta = evaluate("expert", "FindPath2Point-v0", None, 7, 11, n_envs=3)
    b, tb = evaluate("expert", "FindPath2Point-v0", None, 7, 11, n_envs=3)
    assert len(ta) == 7 and sorted(np.bincount(ta.row).tolist()) == [2, 2, 3]
    assert a == b and np.array_equal(ta.time, tb.time)
    c, _ = evaluate("expert", "FindPath2Point-v0", None, 7, 12, n_envs=3)
    assert c["time_to_target"] != a["time_to_target"]


def test_expert_on_example1_matches_the_closed_loop_arrival():
    """Example 1 in closed loop: the env's success (within 1.4 of both centres, slow) comes
    after the paper's arrival of both objects (22.6 / 24.6)."""
    summary, table = evaluate("expert", "FindPath2Point-v0", "example1", 1, 0)
    assert table.outcome.tolist() == [SUCCESS]
    assert summary["time_to_target"] >= 24.5


def test_control_effort_integrates_the_applied_expert_control():
    """``--policy expert`` applies the expert's control (a zero residual on it): its effort is
    ``sum_k |clip(u(s_k) / bound)|^2 dt`` along the paper's closed loop, step for step."""
    summary, table = evaluate("expert", "FindPath2Point-v0", "example1", 1, 0)
    scenario = load_scenario("example1")
    n_steps = int(table.steps[0])
    _, controls = get_stepper("point").simulate(scenario.initial_state, scenario.params,
                                                scenario.dt, n_steps)  # (n_steps, 4) first-stage
    applied = np.clip(controls / np.asarray(scenario.control_bound), -1.0, 1.0)
    expected = float(np.sum(applied ** 2) * scenario.dt)
    assert expected > 0.02  # (about 0.0225 in action units: bound 150, peaks near 35)
    assert table.control_effort[0] == pytest.approx(expected, rel=1e-9)
    assert summary["control_effort"] == pytest.approx(expected, rel=1e-9)


def test_expert_zoh_runs_through_the_plain_env():
    summary, table = evaluate("expert-zoh", "FindPath2Point-v0", "example1", 1, 0)
    assert summary["success_rate"] == 1.0


def test_initial_states_one_episode_per_row():
    venv = make_vector("FindPath2Point-v0", 2, scenario="example1", **residual_env_kwargs(1.0))
    s0 = np.array([[-25.0, 1, 0, 5, 25, 1, 0, 5], [-25.0, 1, 3, 5, 25, 1, 0, 5]])
    table = run_episodes(venv, lambda o: np.zeros((2, 4), np.float32), 2, 0, initial_states=s0)
    assert sorted(table.row.tolist()) == [0, 1]
    with pytest.raises(ValueError, match="one episode per row"):
        run_episodes(venv, lambda o: np.zeros((2, 4), np.float32), 3, 0, initial_states=s0)


def test_table_cache_round_trip(tmp_path):
    summary, table = evaluate("expert", "FindPath2Point-v0", None, 3, 0)
    save_table(tmp_path / "t.npz", summary, table)
    s2, t2 = load_table(tmp_path / "t.npz")
    assert s2 == json.loads(json.dumps(summary)) and np.array_equal(t2.outcome, table.outcome)
    assert t2.clearance_names == table.clearance_names
