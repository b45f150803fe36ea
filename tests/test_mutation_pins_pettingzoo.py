"""findpath_env/pettingzoo/base.py: behaviour that mutation testing (results/mutation_report.md)
found unpinned."""

import math
import re

import numpy as np
import pytest
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from findpath_env.envs.point import FindPath2PointEnv
from findpath_env.pettingzoo import two_point_v0
from findpath_env.pettingzoo.base import FindPathAECEnv, FindPathParallelEnv, define_module
from findpath_env.scenario import load_scenario


def test_define_module_builds_the_parts_of_a_pettingzoo_module():
    """What ``two_point_v0`` is made of, built at test time (the modules build theirs on import):
    classes named and placed so that they pickle by reference, PettingZoo metadata, the AEC
    class sharing it, ``env()`` order-enforced and ``parallel_env()`` native."""
    parallel_class, raw_env, env, parallel_env = define_module(
        "two_point_v0", FindPath2PointEnv, "object", "some.module", "The docs.",
        centralised_kwargs=("num_objects",))
    assert issubclass(parallel_class, FindPathParallelEnv) and issubclass(raw_env, FindPathAECEnv)
    assert (parallel_class.__name__, parallel_class.__qualname__, parallel_class.__module__) == (
        "TwoPointParallelEnv", "TwoPointParallelEnv", "some.module")
    assert (raw_env.__name__, raw_env.__qualname__, raw_env.__module__) == (
        "raw_env", "raw_env", "some.module")
    assert env.__module__ == parallel_env.__module__ == "some.module"
    assert parallel_class.__doc__ == "The docs." and "two_point_v0" in raw_env.__doc__
    assert "two_point_v0" in env.__doc__ and "two_point_v0" in parallel_env.__doc__
    assert parallel_class.metadata == {
        "name": "two_point_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True,
        "render_fps": FindPath2PointEnv.metadata["render_fps"]}
    assert raw_env.metadata is parallel_class.metadata and raw_env.parallel_class is parallel_class
    assert parallel_class.single_env_class is FindPath2PointEnv
    assert parallel_class.agent_prefix == "object"
    assert parallel_class.centralised_kwargs == ("num_objects",)
    native = parallel_env(scenario="example1")
    assert type(native) is parallel_class and native.possible_agents == ["object_0", "object_1"]
    aec = env(scenario="example1")
    assert isinstance(aec, OrderEnforcingWrapper) and type(aec.env) is raw_env
    assert type(aec.env.env) is parallel_class
    aec.close()
    native.close()


def test_the_centralised_env_gets_every_option_and_the_episode_length_follows_frame_skip():
    env = two_point_v0.parallel_env(scenario="example1", frame_skip=3, expert_in_the_loop=True,
                                    residual_scale=0.5, success_tolerance=2.0, success_speed=0.3)
    config = env.centralised.config
    assert (config.frame_skip, config.expert_in_the_loop, config.residual_scale) == (3, True, 0.5)
    assert (config.success_tolerance, config.success_speed) == (2.0, 0.3)
    # the default truncation: the scenario's RK4 steps in decisions of 3, the last one partial
    assert env.max_cycles == math.ceil(load_scenario("example1").n_steps / 3) == 334
    assert two_point_v0.parallel_env(scenario="example1", max_cycles=7).max_cycles == 7


def test_bad_action_keys_are_named_one_by_one():
    env = two_point_v0.parallel_env(scenario="example1")
    env.reset(seed=0)
    a = np.zeros(2, dtype=np.float32)
    live = "(live agents: ['object_0', 'object_1'])"
    cases = [({"object_0": a}, f"actions is missing live agent 'object_1' {live}"),
             ({"object_0": a, "object_1": a, "x": a},
              f"actions has an entry for 'x', which is not a live agent {live}"),
             ({"object_0": a, "x": a}, "actions is missing live agent 'object_1' and has an entry "
                                       f"for 'x', which is not a live agent {live}")]
    for actions, message in cases:
        with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
            env.step(actions)
    env.close()


def test_a_finished_episode_takes_no_more_actions():
    env = two_point_v0.parallel_env(scenario="example1", max_cycles=1)
    env.reset(seed=0)
    a = np.zeros(2, dtype=np.float32)
    env.step({"object_0": a, "object_1": a})  # truncated: no live agents left
    assert env.agents == [] and env.step({}) == ({}, {}, {}, {}, {})
    with pytest.raises(RuntimeError, match=r"^the episode is over \(no live agents\); call reset\(\)$"):
        env.step({"object_0": a})
    env.close()


def _target_distances(env) -> tuple[float, float]:
    """Each object's distance to its own target centre, from the centralised state."""
    central = env.centralised
    p = dict(zip(central.system.param_names, central.params))
    P0, P1, Q0, Q1 = central.system.gripper(central.state, central.params)
    return (math.hypot(P0 - p["p1c1"], P1 - p["p1c2"]), math.hypot(Q0 - p["p2c1"], Q1 - p["p2c2"]))


def test_arrival_step_pays_the_bonus_on_top_of_the_own_progress_and_observations_follow():
    """Example 1 driven by the per-agent experts with ``local_ratio = 1``: in the step where
    object_0 arrives its reward is ``w (gamma phi' - phi) - c |a|^2 / 4 + bonus``; in every step
    object_1 observes the centralised observation from its side (``agent_observation``)."""
    from findpath_env.envs.task import agent_observation
    from findpath_env.pettingzoo import AgentExpert

    env = two_point_v0.parallel_env(scenario="example1", local_ratio=1.0)
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    weights = env.centralised.config.reward
    w, gamma, c, bonus = (weights.shaping_weight, weights.gamma, weights.control_cost,
                          weights.success_bonus)
    obs, _ = env.reset()
    phi0 = -math.log1p(_target_distances(env)[0] ** 2 / 2)
    for _ in range(2000):
        actions = {a: experts[a].predict(obs[a])[0] for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        np.testing.assert_array_equal(obs["object_1"],
                                      agent_observation("point", env.state(), 1))
        phi = -math.log1p(_target_distances(env)[0] ** 2 / 2)
        if infos["object_0"]["is_success"]:
            a = np.clip(np.asarray(actions["object_0"], dtype=float), -1, 1)
            expected = w * (gamma * phi - phi0) - c * float(np.sum(a ** 2)) / 4 + bonus
            assert math.isclose(rewards["object_0"], expected, rel_tol=1e-9, abs_tol=1e-12)
            break
        phi0 = phi
    else:
        pytest.fail("object_0 never arrived")
    env.close()
