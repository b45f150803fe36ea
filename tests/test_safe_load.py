"""Loading never executes code from the file: crafted pickles inside model zips, policy files and
VecNormalize files must not run, and what cannot be rebuilt without them is refused."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
import torch as th

from agents.cli import main
from conftest import WritesMarker, poisoned_data, rewrite_zip, train_smoke_point_model

EVAL = ["--episodes", "3", "--seed", "5", "--json", "--no-progress-bar"]


@pytest.fixture(scope="module")
def point_model(tmp_path_factory):
    return train_smoke_point_model(tmp_path_factory.mktemp("model"), "normalize=false")


def eval_json(capsys, argv) -> dict:
    capsys.readouterr()
    assert main(["eval", *argv, *EVAL]) == 0
    return json.loads(capsys.readouterr().out)


def test_poisoned_model_zip_loads_from_json_and_weights_without_running(point_model, tmp_path,
                                                                          capsys):
    marker = tmp_path / "marker"
    evil = tmp_path / "evil.zip"
    rewrite_zip(point_model, evil, lambda n, b: poisoned_data(b, marker) if n == "data" else b)
    clean = eval_json(capsys, ["--policy", str(point_model)])
    poisoned = eval_json(capsys, ["--policy", str(evil)])
    assert not marker.exists()
    assert {k: v for k, v in poisoned.items() if k != "policy"} == \
        {k: v for k, v in clean.items() if k != "policy"}
    # the payload is live: SB3's own loading runs it
    from stable_baselines3 import PPO

    with pytest.raises(Exception):  # noqa: B017 (whatever the garbage settings then break)
        PPO.load(evil)
    assert marker.read_text() == "ran"


def test_setting_that_only_a_pickle_holds_is_refused(point_model, tmp_path, capsys):
    marker = tmp_path / "marker"
    evil = tmp_path / "evil.zip"
    rewrite_zip(point_model, evil,
                lambda n, b: poisoned_data(b, marker, "surprise") if n == "data" else b)
    capsys.readouterr()
    assert main(["eval", "--policy", str(evil), *EVAL]) == 2
    err = capsys.readouterr().err
    assert "'surprise'" in err and "--trust-pickle" in err and err.count("\n") == 1
    assert not marker.exists()
    # trusted: that one setting is un-pickled (and runs), the rest still comes from the JSON
    assert main(["eval", "--policy", str(evil), "--trust-pickle", *EVAL]) == 0
    assert marker.read_text() == "ran"


def test_plain_sb3_zip_and_policy_file_give_the_same_metrics(point_model, tmp_path, capsys):
    """Any SB3 zip (algorithm detected) and a policy.save() file evaluate like the findpath zip
    (this model has no observation normalisation: the metrics are identical)."""
    from agents.model_io import load_model

    model, meta = load_model(point_model)
    assert meta["obs_normalization"] is None
    plain = tmp_path / "plain.zip"
    model.save(plain)
    policy_file = tmp_path / "policy.pth"
    model.policy.save(policy_file)
    reference = eval_json(capsys, ["--policy", str(point_model)])
    for path in (plain, policy_file):
        got = eval_json(capsys, ["--policy", str(path), "--env", "FindPath2Point-v0"])
        assert {k: v for k, v in got.items() if k != "policy"} == \
            {k: v for k, v in reference.items() if k != "policy"}, path
    capsys.readouterr()
    assert main(["eval", "--policy", str(plain), *EVAL]) == 2
    assert "pass --env" in capsys.readouterr().err


def test_findpath_policy_zip_round_trip(point_model, tmp_path, capsys):
    """save_policy (what behaviour cloning writes): env and options from the file, like a model."""
    from agents.model_io import load_model, read_meta, save_policy

    model, meta = load_model(point_model)
    out = tmp_path / "bc.zip"
    save_policy(model.policy, out, {"env": meta["env"], "env_options": meta["env_options"]})
    assert read_meta(out)["algo"] == "policy"
    got = eval_json(capsys, ["--policy", str(out)])
    reference = eval_json(capsys, ["--policy", str(point_model)])
    assert got["success_rate"] == reference["success_rate"] and got["return"] == reference["return"]


def test_poisoned_policy_file_is_refused(tmp_path, capsys):
    marker = tmp_path / "marker"
    evil = tmp_path / "evil.pth"
    th.save({"data": {"observation_space": WritesMarker(marker)}, "state_dict": {}}, evil)
    capsys.readouterr()
    assert main(["eval", "--policy", str(evil), "--env", "FindPath2Point-v0", *EVAL]) == 2
    assert "--trust-pickle" in capsys.readouterr().err
    assert not marker.exists()


def test_vecnormalize_file_read_with_allow_listed_classes_only(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import gymnasium as gym

    from agents.safe_load import PickleRefused, read_vecnormalize_stats

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), clip_obs=7.0)
    venv.obs_rms.mean = np.array([1.0, 2.0, 3.0])
    venv.obs_rms.var = np.array([4.0, 5.0, 6.0])
    venv.save(tmp_path / "vecnormalize.pkl")
    stats = read_vecnormalize_stats(tmp_path / "vecnormalize.pkl")
    assert stats["mean"] == [1.0, 2.0, 3.0] and stats["var"] == [4.0, 5.0, 6.0]
    assert stats["clip_obs"] == 7.0
    marker = tmp_path / "marker"
    (tmp_path / "evil.pkl").write_bytes(pickle.dumps(WritesMarker(marker)))
    with pytest.raises(PickleRefused, match="builtins.exec"):
        read_vecnormalize_stats(tmp_path / "evil.pkl")
    assert not marker.exists()


def test_checkpoint_state_is_arrays_not_pickles(tmp_path):
    """VecNormalize statistics and the replay buffer round-trip through .npz (allow_pickle off)."""
    import gymnasium as gym
    from stable_baselines3.common.buffers import ReplayBuffer
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.model_io import (
        load_replay_buffer, load_vecnormalize, save_replay_buffer, save_vecnormalize,
    )

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), gamma=0.9)
    venv.reset()
    for _ in range(5):
        venv.step(np.zeros((1, 1), dtype=np.float32))
    save_vecnormalize(venv, tmp_path / "vn.npz")
    again = load_vecnormalize(tmp_path / "vn.npz", venv.venv)
    assert again.gamma == 0.9 and again.obs_rms.count == venv.obs_rms.count
    np.testing.assert_array_equal(again.obs_rms.var, venv.obs_rms.var)
    np.testing.assert_array_equal(again.ret_rms.mean, venv.ret_rms.mean)
    space = gym.spaces.Box(-1, 1, (3,), np.float32)
    buf = ReplayBuffer(10, space, gym.spaces.Box(-1, 1, (2,), np.float32))
    for i in range(4):
        buf.add(np.full(3, i), np.full(3, i + 1), np.zeros(2), np.array([i]), np.array([0.0]), [{}])
    save_replay_buffer(buf, tmp_path / "rb.npz")
    other = ReplayBuffer(10, space, gym.spaces.Box(-1, 1, (2,), np.float32))
    load_replay_buffer(other, tmp_path / "rb.npz")
    assert other.pos == 4 and not other.full
    np.testing.assert_array_equal(other.next_observations, buf.next_observations)
    with np.load(tmp_path / "rb.npz", allow_pickle=False) as data:
        assert set(data) >= {"observations", "actions", "rewards", "pos"}


def test_rebuilt_model_equals_sb3s_own_load(point_model):
    """What the JSON rebuilds is what SB3's un-pickling gives: weights, settings, actions."""
    from stable_baselines3 import PPO

    from agents.model_io import load_model

    ours, _ = load_model(point_model)
    theirs = PPO.load(point_model)
    for a, b in zip(ours.policy.state_dict().values(), theirs.policy.state_dict().values()):
        assert th.equal(a, b)
    for key in ("gamma", "n_steps", "batch_size", "n_epochs", "gae_lambda", "ent_coef"):
        assert getattr(ours, key) == getattr(theirs, key), key
    assert ours.clip_range(0.5) == theirs.clip_range(0.5) and ours.lr_schedule(0.5) == theirs.lr_schedule(0.5)
    assert type(ours.policy) is type(theirs.policy)
    obs = np.random.default_rng(0).normal(size=(16, ours.observation_space.shape[0])).astype(np.float32)
    np.testing.assert_array_equal(ours.predict(obs, deterministic=True)[0],
                                  theirs.predict(obs, deterministic=True)[0])
