"""Random N-point scenarios (findpath_env.npoint_scenarios): seeded, admissible, blocked, Example 1
for N = 2, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import findpath_env.npoint_scenarios as nps
from findpath_env.random_scenarios import load_random_scenario
from findpath_env.scenario import ScenarioError, load_scenario
from findpath_env.systems.point_masses.npoint import NPointSystem, param_blocks

CHECKOUT_FILE = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "npoint_random.yaml"


@pytest.fixture(autouse=True)
def checkout_defaults(monkeypatch):
    """The checkout's YAML, not the installed package's (an editable install may point at
    another checkout; the wheel packages this very file)."""
    monkeypatch.setattr(nps, "default_path", lambda dim=2: CHECKOUT_FILE.with_name(nps.FILES[dim]))


def _segment_point_distance(a, b, c):
    """Distance from points ``c`` to segments ``[a, b]``, rows ``(k, 2)`` (independent of
    findpath_env.geometry)."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", c - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - c, axis=-1)


@pytest.mark.parametrize("n", range(2, 9))
def test_samples_are_admissible_clear_and_blocked(n):
    dist = nps.load_npoint_distribution(n)
    params, states = dist.sample(np.random.default_rng(n), 300)
    assert params.shape == (300, 2 * n * n + 4 * n) and states.shape == (300, 4 * n)
    assert np.all(NPointSystem(n).barriers(states, params) > 0)
    pos = states.reshape(300, n, 4)[:, :, [0, 2]]
    targets = params[:, :2 * n].reshape(300, n, 2)
    rp = params[:, 2 * n:3 * n]
    for i in range(n):
        blocked = np.zeros(300, dtype=bool)
        for j in range(n):
            if j == i:
                continue
            assert np.all(np.linalg.norm(pos[:, i] - pos[:, j], axis=-1) > 2 * dist.object_radius)
            assert np.all(np.linalg.norm(targets[:, i] - targets[:, j], axis=-1) > rp[:, i] + rp[:, j])
            blocked |= _segment_point_distance(pos[:, i], targets[:, i], targets[:, j]) < rp[:, j]
        assert blocked.all(), f"object {i}'s straight path is clear in {np.sum(~blocked)} samples"
    centroid = targets.mean(axis=1, keepdims=True)
    assert np.all(np.linalg.norm(pos - centroid, axis=-1) < dist.arena_radius)
    assert len(np.unique(states[:, 0])) == 300  # really random


def test_same_seed_same_samples_bit_for_bit():
    dist = nps.load_npoint_distribution(5)
    a = dist.sample(np.random.default_rng(3), 50)
    b = dist.sample(np.random.default_rng(3), 50)
    c = dist.sample(np.random.default_rng(4), 50)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])


def test_two_objects_are_example1_with_the_point_random_boxes():
    dist = nps.load_npoint_distribution(2)
    ex1 = load_scenario("example1")
    targets, starts = dist.nominal()
    np.testing.assert_allclose(targets.ravel(), ex1.params[:4], atol=1e-12)
    np.testing.assert_allclose(starts, np.array(ex1.initial_state)[[[0, 2], [4, 6]]], atol=1e-12)
    params, states = dist.sample(np.random.default_rng(0), 500)
    np.testing.assert_array_equal(params[:, 4:], np.broadcast_to(ex1.params[4:], (500, 12)))
    tier = load_random_scenario("point")  # the FindPath2Point-v0 default tier's boxes
    tol = 1e-9
    assert np.all(states >= tier.state_low - tol) and np.all(states <= tier.state_high + tol)
    assert np.all(params >= tier.param_low - tol) and np.all(params <= tier.param_high + tol)
    assert dist.arena_radius == tier.base.safety["arena_radius"]
    assert (dist.dt, dist.n_steps) == (tier.base.dt, tier.base.n_steps)
    # the same decision interval (docs/npoint.md#the-decision-interval)
    assert (dist.frame_skip, tier.base.frame_skip) == (5, 5)


def test_an_unblocked_path_is_rejected():
    dist = nps.load_npoint_distribution(3)
    params, states = dist.sample(np.random.default_rng(0), 1)
    assert dist.admissible(states, params).all()
    moved = states.copy()
    # object 0 just beside its own target, on the side away from the others: nothing in its way
    target0 = params[0, :2]
    moved[0, [0, 2]] = target0 * (1.0 + 8.0 / np.linalg.norm(target0))
    assert np.all(NPointSystem(3).barriers(moved, params) > 0)
    assert not dist.admissible(moved, params).any()


