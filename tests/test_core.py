"""The maths of both systems: gradient, Liapunov decrease, the paper's arrival times, and the
compiled kernels against the NumPy reference."""

from __future__ import annotations

import numpy as np
import pytest

from findpath_env.integrate import get_stepper, rk4_step_numpy
from findpath_env.scenario import PAPER_EXAMPLES, arrived, load_scenario
from findpath_env.systems import get_system, spec

EXAMPLES = {name: load_scenario(name) for name in PAPER_EXAMPLES}


def _trajectory(scenario):
    return get_stepper(scenario.system).simulate(
        scenario.initial_state, scenario.params, scenario.dt, scenario.n_steps)


def _admissible_samples(scenario, n, rng, params=None):
    """Random admissible states around the example's closed-loop trajectory."""
    params = scenario.params if params is None else params
    system = get_system(scenario.system)
    states, _ = _trajectory(scenario)
    scale = np.abs(states).max(axis=0) * 0.05 + 1e-3
    picked = states[rng.integers(0, len(states), size=8 * n)]
    candidates = picked + rng.normal(size=picked.shape) * scale
    ok = np.all(system.barriers(candidates, params) > 1e-3, axis=-1)
    assert ok.sum() >= n, "could not sample enough admissible states"
    return candidates[ok][:n]


def _with_link_centre(scenario, centre):
    if scenario.system != "arm":
        return scenario
    return scenario.replace(parameters={"link_centre": centre})


CASES = [(name, centre) for name in PAPER_EXAMPLES
         for centre in (("paper", "link") if EXAMPLES[name].system == "arm" else ("paper",))]


@pytest.mark.parametrize("name,centre", CASES)
def test_gradient_matches_central_differences(name, centre):
    scenario = _with_link_centre(EXAMPLES[name], centre)
    system = get_system(scenario.system)
    rng = np.random.default_rng(0)
    states = _admissible_samples(scenario, 40, rng, scenario.params)
    grad = system.gradient(states, scenario.params)
    L = lambda s: system.liapunov(s, scenario.params)  # noqa: E731
    for j in range(8):
        h = 1e-5 * np.maximum(1.0, np.abs(states[:, j]))
        shifted = []
        for k in (2, 1, -1, -2):
            s = states.copy()
            s[:, j] += k * h
            shifted.append(L(s))
        # fourth-order central difference: states near an antitarget have large third derivatives
        fd = (-shifted[0] + 8 * shifted[1] - 8 * shifted[2] + shifted[3]) / (12 * h)
        scale = np.maximum(np.linalg.norm(grad, axis=-1), 1.0)
        rel = np.abs(fd - grad[:, j]) / scale
        assert rel.max() < 1e-6, (j, rel.max())


@pytest.mark.parametrize("name,centre", CASES)
def test_liapunov_rate_without_saturation_is_minus_damping(name, centre):
    scenario = _with_link_centre(EXAMPLES[name], centre)
    if scenario.system == "arm":
        scenario = scenario.replace(parameters={"saturation": False})
    system = get_system(scenario.system)
    states = _admissible_samples(scenario, 200, np.random.default_rng(1))
    controls = system.expert_control(states, scenario.params)
    rate = system.liapunov_rate(states, controls, scenario.params)
    a1x, a1y, a2x, a2y = scenario.parameters["convergence"]
    x2, x4, y2, y4 = states[:, 1], states[:, 3], states[:, 5], states[:, 7]
    expected = -(a1x * x2**2 + a1y * x4**2 + a2x * y2**2 + a2y * y4**2)
    # the products in grad L . f cancel terms of size |grad| * |f|: compare relative to those
    size = np.sum(np.abs(system.gradient(states, scenario.params)
                         * system.dynamics(states, controls, scenario.params)), axis=-1)
    assert np.all(np.abs(rate - expected) <= 1e-9 * np.maximum(size, 1.0))


@pytest.mark.parametrize("name", ["example1", "example2", "example4"])
def test_liapunov_non_increasing_along_closed_loop(name):
    scenario = EXAMPLES[name]
    states, _ = _trajectory(scenario)
    L = get_system(scenario.system).liapunov(states, scenario.params)
    assert np.all(np.diff(L) <= 1e-9 * np.abs(L[:-1])), np.diff(L).max()
    assert L[-1] < 0.01 * L[0]


def test_example3_saturation_breaks_liapunov_decrease_early():
    """docs/findings.md: with saturation on, Example 3's dL/dt is positive for t < 1.6."""
    scenario = EXAMPLES["example3"]
    system = get_system("arm")
    states, controls = _trajectory(scenario)
    rate = system.liapunov_rate(states[:-1], controls, scenario.params)
    t = scenario.times[:-1]
    assert rate[0] > 50.0  # docs/findings.md: about +58 at t = 0
    increasing = t[rate > 0]
    assert increasing.min() == 0.0 and increasing.max() < 1.7  # docs/findings.md: t < 1.6 (1.63)
    # two spells here: t in [0, 0.09] and [1.25, 1.63]; then L decreases to the end


@pytest.mark.parametrize("name", PAPER_EXAMPLES)
def test_no_antitarget_is_reached(name):
    scenario = EXAMPLES[name]
    states, _ = _trajectory(scenario)
    assert np.all(get_system(scenario.system).barriers(states, scenario.params) > 0)


def _arrival_times(scenario):
    states, _ = _trajectory(scenario)
    d = get_system(scenario.system).target_distance(states, scenario.params)
    inside = arrived(d, scenario.arrival_tolerance)
    return [scenario.times[np.argmax(inside[:, k])] if inside[:, k].any() else None for k in range(2)]


