"""The shared checks every registered system gets by being registered, as VMAS parametrises its
tests over its scenario folder: the systems are discovered (``findpath_env.systems.SPECS``, one
folder per family), and each is checked through the same public surfaces — its env id, its
PettingZoo module, its array interface (``env.unwrapped.system``) and the one RK4 over its
``KernelMaths``. A new system folder with an env id gets all of these without a line here: the
minimal one in ``tests/kinematic_points`` (registered by ``conftest.py``) is checked like the
paper's systems."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import findpath_env  # noqa: F401  (registers the ids)
import findpath_env.pettingzoo as pz
from findpath_env.integrate import Stepper, rk4_step_numpy
from findpath_env.systems import SPECS

SYSTEMS = list(SPECS.values())
IDS = [s.name for s in SYSTEMS]
#: env options that make a family's env concrete (a family of variable size needs its count)
FAMILY_KWARGS = {True: {"num_objects": 3}, False: {}}


def make(spec, **kwargs) -> gym.Env:
    return gym.make(spec.env_id, **FAMILY_KWARGS[spec.variable_objects], **kwargs)


def samples(spec, k: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray, object]:
    """``k`` admissible initial states ``(k, S)`` with their parameters ``(k, P)`` from the
    system's own default distribution (env resets), and its array interface."""
    env = make(spec).unwrapped
    states, params = [], []
    for i in range(k):
        env.reset(seed=seed + i)
        states.append(env.state)
        params.append(env.params)
    return np.array(states), np.array(params), env.system


def unsaturated(system, params: np.ndarray) -> np.ndarray:
    """The parameters with any acceleration limit lifted: Theorem 2's decrease holds without the
    saturation (the arms' ``accel_limit``; ``inf`` switches it off)."""
    params = params.copy()
    if "accel_limit" in system.param_names:
        params[..., system.param_names.index("accel_limit")] = np.inf
    return params


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
def test_the_env_passes_gymnasiums_checker(spec):
    env = make(spec)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.contains(env.reset(seed=0)[0])


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
def test_the_pettingzoo_env_passes_the_api_test(spec):
    module = pz.module_of(spec.name)  # the system's own module, or the one built from its spec
    env = module.parallel_env(**FAMILY_KWARGS[spec.variable_objects])
    assert env.single_env_class is type(make(spec).unwrapped)  # it steps the id's env class
    assert env.possible_agents == [f"{spec.agent_prefix}_{k}" for k in range(len(env.possible_agents))]
    parallel_api_test(env, num_cycles=60)


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
def test_same_seed_same_trajectory_bit_for_bit(spec):
    def run(seed):
        env, rng = make(spec, expert_in_the_loop=True), np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        trace = [obs]
        for _ in range(40):
            obs, reward, term, trunc, _ = env.step(rng.uniform(-0.2, 0.2, env.action_space.shape))
            trace += [obs, np.array([reward])]
            if term or trunc:
                trace.append(env.reset()[0])
        return np.concatenate([np.ravel(x).astype(np.float64) for x in trace])

    first = run(5)
    assert np.array_equal(run(5), first)
    assert not np.array_equal(run(6), first)


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
def test_gradient_matches_central_differences(spec):
    states, params, system = samples(spec)
    grad = system.gradient(states, params)
    h = 1e-6
    for j in range(states.shape[1]):
        step = np.zeros(states.shape[1])
        step[j] = h
        fd = (system.liapunov(states + step, params) - system.liapunov(states - step, params)) / (2 * h)
        np.testing.assert_allclose(grad[:, j], fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
def test_liapunov_does_not_increase_along_the_unsaturated_closed_loop(spec):
    states, params, system = samples(spec, k=3)
    stepper = Stepper(system)
    for s0, p in zip(states, unsaturated(system, params)):
        traj, controls = stepper.simulate(s0, p, 0.01, 400)
        rate = system.liapunov_rate(traj[:-1], controls, p)
        L = system.liapunov(traj, p)
        assert np.all(np.isfinite(L))
        assert np.all(rate <= 1e-9 * (1 + np.abs(L[:-1])))
        assert np.all(np.diff(L) <= 1e-9 * (1 + L[:-1]))  # RK4 follows the flow closely
        assert L[-1] < L[0]


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
@pytest.mark.parametrize("weight, steer", [(0.0, False), (1.0, False), (1.0, True)],
                         ids=["held", "closed-loop", "steered"])
def test_the_compiled_rk4_is_the_numpy_reference_bit_for_bit(spec, weight, steer):
    states, params, system = samples(spec)
    rng = np.random.default_rng(1)
    held = rng.uniform(-1, 1, (len(states), len(system.control_names)))
    bound = np.full(len(system.control_names), 5.0)
    new, u = Stepper(system).step(states, params, held, weight, -bound, bound, 0.01, steer)
    ref, ref_u = rk4_step_numpy(system, states, params, held, weight, -bound, bound, 0.01, steer)
    assert np.array_equal(new, ref) and np.array_equal(u, ref_u)


@pytest.mark.parametrize("spec", SYSTEMS, ids=IDS)
def test_bad_input_is_one_clear_error(spec):
    env = make(spec)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ValueError, match=r"action must have shape"):
        env.step(np.zeros(n + 1))
    with pytest.raises(ValueError, match=r"finite"):
        env.step(np.full(n, np.nan))
    with pytest.raises(ValueError, match=r"state"):
        env.reset(options={"state": np.zeros(env.unwrapped.state.size + 1)})
    with pytest.raises(ValueError, match=r"reset option"):
        env.reset(options={"stat": None})
