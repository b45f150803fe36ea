"""agents.expert.LiapunovExpert through the public API (SB3 evaluate_policy, vector envs)."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import findpath_env  # noqa: F401
from agents.expert import LiapunovExpert
from findpath_env.systems import get_system

PAPER = [("FindPath2Point-v0", "example1"), ("FindPath2Point-v0", "example2"),
         ("FindPath2Arm-v0", "example3"), ("FindPath2Arm-v0", "example4")]


def _outcomes(env_id, n, **kwargs) -> tuple[float, list[str]]:
    """Success rate of the expert's first episode on each of ``n`` random scenarios, and the
    violations that ended any of them."""
    env = gym.make_vec(env_id, num_envs=n, **kwargs)
    policy = LiapunovExpert(env)
    obs, _ = env.reset(seed=123)
    ended = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    violations: list[str] = []
    while not ended.all():
        obs, _, term, trunc, info = env.step(policy.predict(obs)[0])
        new = (term | trunc) & ~ended
        success |= new & info["is_success"]
        violations += [str(v) for v in np.asarray(info["violation"])[new] if v]
        ended |= term | trunc
    return float(success.mean()), violations


@pytest.mark.parametrize("env_id,example", PAPER)
@pytest.mark.parametrize("loop", [True, False])
def test_expert_succeeds_on_paper_examples(env_id, example, loop):
    env = gym.make(env_id, scenario=example, expert_in_the_loop=loop)
    policy = LiapunovExpert(env)
    _, lengths = evaluate_policy(policy, Monitor(env), n_eval_episodes=1,
                                 return_episode_rewards=True)
    obs, _ = env.reset()
    done = False
    while not done:
        obs, _, te, tr, info = env.step(policy.predict(obs)[0])
        done = te or tr
    assert info["is_success"] and info["violation"] == ""
    assert lengths[0] < env.unwrapped.scenario.n_steps


#: the expert's success rate on random scenarios: 100 % (points) and 99 % (arms, the rest traps
#: and timeouts) over 1000 episodes (docs/environments.md, the tiers); these are floors for 48 episodes
MIN_SUCCESS = {"FindPath2Point-v0": 1.0, "FindPath2Arm-v0": 0.95}


@pytest.mark.parametrize("env_id", sorted(MIN_SUCCESS))
@pytest.mark.parametrize("loop", [True, False])
def test_expert_succeeds_on_most_random_scenarios(env_id, loop):
    rate, violations = _outcomes(env_id, 48, expert_in_the_loop=loop)
    assert rate >= MIN_SUCCESS[env_id], f"success rate {rate:.3f} on 48 random scenarios"
    if loop:  # the paper's closed loop never touches: failures are traps or timeouts
        assert violations == []


def test_predict_single_batch_and_sb3_vecenv():
    env = gym.make("FindPath2Arm-v0")
    policy = LiapunovExpert(env)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    assert action.shape == (4,) and action.dtype == np.float32 and state is None
    batch, _ = policy.predict(np.stack([obs, obs]))
    assert batch.shape == (2, 4) and np.array_equal(batch[0], action)
    vec = make_vec_env("FindPath2Arm-v0", n_envs=2, seed=0)
    assert LiapunovExpert(vec).predict(vec.reset())[0].shape == (2, 4)
    with pytest.raises(ValueError, match="observation"):
        policy.predict(np.zeros(5))


def test_action_is_the_control_law_of_the_decoded_state():
    env = gym.make("FindPath2Point-v0", scenario="example1")
    obs, _ = env.reset()
    u = get_system("point").expert_control(env.unwrapped.state, env.unwrapped.params)
    action = LiapunovExpert(env).predict(obs)[0]
    np.testing.assert_allclose(action, u / env.unwrapped.control_bound, rtol=1e-5, atol=1e-6)
    states, _ = get_system("point").decode_observation(obs, env.unwrapped.params)
    assert np.abs(states - (env.unwrapped.state - [12, 0, 0, 0, 12, 0, 0, 0])).max() < 1e-5


def test_in_the_loop_expert_is_zero_residual():
    env = gym.make("FindPath2Point-v0", expert_in_the_loop=True)
    obs, _ = env.reset(seed=0)
    assert not LiapunovExpert(env).predict(obs)[0].any()


def test_the_expert_finds_the_env_it_reads_by_type():
    """``findpath_env_of``: the describing single env of every kind of findpath env (wrapped,
    native vector, Gymnasium sync vector, SB3 VecEnv over either), and a ValueError naming what
    it needs for anything else."""
    from agents.expert import findpath_env_of
    from agents.vec_adapter import GymnasiumVecEnv
    from findpath_env.envs.base import FindPathEnv

    scenario = "example3"
    native = gym.make_vec("FindPath2Arm-v0", num_envs=2, scenario=scenario)
    sync = gym.make_vec("FindPath2Arm-v0", num_envs=2, vectorization_mode="sync",
                        vector_kwargs={}, scenario=scenario)
    for env in (gym.make("FindPath2Arm-v0", scenario=scenario), native, sync,
                GymnasiumVecEnv(native), make_vec_env("FindPath2Arm-v0", n_envs=2,
                                                       env_kwargs={"scenario": scenario})):
        inner = findpath_env_of(env)
        assert isinstance(inner, FindPathEnv) and inner.system_name == "arm"
        assert inner.scenario.name == scenario
    with pytest.raises(ValueError, match="FindPath2Point-v0 / FindPath2Arm-v0 env.*CartPoleEnv"):
        LiapunovExpert(gym.make("CartPole-v1"))
