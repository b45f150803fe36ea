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


# ---------------------------------------------------------------------- edges (mutation testing)
def feed(acc, steps, n=1):
    """Feed ``steps``, a list of per-step keyword dicts (defaults below), into ``acc``."""
    base = dict(dt=DT, target_distance=np.full((n, 2), 5.0), target_radius=np.ones((n, 2)),
                control=np.zeros((n, 4)), liapunov_rate=np.zeros(n), clearance=np.ones((n, 2)),
                reward=np.zeros(n), done=np.zeros(n, dtype=bool), is_success=np.zeros(n, dtype=bool),
                violation=np.array([""] * n), time=np.zeros(n), active=np.ones(n, dtype=bool))
    for s in steps:
        acc.update(**{**base, **s})
    return acc.table()


def parked_run(xs, y=2.0, thresholds=THRESHOLDS, dts=None, distance=5.0):
    """Object 1 at ``(x_k, y)``, ``distance`` from its target, for each ``x`` of ``xs`` (object 2
    still, inside its target disk); the last step ends the episode."""
    acc = EpisodeAccumulator(1, NAMES, thresholds)
    pos = lambda x: np.array([[x, y, 0.0, 0.0]])  # noqa: E731
    dist = np.array([[distance, 0.5]])
    acc.begin(np.array([True]), pos(xs[0]), dist)
    dts = [DT] * (len(xs) - 1) if dts is None else dts
    steps = [dict(positions=pos(x), dt=dt, target_distance=dist,
                  done=np.array([k == len(xs) - 2])) for k, (x, dt) in enumerate(zip(xs[1:], dts))]
    return feed(acc, steps)


def test_a_trap_needs_the_full_duration_below_the_speed_and_outside_the_disk():
    still = [0.0] * 7  # 6 steps of 0.5: stalled for exactly 3.0 time units
    assert parked_run(still).outcome.tolist() == [TRAP]
    assert parked_run(still[:-1]).outcome.tolist() == [TIMEOUT]  # 2.5 < 3
    # exactly at the speed threshold is not below it (0.25 per 0.5 = 0.5: binary-exact)
    edge = TrapThresholds(speed=0.5, duration=3.0)
    assert parked_run([0.25 * k for k in range(9)], thresholds=edge).outcome.tolist() == [TIMEOUT]
    assert parked_run([0.2 * k for k in range(9)], thresholds=edge).outcome.tolist() == [TRAP]
    # slow but not stalled: 0.04 per 0.5 is 0.08 > 0.05
    assert parked_run([0.04 * k for k in range(9)]).outcome.tolist() == [TIMEOUT]
    # exactly on the target disk's edge is not "away from the target"
    assert parked_run([0.0] * 9, distance=1.0).outcome.tolist() == [TIMEOUT]
    # a zero-length step (dt = 0) keeps the stall going; moving on afterwards keeps the trap
    dts = [DT] * 5 + [0.0] + [DT]
    assert parked_run([0.0] * 8, dts=dts).outcome.tolist() == [TRAP]
    assert parked_run([0.0] * 8 + [5.0, 10.0, 15.0]).outcome.tolist() == [TRAP]


def test_rows_are_trapped_and_measured_independently():
    acc = EpisodeAccumulator(2, NAMES, THRESHOLDS)
    acc.begin(np.array([True, True]), np.zeros((2, 4)), np.array([[0.5, 0.5], [4.0, 4.0]]))
    steps = []
    for k in range(1, 9):  # row 0 parked (trap), row 1 moving 1 unit per step along y
        pos = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, float(k), 0.0, 0.0]])
        steps.append(dict(positions=pos, done=np.array([k == 8, k == 8]),
                          target_distance=np.array([[5.0, 5.0], [5.0, 0.5]])))
    t = feed(acc, steps, n=2)
    assert t.outcome.tolist() == [TRAP, TIMEOUT]
    assert t.path_ratio.tolist() == [0.0, 1.0]  # path 0 and 8 over straight-line 1 and 8


