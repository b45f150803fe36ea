"""agents.metrics on crafted trajectories: a known success time, a known collision, a known trap."""

import numpy as np
import pytest

from agents.metrics import (SUCCESS, TIMEOUT, TRAP, VIOLATION, EpisodeAccumulator, EpisodeTable,
                            TrapThresholds, bootstrap_ci, is_collision, summarize)

NAMES = ("collision", "target")
THRESHOLDS = TrapThresholds(speed=0.05, duration=3.0)
DT = 0.5
RADIUS = np.array([[1.0, 1.0]])


def run(positions, targets, *, success_at=None, violation_at=None, violation="collision",
        clearance=None, rate=None, control=None):
    """Feed one row's trajectory ``positions (T + 1, 4)`` through the accumulator; the episode
    ends at ``success_at``/``violation_at`` (step index) or is truncated at the last step."""
    acc = EpisodeAccumulator(1, NAMES, THRESHOLDS)
    positions = np.asarray(positions, dtype=float)
    dist = lambda p: np.hypot(p[[0, 2]] - targets[[0, 2]], p[[1, 3]] - targets[[1, 3]])  # noqa: E731
    acc.begin(np.array([True]), positions[:1], dist(positions[0])[None])
    steps = len(positions) - 1
    for k in range(1, steps + 1):
        ok = success_at == k
        bad = violation_at == k
        done = ok or bad or k == steps
        acc.update(active=np.array([True]), dt=DT, positions=positions[k:k + 1],
                   target_distance=dist(positions[k])[None], target_radius=RADIUS,
                   control=np.full((1, 4), 0.5) if control is None else control[k - 1:k],
                   liapunov_rate=np.array([-1.0 if rate is None else rate[k - 1]]),
                   clearance=np.array([[2.0, 3.0]]) if clearance is None else clearance[k - 1:k],
                   reward=np.array([1.0]), done=np.array([done]), is_success=np.array([ok]),
                   violation=np.array([violation if bad else ""]), time=np.array([k * DT]))
        if done:
            break
    return acc.table()


def straight(start, end, steps):
    return np.linspace(start, end, steps + 1)


def test_known_success_time_and_straight_path():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    traj = straight([0.0, 0.0, 0.0, 0.0], targets, 8)
    table = run(traj, targets, success_at=8)
    assert table.outcome.tolist() == [SUCCESS]
    s = summarize(table)
    assert s["success_rate"] == 1.0 and s["success_rate_ci"] == [1.0, 1.0]
    assert s["time_to_target"] == pytest.approx(8 * DT)
    assert s["path_ratio"] == pytest.approx(1.0)
    assert s["control_effort"] == pytest.approx(4 * 0.25 * 8 * DT)  # sum u^2 = 1 per unit time
    assert s["liapunov_increase_share"] == 0.0
    assert s["return"] == pytest.approx(8.0)


def test_detour_doubles_the_path_ratio():
    targets = np.array([2.0, 0.0, 0.0, 0.0])
    # object 1 goes up 1 and over to (2, 0) via (1, 1)... along a right angle: 2 * sqrt(2) vs 2
    traj = np.array([[0, 0, 0, 0], [1, 1, 0, 0], [2, 0, 0, 0]], dtype=float)
    s = summarize(run(traj, targets, success_at=2))
    assert s["path_ratio"] == pytest.approx(np.sqrt(2))


def test_known_collision():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    traj = straight([0.0, 0.0, 0.0, 0.0], targets, 8)
    clearance = np.array([[2.0 - k, 3.0] for k in range(8)])
    table = run(traj, targets, violation_at=3, clearance=clearance)
    assert table.outcome.tolist() == [VIOLATION]
    s = summarize(table)
    assert s["collision_rate"] == 1.0 and s["violation_rate"] == 1.0 and s["success_rate"] == 0.0
    assert s["violation_rate_by_type"] == {"collision": 1.0}
    assert s["time_to_target"] is None  # no success
    assert s["min_clearance"] == pytest.approx(0.0)  # clearance 2, 1, 0 before the end
    assert s["min_clearance_by_type"]["target"] == 3.0


