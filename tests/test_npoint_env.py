"""FindPathNPoint-v0 (findpath_env.envs.npoint on the one task kernel) and its native vector env: Gymnasium's
checks, N = 2 against FindPath2Point-v0 bit for bit, seeded determinism, vector rows against the
single env, the reward's telescoping, the expert and bad input."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import findpath_env  # noqa: F401  (registers the ids)
from agents.expert import LiapunovExpert
from findpath_env.envs.task import O
from findpath_env.systems.point_masses.npoint import decode_view, expert_actions, view_size
from findpath_env.scenario import load_scenario
from findpath_env.systems.point_masses.npoint import NPointSystem

ID = "FindPathNPoint-v0"


def _run(env, actions, seed):
    """Observations, rewards, ends and infos of one seeded run of ``actions``."""
    obs, info = env.reset(seed=seed)
    rows = [(obs, 0.0, False, False, info)]
    for a in actions:
        rows.append(env.step(a))
        if rows[-1][2] or rows[-1][3]:
            break
    return rows


def _same_info(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], dict):
            assert a[key] == b[key], key
        else:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("n", [2, 5, 8])
def test_gymnasium_check_env(n):
    env = gym.make(ID, num_objects=n)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (n * (6 * n - 2),)
    assert env.action_space.shape == (2 * n,)
    env.close()


def _two_point_twin(env_n, expert_in_the_loop: bool):
    """FindPath2Point-v0 on the scenario FindPathNPoint-v0 (N = 2) just drew: its targets and
    initial state, the distribution's step, horizon, bound and safety, the env's decision interval."""
    d = env_n.distribution
    p, s = env_n.params, env_n.state
    scenario = load_scenario("example1").replace(
        t_final=d.t_final, control_bound=[d.control_bound] * 4, frame_skip=env_n.frame_skip,
        safety={"object_radius": d.object_radius, "arena_radius": d.arena_radius},
        initial_state=s.tolist(), parameters={"p1": p[0:2].tolist(), "p2": p[2:4].tolist()})
    env_2 = gym.make("FindPath2Point-v0", scenario=scenario, expert_in_the_loop=expert_in_the_loop)
    env_2.reset(seed=0)
    assert np.array_equal(env_2.unwrapped.params, p)  # the same parameter vector, entry by entry
    return env_2


def _same_task_columns(env_2, env_n) -> None:
    """The N-point task output's distances and applied control are FindPath2Point-v0's
    distances and applied control, bit for bit."""
    c, c2 = env_n.unwrapped.output_columns, env_2.unwrapped.output_columns
    assert (c2.distance, c2.control) == (c.distance, c.control)  # one layout, one naming
    out_2, out_n = env_2.unwrapped.task_output, env_n.unwrapped.task_output
    assert np.array_equal(out_2[c2.distance], out_n[c.distance])
    assert np.array_equal(out_2[c2.control], out_n[c.control])


@pytest.mark.parametrize("expert_in_the_loop, scale, seed, frame_skip",
                         [(False, 1.5, 3, None), (True, 0.3, 8, None), (False, 1.5, 8, 10), (True, 0.3, 3, 10)])
def test_two_objects_are_findpath2point_bit_for_bit(expert_in_the_loop, scale, seed, frame_skip):
    """Same scenario, state and actions: the same states, rewards, ends, info and task output's
    distances and applied control, to the last bit (plain mode: random actions, a third of them
    clipped, which end the episode in a violation; expert in the loop: a random residual, which
    reaches the targets), at the N-point default decision interval and at the two-point tier's."""
    env_n = gym.make(ID, num_objects=2, expert_in_the_loop=expert_in_the_loop, frame_skip=frame_skip)
    assert env_n.unwrapped.frame_skip == (5 if frame_skip is None else frame_skip)
    env_n.reset(seed=seed)
    env_2 = _two_point_twin(env_n.unwrapped, expert_in_the_loop)
    _same_task_columns(env_2, env_n)
    rng = np.random.default_rng(seed)
    ends = None
    for _ in range(env_n.unwrapped.config.max_steps):
        a = (scale * rng.uniform(-1.0, 1.0, 4)).astype(np.float32)
        _, r2, term2, trunc2, i2 = env_2.step(a)
        _, rn, termn, truncn, i_n = env_n.step(a)
        assert np.array_equal(env_2.unwrapped.state, env_n.unwrapped.state)
        _same_task_columns(env_2, env_n)
        assert (r2, term2, trunc2) == (rn, termn, truncn)
        for key in ("is_success", "time", "violation", "liapunov", "liapunov_rate", "substeps"):
            assert i2[key] == i_n[key], key
        assert i2["clearance"] == i_n["clearance"]
        assert list(i2["arrival_time"].values()) == list(i_n["arrival_time"].values())
        if term2 or trunc2:
            ends = i2["violation"] or ("success" if i2["is_success"] else "truncated")
            break
    # random actions end in a violation; the expert with a small random residual gets there
    assert ends == "success" if expert_in_the_loop else ends in ("collision", "target", "out_of_bounds")


