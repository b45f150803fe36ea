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
    from findpath_env.systems import POINT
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
                                      POINT.agent_observation(env.state(), 1))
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


def test_options_reach_the_centralised_env_and_survive_pickling():
    """Every constructor option is handed to the centralised env (reward and render mode too)
    and kept by EzPickle, so that a pickled env (vector workers, Ray) is the same env."""
    import pickle

    from findpath_env.pettingzoo import n_point_v0

    kwargs = dict(scenario="example1", local_ratio=0.25, arrived_agents="zero",
                  remove_arrived=True, max_cycles=50, frame_skip=3, expert_in_the_loop=True,
                  residual_scale=0.5, success_tolerance=2.0, success_speed=0.3,
                  reward={"success_bonus": 7.0}, render_mode="rgb_array")
    env = two_point_v0.parallel_env(**kwargs)
    assert env.centralised.config.reward.success_bonus == 7.0
    assert env.render_mode == env.centralised.render_mode == "rgb_array"
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone) is type(env) and clone.centralised.config == env.centralised.config
    assert clone.render_mode == clone.centralised.render_mode == "rgb_array"
    assert (clone.local_ratio, clone.arrived_agents, clone.remove_arrived, clone.max_cycles) == (
        0.25, "zero", True, 50)
    three = n_point_v0.parallel_env(num_objects=3)  # a centralised-only option
    assert len(three.possible_agents) == 3
    assert len(pickle.loads(pickle.dumps(three)).possible_agents) == 3
    for e in (env, clone, three):
        e.close()


def test_defaults_are_the_centralised_envs():
    """By signature, and by behaviour (under mutmut the signature is its trampoline's)."""
    import inspect

    env = two_point_v0.parallel_env(scenario="example1", expert_in_the_loop=True)
    assert env.centralised.config == FindPath2PointEnv("example1", expert_in_the_loop=True).config
    env.close()

    ours = inspect.signature(FindPathParallelEnv.__init__).parameters
    theirs = inspect.signature(FindPath2PointEnv.__init__).parameters
    for name in ("frame_skip", "expert_in_the_loop", "residual_scale", "success_tolerance",
                 "success_speed", "reward", "render_mode"):
        assert ours[name].default == theirs[name].default, name


def test_constructor_messages_name_the_argument():
    with pytest.raises(TypeError, match=r"^unknown keyword argument\(s\) \['bogus'\] for "
                                        r"TwoPointParallelEnv$"):
        two_point_v0.parallel_env(scenario="example1", bogus=1)
    with pytest.raises(ValueError, match=r"^remove_arrived must be True or False, got 1$"):
        two_point_v0.parallel_env(scenario="example1", remove_arrived=1)


def test_spaces_before_and_after_reset():
    env = two_point_v0.parallel_env(scenario="example1")
    assert env.agents == []  # no episode yet (PettingZoo: agents is a list from the start)
    for agent in env.possible_agents:
        assert env.observation_space(agent).dtype == np.float32
        assert env.action_space(agent).dtype == np.float32
    env.close()


def test_reset_info_names_agents_and_an_unknown_option_warns():
    env = two_point_v0.parallel_env(scenario="example1")
    with pytest.warns(UserWarning, match=r"ignoring unknown reset option\(s\) \['x'\]"):
        _, infos = env.reset(seed=0, options={"x": 1})
    for agent in env.possible_agents:
        info = infos[agent]
        assert info["arrival_time"] == {"object_0": math.inf, "object_1": math.inf}
        assert info["is_success"] is False and info["team_success"] is False
    env.close()


def test_each_agent_reports_its_own_success_and_the_teams():
    """Example 1 under the per-agent experts: object_0 arrives first (docs/findings.md), so for
    some steps its info says success and object_1's does not, while the team's is False."""
    from findpath_env.pettingzoo import AgentExpert

    env = two_point_v0.parallel_env(scenario="example1", arrived_agents="expert")
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    obs, reset_infos = env.reset()
    seen_split = False
    while env.agents:
        obs, _, _, _, infos = env.step({a: experts[a].predict(obs[a])[0] for a in env.agents})
        for agent, info in infos.items():  # the reset's infos have the same keys as a step's
            assert set(info) >= {"is_success", "team_success"}
            assert set(info) == set(reset_infos[agent])
        if "object_1" in infos and infos["object_0"]["is_success"] and not infos["object_1"]["is_success"]:
            assert infos["object_0"]["team_success"] is False
            seen_split = True
    assert seen_split
    env.close()


def test_actions_may_be_any_mapping_and_bad_shapes_are_named():
    from types import MappingProxyType

    env = two_point_v0.parallel_env(scenario="example1")
    env.reset(seed=0)
    a = np.zeros(2, dtype=np.float32)
    env.step(MappingProxyType({"object_0": a, "object_1": a}))  # a read-only mapping is fine
    with pytest.raises(ValueError, match=r"^action of 'object_1' must be 2 numbers, shape \(2,\), "
                                         r"got shape \(3,\): "):
        env.step({"object_0": a, "object_1": np.zeros(3)})
    with pytest.raises(ValueError, match=r"^action of 'object_1' must be 2 numbers, shape \(2,\), "
                                         r"got shape \?: "):  # not even an array
        env.step({"object_0": a, "object_1": [[0.0], [0.0, 1.0]]})
    env.close()
