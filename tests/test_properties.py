"""Property-based checks of the core maths over random admissible states of every example."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from findpath_env.integrate import get_stepper
from findpath_env.scenario import PAPER_EXAMPLES, load_scenario
from findpath_env.systems import get_system

EXAMPLES = [load_scenario(n) for n in PAPER_EXAMPLES]


def _state(system: str):
    if system == "point":
        pos, vel = st.floats(-40, 40), st.floats(-10, 10)
        comps = [pos, vel, pos, vel] * 2
    else:
        angle, w, ext, v = st.floats(-7, 7), st.floats(-0.999, 0.999), st.floats(1.001, 1.999), st.floats(-0.999, 0.999)
        comps = [angle, w, ext, v] * 2
    return st.tuples(*comps).map(np.array)


@st.composite
def admissible(draw):
    scenario = draw(st.sampled_from(EXAMPLES))
    s = draw(_state(scenario.system))
    assume(np.all(get_system(scenario.system).barriers(s, scenario.params) > 0))
    return scenario, s


@settings(max_examples=300, deadline=None)
@given(admissible())
def test_liapunov_positive_and_expert_finite_on_the_domain(case):
    scenario, s = case
    system = get_system(scenario.system)
    assert system.liapunov(s, scenario.params) > 0
    assert np.all(np.isfinite(system.gradient(s, scenario.params)))
    u = system.expert_control(s, scenario.params)
    assert np.all(np.isfinite(u))
    if scenario.system == "arm":  # the saturated expert stays within the documented bounds
        assert np.all(np.abs(u) <= np.asarray(scenario.control_bound) + 1e-9)


@settings(max_examples=200, deadline=None)
@given(admissible(), st.lists(st.floats(-1, 1), min_size=4, max_size=4))
def test_bounded_step_is_finite_and_respects_bounds(case, action):
    """Expert plus a residual, clipped to the scenario's bounds: the step never leaves the reals."""
    scenario, s = case
    bound = np.asarray(scenario.control_bound)
    new, u = get_stepper(scenario.system).step(s[None], scenario.params, np.asarray(action) * bound,
                                               1.0, -bound, bound, scenario.dt)
    assert np.all(np.isfinite(new)) and np.all(np.abs(u) <= bound)


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(EXAMPLES), st.floats(1e-12, 1e-3))
def test_expert_finite_arbitrarily_close_to_an_antitarget(scenario, gap):
    """Move object / gripper 1 to within ``gap`` of the other's target boundary: the control is
    huge (it grows like 1/V^2) but finite."""
    system = get_system(scenario.system)
    s = np.array(scenario.initial_state)
    prm = scenario.parameters
    if scenario.system == "point":
        s[0], s[2] = prm["p2"][0] + prm["rp2"] + gap, prm["p2"][1]
    else:  # put gripper 1 on the ray from base 1 through T2's centre, just outside T2
        b, c = np.asarray(prm["b1"]), np.asarray(prm["p2"])
        direction = (c - b) / np.linalg.norm(c - b)
        s[0] = np.arctan2(direction[1], direction[0])
        s[2] = np.linalg.norm(c - b) - prm["rp2"] - gap
    assume(np.all(system.barriers(s, scenario.params) > 0))
    u = system.expert_control(s, scenario.params)
    assert np.all(np.isfinite(u))
