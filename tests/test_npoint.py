"""N point masses (findpath_env.systems.point_masses.npoint, integrate_npoint on the one RK4): gradient, Liapunov decrease,
N = 2 against the two-point system bit for bit, compiled kernels against NumPy, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import admissible_states, finite_difference_gradient

from findpath_env import integrate
from findpath_env.integrate import get_stepper
from findpath_env.integrate_npoint import rk4_closed_loop, rollouts, simulate
from findpath_env.integrate_npoint import SUCCESS as OUT_SUCCESS
from findpath_env.integrate_npoint import O_HOME, O_OUTCOME, O_TIME
from findpath_env.scenario import load_scenario
from findpath_env.systems import POINT
from findpath_env.systems.point_masses.npoint import (
    NPointSystem, beta_index, check_num_objects, damping_index, n_params, param_blocks,
)

NS = range(2, 9)


def _random_params(n: int, rng: np.random.Generator) -> np.ndarray:
    """One parameter vector: targets on a ring, every radius, beta and damping drawn."""
    p = np.empty(n_params(n))
    angle = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.2, 0.2, n)
    ring = 10.0 + 3.0 * n
    blocks = param_blocks(n)
    p[blocks.targets] = np.stack([ring * np.cos(angle), ring * np.sin(angle)], axis=1).ravel()
    radii = rng.uniform(2.0, 4.0, 2 * n)
    p[blocks.target_radii], p[blocks.avoidance_radii] = radii[:n], radii[n:]
    for i in range(n):
        for j in range(n):
            if j != i:
                p[beta_index(n, i, j):beta_index(n, i, j) + 2] = rng.uniform(1.0, 5.0, 2)
        p[damping_index(n, i):damping_index(n, i) + 2] = rng.uniform(1.0, 5.0, 2)
    return p


@pytest.mark.parametrize("n", NS)
def test_gradient_matches_central_differences(n):
    rng = np.random.default_rng(n)
    system = NPointSystem(n)
    params = _random_params(n, rng)
    states = admissible_states(system, params, 30, rng)
    grad = system.gradient(states, params)
    scale = np.maximum(np.linalg.norm(grad, axis=-1), 1.0)
    rel = np.abs(finite_difference_gradient(system, states, params) - grad) / scale[:, None]
    assert rel.max() < 1e-6, (np.unravel_index(rel.argmax(), rel.shape), rel.max())


@pytest.mark.parametrize("n", NS)
def test_liapunov_decreases_along_closed_loop_at_minus_damping(n):
    rng = np.random.default_rng(100 + n)
    system = NPointSystem(n)
    params = _random_params(n, rng)
    start = admissible_states(system, params, 1, rng, margin=5.0)[0]
    traj = simulate(n, start, params, h=0.005, n_steps=400)
    assert np.all(np.isfinite(traj))
    controls = system.expert_control(traj, params)
    rate = system.liapunov_rate(traj, controls, params)
    damping = np.array([params[damping_index(n, i) + c] for i in range(n) for c in (0, 1)])
    expected = -np.sum(damping * traj[:, 1::2] ** 2, axis=-1)
    # grad L . f cancels products of size |grad L| |f|: compare relative to those
    size = np.sum(np.abs(system.gradient(traj, params) * system.dynamics(traj, controls)), axis=-1)
    np.testing.assert_array_less(np.abs(rate - expected), 1e-10 * np.maximum(size, 1.0))
    assert expected.min() < -1e-3  # the trajectory moves: the check is not about a state at rest
    L = system.liapunov(traj, params)
    assert np.all(np.diff(L) <= 1e-9 * L[0]), np.diff(L).max()
    assert L[-1] < L[0]


def test_two_objects_equal_the_two_point_system_bit_for_bit():
    scenario = load_scenario("example1")
    rng = np.random.default_rng(7)
    system = NPointSystem(2)
    params = np.tile(scenario.params, (500, 1))
    params[:, :4] += rng.uniform(-3.0, 3.0, (500, 4))  # random targets, same radii
    params[:, 8:] *= rng.uniform(0.5, 2.0, (500, 8))   # random beta and damping
    states = np.concatenate([admissible_states(system, params[k], 1, rng) for k in range(500)])
    for name in ("liapunov", "gradient", "expert_control", "barriers", "margins", "target_distance"):
        np.testing.assert_array_equal(getattr(system, name)(states, params),
                                      getattr(POINT, name)(states, params), err_msg=name)


@pytest.mark.parametrize("bound", [np.inf, 15.0])
def test_two_object_closed_loop_equals_the_two_point_stepper_bit_for_bit(bound):
    scenario = load_scenario("example1")
    ref, _ = get_stepper("point").simulate(scenario.initial_state, scenario.params, scenario.dt,
                                           scenario.n_steps, lo=np.full(4, -bound),
                                           hi=np.full(4, bound))
    traj = simulate(2, scenario.initial_state, scenario.params, scenario.dt, scenario.n_steps,
                    bound=bound)
    np.testing.assert_array_equal(traj, ref)


@pytest.mark.parametrize("n", [3, 8])
def test_compiled_rk4_equals_the_numpy_run_of_the_same_source(n):
    rng = np.random.default_rng(n)
    system = NPointSystem(n)
    params = _random_params(n, rng)
    states = admissible_states(system, params, 50, rng)
    lo, hi = np.full(2 * n, -15.0), np.full(2 * n, 15.0)
    compiled = np.stack([simulate(n, s, params, 0.03, 1, bound=15.0)[1] for s in states])
    s = states.T  # components first: the NumPy form of the same functions
    out = np.empty_like(s)
    rk4_closed_loop(s, params[:, None], lo[:, None], hi[:, None], 0.03,
                    np.empty((integrate.WORK_ROWS + 2,) + s.shape), out)
    np.testing.assert_array_equal(compiled, out.T)


def test_rollout_of_example1_arrives_at_the_papers_time():
    scenario = load_scenario("example1")
    out = rollouts(2, np.array(scenario.initial_state)[None], scenario.params[None],
                   h=scenario.dt, n_steps=scenario.n_steps, frame_skip=10, bound=150.0,
                   radius=0.5, arena_radius=45.0, success_tolerance=1.4, success_speed=1.0,
                   trap_speed=0.05, trap_duration=3.0)
    assert out[0, O_OUTCOME] == OUT_SUCCESS
    assert 24.5 < out[0, O_TIME] < 24.7  # both within 1.4 of their centres: the paper's 24.6
    assert out[0, O_HOME] == 2


@pytest.mark.parametrize("bad", [1, 9, 0, -3, 2.0, 4.5, "3", True, None])
def test_num_objects_outside_the_range_is_a_value_error(bad):
    with pytest.raises(ValueError, match=r"num_objects must be an integer in 2\.\.8"):
        check_num_objects(bad)
    with pytest.raises(ValueError, match=r"2\.\.8"):
        NPointSystem(bad)


def test_wrong_sized_state_is_a_clear_error():
    system = NPointSystem(3)
    params = _random_params(3, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"states must have shape \(\.\.\., 12\) for num_objects=3"):
        system.gradient(np.zeros((5, 8)), params)
    with pytest.raises(ValueError, match=r"params must have shape \(\.\.\., 30\)"):
        system.liapunov(np.zeros(12), params[:-1])
    with pytest.raises(ValueError, match=r"state must have shape \(12,\) for num_objects=3, got \(8,\)"):
        simulate(3, np.zeros(8), params, 0.01, 3)
    with pytest.raises(ValueError, match=r"states must have shape \(4, 12\)"):
        rollouts(3, np.zeros((4, 16)), np.tile(params, (4, 1)), h=0.01, n_steps=3, frame_skip=1,
                 bound=1.0, radius=0.5, arena_radius=10.0, success_tolerance=1.0,
                 success_speed=1.0, trap_speed=0.05, trap_duration=3.0)


def _three_object_case():
    """Example 1's radii, beta and damping for three objects, targets on a ring of 12."""
    rng = np.random.default_rng(0)
    params = _random_params(3, rng)
    angle = 2 * np.pi * np.arange(3) / 3
    blocks = param_blocks(3)
    params[blocks.targets] = np.stack([12 * np.cos(angle), 12 * np.sin(angle)], axis=1).ravel()
    params[blocks.target_radii] = params[blocks.avoidance_radii] = 3.0
    return params


