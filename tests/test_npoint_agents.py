"""FindPathNPoint-v0 through ``findpath eval`` and ``findpath train`` (num_objects passed through)."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import findpath_env  # noqa: F401  (registers the ids)
from agents.cli import main
from agents.evaluate import _view, evaluate
from agents.metrics import OUTCOMES, SUCCESS, TIMEOUT, TRAP, VIOLATION, EpisodeAccumulator, \
    TrapThresholds
from agents.model_io import load_model
from findpath_env.systems.point_masses.npoint import expert_actions

ENV = "FindPathNPoint-v0"
#: this checkout's PPO hyperparameters (the file the package installs as findpath_env.configs)
PPO_CONF = Path(__file__).resolve().parents[1] / "configs" / "hyperparams" / "ppo.yml"


def direct_expert_outcomes(num_objects: int, episodes: int, seed: int) -> tuple[int, int, int]:
    """(successes, violations, truncations) of the closed-loop expert run straight on the env:
    ``episodes`` rows, row ``i`` seeded ``seed + i``, each row's first episode."""
    venv = gym.make_vec(f"findpath_env:{ENV}", num_envs=episodes, vectorization_mode="vector_entry_point",
                        num_objects=num_objects, expert_in_the_loop=True)
    venv.reset(seed=seed)
    ended = np.zeros(episodes, dtype=bool)
    success = violation = truncation = 0
    zero = np.zeros(venv.action_space.shape, dtype=np.float32)
    while not ended.all():
        _, _, term, trunc, info = venv.step(zero)
        new = (term | trunc) & ~ended
        success += int(np.count_nonzero(new & info["is_success"]))
        violation += int(np.count_nonzero(new & (info["violation"] != "")))
        truncation += int(np.count_nonzero(new & trunc))
        ended |= new
    venv.close()
    return success, violation, truncation


def test_expert_eval_at_three_objects_counts_what_the_env_reports():
    summary, table = evaluate("expert", ENV, None, 50, 7, env_kwargs={"num_objects": 3})
    counts = {name: int(np.count_nonzero(table.outcome == k)) for k, name in enumerate(OUTCOMES)}
    success, violation, truncation = direct_expert_outcomes(3, 50, 7)
    assert counts["success"] == success and counts["violation"] == violation
    assert counts["trap"] + counts["timeout"] == truncation
    assert summary["episodes"] == 50 and summary["success_rate"] == success / 50
    assert success > 25  # the expert solves most N = 3 episodes (results/expert_npoint.md)
    assert table.steps.max() > 1  # real episodes, not one-step ends
    # the applied control is the expert's (the effort of a zero action would be 0)
    assert np.all(table.control_effort > 0)


def test_num_objects_reaches_the_env(capsys):
    assert main(["eval", "--policy", "expert-zoh", "--env", ENV, "--env-kwargs", "num_objects=2",
                 "--episodes", "2", "--seed", "3", "--json", "--no-progress-bar"]) == 0
    two = json.loads(capsys.readouterr().out)
    summary, table = evaluate("expert-zoh", ENV, None, 2, 3, env_kwargs={"num_objects": 2})
    assert two == json.loads(json.dumps(summary))
    _, table8 = evaluate("expert-zoh", ENV, None, 2, 3, env_kwargs={"num_objects": 8})
    assert table8.steps.tolist() != table.steps.tolist() or table8.ret.tolist() != table.ret.tolist()
    with pytest.raises(ValueError, match="num_objects"):
        evaluate("expert", ENV, None, 2, 3, env_kwargs={"num_objects": 9})
    capsys.readouterr()
    assert main(["eval", "--env", ENV, "--env-kwargs", "num_objects", "--episodes", "1"]) == 2
    assert "--env-kwargs expects key=value, got 'num_objects'" in capsys.readouterr().err
    assert main(["eval", "--env", ENV, "--env-kwargs", "objects=3", "--episodes", "1"]) == 2
    assert "unknown keyword argument(s) ['objects']" in capsys.readouterr().err
    assert main(["train", "--env", ENV, "--conf-file", str(PPO_CONF), "--hyperparams",
                 "env_kwargs=3", "-n", "8"]) == 2
    assert "env_kwargs must be a mapping" in capsys.readouterr().err
    assert main(["train", "--env", ENV, "--conf-file", str(PPO_CONF), "--hyperparams",
                 "env_kwargs={num_objects: 9}", "-n", "8"]) == 2
    assert "num_objects" in capsys.readouterr().err