@pytest.mark.parametrize("expert_in_the_loop, residual_scale", [(False, 1.0), (True, 0.5)])
def test_applied_control_column_holds_the_control_at_the_steps_start(expert_in_the_loop,
                                                                     residual_scale):
    """N = 3, the vector env's rows: the ``control`` columns hold the clipped action (plain mode), or
    ``clip(expert(s) + residual_scale B clip(a), -B, B) / B`` at the state ``s`` before the step
    (expert in the loop), computed here from the NumPy maths; 0 after a reset."""
    n, rows = 3, 4
    vec = gym.make_vec(ID, num_envs=rows, num_objects=n, expert_in_the_loop=expert_in_the_loop,
                       residual_scale=residual_scale)
    vec.reset(seed=21)
    u = vec.unwrapped
    c, bound = u.template.output_columns, u.template.control_bound
    assert c.control.stop - c.control.start == 2 * n
    assert not u.task_output[:, c.control].any()
    rng = np.random.default_rng(4)
    clipped, resetting = 0, np.zeros(rows, dtype=bool)
    for _ in range(6):
        a = rng.uniform(-1.6, 1.6, (rows, 2 * n)).astype(np.float32)
        before, params = u.state, u.params
        _, _, term, trunc, _ = vec.step(a)
        out, stepped = u.task_output, ~resetting  # NEXT_STEP autoreset: ended rows reset now
        a_clipped = np.clip(a.astype(np.float64), -1.0, 1.0)
        if expert_in_the_loop:
            law = NPointSystem(n).expert_control(before, params)
            expected = np.clip(law + residual_scale * bound * a_clipped, -bound, bound) / bound
        else:
            expected = a_clipped
        clipped += np.count_nonzero(np.abs(expected[stepped]) == 1.0)
        np.testing.assert_allclose(out[stepped, c.control], expected[stepped],
                                   rtol=1e-12, atol=1e-12)
        assert not out[resetting, c.control].any()
        state = u.state
        np.testing.assert_allclose(  # and the distances beside it
            out[:, c.distance],
            np.hypot(state[:, 0::4] - u.params[:, 0:2 * n:2], state[:, 2::4] - u.params[:, 1:2 * n:2]),
            rtol=1e-14)
        resetting = term | trunc
    assert clipped > 0  # the clip is exercised
    vec.close()


@pytest.mark.parametrize("n", [3, 6])
def test_same_seed_same_trajectory_bit_for_bit(n):
    actions = np.random.default_rng(0).uniform(-1, 1, (60, 2 * n)).astype(np.float32) * 0.2
    runs = [_run(gym.make(ID, num_objects=n), actions, seed=11) for _ in range(2)]
    assert len(runs[0]) == len(runs[1]) > 10
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        _same_info(a[4], b[4])
    other = _run(gym.make(ID, num_objects=n), actions[:1], seed=12)
    assert not np.array_equal(other[0][0], runs[0][0][0])  # the seed matters


