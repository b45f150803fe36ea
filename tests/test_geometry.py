"""Real-geometry distances and clearances (findpath_env.geometry)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from findpath_env import geometry
from findpath_env.scenario import load_scenario
from findpath_env.systems.arms import arm

coord = st.floats(-5, 5, allow_nan=False)


def _brute_segment_distance(a, b, c, d, n=401):
    t = np.linspace(0, 1, n)[:, None]
    p = a + t * (b - a)
    q = c + t * (d - c)
    return np.min(np.linalg.norm(p[:, None] - q[None], axis=-1))


def test_point_segment_distance_cases():
    assert geometry.point_segment_distance(0.0, 1.0, -1.0, 0.0, 1.0, 0.0) == 1.0  # above the middle
    assert geometry.point_segment_distance(3.0, 4.0, 0.0, 0.0, 0.0, 0.0) == 5.0   # degenerate
    assert geometry.point_segment_distance(4.0, 0.0, 0.0, 0.0, 1.0, 0.0) == 3.0   # beyond the end


def test_segment_distance_crossing_parallel_touching():
    assert geometry.segment_distance(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0) == 0.0
    assert geometry.segment_distance(0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 1.0, 2.0) == 2.0
    assert geometry.segment_distance(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 2.0, 5.0) == 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(coord, min_size=8, max_size=8))
def test_segment_distance_matches_brute_force(v):
    a, b, c, d = (np.array(v[i:i + 2]) for i in range(0, 8, 2))
    got = geometry.segment_distance(*a, *b, *c, *d)
    assert got == pytest.approx(_brute_segment_distance(a, b, c, d), abs=0.03 * (1 + np.ptp(v)))
    assert got <= _brute_segment_distance(a, b, c, d) + 1e-12


def test_batched_equals_scalar():
    sc = load_scenario("example4")
    rng = np.random.default_rng(0)
    states = np.array(sc.initial_state) + rng.normal(0, 0.2, (50, 8))
    batch = geometry.clearances("arm", states, sc.params, sc.safety["link_radius"])
    assert batch.shape == (50, len(arm.CLEARANCES))
    for s, row in zip(states, batch):
        assert np.array_equal(row, arm.clearances(s, sc.params, sc.safety["link_radius"]))


def test_point_clearances_values():
    sc = load_scenario("example1")
    c = geometry.clearances("point", np.array(sc.initial_state), sc.params, 0.5)
    # objects at (-25, 0) and (25, 0): 50 apart; object 1 is 13 from p2 = (-12, 0), rp2 = 6
    assert c.tolist() == [49.0, 7.0]


def test_bad_shapes_and_system():
    with pytest.raises(ValueError, match="states"):
        geometry.clearances("point", np.zeros(7), load_scenario("example1").params, 0.5)
    with pytest.raises(ValueError, match="system"):
        geometry.clearance_names("boat")
