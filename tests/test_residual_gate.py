"""``residual_gate="stalled"``: a residual that waits until the expert is stuck (the task kernel,
:data:`findpath_env.envs.task.RESIDUAL_GATES`). Until the gate opens the episode is the
expert's, bit for bit, whatever the actions; it opens after the system's trap thresholds; every
env takes it (and the N-point env the acceleration residual too)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import findpath_env  # noqa: F401  (registers the ids)
from findpath_env.systems import spec
from conftest import one_line_error, train_smoke_arm_residual, trained_and_deployed_envs

GATED = dict(expert_in_the_loop=True, residual_gate="stalled", scenario="random-hard")


def run(env, seed, actions):
    """Observations, rewards and infos of one episode with ``actions(step)``."""
    obs, info = env.reset(seed=seed)
    trace = [(obs, 0.0, info)]
    done, k = False, 0
    while not done:
        obs, reward, terminated, truncated, info = env.step(actions(k))
        trace.append((obs, reward, info))
        done, k = terminated or truncated, k + 1
    return trace


def a_trapped_episode(env):
    """The first reset seed from 0 whose expert episode opens the gate, and that episode."""
    for seed in range(60):
        trace = run(env, seed, lambda k: np.zeros(4, dtype=np.float32))
        if trace[-1][2]["residual_active"]:
            return seed, trace
    raise AssertionError("no hard-tier episode of 60 stalls the expert")


def test_until_the_gate_opens_the_episode_is_the_experts_whatever_the_actions():
    env = gym.make("FindPath2Point-v0", **GATED)
    seed, expert = a_trapped_episode(env)
    rng = np.random.default_rng(0)
    pushes = rng.uniform(-1, 1, (len(expert), 4)).astype(np.float32)
    pushed = run(env, seed, lambda k: pushes[k])
    opened = next(k for k, (_, _, info) in enumerate(expert) if info["residual_active"])
    # the gate is read at a decision's start: up to the decision that opens it, the pushes are
    # gated out (no control cost either): the same observations and rewards
    for (o1, r1, _), (o2, r2, _) in zip(expert[:opened + 1], pushed[:opened + 1]):
        assert np.array_equal(o1, o2) and r1 == r2
    assert pushed[opened][2]["residual_active"]
    assert not np.array_equal(expert[opened + 1][0], pushed[opened + 1][0])  # then they act


def test_the_gate_opens_after_the_trap_thresholds():
    env = gym.make("FindPath2Point-v0", **GATED)
    _, trace = a_trapped_episode(env)
    s = spec("point")
    opened = next(k for k, (_, _, info) in enumerate(trace) if info["residual_active"])
    decision = env.unwrapped.frame_skip * env.unwrapped.config.dt
    stalled_for = np.zeros(2)
    for _, _, info in trace[1:opened + 1]:
        slow = (info["speed"] < s.trap_speed) & (info["distance"] >= env.unwrapped.config.success_tolerance)
        stalled_for = np.where(slow, stalled_for + decision, 0.0)
    assert stalled_for.max() >= s.trap_duration - 1e-9  # it waited the whole duration
    assert stalled_for.max() < s.trap_duration + decision  # and not a decision longer


def test_the_gate_never_opens_where_the_expert_does_not_stall():
    env = gym.make_vec("FindPath2Point-v0", num_envs=16, expert_in_the_loop=True,
                       residual_gate="stalled")
    env.reset(seed=0)
    for _ in range(300):  # longer than an episode: every row has ended once
        *_, info = env.step(np.ones((16, 4), dtype=np.float32))
        assert not info["residual_active"].any()


def test_bad_gates_are_refused():
    with pytest.raises(ValueError, match=r"residual_gate must be one of \['always', 'stalled'\]"):
        gym.make("FindPath2Point-v0", expert_in_the_loop=True, residual_gate="sometimes")
    with pytest.raises(ValueError, match="needs expert_in_the_loop=True"):
        gym.make("FindPath2Arm-v0", residual_gate="stalled")


def test_the_npoint_env_takes_the_residual_options():
    env = gym.make("FindPathNPoint-v0", num_objects=3, expert_in_the_loop=True,
                   residual_space="acceleration", residual_gate="stalled")
    env.reset(seed=0)
    *_, info = env.step(np.zeros(6, dtype=np.float32))
    assert not info["residual_active"]
    with pytest.raises(ValueError, match="residual_space must be one of"):
        gym.make("FindPathNPoint-v0", expert_in_the_loop=True, residual_space="jerk")


def test_a_residual_trained_ungated_is_selected_and_saved_behind_the_gate(tmp_path):
    """``deploy_env_kwargs`` (``configs/hyperparams/ppo_steered_gated.yml``): the training envs
    take ``env_kwargs`` alone, the EvalCallback's env and the model file the gate as well, so
    ``findpath eval`` and the benchmark run the model behind it."""
    from agents.model_io import read_meta
    from agents.training.sb3_env import env_options

    out = train_smoke_arm_residual(tmp_path / "run", "ppo_steered_gated.yml")
    meta = read_meta(out / "best_model.zip")
    assert meta["env_options"]["residual_gate"] == "stalled"
    assert meta["env_options"]["residual_space"] == "acceleration"
    with trained_and_deployed_envs(out) as (config, trained, deployed):
        assert "residual_gate" not in env_options(config)
        assert env_options(config, deployed=True)["residual_gate"] == "stalled"
        assert trained.get_attr("config")[0].residual_gate == "always"
        assert deployed.get_attr("config")[0].residual_gate == "stalled"


def test_deploy_env_kwargs_must_be_a_mapping(tmp_path, capsys):
    one_line_error(capsys, ["train", "--algo", "ppo", "--residual", "--env", "FindPath2Arm-v0",
                            "-n", "64", "--hyperparams", "deploy_env_kwargs=stalled",
                            "--no-progress-bar", "--out", str(tmp_path / "run")],
                   "hyperparameter deploy_env_kwargs must be a mapping of env options")
    assert not (tmp_path / "run").exists()