@pytest.mark.parametrize("name,expected", [
    ("example1", (22.61, 24.56)), ("example3", (29.40, 29.40)), ("example4", (36.31, 46.83))])
def test_paper_arrival_times(name, expected):
    arrival = _arrival_times(EXAMPLES[name])
    assert arrival[0] == pytest.approx(expected[0], abs=0.02)
    assert arrival[1] == pytest.approx(expected[1], abs=0.02)


@pytest.mark.parametrize("name", PAPER_EXAMPLES)
def test_compiled_kernels_equal_numpy_reference(name):
    scenario = EXAMPLES[name]
    system = get_system(scenario.system)
    stepper = get_stepper(scenario.system)
    states = _admissible_samples(scenario, 64, np.random.default_rng(2))
    rng = np.random.default_rng(3)
    held = rng.normal(size=(64, 4))
    bound = np.asarray(scenario.control_bound)
    for weight in (1.0, 0.0):  # closed loop (held: a residual), and zero-order hold (the control)
        ref, ref_u = rk4_step_numpy(system, states, scenario.params, held, weight,
                                    -bound, bound, scenario.dt)
        new, u = stepper.step(states, scenario.params, held, weight, -bound, bound, scenario.dt)
        np.testing.assert_array_equal(new, ref)
        np.testing.assert_array_equal(u, ref_u)
        one, one_u = stepper.step_one(states[5], scenario.params, held[5], weight,
                                      -bound, bound, scenario.dt)
        np.testing.assert_array_equal(np.array(one), ref[5])
    ev = stepper.evaluate(states, scenario.params, held)
    np.testing.assert_allclose(ev["liapunov"], system.liapunov(states, scenario.params), rtol=1e-14)
    np.testing.assert_array_equal(ev["barriers"], system.barriers(states, scenario.params))
    np.testing.assert_allclose(ev["liapunov_rate"],
                               system.liapunov_rate(states, held, scenario.params), rtol=1e-12)


@pytest.mark.parametrize("name", PAPER_EXAMPLES)
def test_closed_loop_simulation_uses_the_expert_in_every_stage(name):
    """simulate() equals repeated batched steps, and its recorded control is the expert's."""
    scenario = EXAMPLES[name]
    stepper = get_stepper(scenario.system)
    states, controls = stepper.simulate(scenario.initial_state, scenario.params, scenario.dt, 50)
    s = np.asarray(scenario.initial_state)[None]
    for k in range(50):
        s, _ = stepper.step(s, scenario.params, h=scenario.dt)
    np.testing.assert_array_equal(s[0], states[50])
    np.testing.assert_array_equal(
        controls, get_system(scenario.system).expert_control(states[:-1], scenario.params))


def test_arm_saturation_clips_demanded_accelerations():
    scenario = EXAMPLES["example3"]
    system = get_system("arm")
    states, _ = _trajectory(scenario)
    controls = system.expert_control(states, scenario.params)
    accel = system.dynamics(states, controls, scenario.params)[:, [1, 3, 5, 7]]
    assert np.abs(accel).max() <= 1.0 + 1e-12
    off = scenario.replace(parameters={"saturation": False})
    accel_off = system.dynamics(states[:1], system.expert_control(states[:1], off.params), off.params)
    assert np.abs(accel_off[0, [1, 3, 5, 7]]).max() > 10.0  # docs/findings.md: x4' of ~14 at t = 0


def test_link_centre_option_moves_the_link_disk():
    scenario = EXAMPLES["example3"]
    link = scenario.replace(parameters={"link_centre": "link"})
    sign = spec("arm").P.link_sign
    assert link.params[sign] == 1.0 and scenario.params[sign] == -1.0
    s = np.asarray(scenario.initial_state)
    # the disk of robot 2's link: centre (y3 -/+ r2)/2 along its arm, same radius
    b_paper = get_system("arm").margins(s, scenario.params)
    b_link = get_system("arm").margins(s, link.params)
    assert b_paper[2] != b_link[2] and b_paper[0] == b_link[0]


def test_batched_functions_accept_any_leading_shape():
    scenario = EXAMPLES["example4"]
    system = get_system("arm")
    states = _admissible_samples(scenario, 12, np.random.default_rng(4)).reshape(3, 4, 8)
    assert system.liapunov(states, scenario.params).shape == (3, 4)
    assert system.gradient(states, scenario.params).shape == (3, 4, 8)
    per_state_params = np.broadcast_to(scenario.params, (3, 4, len(scenario.params)))
    np.testing.assert_array_equal(system.expert_control(states, per_state_params),
                                  system.expert_control(states, scenario.params))
    with pytest.raises(ValueError, match="states must have shape"):
        system.liapunov(np.zeros((3, 7)), scenario.params)


@pytest.mark.parametrize("name", ["example1", "example4"])
def test_shared_and_per_row_parameters_step_alike(name):
    """One parameter vector for the batch (the fast path) or one per row: the same bits."""
    scenario = EXAMPLES[name]
    stepper = get_stepper(scenario.system)
    states = _admissible_samples(scenario, 32, np.random.default_rng(5))
    bound = np.asarray(scenario.control_bound)
    held = np.array([0.1, -0.2, 0.3, -0.4]) * bound
    shared = stepper.step(states, scenario.params, held, 1.0, -bound, bound, scenario.dt)
    rows = stepper.step(states, np.tile(scenario.params, (32, 1)), np.tile(held, (32, 1)), 1.0,
                        np.tile(-bound, (32, 1)), np.tile(bound, (32, 1)), scenario.dt)
    for a, b in zip(shared, rows):
        np.testing.assert_array_equal(a, b)
