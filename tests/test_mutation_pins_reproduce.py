"""agents/reproduce's findings and verdicts on hand-made trajectories: behaviour that mutation
testing (results/mutation_report.md) found unpinned. The thresholds are docs/findings.md's."""

import numpy as np
import pytest

from agents.reproduce import findings
from findpath_env.scenario import load_scenario

#: docs/findings.md#example-3-saturation: both robots arrive at 29.53 without saturation
EX3_UNSATURATED_ARRIVAL = 29.53


class HandMadeRun:
    """What the findings read of a :class:`agents.reproduce.simulate.Trajectory`, set by hand: the scenario, the
    states ``(T, 8)``, the arrival times and the ``evaluation`` arrays."""

    def __init__(self, scenario, arrivals=(None, None), states=None, evaluation=None):
        self.scenario, self.arrivals = scenario, list(arrivals)
        self.states = np.zeros((3, 8)) if states is None else np.asarray(states, dtype=float)
        self.evaluation = evaluation or {}
        self.times = scenario.times[: len(self.states)]

    def arrival_times(self):
        return self.arrivals


def _zoh_finding(ex1_shift: float | None, arm_shift: float | None):
    """finding_zoh on hand-made arrival times: the zero-order hold shifts Example 1's second
    object by ``ex1_shift`` and Example 4's second robot by ``arm_shift`` (None: never arrives)."""
    ours = {"example1": (22.6, 24.6), "example3": (29.4, 29.4), "example4": (36.3, 46.8)}
    held = {"example1": (22.6, None if ex1_shift is None else 24.6 + ex1_shift),
            "example3": (29.4, 29.4),
            "example4": (36.3, None if arm_shift is None else 46.8 + arm_shift)}
    runs = {n: HandMadeRun(load_scenario(n), a) for n, a in ours.items()}
    zoh = {n: HandMadeRun(load_scenario(n), a) for n, a in held.items()}
    return findings.finding_zoh(runs, zoh)


def test_zoh_verdict_is_example1_about_0_2_and_the_arms_at_most_0_03():
    """docs/findings.md#zero-order-hold: Example 1 shifted by about 0.2 (read as 0.1..0.4, half
    to twice), the arms by at most 0.03, in either direction."""
    found = _zoh_finding(0.21, -0.03)
    assert found["confirmed"] is True
    assert found["max_shift_example1"] == 0.21 and found["max_shift_arms"] == 0.03
    assert found["examples"]["example1"]["shift"] == [0.0, 0.21]  # held minus closed loop
    assert found["examples"]["example4"]["shift"] == [0.0, -0.03]
    assert found["examples"]["example1"]["zero_order_hold"] == [22.6, 24.81]
    assert found["examples"]["example1"]["closed_loop"] == [22.6, 24.6]
    for ex1, arms in ((0.4, 0.0), (0.1, 0.0), (-0.4, 0.0)):
        assert _zoh_finding(ex1, arms)["confirmed"] is True, (ex1, arms)
    for ex1, arms in ((0.41, 0.0), (0.09, 0.0), (-0.41, 0.0), (0.2, 0.031), (0.2, -0.031)):
        assert _zoh_finding(ex1, arms)["confirmed"] is False, (ex1, arms)
    unconfirmed = _zoh_finding(None, None)  # only zero shifts left: Example 1 not shifted
    assert unconfirmed["confirmed"] is False and unconfirmed["max_shift_example1"] == 0.0


def _ex2_run(x1, x3, arrivals=(None, None), distances=None, x4_0=5.0):
    scenario = load_scenario("example2")
    state = list(scenario.initial_state)
    state[3] = x4_0
    states = np.zeros((len(x1), 8))
    states[:, 0], states[:, 2] = x1, x3
    evaluation = {"target_distance": np.full((len(x1), 2), 50.0) if distances is None
                  else np.asarray(distances, dtype=float)}
    return HandMadeRun(scenario.replace(initial_state=state), arrivals, states, evaluation)


def test_object1_passes_above_or_below_T2_at_its_first_crossing():
    """Example 2's T2 is centred at p2 = (-12, 0): object 1's height x3 just after x1 first
    crosses -12 decides, strictly above 0 being 'above'."""
    passes = lambda x1, x3: findings._passes_T2(_ex2_run(x1, x3))  # noqa: E731
    assert passes([-20, -15, -10], [1, 2, 3]) == "above"
    assert passes([-20, -15, -10], [1, 2, -1]) == "below"
    assert passes([-20, -15, -10], [1, 2, 0.0]) == "below"  # at the centre's height: not above
    assert passes([-5, -10, -14], [0, 0, 2]) == "above"  # crossing leftwards counts too
    assert passes([-20, -10, -14, -10], [0, 5, -5, -5]) == "above"  # the first crossing decides
    assert passes([-20, -15, -13], [1, 2, 3]) == "never crosses"


