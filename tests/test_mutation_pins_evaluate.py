"""agents/evaluate.py: behaviour that mutation testing (results/mutation_report.md) found unpinned."""


import numpy as np
import pytest

from agents.evaluate import evaluate, is_model_path, load_policy
from agents.user_input import UserError
from agents.vec_adapter import make_vector
from findpath_env.scenario import load_scenario


def test_is_model_path_tells_model_files_from_the_expert_policies(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "expert").write_text("")  # a file of that name does not make it a model
    (tmp_path / "run").mkdir()
    assert not is_model_path("expert") and not is_model_path("expert-zoh")
    assert is_model_path("missing.zip") and is_model_path("missing.pth")  # by suffix
    assert is_model_path("run") and not is_model_path("missing")  # by existence


def test_expert_policies_env_options_and_actions():
    """``expert``: the env's expert-in-the-loop mode at residual scale 1 with a zero action;
    ``expert-zoh``: the plain env; a scenario is passed on."""
    options, make_act = load_policy("expert", "FindPath2Point-v0", "example1")
    assert options == {"scenario": "example1", "expert_in_the_loop": True, "residual_scale": 1.0}
    assert load_policy("expert", "FindPath2Point-v0", None)[0] == {
        "expert_in_the_loop": True, "residual_scale": 1.0}
    venv = make_vector("FindPath2Point-v0", 3, **options)
    obs, _ = venv.reset(seed=0)
    action = make_act(venv)(obs)
    assert action.shape == (3, 4) and not action.any()
    venv.close()
    options, make_act = load_policy("expert-zoh", "FindPath2Point-v0", "example1")
    assert options == {"scenario": "example1"}
    assert load_policy("expert-zoh", "FindPath2Point-v0", None)[0] == {}
    with pytest.raises(UserError, match="--policy must be one of"):
        load_policy("no-such-policy", "FindPath2Point-v0", None)


class WritesMarker:
    """Un-pickling this writes a file: the stand-in for any code a downloaded file could run."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return exec, (f"open({self.path!r}, 'w').write('ran')",)


def test_load_policy_refuses_pickles_unless_trusted_by_default(tmp_path):
    """The API's default is the CLI's: a policy file that needs un-pickling is refused (naming
    --trust-pickle) and nothing in it runs."""
    import torch as th

    marker, evil = tmp_path / "marker", tmp_path / "evil.pth"
    th.save({"data": {"observation_space": WritesMarker(marker)}, "state_dict": {}}, evil)
    options, make_act = load_policy(str(evil), "FindPath2Point-v0", None)
    venv = make_vector("FindPath2Point-v0", 1, **options)
    with pytest.raises(UserError, match="--trust-pickle"):
        make_act(venv)
    venv.close()
    assert not marker.exists()


@pytest.fixture(scope="module")
def untrained_model(tmp_path_factory):
    """An untrained PPO of the points saved by findpath (``findpath.json`` with env options and
    observation statistics mean 0.5, variance 4) and its policy alone, naming no env."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.model_io import save_model, save_policy

    out = tmp_path_factory.mktemp("untrained")
    vecnorm = VecNormalize(DummyVecEnv([lambda: gym.make("FindPath2Point-v0", frame_skip=4)]))
    vecnorm.obs_rms.mean[:] = 0.5
    vecnorm.obs_rms.var[:] = 4.0
    model = PPO("MlpPolicy", vecnorm, seed=0, device="cpu", n_steps=64, batch_size=64)
    meta = {"algo": "ppo", "env": "FindPath2Point-v0", "scenario": None, "residual": False,
            "env_options": {"frame_skip": 4}, "seed": 0}
    save_model(model, out / "ppo.zip", meta, vecnorm)
    save_policy(model.policy, out / "policy.zip", {"env": None, "env_options": {}})
    return model, out / "ppo.zip", out / "policy.zip"


