"""The drawing module: env frames and the paper-style scene figures."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from findpath_env import render
from findpath_env.integrate import get_stepper
from findpath_env.scenario import load_scenario
from findpath_env.systems.arms import arm


def _trajectory(name: str, n: int):
    sc = load_scenario(name)
    states, _ = get_stepper(sc.system).simulate(sc.initial_state, sc.params, sc.dt, n)
    return sc, states


@pytest.mark.parametrize("name", ["example1", "example4"])
@pytest.mark.parametrize("size", [(600, 600), (320, 240)])
def test_render_frame_shape_and_content(name, size):
    sc, states = _trajectory(name, 50)
    frame = render.render_frame(sc.system, sc.params, states, size=size)
    assert frame.shape == (size[1], size[0], 3) and frame.dtype == np.uint8
    assert frame.std() > 1, "blank frame"
    # one state (no trail yet) still renders
    assert render.render_frame(sc.system, sc.params, states[:1], size=size).shape == frame.shape


def test_render_frame_changes_with_state():
    sc, states = _trajectory("example3", 300)
    a = render.render_frame(sc.system, sc.params, states[:2])
    b = render.render_frame(sc.system, sc.params, states)
    assert np.any(a != b)


def test_render_frame_rejects_bad_input():
    sc, states = _trajectory("example1", 2)
    with pytest.raises(ValueError):
        render.render_frame(sc.system, sc.params, states[:0])
    with pytest.raises(ValueError):
        render.render_frame(sc.system, sc.params, states, size=(0, 10))


@pytest.mark.parametrize("centre", ["paper", "link"])
def test_link_disks_follow_link_centre_option(centre):
    sc = load_scenario("example3").replace(parameters={"link_centre": centre})
    s = np.asarray(sc.initial_state)
    centres, radii = arm.moving_disks(s[None], sc.params)
    r1, eps1 = sc.parameters["r1"], sc.parameters["eps1"]
    sign = -1.0 if centre == "paper" else 1.0
    expected = np.asarray(sc.parameters["b1"]) + 0.5 * (s[2] + sign * r1) * np.array(
        [np.cos(s[0]), np.sin(s[0])])
    assert centres[0, 0] == pytest.approx(expected)
    assert radii[0, 0] == pytest.approx(0.5 * (s[2] - r1) + eps1)


def test_positions_are_grippers_for_arms():
    sc, states = _trajectory("example4", 3)
    xy = render.positions(sc.system, sc.params, states)
    b1 = np.asarray(sc.parameters["b1"])
    assert np.linalg.norm(xy[:, 0] - b1, axis=-1) == pytest.approx(states[:, 2])


def test_scene_figure_has_equal_aspect_and_labels():
    sc, states = _trajectory("example1", 100)
    fig = render.scene_figure(sc.system, sc.params, states, sc.times[:101], "title")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "z1"
    assert fig.legends and fig._suptitle.get_text() == "title"



def test_every_figure_gets_the_one_provenance_footer():
    """``figure_png`` (benchmark, expert-map) stamps the same footer as the reproduction's and
    the benchmarks' figures: ``records.footer`` of the provenance, via ``stamp_provenance``."""
    import matplotlib.pyplot as plt

    from findpath_env.records import footer

    prov = {"command": "findpath x --y", "commit": "abc123", "machine": "box", "date": "today"}
    fig = plt.figure()
    assert render.figure_png(fig, prov)[:8] == b"\x89PNG\r\n\x1a\n"
    assert [t.get_text() for t in fig.texts] == [footer(prov)]
    fig = plt.figure()
    render.stamp_provenance(fig, prov, width=20)
    assert all(len(line) <= 20 for line in fig.texts[0].get_text().splitlines())
    assert fig.texts[0].get_text().replace("\n", " ") == footer(prov)
    plt.close(fig)
