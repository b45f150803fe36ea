"""The PettingZoo envs ``two_point_v0`` / ``two_arm_v0``: PettingZoo's own API tests, the per-agent
experts against the centralised one, rewards, terminations, the arrival rule, bad input and the
SuperSuit parameter-sharing example."""

from __future__ import annotations

import importlib.util
import math
import pickle
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import (
    api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, seed_test,
)
from pettingzoo.utils.conversions import aec_to_parallel

import findpath_env  # noqa: F401  (registers the Gymnasium ids)
from agents.expert import LiapunovExpert
from findpath_env.integrate import get_stepper
from findpath_env.pettingzoo import AgentExpert, two_arm_v0, two_point_v0
from findpath_env.scenario import load_scenario

MODULES = {"two_point_v0": two_point_v0, "two_arm_v0": two_arm_v0}
GYM_IDS = {"two_point_v0": "FindPath2Point-v0", "two_arm_v0": "FindPath2Arm-v0"}
EXAMPLES = {"two_point_v0": ("example1", "example2"), "two_arm_v0": ("example3", "example4")}
#: examples in which agent 0 arrives well before agent 1 (in Example 3 both arrive together)
FIRST_ARRIVAL = {"two_point_v0": "example1", "two_arm_v0": "example4"}
PAPER = [(m, ex) for m, exs in EXAMPLES.items() for ex in exs]
#: the one warning our envs emit under PettingZoo's tests (they reset with options={"options": 1})
UNKNOWN_OPTION = "ignoring unknown reset option"


@pytest.fixture(params=sorted(MODULES))
def module(request):
    return MODULES[request.param]


def _only_unknown_option_warnings(record) -> None:
    """PettingZoo's API tests report most problems as warnings: none may appear but ours."""
    others = [str(w.message) for w in record if UNKNOWN_OPTION not in str(w.message)]
    assert others == []


# ---------------------------------------------------------------------------- PettingZoo's tests
def test_api_test(module):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        api_test(module.env(), num_cycles=300)
    _only_unknown_option_warnings(record)


def test_parallel_api_test(module):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        parallel_api_test(module.parallel_env(), num_cycles=300)
    _only_unknown_option_warnings(record)


def test_seed_tests(module):
    seed_test(module.env, num_cycles=200)
    parallel_seed_test(module.parallel_env, num_cycles=200)


def test_max_cycles_test(module):
    """On the module's first paper example: PettingZoo's test resets without a seed and samples
    actions without one, and on a random scenario 4 random decisions occasionally end an episode
    by a violation, which the test counts as a short episode (it did once in a mutation run)."""
    from functools import partial
    from types import SimpleNamespace

    first = EXAMPLES[module.__name__.rsplit(".", 1)[-1]][0]
    max_cycles_test(SimpleNamespace(parallel_env=partial(module.parallel_env, scenario=first),
                                    env=partial(module.env, scenario=first)))


