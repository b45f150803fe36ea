"""The native vector envs against N single envs (SyncVectorEnv) and their autoreset."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode

import findpath_env  # noqa: F401
from findpath_env.envs.vector import FindPath2PointVectorEnv
from findpath_env.geometry import clearances
from findpath_env.random_scenarios import load_random_scenario
from findpath_env.systems import get_system

IDS = ["FindPath2Point-v0", "FindPath2Arm-v0"]


def test_make_vec_uses_native_vector_env():
    env = gym.make_vec("FindPath2Point-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(env, FindPath2PointVectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=0)
    assert obs.shape == (3, 14) and obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert set(info) >= {"is_success", "time", "arrival_time", "clearance", "violation",
                         "liapunov", "liapunov_rate"}


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("loop", [False, True])
def test_vector_equals_single_envs_bit_for_bit(env_id, loop):
    """Same seeds and actions: obs, rewards, flags and info identical, through autoresets
    (a short time limit forces truncations; full-thrust actions force violations)."""
    random = load_random_scenario("point" if "Point" in env_id else "arm")
    short = dataclasses.replace(random, base=random.base.replace(t_final=100 * random.base.dt))
    kw = dict(num_envs=3, scenario=short, expert_in_the_loop=loop, residual_scale=0.3)
    native = gym.make_vec(env_id, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(env_id, vectorization_mode="sync", **kw)
    a, b = native.reset(seed=11), sync.reset(seed=11)
    assert data_equivalence(a, b, exact=True)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(400):
        actions = rng.choice([-1.0, 0.0, 1.0], (3, 4)).astype(np.float32)
        a, b = native.step(actions), sync.step(actions)
        assert data_equivalence(a, b, exact=True)
        ended += int(a[2].sum() + a[3].sum())
    assert ended > 0  # autoreset was exercised


def test_autoreset_next_step_semantics():
    env = gym.make_vec("FindPath2Point-v0", num_envs=2)
    env.reset(seed=0)
    push = np.array([[0, 1, 0, -1], [0, 0, 0, 0]], dtype=np.float32)
    env.unwrapped.reset(seed=0, options={"state": [[0, 0, 10, 40, 0, 0, 17, -40],
                                                      [-25, 1, 0, 5, 25, 1, 0, 5]]})
    for _ in range(5):
        obs, rew, term, trunc, info = env.step(push)
        if term[0]:
            break
    assert term[0] and info["violation"][0] == "collision"
    obs, rew, term, trunc, info = env.step(push)  # row 0 is reset, not stepped
    assert rew[0] == 0.0 and not term[0] and not trunc[0] and info["time"][0] == 0.0
    assert info["time"][1] > 0.0


def test_vector_bad_input():
    env = gym.make_vec("FindPath2Arm-v0", num_envs=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        env.step(np.zeros((3, 4), dtype=np.float32))
    with pytest.raises(ValueError, match=r"actions must be finite; rows \[1\]"):
        env.step(np.array([[0, 0, 0, 0], [0, np.inf, 0, 0]], dtype=np.float32))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=[1, 2, 3])


def test_random_samples_are_admissible_and_rowwise_reproducible():
    random = load_random_scenario("arm")
    params, states = random.sample(np.random.default_rng(5), 200)
    assert random.admissible(states, params).all()
    assert params[:, :4].std(axis=0).min() > 0  # the targets really vary
    rngs = [np.random.default_rng(k) for k in range(4)]
    each = random.sample_each(rngs)
    for k in range(4):
        p, s = random.sample(np.random.default_rng(k), 1)
        assert np.array_equal(each[0][k], p[0]) and np.array_equal(each[1][k], s[0])


@pytest.mark.parametrize("system", ["point", "arm"])
def test_admissibility_kernel_equals_the_numpy_maths(system):
    """The compiled admissibility test (used by every reset) against the same conditions written
    with the NumPy interfaces of the systems and the geometry, on candidates that are often
    inadmissible (states pushed out of the sampling box, targets moved onto each other)."""
    random = load_random_scenario(system)
    rng = np.random.default_rng(11)
    params, states = random._candidates(rng.random((4000, random.param_low.size + 8)))
    states = states + rng.normal(0.0, 1.0, states.shape) * (random.state_high - random.state_low + 0.1)
    params[::7, 2:4] = params[::7, 0:2] + rng.normal(0.0, 0.5, (len(params[::7]), 2))
    sys_ = get_system(system)
    key = sys_.spec.safety_key
    P = sys_.spec.P
    expected = (np.all(sys_.barriers(states, params) > 0, axis=-1)
                & np.all(clearances(system, states, params, random.base.safety[key]) > 0, axis=-1)
                & (np.hypot(params[:, P.p1c1] - params[:, P.p2c1], params[:, P.p1c2] - params[:, P.p2c2])
                   - params[:, P.rp1] - params[:, P.rp2] > 0))
    if system == "arm":  # each target within its own arm's reach
        for target, base in (((P.p1c1, P.p1c2), (P.b1c1, P.b1c2)), ((P.p2c1, P.p2c2), (P.b2c1, P.b2c2))):
            reach = np.hypot(params[:, target[0]] - params[:, base[0]],
                             params[:, target[1]] - params[:, base[1]])
            expected &= (reach > params[:, P.min_extension]) & (reach < params[:, P.max_extension])
    got = random.admissible(states, params)
    assert 0.05 < expected.mean() < 0.95  # both outcomes are exercised
    assert np.array_equal(got, expected)


def test_returned_arrays_are_not_overwritten_by_later_steps():
    """Observations, rewards and info arrays are views of per-step buffers: a later step or reset
    must not change what an earlier call returned."""
    env = gym.make_vec("FindPath2Point-v0", num_envs=6, vectorization_mode="vector_entry_point")
    obs0, info0 = env.reset(seed=3)
    kept = [(obs0, obs0.copy()), (info0["time"], info0["time"].copy())]
    a = np.ones((6, 4), dtype=np.float32)
    for _ in range(3):
        obs, rew, term, trunc, info = env.step(a)
        kept += [(obs, obs.copy()), (rew, rew.copy()), (info["liapunov"], info["liapunov"].copy()),
                 (info["clearance"]["collision"], info["clearance"]["collision"].copy())]
    env.reset(seed=4, options={"reset_mask": np.array([True, False] * 3)})
    env.step(-a)
    assert all(np.array_equal(x, y) for x, y in kept)


def test_reset_mask_restarts_only_the_masked_rows():
    env = gym.make_vec("FindPath2Point-v0", num_envs=3, vectorization_mode="vector_entry_point")
    env.reset(seed=7)
    for _ in range(5):
        env.step(np.zeros((3, 4), dtype=np.float32))
    before = env.unwrapped.state
    obs, info = env.reset(options={"reset_mask": np.array([False, True, False])})
    after = env.unwrapped.state
    np.testing.assert_array_equal(after[[0, 2]], before[[0, 2]])
    assert not np.array_equal(after[1], before[1])
    assert info["time"][1] == 0.0 and info["time"][0] > 0.0
    with pytest.raises(ValueError, match=r"reset_mask.*bool array of shape \(3,\)"):
        env.reset(options={"reset_mask": [1, 0, 0]})


@pytest.mark.parametrize("env_id", ["FindPath2Point-v0", "FindPath2Arm-v0"])
def test_serial_and_parallel_batch_kernels_agree_bit_for_bit(env_id):
    """The vector env steps with the serial kernel on one numba thread and the parallel one
    otherwise: the same rows, the same numbers."""
    import numba

    results = []
    threads = numba.get_num_threads()
    for n_threads in (1, max(threads, 2)):
        numba.set_num_threads(min(n_threads, numba.config.NUMBA_NUM_THREADS))
        try:
            venv = gym.make_vec(env_id, num_envs=16, vectorization_mode="vector_entry_point")
            obs, _ = venv.reset(seed=3)
            rng = np.random.default_rng(0)
            trace = [obs.copy()]
            for _ in range(30):
                obs, reward, *_ = venv.step(rng.uniform(-1, 1, (16, 4)))
                trace += [obs.copy(), reward.copy()]
            results.append(trace)
        finally:
            numba.set_num_threads(threads)
    assert all(np.array_equal(a, b) for a, b in zip(*results))


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("loop", [False, True])
def test_task_output_carries_the_applied_control_and_the_target_distances(env_id, loop):
    """the task output's ``control`` columns hold the control the first RK4 stage of the decision applied, in
    action units (the held action in plain mode, the expert plus the scaled residual, clipped, in
    the loop); its ``distance`` columns each object's distance to its target after the step."""
    from findpath_env.integrate import rk4_step_numpy

    venv = gym.make_vec(env_id, num_envs=4, expert_in_the_loop=loop, residual_scale=0.3)
    u = venv.unwrapped
    system, scale = u.system, (0.3 if loop else 1.0)
    c = u.template.output_columns
    bound = np.asarray(u.control_bound, dtype=np.float64)
    venv.reset(seed=3)
    assert np.all(u.task_output[:, c.control] == 0.0)  # nothing applied at a reset
    with pytest.raises(ValueError):
        u.task_output[0, 0] = 1.0  # a read-only view
    rng = np.random.default_rng(1)
    stepped = np.ones(4, dtype=bool)  # rows not reset by this step (NEXT_STEP autoreset)
    for _ in range(5):
        states, params = u.state, u.params
        actions = rng.uniform(-1.5, 1.5, (4, 4)).astype(np.float32)  # some beyond the bound
        _, _, term, trunc, _ = venv.step(actions)
        held = np.clip(actions.astype(np.float64), -1.0, 1.0) * scale * bound
        # the NumPy reference of the RK4 kernels (bit for bit: tests/test_core.py)
        _, first_stage = rk4_step_numpy(system, states, params, held, 1.0 if loop else 0.0,
                                        -bound, bound, u.scenario.dt)
        control = u.task_output[:, c.control]
        assert np.all(control[~stepped] == 0.0)
        control, first_stage, actions = control[stepped], first_stage[stepped], actions[stepped]
        held, states, params = held[stepped], states[stepped], params[stepped]
        if loop:
            assert np.array_equal(control, first_stage / bound)
            expert = np.clip(system.expert_control(states, params) / bound + held / bound, -1, 1)
            assert np.allclose(control, expert, rtol=1e-12, atol=1e-15)
        else:
            assert np.array_equal(control, np.clip(actions, -1.0, 1.0))
        now = u.params
        pos = system.gripper(u.state, now)
        distance = np.hypot(pos[:, [0, 2]] - now[:, [0, 2]], pos[:, [1, 3]] - now[:, [1, 3]])
        assert np.allclose(u.task_output[:, c.distance], distance, rtol=1e-12, atol=0)
        stepped = ~(term | trunc)
