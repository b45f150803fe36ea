"""One policy for every object (agents/shared_policy.py): agent rows of any N, a pooled input
that ignores the others' order, rows that carry their scene's reward and end, and a model
trained at some N that ``findpath eval`` runs at another."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml

from agents.cli import main
from agents.shared_policy import (
    MAX_OTHERS, POSITION_SCALE, VELOCITY_SCALE, AgentRowsVectorEnv, AgentSetExtractor,
    agent_rows, frames, row_size, to_world,
)
from findpath_env.systems.point_masses.npoint import NPointSystem
from findpath_env.scenario import config_dir


def _venv(n: int, envs: int = 3, **kwargs):
    return gym.make_vec("findpath_env:FindPathNPoint-v0", num_envs=envs,
                        vectorization_mode="vector_entry_point", num_objects=n,
                        expert_in_the_loop=True, residual_scale=0.3, **kwargs)


@pytest.mark.parametrize("n, dim", [(2, 2), (5, 2), (8, 2), (4, 3)])
def test_agent_rows_hold_each_view_scaled_and_padded(n, dim):
    venv = _venv(n, 2, dim=dim)
    obs, _ = venv.reset(seed=1)
    rows = agent_rows(obs, n, dim)
    D, view = dim, dim * (3 * n - 1)
    assert rows.shape == (2 * n, row_size(dim)) and rows.dtype == np.float32
    for r in range(2):
        for k in range(n):
            v, row = obs[r, k * view:(k + 1) * view], rows[r * n + k]
            np.testing.assert_allclose(row[:D] * POSITION_SCALE, v[:D], rtol=1e-6)
            np.testing.assert_allclose(row[D:2 * D] * VELOCITY_SCALE, v[D:2 * D], rtol=1e-6)
            others = row[2 * D:2 * D + MAX_OTHERS * 3 * D].reshape(MAX_OTHERS, 3, D)
            scale = np.array([POSITION_SCALE, VELOCITY_SCALE, POSITION_SCALE])[:, None]
            np.testing.assert_allclose((others[:n - 1] * scale).ravel(), v[2 * D:], rtol=1e-6)
            assert not others[n - 1:].any()
            mask = row[2 * D + MAX_OTHERS * 3 * D:]
            assert mask.tolist() == [1.0] * (n - 1) + [0.0] * (MAX_OTHERS - n + 1)
    with pytest.raises(ValueError, match="num_objects must be in 2..8"):
        agent_rows(np.zeros((1, 9 * 52)), 9, 2)


def test_rows_in_the_objects_frames_do_not_change_when_the_scene_turns():
    """In the plane each row is in its object's frame: turning the whole scene (positions,
    velocities, targets) leaves every row as it was, and an action given in the frame is the
    same action turned with the scene."""
    n = 3
    env = _venv(n, 1)
    env.reset(seed=4)
    t = env.unwrapped.template
    states, params = env.unwrapped.state[0], env.unwrapped.params[0]
    system = NPointSystem(n)
    c, s_ = np.cos(0.7), np.sin(0.7)
    turn = np.array([[c, -s_], [s_, c]])
    turned_s, turned_p = states.copy(), params.copy()
    blocks = turned_s.reshape(n, 2, 2)  # per object: (x, x'), (y, y')
    blocks[:] = np.einsum("ij,kjl->kil", turn, states.reshape(n, 2, 2))
    turned_p[:2 * n] = (params[:2 * n].reshape(n, 2) @ turn.T).ravel()
    obs = system.observation(states, params)[None]
    obs_turned = system.observation(turned_s, turned_p)[None]
    f, g = frames(obs, n, 2), frames(obs_turned, n, 2)
    np.testing.assert_allclose(agent_rows(obs_turned, n, 2, g), agent_rows(obs, n, 2, f), atol=1e-5)
    a = np.random.default_rng(0).uniform(-1, 1, (n, 2)).astype(np.float32)
    np.testing.assert_allclose(to_world(a, g), to_world(a, f) @ turn.T, atol=1e-5)
    assert frames(_venv(2, 1, dim=3).reset(seed=0)[0], 2, 3) is None  # space: the world frame
    del t


def test_the_pooled_features_ignore_the_order_and_the_padding():
    th.manual_seed(0)
    space = gym.spaces.Box(-np.inf, np.inf, (row_size(2),), dtype=np.float32)
    extractor = AgentSetExtractor(space, dim=2)
    rows = agent_rows(_venv(5, 1).reset(seed=2)[0], 5, 2)
    permuted = rows.copy()
    block = permuted[:, 4:4 + MAX_OTHERS * 6].reshape(-1, MAX_OTHERS, 6)
    block[:, :4] = block[:, [2, 0, 3, 1]]
    junk = rows.copy()  # what sits in the padding does not matter
    junk[:, 4 + 4 * 6:4 + MAX_OTHERS * 6] = 123.0
    with th.no_grad():
        base = extractor(th.as_tensor(rows))
        np.testing.assert_allclose(extractor(th.as_tensor(permuted)), base, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(extractor(th.as_tensor(junk)), base, rtol=1e-6, atol=1e-6)
    with pytest.raises(ValueError, match="needs agent rows"):
        AgentSetExtractor(gym.spaces.Box(-1, 1, (10,)), dim=2)


def test_rows_carry_their_scene_reward_and_end_and_reset_partially():
    envs = [_venv(2, 2), _venv(3, 1)]
    rows = AgentRowsVectorEnv(envs)
    assert rows.num_envs == 2 * 2 + 3 and rows.single_action_space.shape == (2,)
    obs, info = rows.reset(seed=7)
    reference = [_venv(2, 2).reset(seed=7)[0], _venv(3, 1).reset(seed=9)[0]]
    np.testing.assert_array_equal(obs, np.concatenate(
        [agent_rows(o, n, 2, frames(o, n, 2)) for o, n in zip(reference, (2, 3))]))
    rng = np.random.default_rng(0)
    for _ in range(20):
        actions = rng.uniform(-1, 1, (rows.num_envs, 2)).astype(np.float32)
        obs, reward, term, trunc, info = rows.step(actions)
        assert reward.shape == (7,) and np.all(reward[0:2] == reward[0]) and np.all(reward[4:7] == reward[4])
        assert np.all(term[0:2] == term[0]) and np.all(term[4:7] == term[4])
        assert "is_success" in info and info["is_success"].shape == (7,)
        assert "distance" not in info  # per-object arrays of scenes of different N are left out
    before = obs.copy()
    mask = np.zeros(7, dtype=bool)
    mask[4] = True  # one row of the 3-object scene: the whole scene starts anew
    after, _ = rows.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(after[:4], before[:4])
    assert not np.array_equal(after[4:], before[4:])
    with pytest.raises(ValueError, match="expert_in_the_loop=True"):
        AgentRowsVectorEnv([gym.make_vec("findpath_env:FindPathNPoint-v0", num_envs=1,
                                         vectorization_mode="vector_entry_point")])


def _tiny_conf(tmp_path, **shared):
    table = yaml.safe_load((config_dir() / "hyperparams" / "ppo_shared.yml").read_text())
    table["FindPathNPoint-v0"].update(n_envs=2, n_steps=16, batch_size=32, n_epochs=1)
    table["residual"]["FindPathNPoint-v0"].update(critic_warmup=0, shared_policy=shared or
                                                  {"objects": [2, 3]})
    path = tmp_path / "tiny.yml"
    path.write_text(yaml.safe_dump(table))
    return path


def test_a_model_trained_at_some_n_runs_at_any_n_and_resumes(tmp_path, capsys):
    conf, out = _tiny_conf(tmp_path), tmp_path / "run"
    argv = ["train", "--algo", "ppo", "--residual", "--env", "FindPathNPoint-v0", "--conf-file",
            str(conf), "--eval-freq", "80", "--eval-episodes", "4", "--save-freq", "160",
            "--no-progress-bar", "--out", str(out)]
    assert main([*argv, "-n", "160"]) == 0
    meta = json.loads(__import__("zipfile").ZipFile(out / "final_model.zip").read("findpath.json"))
    assert meta["shared_policy"] is True and meta["env_options"]["expert_in_the_loop"] is True
    assert main(["train", "--resume", "--out", str(out), "-n", "320", "--no-progress-bar"]) == 0
    for n in (2, 6):
        capsys.readouterr()
        assert main(["eval", "--policy", str(out / "best_model.zip"), "--env-kwargs",
                     f"num_objects={n}", "--episodes", "4", "--json", "--no-progress-bar"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["episodes"] == 4 and 0.0 <= report["success_rate"] <= 1.0


@pytest.mark.parametrize("change, match", [
    ({"residual": False}, "use --env FindPathNPoint-v0 --residual"),
    ({"normalize": "dict(norm_obs=True, norm_reward=True)"}, "set normalize to dict(norm_obs=False"),
    ({"objects": [3, 9]}, "shared_policy.objects must be a list of object counts in 2..8"),
])
def test_bad_shared_policy_blocks_are_one_line_errors(tmp_path, capsys, change, match):
    conf = _tiny_conf(tmp_path, objects=change.get("objects", [2, 3]))
    table = yaml.safe_load(conf.read_text())
    if "normalize" in change:
        table["FindPathNPoint-v0"]["normalize"] = change["normalize"]
    if not change.get("residual", True):  # in the env's own block: without --residual too
        table["FindPathNPoint-v0"]["shared_policy"] = True
    conf.write_text(yaml.safe_dump(table))
    argv = ["train", "--algo", "ppo", "--env", "FindPathNPoint-v0", "--conf-file", str(conf),
            "-n", "64", "--no-progress-bar", "--out", str(tmp_path / "run")]
    if change.get("residual", True):
        argv.insert(3, "--residual")
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err, err