def test_applied_control_of_the_closed_loop_is_the_experts_action():
    """What eval reads as the applied control (the task output's ``control`` columns): under a
    zero residual, the expert's action at the state before the step."""
    venv = gym.make_vec(f"findpath_env:{ENV}", num_envs=4, vectorization_mode="vector_entry_point",
                        num_objects=3, expert_in_the_loop=True)
    obs, _ = venv.reset(seed=1)
    t = venv.unwrapped.template
    expert = expert_actions(obs, t.base_params, t.control_bound)  # from the float32 observation
    assert not _view(venv)[3].any()  # nothing applied at a reset
    venv.step(np.zeros(venv.action_space.shape, dtype=np.float32))
    control = _view(venv)[3]
    assert control.shape == (4, 6) and np.abs(control).max() > 0.05
    np.testing.assert_allclose(control, expert, atol=1e-4)
    venv.close()


def test_accumulator_tracks_every_one_of_n_objects():
    """Three objects, the third stalled outside its target: a trap, with its path counted."""
    acc = EpisodeAccumulator(1, ("collision",), TrapThresholds(speed=0.05, duration=1.0), 3)
    pos = np.zeros((1, 6))
    acc.begin(np.ones(1, bool), pos, np.full((1, 3), 5.0))
    for step in range(1, 5):
        pos = np.array([[0.5 * step, 0.0, 0.0, 0.5 * step, 0.0, 0.0]])  # objects 0, 1 move
        done = step == 4
        acc.update(active=np.ones(1, bool), dt=0.5, positions=pos,
                   target_distance=np.array([[1.0, 1.0, 5.0]]), target_radius=np.ones((1, 3)),
                   control=np.zeros((1, 6)), liapunov_rate=np.zeros(1),
                   clearance=np.ones((1, 1)), reward=np.zeros(1), done=np.array([done]),
                   is_success=np.zeros(1, bool), violation=np.array([""]),
                   time=np.array([0.5 * step]))
    table = acc.table()
    assert table.outcome.tolist() == [TRAP]
    assert table.path_ratio[0] == pytest.approx(4.0 / 15.0)  # 2 + 2 of 5 + 5 + 5
    assert SUCCESS != TRAP and VIOLATION != TIMEOUT


def test_ppo_trains_and_evaluates_on_three_objects(tmp_path, capsys):
    out = tmp_path / "ppo_n3"
    assert main(["train", "--algo", "ppo", "--env", ENV, "-n", "2048", "--n-envs", "2",
                 "--eval-freq", "1024", "--eval-episodes", "1", "--out", str(out),
                 "--no-progress-bar", "--conf-file", str(PPO_CONF), "--hyperparams", "n_steps=256", "batch_size=128",
                 "n_epochs=1", "env_kwargs={num_objects: 3}"]) == 0
    model, meta = load_model(out / "final_model.zip")
    assert meta["env"] == ENV and meta["env_options"]["num_objects"] == 3
    assert model.observation_space.shape == (3 * 16,) and model.action_space.shape == (6,)
    assert model.num_timesteps >= 2048
    capsys.readouterr()
    assert main(["eval", "--policy", str(out / "final_model.zip"), "--episodes", "3", "--json",
                 "--no-progress-bar"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["env"] == ENV and result["episodes"] == 3
    assert sum(result[f"{o}_rate"] for o in OUTCOMES) == pytest.approx(1.0)
    # a 3-object model does not fit the 4-object spaces
    assert main(["eval", "--policy", str(out / "final_model.zip"), "--env-kwargs", "num_objects=4",
                 "--episodes", "1", "--no-progress-bar"]) == 2
    assert "observation" in capsys.readouterr().err