def test_a_model_acts_deterministically_on_its_normalised_observations(untrained_model):
    """A findpath zip brings its env options (a scenario overrides its own) and acts with its
    deterministic action on ``clip((obs - mean) / sqrt(var + 1e-8), -10, 10)`` (VecNormalize's
    defaults)."""
    model, path, _ = untrained_model
    options, make_act = load_policy(str(path), "FindPath2Point-v0", "example2")
    assert options == {"frame_skip": 4, "scenario": "example2"}
    venv = make_vector("FindPath2Point-v0", 3, **options)
    obs, _ = venv.reset(seed=0)
    normalised = np.clip((obs.astype(np.float64) - 0.5) / np.sqrt(4.0 + 1e-8), -10, 10)
    expected = model.predict(normalised.astype(np.float32), deterministic=True)[0]
    action = make_act(venv)(obs)
    np.testing.assert_allclose(action, expected, rtol=0, atol=1e-6)
    assert not np.allclose(action, model.predict(obs, deterministic=True)[0], atol=1e-3)
    venv.close()
    with pytest.raises(UserError, match="trained on FindPath2Point-v0, not FindPath2Arm-v0"):
        load_policy(str(path), "FindPath2Arm-v0", None)


def test_evaluate_reports_what_it_ran_and_checks_its_arguments(untrained_model):
    from agents.metrics import summarize

    _, path, policy_file = untrained_model
    summary, table = evaluate(str(path), "FindPath2Point-v0", None, 2, 5, n_envs=1)
    assert len(table) == 2 and set(table.row.tolist()) == {0}  # one sub-env ran both
    assert (summary["policy"], summary["env"], summary["scenario"], summary["seed"]) == (
        str(path), "FindPath2Point-v0", "random", 5)
    with pytest.raises(UserError, match=r"^--episodes must be >= 1, got 0$"):
        evaluate("expert", "FindPath2Point-v0", None, 0, 0)
    with pytest.raises(UserError, match=r"^--n-envs must be >= 1, got 0$"):
        evaluate("expert", "FindPath2Point-v0", None, 1, 0, n_envs=0)
    with pytest.raises(UserError, match=f"{policy_file}: model observations have shape"):
        evaluate(str(policy_file), "FindPath2Arm-v0", None, 1, 0)


def test_evaluate_seeds_the_bootstrap_with_its_seed_and_is_quiet_by_default(capsys, monkeypatch):
    import agents.progress
    from agents.metrics import summarize

    monkeypatch.setattr(agents.progress, "SHOW_AFTER", 0.0)  # a bar would show at once
    summary, table = evaluate("expert", "FindPath2Point-v0", None, 6, 11)
    assert capsys.readouterr().err == ""  # no progress bar unless asked for
    assert summary["time_to_target_ci"] == summarize(table, seed=11)["time_to_target_ci"]
    assert summary["time_to_target_ci"] != summarize(table, seed=0)["time_to_target_ci"]


def test_evaluate_refuses_pickles_unless_trusted_by_default(tmp_path):
    import torch as th

    marker, evil = tmp_path / "marker", tmp_path / "evil.pth"
    th.save({"data": {"observation_space": WritesMarker(marker)}, "state_dict": {}}, evil)
    with pytest.raises(UserError, match="--trust-pickle"):
        evaluate(str(evil), "FindPath2Point-v0", None, 1, 0)
    assert not marker.exists()


