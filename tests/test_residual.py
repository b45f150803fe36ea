"""Residual RL: a zero-initialised policy in expert-in-the-loop mode is exactly the expert."""

import numpy as np
import pytest
import torch as th

from agents.model_io import normalize_obs, obs_rms_meta
from agents.run_config import RunConfig
from agents.residual import CriticWarmup, residual_env_kwargs, zero_init_actor
from agents.model_io import algo_class
from agents.training.hyperparams import resolve_config
from agents.training.loop import one_thread
from agents.training.sb3_env import make_sb3_env
from agents.training.sb3_kwargs import algo_kwargs
from agents.vec_adapter import make_vector
from findpath_env.integrate import get_stepper
from findpath_env.scenario import load_scenario


def residual_model(algo: str, env_id: str = "FindPath2Arm-v0", **overrides):
    one_thread()
    block = resolve_config(algo, env_id, True, None, overrides)
    config = RunConfig(algo=algo, env=env_id, scenario="example3" if "Arm" in env_id else "example1",
                       seed=0, residual=True, n_envs=2, n_timesteps=1, eval_freq=1,
                       eval_episodes=1, save_freq=1, device="cpu", hyperparams=block,
                       command="tests/test_residual.py")
    env = make_sb3_env(config, 2, 0)
    model = algo_class(algo)(env=env, seed=0, verbose=0, device="cpu",
                             **algo_kwargs(algo, block, 4))
    zero_init_actor(model)
    return model, env, config


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "a2c"])
def test_zero_policy_reproduces_the_expert_trajectory_exactly(algo):
    model, env, config = residual_model(algo)
    scenario = load_scenario("example3")
    n = 400
    stats = obs_rms_meta(env)  # VecNormalize of the training env (untrained statistics)
    venv = make_vector("FindPath2Arm-v0", 1, scenario="example3",
                       **residual_env_kwargs(config.hyperparams["residual_scale"]))
    obs, _ = venv.reset(seed=0)
    states = [venv.unwrapped.state[0]]
    for _ in range(n):
        action, _ = model.predict(normalize_obs(obs, stats), deterministic=True)
        assert np.all(action == 0.0)
        obs, *_ = venv.step(action)
        states.append(venv.unwrapped.state[0])
    bound = np.array(scenario.control_bound)
    expected, _ = get_stepper("arm").simulate(scenario.initial_state, scenario.params, scenario.dt,
                                              n, expert_weight=1.0, lo=-bound, hi=bound)
    assert np.array_equal(np.array(states), expected)


def test_zero_init_does_not_touch_exploration_for_ppo():
    model, _, _ = residual_model("ppo")
    assert not model.policy.action_net.weight.detach().any()
    obs = th.zeros((5, model.observation_space.shape[0]))
    dist = model.policy.get_distribution(obs)
    assert th.all(dist.distribution.stddev > 0)  # the Gaussian still explores


@pytest.mark.parametrize("warmup", [True, False])
def test_critic_warmup_keeps_the_actor_at_the_expert(warmup):
    model, _, _ = residual_model("sac", learning_starts=0, train_freq=4, gradient_steps=2,
                                 batch_size=32)
    actor0 = {k: v.clone() for k, v in model.policy.actor.state_dict().items()}
    critic0 = {k: v.clone() for k, v in model.policy.critic.state_dict().items()}
    callback = CriticWarmup(10_000 if warmup else 0)
    model.learn(200, callback=callback)
    callback.on_rollout_start()  # what the next rollout would start with
    critic1, actor1 = model.policy.critic.state_dict(), model.policy.actor.state_dict()
    assert any(not th.equal(critic0[k], critic1[k]) for k in critic0)
    assert all(th.equal(actor0[k], actor1[k]) for k in actor0) == warmup
    obs = np.zeros((3, model.observation_space.shape[0]), dtype=np.float32)
    assert np.all(model.predict(obs, deterministic=True)[0] == 0.0) == warmup


def test_residual_scale_must_be_positive():
    with pytest.raises(ValueError, match="residual_scale"):
        residual_env_kwargs(0.0)



@pytest.mark.parametrize("residual", [True, False])
def test_the_residual_mode_maps_through_the_layers(residual):
    """DEVELOPERS.md, "The residual mode": RunConfig.residual -> the env's expert_in_the_loop and
    residual_scale -> the kernels' expert weight and scale."""
    from findpath_env.envs.task import C
    from agents.training.sb3_env import env_options

    block = resolve_config("ppo", "FindPath2Arm-v0", residual, None, {})
    config = RunConfig(algo="ppo", env="FindPath2Arm-v0", scenario=None, seed=0, residual=residual,
                       n_envs=1, n_timesteps=1, eval_freq=1, eval_episodes=1, save_freq=1,
                       device="cpu", hyperparams=block, command="tests/test_residual.py")
    options = env_options(config)
    assert options.get("expert_in_the_loop", False) is residual
    venv = make_vector(config.env, 1, **options)
    vector = venv.unwrapped.config.vector()
    venv.close()
    assert vector[C.expert_weight] == (1.0 if residual else 0.0)
    assert vector[C.residual_scale] == (block["residual_scale"] if residual else 1.0)