def _rollout(states, params, bound, n_steps=400):
    return rollouts(3, states, params, h=0.03, n_steps=n_steps, frame_skip=10, bound=bound,
                    radius=0.5, arena_radius=40.0, success_tolerance=1.4, success_speed=1.0,
                    trap_speed=0.05, trap_duration=3.0)


def test_rollout_outcomes_violation_trap_and_timeout():
    from findpath_env.integrate_npoint import O_VIOLATION, TIMEOUT, TRAP, VIOLATION, VIOLATIONS

    params = _three_object_case()
    at_rest = np.zeros(12)
    at_rest[[0, 2]], at_rest[[4, 6]], at_rest[[8, 10]] = (-20.0, 0.0), (20.0, 10.0), (0.0, -25.0)
    # colliding: objects 0 and 1 rush at each other, the bound too small to brake
    collide = at_rest.copy()
    collide[[0, 2, 4, 6]] = -5.0, 30.0, 5.0, 30.0
    collide[[1, 5]] = 20.0, -20.0
    # leaving: object 2 flies out of the arena
    leave = at_rest.copy()
    leave[11] = -20.0
    # drifting: every object moves at 0.2 (faster than the trap speed 0.05) and never arrives
    creep = at_rest.copy()
    creep[[1, 5, 9]] = 0.2, -0.2, 0.2
    out = _rollout(np.stack([at_rest, collide, leave, creep]), np.tile(params, (4, 1)), bound=1e-6)
    names = [VIOLATIONS[int(c)] if c >= 0 else "" for c in out[:, O_VIOLATION]]
    assert out[0, O_OUTCOME] == TRAP and names[0] == ""  # at rest, away from the targets
    assert out[1, O_OUTCOME] == VIOLATION and names[1] == "collision"
    assert out[2, O_OUTCOME] == VIOLATION and names[2] == "out_of_bounds"
    assert out[3, O_OUTCOME] == TIMEOUT and out[3, O_TIME] == pytest.approx(400 * 0.03)
    assert out[0, O_TIME] == pytest.approx(400 * 0.03)  # a trap runs to the end, as in metrics
    # the same states under the real law's bound: nobody collides or leaves
    free = _rollout(np.stack([at_rest]), params[None], bound=15.0, n_steps=1333)
    assert free[0, O_VIOLATION] == -1