def test_vector_env_rows_equal_single_envs():
    """make_vec's rows are the single env seeded ``seed + i``, through an autoreset
    (NEXT_STEP: the step after an episode's end resets that row)."""
    n, rows, steps = 3, 3, 30
    overrides = {"t_final": 3.0}  # 10 decisions: every row truncates and resets within the run
    vec = gym.make_vec(ID, num_envs=rows, num_objects=n, scenario=overrides)
    assert type(vec.unwrapped).__name__ == "FindPathNPointVectorEnv"
    actions = np.random.default_rng(1).uniform(-1, 1, (steps, rows, 2 * n)).astype(np.float32) * 0.3
    obs, infos = vec.reset(seed=40)
    singles = [gym.make(ID, num_objects=n, scenario=overrides) for _ in range(rows)]
    single_obs = [e.reset(seed=40 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(single_obs))
    done = np.zeros(rows, dtype=bool)
    resets = 0
    for t in range(steps):
        obs, rewards, terms, truncs, infos = vec.step(actions[t])
        for i, env in enumerate(singles):
            if done[i]:
                o, info = env.reset()
                r, term, trunc = 0.0, False, False
                resets += 1
            else:
                o, r, term, trunc, info = env.step(actions[t, i])
            np.testing.assert_array_equal(obs[i], o)
            assert (rewards[i], terms[i], truncs[i]) == (r, term, trunc)
            np.testing.assert_array_equal(infos["distance"][i], info["distance"])
            assert infos["arrival_time"]["object_2"][i] == info["arrival_time"]["object_2"]
            assert infos["clearance"]["collision"][i] == info["clearance"]["collision"]
            assert infos["violation"][i] == info["violation"] and infos["_violation"][i]
        done = terms | truncs
    assert resets >= rows
    assert infos["distance"].shape == (rows, n)


@pytest.mark.parametrize("expert_in_the_loop", [False, True])
def test_shaping_telescopes_to_the_potential_difference(expert_in_the_loop):
    """Sum of the shaping terms over an episode = Phi(s_T) - Phi(s_0), Phi = -log(1 + L)
    (the default gamma = 1, liapunov_scale = 1), whichever way it ends."""
    n = 3
    env = gym.make(ID, num_objects=n, expert_in_the_loop=expert_in_the_loop)
    obs, info = env.reset(seed=5)
    phi0 = -math.log1p(info["liapunov"])
    rng = np.random.default_rng(2)
    total, steps = 0.0, 0
    while True:
        a = rng.uniform(-1, 1, 2 * n).astype(np.float32) * (0.2 if expert_in_the_loop else 1.0)
        obs, r, term, trunc, info = env.step(a)
        total += env.unwrapped.task_output[O.shaping]
        steps += 1
        if term or trunc:
            break
    if info["violation"]:
        floor = -math.log1p(env.unwrapped.config.reward.liapunov_cap)
        assert total == pytest.approx(floor - phi0, rel=1e-12, abs=1e-9)
    else:
        assert total == pytest.approx(-math.log1p(info["liapunov"]) - phi0, rel=1e-12, abs=1e-9)
    assert steps > 3 and total != 0.0


def _returns(env, policy, episodes: int = 20) -> tuple[float, float]:
    """Mean return and success rate of ``policy(obs, rng)`` over seeded episodes."""
    rng = np.random.default_rng(0)
    returns, successes = [], 0
    for ep in range(episodes):
        obs, _ = env.reset(seed=1000 + ep)
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, info = env.step(policy(obs, rng))
            total += r
            done = term or trunc
        returns.append(total)
        successes += info["is_success"]
    return float(np.mean(returns)), successes / episodes


def test_expert_out_earns_zero_and_random_actions_at_three_objects():
    n = 3
    env = gym.make(ID, num_objects=n)
    expert = LiapunovExpert(env)
    expert_return, expert_success = _returns(env, lambda o, rng: expert.predict(o)[0])
    zero_return, zero_success = _returns(env, lambda o, rng: np.zeros(2 * n, dtype=np.float32))
    random_return, _ = _returns(env, lambda o, rng: rng.uniform(-1, 1, 2 * n).astype(np.float32))
    assert expert_return > zero_return + 5.0 and expert_return > random_return + 5.0
    assert expert_success >= 0.7 and zero_success == 0.0
    # in the loop the expert's policy is the zero residual: the paper's closed loop
    closed = gym.make(ID, num_objects=n, expert_in_the_loop=True)
    residual = LiapunovExpert(closed)
    assert not residual.predict(np.zeros((2, closed.observation_space.shape[0])))[0].any()
    _, closed_success = _returns(closed, lambda o, rng: residual.predict(o)[0])
    assert closed_success >= 0.7


def test_expert_decodes_every_view_and_works_on_the_vector_env():
    n = 4
    env = gym.make(ID, num_objects=n).unwrapped
    obs, _ = env.reset(seed=2)
    size = view_size(n)
    state, params = env.state, env.params
    for k in range(n):  # each view determines the scene (up to a translation), objects from k
        s, p = decode_view(obs[k * size:(k + 1) * size].astype(np.float64), env.base_params)
        order = [(k + m) % n for m in range(n)]
        xy = np.stack([state[0::4], state[2::4]], -1)[order] - np.array([state[4 * k], state[4 * k + 2]])
        np.testing.assert_allclose(np.stack([s[0::4], s[2::4]], -1), xy, atol=1e-4)
        np.testing.assert_allclose(s[1::2], state[1::2].reshape(n, 2)[order].ravel(), atol=1e-4)
        targets = params[:2 * n].reshape(n, 2)[order] - np.array([state[4 * k], state[4 * k + 2]])
        np.testing.assert_allclose(p[:2 * n].reshape(n, 2), targets, atol=1e-4)
    u = NPointSystem(n).expert_control(state, params) / env.control_bound
    np.testing.assert_allclose(expert_actions(obs, env.base_params, env.control_bound),
                               np.clip(u, -1, 1), atol=1e-4)
    vec = gym.make_vec(ID, num_envs=3, num_objects=n)
    obs, _ = vec.reset(seed=0)
    actions, _ = LiapunovExpert(vec).predict(obs)
    assert actions.shape == (3, 2 * n) and np.abs(actions).max() > 0


def test_render_draws_every_object():
    env = gym.make(ID, num_objects=5, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (480, 480, 3) and frame.std() > 0


@pytest.mark.parametrize("bad", [1, 9, 2.5, "3", True])
def test_num_objects_outside_two_to_eight_is_a_value_error(bad):
    with pytest.raises(ValueError, match=r"num_objects must be an integer in 2\.\.8"):
        gym.make(ID, num_objects=bad)
    with pytest.raises(ValueError, match=r"num_objects must be an integer in 2\.\.8"):
        gym.make_vec(ID, num_envs=2, num_objects=bad)


def test_bad_states_actions_and_keywords_are_clear_errors():
    env = gym.make(ID, num_objects=3)
    env.reset(seed=0)
    good = env.unwrapped.state
    with pytest.raises(ValueError, match=r"must have 12 components for num_objects=3.*\(8,\)"):
        env.reset(seed=0, options={"state": np.zeros(8)})
    with pytest.raises(ValueError, match="must be finite"):
        env.reset(seed=0, options={"state": np.where(np.arange(12) == 3, np.nan, good)})
    clash = good.copy()
    clash[4], clash[6] = clash[0] + 0.1, clash[2]  # object 1 on top of object 0
    with pytest.raises(ValueError, match="outside the domain: O_1_2"):
        env.reset(seed=0, options={"state": clash})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"targets": 1})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(6,\), got \(4,\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.full(6, np.inf))
    vec = gym.make_vec(ID, num_envs=2, num_objects=3)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 6\)"):
        vec.step(np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"options\['state'\] must have shape \(12,\) or \(2, 12\)"):
        vec.reset(seed=0, options={"state": np.zeros(8)})
    with pytest.raises(TypeError, match="num_objects"):
        gym.make(ID, num_objects=3, n_agents=3)
    with pytest.raises(ValueError, match="target_radius must be"):
        gym.make(ID, num_objects=3, scenario={"target_radius": [6.0, 6.0]})