def test_inactive_rows_are_not_counted_and_begin_touches_only_its_rows():
    acc = EpisodeAccumulator(2, NAMES, THRESHOLDS)
    acc.begin(np.array([True, True]), np.zeros((2, 4)), np.ones((2, 2)))
    pos = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])
    feed(acc, [dict(positions=pos, reward=np.ones(2)),
               dict(positions=pos, reward=np.ones(2), active=np.array([True, False]))], n=2)
    acc.begin(np.array([True, False]), np.zeros((2, 4)) + 7.0, np.ones((2, 2)))  # row 0 anew
    t = feed(acc, [dict(positions=pos, reward=np.ones(2), done=np.ones(2, dtype=bool))], n=2)
    assert t.row.tolist() == [0, 1] and t.steps.tolist() == [1, 2] and t.ret.tolist() == [1.0, 2.0]
    assert t.steps.dtype == np.int64 and t.outcome.dtype == np.int64
    assert t.path_ratio[1] == 0.5  # row 1 kept its start (0, 0): path 1 over distances 1 + 1


def test_integer_flags_are_flags():
    """0/1 flags (as an int array) mean what the booleans mean, not row indices."""
    def table(cast):
        acc = EpisodeAccumulator(2, NAMES, THRESHOLDS)
        acc.begin(cast([1, 1]), np.zeros((2, 4)), np.ones((2, 2)))
        pos = np.array([[1.0, 0, 0, 0], [2.0, 0, 0, 0]])
        return feed(acc, [dict(positions=pos, active=cast([1, 1]), done=cast([1, 0]),
                               is_success=cast([1, 0]), reward=np.array([1.0, 2.0])),
                          dict(positions=pos * 2, active=cast([0, 1]), done=cast([1, 1]),
                               is_success=cast([0, 0]), reward=np.array([1.0, 2.0]))], n=2)
    flags, ints = table(lambda v: np.array(v, dtype=bool)), table(np.array)
    assert flags.outcome.tolist() == [SUCCESS, TIMEOUT] and flags.row.tolist() == [0, 1]
    for name in ("outcome", "row", "steps", "ret", "path_ratio"):
        assert getattr(ints, name).tolist() == getattr(flags, name).tolist(), name


def test_violation_names_success_precedence_and_none():
    acc = EpisodeAccumulator(3, NAMES, THRESHOLDS)
    acc.begin(np.ones(3, dtype=bool), np.zeros((3, 4)), np.ones((3, 2)))
    t = feed(acc, [dict(positions=np.ones((3, 4)), done=np.ones(3, dtype=bool),
                        is_success=np.array([True, False, False]),
                        violation=np.array(["collision", None, "links"], dtype=object))], n=3)
    assert t.outcome.tolist() == [SUCCESS, TIMEOUT, VIOLATION]
    assert t.violation.tolist() == ["", "", "links"]


def test_path_ratio_edges_and_the_rate_tolerance():
    from agents.metrics import LIAPUNOV_RATE_TOL

    acc = EpisodeAccumulator(3, NAMES, THRESHOLDS)
    # straight-line distances 0 (starts on its targets), 0.5 and 2
    acc.begin(np.ones(3, dtype=bool), np.zeros((3, 4)), np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 1.0]]))
    pos = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0], [1.0, 0, 0, 0]])
    t = feed(acc, [dict(positions=pos, done=np.ones(3, dtype=bool),
                        liapunov_rate=np.array([LIAPUNOV_RATE_TOL, 2e-9, -1.0]))], n=3)
    assert np.isnan(t.path_ratio[0]) and t.path_ratio[1:].tolist() == [2.0, 0.5]
    assert t.liapunov_increase.tolist() == [0.0, 1.0, 0.0]  # one step each; the tolerance is not above


def test_empty_tables():
    t = EpisodeAccumulator(2, NAMES, THRESHOLDS).table()
    assert len(t) == 0 and t.clearance_names == NAMES
    assert t.min_clearance.shape == (0, 2)
    for name, dtype in (("outcome", np.int64), ("steps", np.int64), ("row", np.int64),
                        ("time", np.float64), ("ret", np.float64)):
        assert getattr(t, name).shape == (0,) and getattr(t, name).dtype == dtype, name
    assert t.violation.shape == (0,) and t.violation.dtype.kind == "U"
    s = summarize(t)
    assert s["episodes"] == 0 and s["success_rate"] is None and s["success_rate_ci"] is None
    assert s["min_clearance_by_type"] == {"collision": None, "target": None}
    lo, hi = bootstrap_ci(np.array([]), np.random.default_rng(0))
    assert np.isnan(lo) and np.isnan(hi)