def test_render_test(module, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # 'human' opens a pygame window
    render_test(module.env)
    frame = module.parallel_env(render_mode="rgb_array")
    frame.reset(seed=0)
    image = frame.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.std() > 0  # something is drawn


# ---------------------------------------------------------------------------- conventions
def test_metadata_spaces_and_agents(module):
    name = module.__name__.rsplit(".", 1)[1]
    env = module.parallel_env()
    assert env.metadata["name"] == name and env.metadata["is_parallelizable"] is True
    assert module.raw_env.metadata == env.metadata
    assert set(env.metadata["render_modes"]) == {"human", "rgb_array"}
    prefix = "object" if name == "two_point_v0" else "robot"
    assert env.possible_agents == [f"{prefix}_0", f"{prefix}_1"]
    a0, a1 = env.possible_agents
    assert env.action_space(a0) == env.action_space(a1) == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.observation_space(a0) == env.observation_space(a1) == env.state_space
    assert env.action_space(a0) is not env.action_space(a1)  # seeded independently
    obs, infos = env.reset(seed=3)
    assert np.array_equal(env.state(), obs[a0])  # agent 0's view is the centralised observation
    # the AEC env is PettingZoo's conversion of the native parallel one, and converts back to it
    assert type(aec_to_parallel(module.env())) is type(env)


def test_each_agent_observes_from_its_own_side():
    """Agent 1's observation starts with its own state relative to its own target and ends with
    the other object relative to itself, computed here from the state and the parameters."""
    for module, scenario in ((two_point_v0, "example1"), (two_arm_v0, "example4")):
        env = module.parallel_env(scenario=scenario)
        obs, _ = env.reset()
        a0, a1 = env.possible_agents
        x1, x2, x3, x4, y1, y2, y3, y4 = env.centralised.state
        p = env.centralised.params
        if module is two_point_v0:
            own = [y1 - p[2], y3 - p[3], y2, y4]
            other = [x1 - p[0], x3 - p[1], x2, x4]
            rel = [x1 - y1, x3 - y3]
            assert np.array_equal(obs[a1][:4], np.float32(own))
            assert np.array_equal(obs[a1][4:8], np.float32(other))
            assert np.array_equal(obs[a0][:4], np.float32(other))  # agent 0: itself first
        else:
            own = [np.cos(y1), np.sin(y1), y2, y3, y4]
            P = p[6:8] + x3 * np.array([np.cos(x1), np.sin(x1)])
            Q = p[8:10] + y3 * np.array([np.cos(y1), np.sin(y1)])
            rel = list(P - Q)
            assert np.array_equal(obs[a1][:5], np.float32(own))
            assert np.allclose(obs[a1][10:12], Q - p[2:4], atol=1e-6)
        assert np.allclose(obs[a1][-2:], rel, atol=1e-5)
        assert np.allclose(obs[a0][-2:], -np.array(rel), atol=1e-5)


def test_pickle_round_trip(module):
    env = module.parallel_env(scenario=EXAMPLES[module.__name__.rsplit(".", 1)[1]][1],
                              local_ratio=0.25, arrived_agents="zero", max_cycles=7)
    copy = pickle.loads(pickle.dumps(env))
    assert (copy.local_ratio, copy.arrived_agents, copy.max_cycles) == (0.25, "zero", 7)
    o1, _ = env.reset(seed=1)
    o2, _ = copy.reset(seed=1)
    assert all(np.array_equal(o1[a], o2[a]) for a in env.possible_agents)
    aec = pickle.loads(pickle.dumps(module.raw_env(max_cycles=5)))
    assert aec.unwrapped.max_cycles == 5


# ---------------------------------------------------------------------------- the expert
def _centralised_run(gym_id: str, scenario: str, **kwargs):
    env = gym.make(gym_id, scenario=scenario, **kwargs)
    policy = LiapunovExpert(env)
    obs, _ = env.reset()
    states, actions = [env.unwrapped.state], []
    while True:
        a = policy.predict(obs)[0]
        obs, _, terminated, truncated, info = env.step(a)
        states.append(env.unwrapped.state)
        actions.append(a)
        if terminated or truncated:
            return np.array(states), np.array(actions), info


def _per_agent_run(module, scenario: str, **kwargs):
    env = module.parallel_env(scenario=scenario, **kwargs)
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    obs, _ = env.reset()
    states, ended = [env.centralised.state], {}
    while env.agents:
        actions = {a: experts[a].predict(obs[a])[0] for a in env.agents}
        obs, _, terms, truncs, infos = env.step(actions)
        states.append(env.centralised.state)
        for a in terms:
            if terms[a] or truncs[a]:
                ended[a] = (len(states) - 1, terms[a], infos[a]["is_success"])
    return np.array(states), ended


@pytest.mark.parametrize("name,scenario", PAPER)
def test_per_agent_experts_reproduce_the_centralised_expert(name, scenario):
    """Zero-order hold, through the public APIs: the two halves, each from its own agent's
    observation, drive the same trajectory as the centralised expert, bit for bit, to the same
    end (each agent terminates when it arrives and is then held by its half of the law)."""
    central, actions, info = _centralised_run(GYM_IDS[name], scenario)
    states, ended = _per_agent_run(MODULES[name], scenario)
    assert info["is_success"]
    assert states.shape == central.shape and np.array_equal(states, central)
    assert all(success and terminated for _, terminated, success in ended.values())
    assert max(step for step, _, _ in ended.values()) == len(central) - 1


@pytest.mark.parametrize("name,scenario", [PAPER[0], PAPER[2]])
def test_zero_residual_per_agent_experts_are_the_paper_closed_loop(name, scenario):
    """Expert-in-the-loop mode: the per-agent experts' zero residuals give the paper's closed
    loop (control recomputed in every RK4 stage), bit for bit."""
    states, _ = _per_agent_run(MODULES[name], scenario, expert_in_the_loop=True)
    sc = load_scenario(scenario)
    bound = np.array(sc.control_bound)
    paper, _ = get_stepper(sc.system).simulate(sc.initial_state, sc.params, sc.dt, len(states) - 1,
                                               lo=-bound, hi=bound)
    assert np.array_equal(states, paper)


def test_halves_of_the_expert_are_the_centralised_expert_on_batches(module):
    env = module.parallel_env()
    a0, a1 = env.possible_agents
    gym_env = gym.make(GYM_IDS[module.__name__.rsplit(".", 1)[1]])
    central = LiapunovExpert(gym_env)
    batch_0, batch_1, batch_c = [], [], []
    for seed in range(16):
        obs, _ = env.reset(seed=seed)
        batch_0.append(obs[a0])
        batch_1.append(obs[a1])
        batch_c.append(env.state())
    halves = np.concatenate([AgentExpert(env, a0).actions(np.array(batch_0)),
                             AgentExpert(env, a1).actions(np.array(batch_1))], axis=1)
    assert halves.shape == (16, 4) and np.array_equal(halves, central.predict(np.array(batch_c))[0])
    with pytest.raises(ValueError, match=a1):
        AgentExpert(env, a1).actions(np.zeros(3))
    with pytest.raises(ValueError, match="agent_7"):
        AgentExpert(env, "agent_7")


# ---------------------------------------------------------------------------- rewards, episodes
def _zero_actions(env) -> dict:
    return {a: np.zeros(2, dtype=np.float32) for a in env.agents}


def test_local_ratio_mixes_own_and_shared_terms():
    """``r_k = lr l_k + (1 - lr) g`` is affine in ``lr``; with ``lr = 0`` both agents get the
    shared term ``g``, which (no violation, no success) is the Gymnasium reward plus the control
    costs: the Liapunov shaping."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.3, 0.3, size=(40, 4)).astype(np.float32)
    runs = {}
    for lr in (0.0, 0.3, 1.0):
        env = two_point_v0.parallel_env(scenario="example1", local_ratio=lr)
        env.reset()
        runs[lr] = [env.step({"object_0": a[:2], "object_1": a[2:]})[1] for a in actions]
    gym_env = gym.make("FindPath2Point-v0", scenario="example1")
    gym_env.reset()
    cost = gym_env.unwrapped.config.reward.control_cost / 4
    for t, a in enumerate(actions):
        r_gym = gym_env.step(a)[1]
        r0, r3, r1 = runs[0.0][t], runs[0.3][t], runs[1.0][t]
        assert r0["object_0"] == r0["object_1"]
        assert math.isclose(r0["object_0"], r_gym + cost * float(np.sum(a.astype(float) ** 2)),
                            rel_tol=1e-9, abs_tol=1e-12)
        for agent in r1:
            assert math.isclose(r3[agent], 0.3 * r1[agent] + 0.7 * r0[agent],
                                rel_tol=1e-9, abs_tol=1e-12)
        assert r1["object_0"] != r1["object_1"]  # own progress differs


def _target_distances(env) -> tuple[float, float]:
    """Each object's / gripper's distance to its own target centre, from the centralised state."""
    central = env.centralised
    p = dict(zip(central.system.param_names, central.params))
    P0, P1, Q0, Q1 = central.system.gripper(central.state, central.params)
    return (math.hypot(P0 - p["p1c1"], P1 - p["p1c2"]), math.hypot(Q0 - p["p2c1"], Q1 - p["p2c2"]))


@pytest.mark.parametrize("name", sorted(MODULES))
def test_own_reward_is_the_documented_potential_difference(name):
    """With ``local_ratio = 1``: ``r_k = w (gamma phi_k(s') - phi_k(s)) - c |a_k|^2 / 4`` with
    ``phi_k = -log(1 + d_k^2 / 2)`` (the module docstring), recomputed here from the state."""
    env = MODULES[name].parallel_env(scenario=EXAMPLES[name][0], local_ratio=1.0)
    env.reset()
    weights = env.centralised.config.reward
    w, gamma, c = weights.shaping_weight, weights.gamma, weights.control_cost
    phi = [-math.log1p(d * d / 2) for d in _target_distances(env)]
    actions = np.random.default_rng(1).uniform(-0.5, 0.5, size=(20, 4)).astype(np.float32)
    for a in actions:
        per_agent = dict(zip(env.possible_agents, (a[:2], a[2:])))
        _, rewards, terms, _, _ = env.step(per_agent)
        assert not any(terms.values())  # no arrival bonus, no violation in these 20 steps
        new_phi = [-math.log1p(d * d / 2) for d in _target_distances(env)]
        for k, agent in enumerate(env.possible_agents):
            own = float(np.sum(per_agent[agent].astype(float) ** 2))
            expected = w * (gamma * new_phi[k] - phi[k]) - c * own / 4
            assert math.isclose(rewards[agent], expected, rel_tol=1e-9, abs_tol=1e-12), agent
        phi = new_phi


def _arrived_state(name: str) -> tuple[str, np.ndarray]:
    """A paper example's state where agent 0 sits still on its target (from the expert run)."""
    scenario = FIRST_ARRIVAL[name]
    env = MODULES[name].parallel_env(scenario=scenario, remove_arrived=True)
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    obs, _ = env.reset()
    while env.possible_agents[0] in env.agents:
        obs, *_ = env.step({a: experts[a].predict(obs[a])[0] for a in env.agents})
    return scenario, env.centralised.state


@pytest.mark.parametrize("name", sorted(MODULES))
def test_agent_that_arrives_first_terminates_and_is_held(name):
    scenario, state = _arrived_state(name)
    env = MODULES[name].parallel_env(scenario=scenario, arrived_agents="expert",
                                     remove_arrived=True)
    a0, a1 = env.possible_agents
    obs, _ = env.reset(options={"state": state})
    _, rewards, terms, truncs, infos = env.step(_zero_actions(env))
    assert terms == {a0: True, a1: False} and truncs == {a0: False, a1: False}
    assert infos[a0]["is_success"] and not infos[a1]["is_success"] and not infos[a0]["team_success"]
    assert env.agents == [a1]
    with pytest.raises(ValueError, match=a0):
        env.step({a0: np.zeros(2), a1: np.zeros(2)})
    tol = env.centralised.config.success_tolerance
    for _ in range(30):  # the held agent stays on its target (its half of the law holds it)
        obs, rewards, *_ = env.step({a1: np.zeros(2, dtype=np.float32)})
        assert set(rewards) == {a1}
        assert env.centralised.unwrapped.task_output[env.centralised.unwrapped.output_columns.distance][0] < tol  # agent 0's distance to its target


@pytest.mark.parametrize("rule", ["zero", "keep_acting"])
def test_other_arrival_rules(rule):
    scenario, state = _arrived_state("two_point_v0")
    env = two_point_v0.parallel_env(scenario=scenario, arrived_agents=rule, local_ratio=1.0,
                                    remove_arrived=True)
    expert_env = two_point_v0.parallel_env(scenario=scenario, arrived_agents="expert",
                                           remove_arrived=True)
    a0, a1 = env.possible_agents
    env.reset(options={"state": state})
    expert_env.reset(options={"state": state})
    _, first, terms, _, infos = env.step(_zero_actions(env))
    expert_env.step(_zero_actions(expert_env))
    assert infos[a0]["is_success"]
    if rule == "zero":
        assert terms[a0] and env.agents == [a1]
        velocity = env.centralised.state[[1, 3]]
        for _ in range(5):
            env.step({a1: np.zeros(2)})
            expert_env.step({a1: np.zeros(2)})
            assert np.array_equal(env.centralised.state[[1, 3]], velocity)  # no force on object 1
        assert not np.array_equal(env.centralised.state, expert_env.centralised.state)
    else:
        assert not terms[a0] and env.agents == [a0, a1]
        bonus = env.centralised.config.reward.success_bonus
        _, second, *_ = env.step(_zero_actions(env))
        assert first[a0] > bonus / 2 and second[a0] < bonus / 2  # the bonus is paid once


def test_violation_terminates_every_agent():
    env = two_point_v0.parallel_env(scenario="example1")
    # admissible (7 apart, outside every antitarget) but closing at 200: the discs collide
    env.reset(options={"state": [-3.5, 100.0, 0.0, 0.0, 3.5, -100.0, 0.0, 0.0]})
    _, rewards, terms, truncs, infos = env.step({"object_0": np.array([1.0, 0.0]),
                                                  "object_1": np.array([-1.0, 0.0])})
    assert terms == {"object_0": True, "object_1": True} and env.agents == []
    assert infos["object_0"]["violation"] == infos["object_1"]["violation"] != ""
    penalty = env.centralised.config.reward.violation_penalty
    assert all(r < -penalty / 4 for r in rewards.values())
    assert env.step({}) == ({}, {}, {}, {}, {})  # what PettingZoo's converted envs return
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"object_0": np.zeros(2)})


def test_max_cycles_truncates_live_agents():
    env = two_arm_v0.parallel_env(scenario="example3", max_cycles=3)
    env.reset()
    for _ in range(2):
        assert not any(env.step(_zero_actions(env))[3].values())
    _, _, terms, truncs, _ = env.step(_zero_actions(env))
    assert truncs == {"robot_0": True, "robot_1": True} and not any(terms.values())
    assert env.agents == []


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("actions,agent", [
    ({"object_0": [0.0, 0.0]}, "object_1"),                                       # missing
    ({"object_0": [0.0, 0.0], "object_1": [0.0, 0.0], "object_2": [0, 0]}, "object_2"),  # extra
    ({"object_0": [0.0, np.nan], "object_1": [0.0, 0.0]}, "object_0"),            # NaN
    ({"object_0": [0.0, 0.0], "object_1": [np.inf, 0.0]}, "object_1"),            # inf
    ({"object_0": [0.0, 0.0, 0.0], "object_1": [0.0, 0.0]}, "object_0"),          # shape (3,)
    ({"object_0": [0.0, 0.0], "object_1": [[0.0], [0.0]]}, "object_1"),           # shape (2, 1)
    ({"object_0": 0.5, "object_1": [0.0, 0.0]}, "object_0"),                       # scalar
    ({"object_0": ["a", "b"], "object_1": [0.0, 0.0]}, "object_0"),               # not numbers
    ({"object_0": [[0.0, 1.0], [0.0]], "object_1": [0.0, 0.0]}, "object_0"),       # ragged
])
def test_bad_actions_name_the_agent(actions, agent):
    env = two_point_v0.parallel_env(scenario="example1")
    env.reset()
    before = env.centralised.state
    with pytest.raises(ValueError, match=agent):
        env.step(actions)
    assert np.array_equal(env.centralised.state, before)  # nothing was stepped


def test_bad_input_in_aec_and_constructor():
    aec = two_arm_v0.env(scenario="example3")
    aec.reset()
    aec.step(np.zeros(2, dtype=np.float32))
    with pytest.raises(ValueError, match="robot_1"):
        aec.step(np.array([np.nan, 0.0], dtype=np.float32))
    for kwargs, field in (({"local_ratio": 1.5}, "local_ratio"),
                          ({"arrived_agents": "x"}, "arrived_agents"),
                          ({"max_cycles": 0}, "max_cycles"), ({"scenario": "example3"}, "point")):
        with pytest.raises(ValueError, match=field):
            two_point_v0.parallel_env(**kwargs)
    with pytest.raises(ValueError, match="dict"):
        env = two_point_v0.parallel_env()
        env.reset()
        env.step([np.zeros(2), np.zeros(2)])


def test_reset_options():
    env = two_point_v0.parallel_env(scenario="example1")
    state = [-20.0, 0.0, 3.0, 0.0, 20.0, 0.0, -3.0, 0.0]
    env.reset(options={"state": state})
    assert np.array_equal(env.centralised.state, state)
    with pytest.warns(UserWarning, match=UNKNOWN_OPTION):
        env.reset(options={"stat": state})
    with pytest.raises(ValueError, match="V1"):  # object 1 inside target T2
        env.reset(options={"state": [-12.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0, 0.0]})


# ---------------------------------------------------------------------------- parameter sharing
def test_supersuit_shared_policy_example_trains_and_plays():
    path = Path(__file__).resolve().parents[1] / "examples" / "pettingzoo_shared_policy.py"
    spec = importlib.util.spec_from_file_location("pettingzoo_shared_policy", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    model = example.train("two_point_v0", timesteps=256, copies=2, n_steps=32, max_cycles=50)
    assert model.num_timesteps >= 256 and model.env.num_envs == 4  # 2 copies x 2 agents
    env = example.make_env("two_point_v0", "random", 50)
    n_obs = env.observation_space("object_0").shape[0]
    assert model.observation_space.shape == (n_obs,)
    assert n_obs == two_point_v0.parallel_env().observation_space("object_0").shape[0] + 2
    result = example.play(model, "two_point_v0", "random", seed=1, max_cycles=50)
    assert set(result) == {"object_0", "object_1"}
    assert all(r["steps"] > 0 and math.isfinite(r["return"]) for r in result.values())


# ---------------------------------------------------------------------------- SuperSuit vec envs
def _run_supersuit_episode(black_death: bool, remove_arrived: bool):
    """Drive SuperSuit's vector env of example 1 (objects arrive at 22.6 and 24.6) with the
    per-agent experts until the vector env reports the episode's end; returns what it saw."""
    import supersuit as ss

    env = two_point_v0.parallel_env(scenario="example1", remove_arrived=remove_arrived)
    experts = [AgentExpert(env, a) for a in env.possible_agents]
    wrapped = ss.black_death_v3(env) if black_death else env
    vec = ss.pettingzoo_env_to_vec_env_v1(wrapped)
    obs, _ = vec.reset(seed=0)
    first_arrival = None
    for step in range(2 * env.max_cycles):
        actions = np.stack([e.predict(o)[0] for e, o in zip(experts, obs)])
        obs, rewards, terms, truncs, infos = vec.step(actions)
        arrived = [bool(i.get("is_success")) for i in infos]
        if first_arrival is None and any(arrived):
            first_arrival = (step, arrived.index(True), infos)
        elif first_arrival is not None and not (terms | truncs).all():
            assert rewards[first_arrival[1]] == 0.0  # held after arriving: no more reward
        if (terms | truncs).all():
            # the vector env reset: the next step starts a new episode without error
            vec.step(np.zeros((2, 2), dtype=np.float32))
            return first_arrival, step, infos
    raise AssertionError("the vector env never ended the episode")


def test_supersuit_vector_env_runs_full_episodes_with_arrivals_at_different_times():
    """Plain conversion (the default keeps arrived agents), black_death_v3 over it, and
    black_death_v3 over agent removal all run example 1 to its end and reset."""
    runs = {(bd, rm): _run_supersuit_episode(bd, rm)
            for bd, rm in [(False, False), (True, False), (True, True)]}
    dt = load_scenario("example1").dt
    (first_step, first_agent, first_infos), end, _ = runs[False, False]
    assert first_agent == 0 and end > first_step + 50  # object 1 arrives ~2 time units first
    assert (end + 1) * dt > 24.5 and end + 1 < two_point_v0.parallel_env(
        scenario="example1").max_cycles  # ended by both arriving, not by truncation
    times = first_infos[0]["arrival_time"]
    assert list(times) == ["object_0", "object_1"]  # keyed by the agent names
    assert math.isclose(times["object_0"], 22.62, abs_tol=0.3) and times["object_1"] == math.inf
    for key in [(True, False), (True, True)]:
        assert runs[key][0][0] == first_step
        # SuperSuit 3.11's black_death_v3 sees the end one step late (its AND of the flags)
        assert runs[key][1] == end + 1


def test_without_black_death_agent_removal_is_what_supersuit_rejects():
    """``remove_arrived=True`` is PettingZoo's agent death: SuperSuit needs black_death_v3 then
    (the test above); the default keeps the agents, which is why it vectorises as it is."""
    with pytest.raises(AssertionError, match="black_death"):
        _run_supersuit_episode(black_death=False, remove_arrived=True)


def test_arrived_agent_stays_until_the_episode_ends_by_default():
    scenario, state = _arrived_state("two_point_v0")
    env = two_point_v0.parallel_env(scenario=scenario, max_cycles=40)
    a0, a1 = env.possible_agents
    env.reset(options={"state": state})
    _, rewards, terms, truncs, infos = env.step(_zero_actions(env))
    assert infos[a0]["is_success"] and not terms[a0] and env.agents == [a0, a1]
    other = two_point_v0.parallel_env(scenario=scenario, max_cycles=40)
    other.reset(options={"state": state})
    other.step(_zero_actions(other))
    tol = env.centralised.config.success_tolerance
    for _ in range(38):  # its actions are ignored (the expert holds it), and it earns nothing
        _, rewards, terms, truncs, _ = env.step({a0: np.ones(2), a1: np.zeros(2)})
        other.step({a0: -np.ones(2), a1: np.zeros(2)})
        assert rewards[a0] == 0.0 and env.agents == [a0, a1]
        assert np.array_equal(env.centralised.state, other.centralised.state)
        assert env.centralised.unwrapped.task_output[env.centralised.unwrapped.output_columns.distance][0] < tol
    _, _, terms, truncs, _ = env.step(_zero_actions(env))  # max_cycles: the episode ends
    assert terms == {a0: True, a1: False} and truncs == {a0: False, a1: True}
    assert env.agents == []
