"""Numerical robustness through the public env API, property-based.

Random scenarios and random admissible states, random actions and random residuals, states a
hair outside an antitarget (where the expert's control grows like 1/V^2): observations, rewards
and info stay finite (``arrival_time`` may be ``inf`` before arrival, as documented), and
violations are reported consistently with the clearances. The long randomised run is
``benchmarks/robustness_run.py``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import findpath_env  # noqa: F401  (registers the envs)
from agents.expert import LiapunovExpert
from findpath_env.envs.task import violation_names
from findpath_env.scenario import ScenarioError, load_scenario

IDS = {"point": "FindPath2Point-v0", "arm": "FindPath2Arm-v0"}
EXAMPLES = {"point": ("example1", "example2"), "arm": ("example3", "example4")}
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])
_ENVS: dict = {}


def env_for(system: str, scenario: str, loop: bool):
    """One cached env per (system, scenario, mode): building envs is not what is tested."""
    key = (system, scenario, loop)
    if key not in _ENVS:
        _ENVS[key] = gym.make(IDS[system], scenario=scenario, expert_in_the_loop=loop).unwrapped
    return _ENVS[key]


def check_transition(env, obs, reward, terminated, info) -> None:
    """Everything finite but the documented ``inf`` arrival times; the violation is the
    negative clearance (or ``non_finite``) and ends the episode."""
    assert obs.dtype == np.float32 and np.all(np.isfinite(obs)), obs
    assert env.observation_space.contains(obs)
    assert math.isfinite(reward), reward
    for key in ("time", "liapunov", "liapunov_rate"):
        assert math.isfinite(info[key]), (key, info[key])
    for name, t in info["arrival_time"].items():
        assert math.isfinite(t) or t == math.inf, (name, t)
    clearance = info["clearance"]
    assert all(math.isfinite(c) for c in clearance.values()), clearance
    violation = info["violation"]
    assert violation in ("",) + violation_names(env.system_name)
    if violation == "":
        assert all(c >= 0 for c in clearance.values()), clearance
    else:
        assert terminated and not info["is_success"]
        if violation != "non_finite":
            assert clearance[violation] < 0, (violation, clearance)
            first_negative = next(k for k, c in clearance.items() if c < 0)
            assert violation == first_negative
    if info["is_success"]:
        assert terminated and violation == ""


actions = st.lists(st.tuples(*[st.sampled_from([-1.0, 1.0]) | st.floats(-3, 3)] * 4),
                   min_size=1, max_size=40)


@settings(max_examples=40, **SETTINGS)
@given(st.sampled_from(sorted(IDS)), st.booleans(), st.integers(0, 2**31 - 1), actions)
def test_random_scenarios_random_actions_stay_finite(system, loop, seed, steps):
    """Random scenario draws and random (possibly full-thrust, out-of-range) actions or residuals."""
    env = env_for(system, "random", loop)
    env.reset(seed=seed)
    for a in steps:
        obs, reward, terminated, truncated, info = env.step(np.asarray(a, dtype=np.float32))
        check_transition(env, obs, reward, terminated, info)
        if terminated or truncated:
            break


def near_boundary_state(scenario, which: str, gap: float, rng: np.random.Generator) -> np.ndarray:
    """The scenario's initial state with object / gripper 1 moved to ``gap`` outside one of its
    antitargets (``target``: the other's target disk, in a random direction; ``other``: the other
    object's avoidance disk (points) or robot 1's extension and linear speed limits (arms)), with
    random velocities."""
    s = np.array(scenario.initial_state)
    prm = scenario.parameters
    phi = rng.uniform(0, 2 * np.pi)
    if scenario.system == "point":
        if which == "target":
            centre, radius = np.asarray(prm["p2"]), prm["rp2"]
        else:
            centre, radius = s[[4, 6]], prm["rap2"]
        s[0], s[2] = centre + (radius + gap) * np.array([np.cos(phi), np.sin(phi)])
        s[1], s[3] = rng.uniform(-5, 5, 2)
    elif which == "target":
        point = np.asarray(prm["p2"]) + (prm["rp2"] + gap) * np.array([np.cos(phi), np.sin(phi)])
        offset = point - np.asarray(prm["b1"])
        s[0], s[2] = np.arctan2(offset[1], offset[0]), np.hypot(*offset)
        s[1], s[3] = rng.uniform(-0.9, 0.9, 2)
    else:  # (the base disk is out of reach) at an extension limit, at the linear speed limit
        s[2] = prm["min_extension"] + gap if rng.random() < 0.5 else prm["max_extension"] - gap
        s[3] = rng.choice([-1.0, 1.0]) * (prm["max_linear_speed"] - gap)
        s[1] = rng.uniform(-0.9, 0.9)
    return s


@settings(max_examples=60, **SETTINGS)
@given(st.sampled_from([(sys_, ex) for sys_ in EXAMPLES for ex in EXAMPLES[sys_]]),
       st.sampled_from(["target", "other"]), st.floats(1e-9, 1e-2), st.booleans(),
       st.integers(0, 2**31 - 1))
def test_a_hair_outside_an_antitarget(case, which, gap, loop, seed):
    """Start ``gap`` outside an antitarget; step with the expert (closed loop: random residuals;
    plain: the LiapunovExpert's clipped action, then random actions). Nothing non-finite, ever:
    if the state is admissible at all (else the reset says which constraint it breaks)."""
    system, example = case
    rng = np.random.default_rng(seed)
    env = env_for(system, example, loop)
    s = near_boundary_state(load_scenario(example), which, gap, rng)
    try:
        obs, info = env.reset(options={"state": s})
    except ScenarioError as exc:  # e.g. a random direction that crosses another antitarget
        assert "options['state']" in str(exc) and "must be > 0" in str(exc)
        return
    assert np.all(np.isfinite(obs)) and math.isfinite(info["liapunov"])
    expert = None if loop else LiapunovExpert(env)
    for k in range(15):
        if loop:
            action = rng.uniform(-1, 1, 4).astype(np.float32)
        else:
            action = expert.predict(obs)[0] if k < 10 else rng.uniform(-1, 1, 4).astype(np.float32)
            assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1)
        obs, reward, terminated, truncated, info = env.step(action)
        check_transition(env, obs, reward, terminated, info)
        if terminated or truncated:
            break


@settings(max_examples=15, **SETTINGS)
@given(st.sampled_from(sorted(IDS)), st.integers(0, 2**31 - 1), st.floats(0.0, 1.0))
def test_vector_env_with_random_residuals_stays_finite(system, seed, scale):
    """The native vector env, expert in the loop with random residuals of a random scale,
    through autoresets."""
    venv = gym.make_vec(IDS[system], num_envs=8, expert_in_the_loop=True, residual_scale=scale)
    rng = np.random.default_rng(seed)
    obs, info = venv.reset(seed=seed)
    for _ in range(30):
        obs, reward, terminated, truncated, info = venv.step(rng.uniform(-1, 1, (8, 4)))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        for key in ("time", "liapunov", "liapunov_rate"):
            assert np.all(np.isfinite(info[key])), key
        arrivals = np.concatenate([v for k, v in info["arrival_time"].items() if not k.startswith("_")])
        assert np.all(np.isfinite(arrivals) | (arrivals == np.inf))
        bad = (info["violation"] != "") & ~terminated
        assert not bad.any()