def test_ex2_record_names_who_arrives_first_and_when_each_enters_its_disk():
    crossing = ([-20, -15, -10], [1, 2, 3])
    first = lambda arrivals: findings._ex2_record(_ex2_run(*crossing, arrivals))["first_to_arrive"]  # noqa: E731
    assert first((10.0, 12.0)) == "object 1" and first((12.0, 10.0)) == "object 2"
    assert first((10.0, 10.0)) == "both" and first((None, None)) == "none"
    assert first((None, 5.0)) == "object 2" and first((5.0, None)) == "object 1"
    # target radii rp1 = rp2 = 6: entering the disk is a distance below 6 (times 0, 0.03, 0.06)
    record = findings._ex2_record(_ex2_run(*crossing, (0.06, None),
                                            [[10, 10], [5.9, 7], [3, 6.0]], x4_0=2.0))
    assert record["enters_target_disk"] == [0.03, None] and record["arrival_time"] == [0.06, None]
    assert record["x4_0"] == 2.0 and record["object1_passes_T2"] == "above"


def test_ex2_verdict_needs_above_at_the_papers_speed_and_below_exactly_at_or_under_1():
    above = ([-20, -15, -10], [1, 2, 3])
    below = ([-20, -15, -10], [1, 2, -3])
    paper = _ex2_run(*above, x4_0=5.0)
    sweep = lambda *runs: [_ex2_run(*shape, x4_0=v) for v, shape in runs]  # noqa: E731
    good = sweep((5.0, above), (1.2, above), (1.0, below), (0.0, below))
    found = findings.finding_ex2(paper, good)
    assert found["confirmed"] is True
    assert [r["x4_0"] for r in found["sweep_x4_0"]] == [5.0, 1.2, 1.0, 0.0]
    assert found["paper_initial_state"]["object1_passes_T2"] == "above"
    assert findings.finding_ex2(paper, sweep((1.0, above)))["confirmed"] is False  # 1: below
    assert findings.finding_ex2(paper, sweep((1.2, below)))["confirmed"] is False  # above 1
    assert findings.finding_ex2(_ex2_run(*below), good)["confirmed"] is False  # the paper's


def _ex4_gap(robot2_arrival, n: int = 3000):
    """finding_ex4_gap on ``n`` hand-made samples (3000: more than the paper's 46.9 / dt =
    2758.8), robot 2's distance at sample k being k."""
    scenario = load_scenario("example4")
    distances = np.stack([np.zeros(n), np.arange(n, dtype=float)], axis=1)
    run = HandMadeRun(scenario, (36.3, robot2_arrival), np.zeros((n, 8)),
                      {"target_distance": distances})
    return findings.finding_ex4_gap(run)


def test_ex4_gap_is_0_07_within_0_01_and_read_at_the_papers_time():
    found = _ex4_gap(46.825)
    assert found["confirmed"] is True and found["paper_minus_ours"] == 0.075
    assert found["ours"] == 46.825 and found["paper"] == 46.9
    assert found["distance_at_paper_time"] == 2759.0  # sample round(46.9 / 0.017)
    assert _ex4_gap(46.835)["confirmed"] is True  # 0.065
    assert _ex4_gap(46.815)["confirmed"] is False  # 0.085
    assert _ex4_gap(46.845)["confirmed"] is False  # 0.055
    assert _ex4_gap(46.95)["confirmed"] is False  # arrives after the paper
    # times and the gap to 4 decimals, as every reported time
    found = _ex4_gap(46.82513)
    assert found["ours"] == 46.8251 and found["paper_minus_ours"] == 0.0749
    # a run shorter than the paper's time is read at its last sample
    assert _ex4_gap(46.825, n=100)["distance_at_paper_time"] == 99.0
    missing = _ex4_gap(None)
    assert missing["confirmed"] is False and missing["paper_minus_ours"] is None


def test_domain_verdict_is_every_barrier_positive():
    summaries = {"example1": {"min_barrier": {"V1": 0.5, "V2": 2.0}},
                 "example3": {"min_barrier": {"W1": 1e-6, "W2": 3.0}}}
    found = findings.finding_domain(summaries)
    assert found["confirmed"] is True and found["min_barrier"] == {"example1": 0.5, "example3": 1e-6}
    summaries["example3"]["min_barrier"]["W2"] = -1e-6
    assert findings.finding_domain(summaries)["confirmed"] is False


