"""The residual path through ``train()``: behaviour that mutation testing
(results/mutation_report.md) found unpinned."""

import argparse

import numpy as np
import pytest
import torch as th

from agents.residual import CriticWarmup, zero_init_actor
from agents.run_config import RunConfig
from agents.train import algo_class, algo_kwargs, build_config, make_sb3_env, one_thread, \
    resolve_config
from agents.train import train as train_run
from agents.train_command import add_arguments

#: residual TD3 at smoke size (as tests/test_train.py's SMOKE["td3"])
TD3_SMOKE = ["learning_starts=64", "batch_size=32", "buffer_size=2000"]


def test_critic_warmup_in_the_config_keeps_residual_td3_at_the_expert(tmp_path):
    """``critic_warmup: N`` reaches ``train()``: for N steps every rollout starts from the
    zero-initialised actor, so (no exploration noise) every action TD3 takes is exactly zero,
    although the actor is updated after each rollout (tests/test_train.py: without the warm-up
    the actions leave zero after the first update)."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    steps_per_env, n_envs = 8, 2
    args = parser.parse_args([
        "--algo", "td3", "--env", "FindPath2Point-v0", "--scenario", "example1", "--residual",
        "-n", str(4 * steps_per_env * n_envs), "--n-envs", str(n_envs), "--eval-freq", "1000",
        "--eval-episodes", "1", "--hyperparams", *TD3_SMOKE, f"train_freq={steps_per_env}",
        "learning_starts=0", "noise_std=0.0", "critic_warmup=1000"])
    model = train_run(build_config(args), tmp_path, progress_bar=False)
    buffer = model.replay_buffer
    assert buffer.pos == 4 * steps_per_env and np.all(buffer.actions[:buffer.pos] == 0.0)


@pytest.mark.parametrize("warmup", [True, False])
def test_critic_warmup_keeps_ppos_actor_and_log_std_and_trains_its_value_net(warmup):
    """PPO's actor is the policy MLP, the mean head and ``log_std``: the warm-up restores all
    three before every rollout while the value net learns (tests/test_residual.py: SAC)."""
    one_thread()
    block = resolve_config("ppo", "FindPath2Point-v0", True, None,
                           {"n_steps": 32, "batch_size": 32, "n_epochs": 2})
    config = RunConfig(algo="ppo", env="FindPath2Point-v0", scenario="example1", seed=0,
                       residual=True, n_envs=2, n_timesteps=1, eval_freq=1, eval_episodes=1,
                       save_freq=1, device="cpu", hyperparams=block,
                       command="tests/test_mutation_pins_residual.py")
    model = algo_class("ppo")(env=make_sb3_env(config, 2, 0), seed=0, verbose=0, device="cpu",
                              **algo_kwargs("ppo", block, 4))
    zero_init_actor(model)
    policy = model.policy
    actor = (policy.mlp_extractor.policy_net, policy.action_net)
    actor0 = [{k: v.clone() for k, v in m.state_dict().items()} for m in actor]
    log_std0 = policy.log_std.detach().clone()
    value0 = {k: v.clone() for k, v in policy.value_net.state_dict().items()}
    callback = CriticWarmup(10_000 if warmup else 0)
    model.learn(128, callback=callback)
    callback.on_rollout_start()  # what the next rollout would start with
    kept = [all(th.equal(before[k], m.state_dict()[k]) for k in before)
            for before, m in zip(actor0, actor)]
    assert kept == [warmup, warmup]
    assert th.equal(log_std0, policy.log_std.detach()) == warmup
    assert any(not th.equal(value0[k], v) for k, v in policy.value_net.state_dict().items())