def test_concatenate_checks_and_keeps_the_clearance_names():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    one = run(straight([0.0, 0.0, 0.0, 0.0], targets, 8), targets, success_at=8)
    assert EpisodeTable.concatenate([one]).clearance_names == NAMES
    with pytest.raises(ValueError, match="^no episode tables to concatenate$"):
        EpisodeTable.concatenate([])
    other = EpisodeAccumulator(1, ("links",), THRESHOLDS).table()
    with pytest.raises(ValueError, match="^episode tables have different clearance names$"):
        EpisodeTable.concatenate([one, other])


def test_summary_rates_means_and_types():
    targets = np.array([10.0, 0.0, -10.0, 0.0])
    traj = straight([0.0, 0.0, 0.0, 0.0], targets, 8)
    parked = np.vstack([traj[:3], np.repeat(traj[2:3], 8, axis=0)])
    pooled = EpisodeTable.concatenate([
        run(traj, targets, success_at=8, clearance=np.array([[2.0, 3.0]] * 8)),
        run(traj, targets, violation_at=2, clearance=np.array([[0.5, 4.0]] * 8)),
        run(parked, targets, clearance=np.array([[5.0, 1.0]] * 10)),
        run(traj[:5], targets)])
    assert pooled.outcome.tolist() == [SUCCESS, VIOLATION, TRAP, TIMEOUT]
    s = summarize(pooled)
    assert s["episodes"] == 4
    for name in ("success", "violation", "trap", "timeout", "collision"):
        assert s[f"{name}_rate"] == 0.25, name
    assert s["violation_rate_by_type"] == {"collision": 0.25}  # successes carry no type
    assert s["min_clearance"] == pytest.approx((2.0 + 0.5 + 1.0 + 2.0) / 4)  # per episode, then mean
    assert s["min_clearance_by_type"] == {"collision": pytest.approx((2 + 0.5 + 5 + 2) / 4),
                                          "target": pytest.approx((3 + 4 + 1 + 3) / 4)}


def test_summary_and_bootstrap_are_seeded_with_their_documented_defaults():
    values = np.random.default_rng(1).random(40)
    table = EpisodeTable(
        outcome=np.zeros(40, dtype=np.int64), violation=np.array([""] * 40), time=values,
        path_ratio=values + 1, min_clearance=values[:, None], control_effort=values,
        liapunov_increase=values, ret=values, steps=np.ones(40, dtype=np.int64),
        row=np.arange(40), clearance_names=("collision",))
    assert summarize(table) == summarize(table, seed=0, n_boot=2000) == summarize(table, seed=0)
    assert summarize(table)["return_ci"] != summarize(table, seed=1)["return_ci"]
    assert summarize(table)["return_ci"] != summarize(table, n_boot=500)["return_ci"]
    # the percentile interval, by hand: 2000 resamples, the 2.5 and 97.5 percentiles
    idx = np.random.default_rng(7).integers(0, 40, size=(2000, 40))
    expected = np.percentile(values[idx].mean(axis=1), [2.5, 97.5])
    assert bootstrap_ci(values, np.random.default_rng(7)) == tuple(expected)
    assert bootstrap_ci(values, np.random.default_rng(7), level=0.5) == tuple(
        np.percentile(values[idx].mean(axis=1), [25.0, 75.0]))


def test_format_summary_lines():
    from agents.metrics import format_summary

    summary = {"episodes": 4, "success_rate": 0.5, "success_rate_ci": [0.25, 0.75],
               "time_to_target": None, "violation_rate_by_type": {"collision": 0.25}}
    assert format_summary(summary).splitlines() == [
        "episodes                 4",
        "success_rate             0.500  [0.250, 0.750]",
        *[f"{name:24s} n/a" for name in (
            "collision_rate", "violation_rate", "trap_rate", "timeout_rate", "time_to_target",
            "path_ratio", "min_clearance", "control_effort", "liapunov_increase_share", "return")],
        "  violation collision      0.250",
    ]
