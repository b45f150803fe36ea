"""``findpath reproduce``: the JSON layout of its record, the paper's arrival times, the figures."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pytest

from agents import reproduce
from agents.reproduce import figures, findings, simulate
from findpath_env.scenario import PAPER_EXAMPLES, load_scenario

#: reproduced arrival times (docs/findings.md#arrival-times) and their tolerance
EXPECTED = {"example1": (22.61, 24.56), "example3": (29.40, 29.40), "example4": (36.31, 46.83)}
TOLERANCE = 0.02
KEYS = {"arrival_time", "paper_arrival_time", "final_distance", "min_margin", "max_dLdt",
        "steps_L_increased"}


#: what docs/findings.md states, as the tests check it
EX2_BELOW_AT_MOST = 1.0  # object 1 passes below T2 iff its initial upward speed x4(0) <= this
EX3_MAX_DLDT, EX3_LAST_POSITIVE, EX3_UNSATURATED_ARRIVAL = 58.0, 1.63, 29.53
EX4_GAP = 0.065  # paper 46.9 minus our robot-2 arrival
ZOH_SHIFT_EXAMPLE1, ZOH_SHIFT_ARMS_AT_MOST = 0.21, 0.03
VERDICTS = ("zero_order_hold", "example2_below", "example3_saturation", "example4_gap", "domain")


@pytest.fixture(scope="module")
def run_output(tmp_path_factory):
    """The output directory of one ``findpath reproduce`` and its wall time (seconds)."""
    directory = tmp_path_factory.mktemp("paper")
    parser = argparse.ArgumentParser()
    reproduce.add_arguments(parser)
    start = time.perf_counter()
    assert reproduce.run(parser.parse_args(["--out", str(directory), "--no-progress"])) == 0
    return directory, time.perf_counter() - start


@pytest.fixture(scope="module")
def out(run_output):
    return run_output[0]


@pytest.fixture(scope="module")
def data(out):
    return json.loads((out / "reproduction.json").read_text())


def test_json_layout(data):
    assert set(data["examples"]) == set(PAPER_EXAMPLES)
    for name, ex in data["examples"].items():
        assert KEYS <= set(ex), name
        assert len(ex["arrival_time"]) == 2 and len(ex["final_distance"]) == 2
        assert all(t is None or isinstance(t, float) for t in ex["arrival_time"])
        assert isinstance(ex["steps_L_increased"], int)
        assert set(ex["min_margin"]) == set(ex["antitargets"])
    for key in ("command", "commit", "machine", "date", "timing"):
        assert key in data


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_arrival_times_match_spec(data, name):
    assert data["examples"][name]["arrival_time"] == pytest.approx(EXPECTED[name], abs=TOLERANCE)


def test_paper_numbers_and_no_collision(data):
    for name, ex in data["examples"].items():
        assert all(m > 0 for m in ex["min_margin"].values()), name
        assert all(v > 0 for v in ex["min_barrier"].values()), name
        assert all(c > 0 for c in ex["clearance"].values()), name
    assert data["examples"]["example4"]["paper_arrival_time"] == [36.3, 46.9]


def test_liapunov_decrease_without_saturation(data):
    """Points: dL/dt = -sum rho v^2 <= 0 along the whole trajectory."""
    for name in ("example1", "example2"):
        assert data["examples"][name]["max_dLdt"] <= 0
        assert data["examples"][name]["steps_L_increased"] == 0


def test_findings_hold_with_their_directions_and_numbers(data):
    """Each finding of docs/findings.md, with its direction (above / below, who arrives first)
    and its number, and every verdict "confirmed"."""
    f = data["findings"]
    assert {key: f[key]["confirmed"] for key in VERDICTS} == {key: True for key in VERDICTS}
    ex2 = f["example2_below"]
    assert ex2["paper_initial_state"]["object1_passes_T2"] == "above"  # the paper says 'below'
    assert ex2["paper_initial_state"]["first_to_arrive"] == "object 2"
    assert [r["x4_0"] for r in ex2["sweep_x4_0"]] == list(findings.EX2_UPWARD_SPEEDS)
    for record in ex2["sweep_x4_0"]:
        expected = "below" if record["x4_0"] <= EX2_BELOW_AT_MOST else "above"
        assert record["object1_passes_T2"] == expected, record
    sat = f["example3_saturation"]
    assert sat["max_dLdt"] == pytest.approx(EX3_MAX_DLDT, rel=0.01)  # a finding, not a bug
    assert sat["last_time_dLdt_positive"] == pytest.approx(EX3_LAST_POSITIVE, abs=0.01)
    assert sat["without_saturation"]["max_dLdt"] <= 0
    assert sat["without_saturation"]["arrival_time"] == pytest.approx(
        [EX3_UNSATURATED_ARRIVAL] * 2, abs=0.01)
    assert f["example4_gap"]["paper_minus_ours"] == pytest.approx(EX4_GAP, abs=0.002)
    zoh = f["zero_order_hold"]
    assert zoh["max_shift_example1"] == pytest.approx(ZOH_SHIFT_EXAMPLE1, abs=0.01)
    assert zoh["max_shift_arms"] <= ZOH_SHIFT_ARMS_AT_MOST
    assert all(v > 0 for v in f["domain"]["min_barrier"].values())


def test_report_states_the_verdicts_and_directions(out):
    md = (out / "reproduction.md").read_text()
    assert md.count("**confirmed**") == len(VERDICTS) and "**refuted**" not in md
    assert "object 1 passes **above** T2" in md and "object 2 arrives first" in md


def test_verdicts_follow_the_evidence():
    """Fed counter-evidence, each finding comes out refuted: the verdicts are computed."""
    runs = {name: simulate.closed_loop(load_scenario(name)) for name in PAPER_EXAMPLES}
    assert findings.finding_zoh(runs, runs)["confirmed"] is False  # no shift at all
    slow = runs["example2"].scenario.replace(initial_state=[-25.0, 1, 0, 0.0, 25, 1, 0, 5])
    slow_run = simulate.closed_loop(slow)  # x4(0) = 0: object 1 passes below
    ex2 = findings.finding_ex2(slow_run, [slow_run])
    assert ex2["paper_initial_state"]["object1_passes_T2"] == "below" and not ex2["confirmed"]
    unsaturated = runs["example3"].scenario.replace(parameters={"saturation": False})
    assert not findings.finding_ex3_saturation(simulate.closed_loop(unsaturated))["confirmed"]
    link = runs["example4"].scenario.replace(parameters={"link_centre": "link"})
    assert not findings.finding_ex4_gap(simulate.closed_loop(link))["confirmed"]
    touched = {"example1": {"min_barrier": {"V1": 0.0, "V2": 1.0}}}
    assert not findings.finding_domain(touched)["confirmed"]


def test_timings_are_parts_of_the_run(data, run_output):
    """Each recorded stage took time, and together no longer than the whole run."""
    timing = data["timing"]
    assert set(timing) == {"simulations_s", "jit_load_s", "analysis_s", "figures_s"}
    assert all(seconds > 0 for seconds in timing.values())
    assert sum(timing.values()) <= run_output[1]


def test_reports_and_figures_written(out, data):
    md = (out / "reproduction.md").read_text()
    assert data["commit"] in md and "Paper vs ours" in md and "confirmed" in md
    assert "| example1 |" in (out / "README_SNIPPET.md").read_text()
    import matplotlib.image as mpimg

    for name in figures.FIGURES:
        image = mpimg.imread(out / name)
        assert image.shape[0] > 200 and image.shape[1] > 200, name
        assert np.std(image[..., :3]) > 0.05, f"{name} looks blank"
    assert not list(out.glob(".*")), "temporary files left behind"