def test_npoint_view_reads_each_objects_position_and_target_distance():
    """FindPathNPoint-v0: object i is at ``(s[4i], s[4i+2])`` of the state ``(x, x', y, y')``
    blocks and its target at ``(p[2i], p[2i+1])`` (docs/npoint.md's layouts); the metrics get
    those positions and the distances between them."""
    from agents.evaluate import _view

    venv = make_vector("FindPathNPoint-v0", 2, num_objects=3)
    venv.reset(seed=4)
    params, positions, distances, control = _view(venv)
    state = venv.unwrapped.state
    expected = np.stack([state[:, [4 * i, 4 * i + 2]] for i in range(3)], axis=1)  # (R, 3, 2)
    np.testing.assert_array_equal(positions, expected.reshape(2, 6))
    targets = np.stack([params[:, [2 * i, 2 * i + 1]] for i in range(3)], axis=1)
    np.testing.assert_allclose(distances, np.linalg.norm(expected - targets, axis=2), rtol=1e-6)
    assert control.shape == (2, 6) and not control.any()  # no step yet: the reset's zeros
    venv.close()


def test_initial_states_start_the_first_episodes():
    """Example 1's targets are p1 = (12, 0) and p2 = (-12, 0): started there at rest, row 0 is a
    success in its first step; row 1, started as the paper's Example 1, takes its ~25 time units."""
    from agents.evaluate import run_episodes
    from agents.metrics import SUCCESS

    venv = make_vector("FindPath2Point-v0", 2, scenario="example1", expert_in_the_loop=True)
    at_targets = [12.0, 0, 0, 0, -12.0, 0, 0, 0]
    paper = list(load_scenario("example1").initial_state)
    table = run_episodes(venv, lambda o: np.zeros((2, 4), np.float32), 2, 0,
                         initial_states=np.array([at_targets, paper]))
    venv.close()
    by_row = {int(r): k for k, r in enumerate(table.row)}
    assert table.outcome[by_row[0]] == SUCCESS and table.steps[by_row[0]] == 1
    assert table.outcome[by_row[1]] == SUCCESS and table.time[by_row[1]] > 24.5


def test_the_table_keeps_each_real_geometry_clearance_and_no_info_masks():
    """The points' clearances are ``collision`` and ``target`` (docs/corrections.md, real
    geometry) and the arena's ``out_of_bounds`` (docs/environments.md); the vector env's ``_name`` masks are not
    clearances. Example 1's expert keeps all three positive."""
    summary, table = evaluate("expert", "FindPath2Point-v0", "example1", 1, 0)
    assert table.clearance_names == ("collision", "target", "out_of_bounds")
    assert table.min_clearance.shape == (1, 3) and np.all(table.min_clearance > 0)


def test_path_ratio_of_a_first_episode_is_the_closed_loops():
    """``sum_k path_k / sum_k |start_k - target_k|`` (agents/metrics.py) of Example 1's first
    and only episode, from the paper's closed loop simulated here: the path starts at the
    initial state, not at the origin."""
    from findpath_env.integrate import get_stepper

    _, table = evaluate("expert", "FindPath2Point-v0", "example1", 1, 0)
    scenario = load_scenario("example1")
    states, _ = get_stepper("point").simulate(scenario.initial_state, scenario.params,
                                              scenario.dt, int(table.steps[0]))
    objects = [states[:, [0, 2]], states[:, [4, 6]]]  # (x1, x3) and (y1, y3)
    targets = [np.array(scenario.parameters["p1"]), np.array(scenario.parameters["p2"])]
    path = sum(np.linalg.norm(np.diff(o, axis=0), axis=1).sum() for o in objects)
    straight = sum(np.linalg.norm(o[0] - t) for o, t in zip(objects, targets))
    assert table.path_ratio[0] == pytest.approx(path / straight, rel=1e-9)


def test_an_autoreset_starts_the_next_episodes_sums_afresh():
    """One sub-env, Example 1 twice: both episodes start from the scenario's state, so the second
    has the first's time, steps, path ratio and control effort (nothing carried over)."""
    _, table = evaluate("expert", "FindPath2Point-v0", "example1", 2, 0, n_envs=1)
    assert len(table) == 2
    for field in ("time", "steps", "path_ratio", "control_effort", "ret"):
        values = getattr(table, field)
        assert values[1] == pytest.approx(values[0], rel=1e-12), field
