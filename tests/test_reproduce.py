"""``findpath reproduce``: the JSON layout of issue 2, the paper's arrival times, the figures."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from agents import reproduce
from findpath_env.scenario import PAPER_EXAMPLES

#: reproduced arrival times (docs/findings.md#arrival-times) and the issue's tolerance
EXPECTED = {"example1": (22.61, 24.56), "example3": (29.40, 29.40), "example4": (36.31, 46.83)}
TOLERANCE = 0.02
KEYS = {"arrival_time", "paper_arrival_time", "final_distance", "min_margin", "max_dLdt",
        "steps_L_increased"}


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    directory = tmp_path_factory.mktemp("paper")
    parser = argparse.ArgumentParser()
    reproduce.add_arguments(parser)
    assert reproduce.run(parser.parse_args(["--out", str(directory), "--no-progress"])) == 0
    return directory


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


def test_spec_findings_are_reported(data):
    f = data["findings"]
    # docs/findings.md: Ex3 with saturation has dL/dt > 0 early (not a bug: a finding)
    assert f["example3_saturation"]["max_dLdt"] > 0
    assert f["example3_saturation"]["without_saturation"]["max_dLdt"] <= 0
    assert f["example2_below"]["paper_initial_state"]["object1_passes_T2"] in ("above", "below")
    assert len(f["example2_below"]["sweep_x4_0"]) == len(reproduce.EX2_UPWARD_SPEEDS)
    for key in ("zero_order_hold", "example2_below", "example3_saturation", "example4_gap", "domain"):
        assert isinstance(f[key]["confirmed"], bool), key


def test_simulations_are_timed(data):
    assert data["timing"]["simulations_s"] > 0


def test_reports_and_figures_written(out, data):
    md = (out / "reproduction.md").read_text()
    assert data["commit"] in md and "Paper vs ours" in md and "confirmed" in md
    assert "| example1 |" in (out / "README_SNIPPET.md").read_text()
    import matplotlib.image as mpimg

    for name in reproduce.FIGURES:
        image = mpimg.imread(out / name)
        assert image.shape[0] > 200 and image.shape[1] > 200, name
        assert np.std(image[..., :3]) > 0.05, f"{name} looks blank"
    assert not list(out.glob(".*")), "temporary files left behind"