def test_limit_violation_is_not_a_collision():
    assert is_collision("collision") and is_collision("links") and is_collision("base")
    assert not is_collision("extension") and not is_collision("angular_speed")
    assert not is_collision("")


def test_known_trap_and_short_stop_is_timeout():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    moving = straight([0.0, 0.0, 0.0, 0.0], [5.0, 0.0, -5.0, 0.0], 4)
    # stop 5 away from the targets (outside their radius 1) for 8 steps = 4 time units > 3
    parked = np.vstack([moving, np.repeat(moving[-1:], 8, axis=0)])
    assert run(parked, targets).outcome.tolist() == [TRAP]
    # the same stop for 4 steps = 2 time units < 3, then moving on: a timeout, not a trap
    short = np.vstack([moving, np.repeat(moving[-1:], 4, axis=0),
                       straight(moving[-1], [6.0, 0.0, -6.0, 0.0], 4)[1:]])
    assert run(short, targets).outcome.tolist() == [TIMEOUT]


def test_stopping_inside_the_target_disk_is_not_a_trap():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    near = straight([0.0, 0.0, 0.0, 0.0], [9.5, 0.0, -9.5, 0.0], 4)  # 0.5 < radius 1
    parked = np.vstack([near, np.repeat(near[-1:], 10, axis=0)])
    assert run(parked, targets).outcome.tolist() == [TIMEOUT]


def test_liapunov_increase_share():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    traj = straight([0.0, 0.0, 0.0, 0.0], targets, 4)
    s = summarize(run(traj, targets, success_at=4, rate=np.array([2.0, -1.0, 1e-12, 3.0])))
    assert s["liapunov_increase_share"] == pytest.approx(0.5)  # 1e-12 is round-off


def test_rows_finish_independently_and_only_active_rows_count():
    acc = EpisodeAccumulator(2, NAMES, THRESHOLDS)
    z = np.zeros((2, 4))
    acc.begin(np.array([True, True]), z, np.ones((2, 2)) * 5)
    kw = dict(dt=1.0, target_distance=np.ones((2, 2)) * 5, target_radius=np.ones((2, 2)),
              control=np.zeros((2, 4)), liapunov_rate=np.zeros(2), clearance=np.ones((2, 2)),
              reward=np.ones(2), violation=np.array(["", ""]))
    pos = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])
    assert acc.update(active=np.array([True, True]), positions=pos, done=np.array([True, False]),
                      is_success=np.array([True, False]), time=np.ones(2), **kw) == 1
    # row 0 is inactive (past its quota): nothing of it is recorded
    assert acc.update(active=np.array([False, True]), positions=pos * 2,
                      done=np.array([True, True]), is_success=np.array([True, True]),
                      time=np.full(2, 2.0), **kw) == 1
    t = acc.table()
    assert t.row.tolist() == [0, 1] and t.steps.tolist() == [1, 2]
    assert t.ret.tolist() == [1.0, 2.0]


def test_bootstrap_is_seeded_and_brackets_the_mean():
    rng_values = np.random.default_rng(1).random(300) < 0.3
    a = bootstrap_ci(rng_values, np.random.default_rng(7))
    b = bootstrap_ci(rng_values, np.random.default_rng(7))
    assert a == b and a[0] < rng_values.mean() < a[1] and a[1] - a[0] < 0.15


def test_concatenate_pools_episodes():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    traj = straight([0.0, 0.0, 0.0, 0.0], targets, 8)
    pooled = EpisodeTable.concatenate([run(traj, targets, success_at=8),
                                       run(traj, targets, violation_at=2)])
    s = summarize(pooled)
    assert len(pooled) == 2 and s["success_rate"] == 0.5 and s["collision_rate"] == 0.5
