"""n_point_v0 (findpath_env.pettingzoo.n_point_v0): PettingZoo's own tests for N = 2, 5 and 8,
each agent's own view and half of the expert, and SuperSuit's vector envs."""

from __future__ import annotations

import functools
import warnings
from types import SimpleNamespace

import numpy as np
import pytest
from pettingzoo.test import (
    api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, seed_test,
)

from findpath_env.systems.point_masses.npoint import expert_actions, view_size
from findpath_env.pettingzoo import AgentExpert, n_point_v0

NS = [2, 5, 8]
#: the one warning our envs emit under PettingZoo's tests (they reset with options={"options": 1})
UNKNOWN_OPTION = "ignoring unknown reset option"


def _module(n: int) -> SimpleNamespace:
    """``n_point_v0`` with ``num_objects=n`` (what max_cycles_test calls)."""
    return SimpleNamespace(env=functools.partial(n_point_v0.env, num_objects=n),
                           parallel_env=functools.partial(n_point_v0.parallel_env, num_objects=n))


#: the seed of max_cycles_test's episodes (it resets and samples actions without one)
MAX_CYCLES_SEED = 0


def _seeded(factory, seed: int):
    """``factory``'s envs, reset with ``seed`` when no seed is given and with seeded action
    spaces: PettingZoo's max_cycles_test resets and samples unseeded, and a random episode of 8
    objects under full random thrust can end in a collision before its 4 cycles (about one run in
    20 did), which would make the test depend on the clock's entropy."""
    def make(**kwargs):
        env = factory(**kwargs)
        reset = env.reset

        def seeded_reset(seed_=None, options=None, **rest):
            return reset(seed=seed if seed_ is None else seed_, options=options, **rest)

        env.reset = lambda seed=None, options=None: seeded_reset(seed, options)
        for k, agent in enumerate(env.possible_agents):
            env.action_space(agent).seed(seed + k)
        return env
    return make


@pytest.mark.parametrize("n", NS)
def test_pettingzoo_api_and_seed_tests(n):
    module = _module(n)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        api_test(module.env(), num_cycles=60)
        parallel_api_test(module.parallel_env(), num_cycles=60)
    assert [str(w.message) for w in record if UNKNOWN_OPTION not in str(w.message)] == []
    seed_test(module.env, num_cycles=30)
    parallel_seed_test(module.parallel_env, num_cycles=30)
    max_cycles_test(SimpleNamespace(env=_seeded(module.env, MAX_CYCLES_SEED),
                                    parallel_env=_seeded(module.parallel_env, MAX_CYCLES_SEED)))


@pytest.mark.parametrize("n", NS)
def test_render_test(n, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # 'human' opens a pygame window
    render_test(_module(n).env)


@pytest.mark.parametrize("n", [3, 8])
def test_agents_see_their_own_view_and_act_on_their_own_object(n):
    env = n_point_v0.parallel_env(num_objects=n)
    obs, infos = env.reset(seed=4)
    assert env.possible_agents == [f"object_{k}" for k in range(n)]
    size = view_size(n)
    state = env.state()
    central = env.centralised
    s, p = central.state, central.params
    for k, agent in enumerate(env.possible_agents):
        assert env.observation_space(agent).shape == (size,)
        np.testing.assert_array_equal(obs[agent], state[k * size:(k + 1) * size])
        # own block first: own position relative to own target
        np.testing.assert_allclose(obs[agent][:2], [s[4 * k] - p[2 * k], s[4 * k + 2] - p[2 * k + 1]],
                                   atol=1e-4)
        assert set(infos[agent]["arrival_time"]) == set(env.possible_agents)
    # agent 1 alone pushes: only object 1 accelerates
    before = central.state
    env.step({a: np.array([1.0, 0.0] if a == "object_1" else [0.0, 0.0], dtype=np.float32)
              for a in env.agents})
    moved = np.abs(central.state[1::4] - before[1::4]) > 1e-9
    assert moved.tolist() == [k == 1 for k in range(n)]
    # each agent's expert (from its own view) is its part of the centralised expert
    obs = {a: env.state()[k * size:(k + 1) * size] for k, a in enumerate(env.possible_agents)}
    full = expert_actions(env.state(), central.base_params, central.control_bound)
    for k, agent in enumerate(env.possible_agents):
        np.testing.assert_allclose(AgentExpert(env, agent).predict(obs[agent])[0],
                                   full[2 * k:2 * k + 2], atol=1e-4)


def test_agent_experts_bring_three_objects_home():
    env = n_point_v0.parallel_env(num_objects=3)
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    obs, _ = env.reset(seed=1)
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step(
            {a: experts[a].predict(obs[a])[0] for a in env.agents})
    assert all(info["team_success"] for info in infos.values())


def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match=r"num_objects must be an integer in 2\.\.8"):
        n_point_v0.parallel_env(num_objects=9)
    env = n_point_v0.parallel_env(num_objects=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing live agent 'object_2'"):
        env.step({"object_0": np.zeros(2), "object_1": np.zeros(2)})
    with pytest.raises(ValueError, match="action of 'object_1' must be 2 numbers"):
        env.step({a: np.zeros(3 if a == "object_1" else 2) for a in env.agents})
    with pytest.raises(TypeError, match="unknown keyword"):
        n_point_v0.parallel_env(num_objects=3, n_agents=3)


def test_supersuit_vector_envs_step():
    import supersuit as ss

    n = 4
    env = n_point_v0.parallel_env(num_objects=n)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="gymnasium")
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (2 * n, view_size(n))  # 2 copies of 4 agents
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, rewards, terms, truncs, infos = vec.step(rng.uniform(-1, 1, (2 * n, 2)).astype(np.float32))
    assert obs.shape == (2 * n, view_size(n)) and rewards.shape == (2 * n,)
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
    vec.close()