def test_the_kernels_cache_keys_carry_the_maths_stamp():
    """As tests/test_kernel_cache.py for the two-object kernels: an edit of systems/point_masses/npoint.py
    must not keep running the old compiled maths from numba's on-disk cache."""
    from numba.core.serialize import dumps

    from findpath_env import integrate_npoint
    from findpath_env._numba import MATHS_STAMP

    for kernel in [k for _, *pair in integrate_npoint._KERNELS.values() for k in pair]:
        assert kernel._cache.__class__.__name__ == "FunctionCache"
        cells = tuple(c.cell_contents for c in kernel.py_func.__closure__ or ())
        assert MATHS_STAMP.encode() in dumps(cells)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_param_blocks_follow_the_names(n):
    """The named blocks and positions are the parameter vector's layout (param_names)."""
    from findpath_env.systems.point_masses.npoint import avoidance_radius_index, param_names, target_radius_index

    names, blocks = param_names(n), param_blocks(n)
    assert names[blocks.targets] == tuple(f"p{i + 1}c{k + 1}" for i in range(n) for k in range(2))
    assert names[blocks.target_radii] == tuple(f"rp{i + 1}" for i in range(n))
    assert names[blocks.avoidance_radii] == tuple(f"rap{i + 1}" for i in range(n))
    assert names[blocks.betas] == tuple(f"b{kind}_{i + 1}_{j + 1}" for i in range(n)
                                        for j in range(n) if j != i for kind in ("T", "O"))
    assert names[blocks.damping] == tuple(f"a{i + 1}{c}" for i in range(n) for c in ("x", "y"))
    assert blocks.damping.stop == n_params(n)
    for j in range(n):
        assert names[target_radius_index(n, j)] == f"rp{j + 1}"
        assert names[avoidance_radius_index(n, j)] == f"rap{j + 1}"