def _ex3_saturation(max_rate: float, positive_until: int):
    """finding_ex3_saturation on Example 3 with a hand-made dL/dt: ``max_rate`` at t = 0, then 1
    up to sample ``positive_until`` (dt = 0.01), then -1."""
    scenario = load_scenario("example3")
    rate = -np.ones(400)
    rate[0], rate[1:positive_until + 1] = max_rate, 1.0
    return findings.finding_ex3_saturation(
        HandMadeRun(scenario, states=np.zeros((400, 8)), evaluation={"liapunov_rate": rate}))


def test_ex3_saturation_verdict_is_about_58_until_about_1_6():
    """docs/findings.md#example-3-saturation: dL/dt up to about +58 at t = 0 (read as within 5 %)
    and positive until about t = 1.6 (within 10 %)."""
    found = _ex3_saturation(58.0, 160)
    assert found["confirmed"] is True
    assert found["max_dLdt"] == 58.0 and found["dLdt_at_0"] == 58.0
    assert found["time_of_max_dLdt"] == 0.0 and found["last_time_dLdt_positive"] == 1.6
    assert found["time_dLdt_positive"] == pytest.approx(1.61)  # 161 samples of 0.01
    assert found["accel_limit"] == 1.0
    # the demanded x4' at t = 0 is -13.7 (docs/corrections.md), clipped to the limit -1
    assert found["demanded_acceleration_at_0"]["x4'"] == pytest.approx(-13.7, abs=0.05)
    assert found["without_saturation"]["arrival_time"] == pytest.approx(
        [EX3_UNSATURATED_ARRIVAL] * 2, abs=0.01)
    assert found["without_saturation"]["max_dLdt"] <= 0
    assert found["without_saturation"]["min_barrier"] > 0
    # dL/dt = 0 (at rest) is not an increase: zeros after t = 1.6 leave its last positive time
    scenario = load_scenario("example3")
    rate = np.zeros(400)
    rate[0], rate[1:161] = 58.0, 1.0
    resting = findings.finding_ex3_saturation(
        HandMadeRun(scenario, states=np.zeros((400, 8)), evaluation={"liapunov_rate": rate}))
    assert resting["last_time_dLdt_positive"] == 1.6 and resting["confirmed"] is True
    for rate, until in ((60.8, 160), (55.2, 160), (58.0, 175), (58.0, 145)):
        assert _ex3_saturation(rate, until)["confirmed"] is True, (rate, until)
    for rate, until in ((61.0, 160), (55.0, 160), (58.0, 177), (58.0, 143)):
        assert _ex3_saturation(rate, until)["confirmed"] is False, (rate, until)


def test_verdict_is_confirmed_only_when_the_finding_says_so():
    assert findings.verdict({"confirmed": True}) == "**confirmed**"
    assert findings.verdict({"confirmed": False}) == "**refuted**"
    assert findings.verdict({"spec": "no verdict"}) == "**refuted**"


def test_shifts_are_read_to_four_decimals_and_closeness_includes_the_tolerance():
    assert findings._shift([1.23456, None, 2.0], [0.0, 1.0, None]) == [1.2346, None, None]
    assert findings._close(1.5, 1.0, 0.5) is True  # exactly at the tolerance (binary-exact)
    assert findings._close(1.5, 1.0, 0.25) is False and findings._close(None, 1.0, 9.0) is False


def test_zoh_finding_without_any_held_arrival_reports_no_shift():
    names = ("example1", "example3", "example4")
    runs = {n: HandMadeRun(load_scenario(n), (20.0, 21.0)) for n in names}
    zoh = {n: HandMadeRun(load_scenario(n), (None, None)) for n in names}
    found = findings.finding_zoh(runs, zoh)
    assert found["max_shift_example1"] is None and found["max_shift_arms"] is None
    assert found["confirmed"] is False


def test_ex3_saturation_times_are_read_off_the_run_to_four_decimals():
    """Times off the 0.01 grid (a hand-made time axis): the maximum of dL/dt and its last
    positive time are the run's own times, rounded to 4 decimals; the demanded accelerations are
    named by the state's rates."""
    scenario = load_scenario("example3")
    rate = -np.ones(400)
    rate[1:160], rate[160] = 1.0, 58.0  # the maximum is the last positive sample
    run = HandMadeRun(scenario, states=np.zeros((400, 8)), evaluation={"liapunov_rate": rate})
    run.times = run.times + 0.000049
    found = findings.finding_ex3_saturation(run)
    assert found["time_of_max_dLdt"] == 1.6 and found["last_time_dLdt_positive"] == 1.6
    assert set(found["demanded_acceleration_at_0"]) == {"x2'", "x4'", "y2'", "y4'"}
