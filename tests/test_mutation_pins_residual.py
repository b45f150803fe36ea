"""The residual path through ``train()``: behaviour that mutation testing
(results/mutation_report.md) found unpinned."""

import argparse
from types import SimpleNamespace

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from agents.residual import CriticWarmup, zero_init_actor
from agents.run_config import RunConfig
from agents.commands.train import add_arguments
from agents.model_io import algo_class
from agents.training.configure import build_config
from agents.training.hyperparams import resolve_config
from agents.training.loop import one_thread
from agents.training.loop import train as train_run
from agents.training.sb3_env import make_sb3_env
from agents.training.sb3_kwargs import algo_kwargs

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


def _model(algo: str, **overrides):
    """A zero-initialised residual ``algo`` model on Example 1 of the points (2 envs)."""
    one_thread()
    block = resolve_config(algo, "FindPath2Point-v0", True, None, overrides)
    config = RunConfig(algo=algo, env="FindPath2Point-v0", scenario="example1", seed=0,
                       residual=True, n_envs=2, n_timesteps=1, eval_freq=1, eval_episodes=1,
                       save_freq=1, device="cpu", hyperparams=block,
                       command="tests/test_mutation_pins_residual.py")
    model = algo_class(algo)(env=make_sb3_env(config, 2, 0), seed=0, verbose=0, device="cpu",
                             **algo_kwargs(algo, block, 4))
    zero_init_actor(model)
    return model


def _state(module) -> dict:
    return {k: v.clone() for k, v in module.state_dict().items()}


def _same(before: dict, module) -> bool:
    return all(th.equal(v, module.state_dict()[k]) for k, v in before.items())


def test_critic_warmup_restores_td3s_target_actor_and_sacs_entropy_coefficient():
    """TD3's actor has a target copy and SAC an entropy coefficient: both are part of the
    actor the warm-up keeps (without it they move in the same steps)."""
    td3 = _model("td3", learning_starts=0, train_freq=4, gradient_steps=2, batch_size=32,
                 policy_delay=1)
    target0 = _state(td3.policy.actor_target)
    sac = _model("sac", learning_starts=0, train_freq=4, gradient_steps=2, batch_size=32)
    ent0 = sac.log_ent_coef.detach().clone()
    for model, warmup in ((td3, CriticWarmup(10_000)), (sac, CriticWarmup(10_000))):
        model.learn(64, callback=warmup)
        warmup.on_rollout_start()
    assert _same(target0, td3.policy.actor_target)
    assert th.equal(ent0, sac.log_ent_coef.detach())
    # the same runs without the warm-up move both
    td3, sac = (_model("td3", learning_starts=0, train_freq=4, gradient_steps=2, batch_size=32,
                       policy_delay=1),
                _model("sac", learning_starts=0, train_freq=4, gradient_steps=2, batch_size=32))
    td3.learn(64)
    sac.learn(64)
    assert not _same(target0, td3.policy.actor_target)
    assert not th.equal(ent0, sac.log_ent_coef.detach())


def test_critic_warmup_ends_after_exactly_n_steps():
    """PPO with rollouts of 64 steps (2 envs x 32) and a warm-up of 64: the rollout at step 64
    still starts from the initial actor (the update after the first rollout was warm-up), the
    one at step 128 from the actor trained after the second."""
    model = _model("ppo", n_steps=32, batch_size=32, n_epochs=2)
    actor = model.policy.action_net
    initial = _state(actor)
    at_start = []

    class Record(BaseCallback):
        def _on_rollout_start(self) -> None:
            at_start.append((self.model.num_timesteps, _same(initial, actor)))

        def _on_step(self) -> bool:
            return True

    model.learn(192, callback=CallbackList([CriticWarmup(64), Record()]))
    assert at_start == [(0, True), (64, True), (128, False)]


def test_zero_init_sets_sacs_log_std_head_to_the_given_constant():
    """SAC's ``log_std`` head becomes the constant ``log_std_init`` (default SAC_LOG_STD_INIT,
    -1.5: std 0.22), its weights zero."""
    head = _model("sac").policy.actor.log_std
    assert not head.weight.detach().any() and th.all(head.bias == -1.5)
    model = _model("sac")
    zero_init_actor(model, log_std_init=-0.5)
    head = model.policy.actor.log_std
    assert not head.weight.detach().any() and th.all(head.bias == -0.5)


def test_zero_init_names_what_it_cannot_initialise():
    from agents.residual import _last_linear

    with pytest.raises(ValueError, match="Sequential has no linear layer to zero"):
        _last_linear(th.nn.Sequential(th.nn.Tanh()))
    with pytest.raises(ValueError, match="residual initialisation does not know SimpleNamespace"):
        zero_init_actor(SimpleNamespace(policy=SimpleNamespace()))


@pytest.mark.parametrize("hyperparams, scale", [({}, 0.3), ({"residual_scale": 0.7}, 0.7)])
def test_env_options_of_the_residual_mode(hyperparams, scale):
    """The residual mode's env options: the config's ``residual_scale`` (default 0.3,
    DEFAULT_RESIDUAL_SCALE), the scenario and ``env_kwargs`` passed on."""
    from agents.training.sb3_env import env_options

    config = RunConfig(algo="td3", env="FindPath2Point-v0", scenario="example1", seed=0,
                       residual=True, n_envs=1, n_timesteps=1, eval_freq=1, eval_episodes=1,
                       save_freq=1, device="cpu",
                       hyperparams={**hyperparams, "env_kwargs": {"frame_skip": 5}},
                       command="tests/test_mutation_pins_residual.py")
    assert env_options(config) == {"frame_skip": 5, "scenario": "example1",
                                   "expert_in_the_loop": True, "residual_scale": scale}