def test_per_object_lists_and_overrides():
    dist = nps.load_npoint_distribution(3, {"target_radius": [5.0, 6.0, 4.0],
                                            "convergence": [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]})
    np.testing.assert_array_equal(dist.target_radius, [5.0, 6.0, 4.0])
    np.testing.assert_array_equal(dist.convergence, [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    params, _ = dist.sample(np.random.default_rng(0), 2)
    blocks = param_blocks(3)
    np.testing.assert_array_equal(params[:, blocks.target_radii], [[5.0, 6.0, 4.0]] * 2)
    np.testing.assert_array_equal(params[:, blocks.damping], [[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]] * 2)


@pytest.mark.parametrize("bad", [1, 9, 2.0, "4", True])
def test_num_objects_outside_the_range(bad):
    with pytest.raises(ValueError, match=r"num_objects must be an integer in 2\.\.8"):
        nps.load_npoint_distribution(bad)


@pytest.mark.parametrize("field,value", [
    ("target_radius", [6.0, 6.0]), ("avoidance_radius", [1.0, 2.0, 3.0, 4.0]),
    ("beta_object", []), ("convergence", [[5.0, 5.0], [5.0, 5.0]]), ("convergence", [5.0]),
])
def test_per_object_list_of_the_wrong_length_names_the_field(field, value):
    with pytest.raises(ScenarioError, match=rf"^{field} must be .* list of 3 such values .*num_objects=3"):
        nps.load_npoint_distribution(3, {field: value})


@pytest.mark.parametrize("overrides,match", [
    ({"target_radius": [6.0, -1.0, 6.0]}, r"target_radius\[1\] must be > 0"),
    ({"beta_target": "big"}, r"beta_target\[0\] must be a number"),
    ({"lane": 0}, r"lane must be > 0"),
    ({"start_jitter": [1.0]}, r"start_jitter must be a list of 2 numbers"),
    ({"frame_skip": 0}, r"frame_skip must be an integer in \[1, 1333\]"),
    ({"rings": 3}, r"unknown key\(s\) \['rings'\]"),
])
def test_bad_fields_are_named(overrides, match):
    with pytest.raises(ScenarioError, match=match):
        nps.load_npoint_distribution(3, overrides)


def test_state_of_the_wrong_size_is_a_clear_error():
    dist = nps.load_npoint_distribution(4)
    params, states = dist.sample(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match=r"states must have shape \(\.\.\., 16\) for num_objects=4"):
        dist.admissible(states[:, :12], params)
    with pytest.raises(ValueError, match=r"targets must have shape \(k, 4, 2\)"):
        dist.params(np.zeros((2, 3, 2)))


def test_a_yaml_override_file(tmp_path):
    path = tmp_path / "wide.yaml"
    path.write_text("lane: 10.0\nname: wide\n")
    dist = nps.load_npoint_distribution(8, path)
    assert dist.name == "wide"
    assert dist.ring_radius == pytest.approx((6.0 + 5.0) / np.sin(np.pi / 8))


def test_two_object_episodes_end_as_in_findpath2point_with_the_expert_in_the_loop():
    """The N-point episode kernel against the two-point env on the same scenarios: the same
    outcome at the same time (the env's expert-in-the-loop mode with a zero residual)."""
    import gymnasium as gym

    import findpath_env  # noqa: F401  (registers the envs)
    from agents.metrics import TRAP_THRESHOLDS
    from findpath_env.integrate_npoint import O_OUTCOME, O_TIME, O_VIOLATION, SUCCESS, VIOLATION, rollouts

    dist = nps.load_npoint_distribution(2, {"t_final": 21.0})  # some episodes end by truncation
    params, states = dist.sample(np.random.default_rng(11), 8)
    trap = TRAP_THRESHOLDS["point"]
    out = rollouts(2, states, params, h=dist.dt, n_steps=dist.n_steps, frame_skip=dist.frame_skip,
                   bound=dist.control_bound, radius=dist.object_radius,
                   arena_radius=dist.arena_radius, success_tolerance=dist.success_tolerance,
                   success_speed=dist.success_speed, trap_speed=trap.speed,
                   trap_duration=trap.duration)
    base = load_scenario("example1").replace(t_final=dist.t_final, control_bound=[dist.control_bound] * 4,
                                             frame_skip=dist.frame_skip)
    outcomes = set()
    for k in range(len(states)):
        scenario = base.replace(initial_state=states[k].tolist(),
                                parameters={"p1": params[k, 0:2].tolist(), "p2": params[k, 2:4].tolist()})
        env = gym.make("FindPath2Point-v0", scenario=scenario, expert_in_the_loop=True)
        env.reset(seed=0)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
            done = terminated or truncated
        env.close()
        assert info["time"] == out[k, O_TIME]
        assert info["is_success"] == (out[k, O_OUTCOME] == SUCCESS)
        assert (info["violation"] != "") == (out[k, O_OUTCOME] == VIOLATION)
        assert out[k, O_VIOLATION] == -1 or info["violation"] != ""
        outcomes.add(bool(info["is_success"]))
    assert outcomes == {True, False}  # both kinds of ending were compared
