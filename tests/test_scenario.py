"""Scenario loading and validation: every bad field gives its own clear error."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
import yaml

from findpath_env.scenario import (
    PAPER_EXAMPLES, Scenario, ScenarioError, config_dir, load_scenario, load_yaml)
from findpath_env.systems import get_system


@pytest.fixture(scope="module")
def raw():
    return {name: load_yaml(config_dir() / "paper" / f"{name}.yaml") for name in PAPER_EXAMPLES}


@pytest.mark.parametrize("name", PAPER_EXAMPLES)
def test_paper_examples_load_with_every_table_parameter(name):
    scenario = load_scenario(name)
    system = get_system(scenario.system)
    assert scenario.name == name
    assert scenario.params.shape == (len(system.param_names),)
    assert len(scenario.initial_state) == 8
    assert scenario.arrival_tolerance == (1.4 if scenario.system == "point" else 0.001)
    assert scenario.n_steps == math.floor(scenario.t_final / scenario.dt + 1e-9)
    # round trip
    assert Scenario.from_dict(scenario.to_dict()).params.tolist() == scenario.params.tolist()


def test_table_values_and_spec_corrections():
    ex1, ex2, ex3, ex4 = (load_scenario(n) for n in PAPER_EXAMPLES)
    assert (ex1.t_final, ex1.dt, ex2.t_final, ex3.dt, ex4.dt) == (30.0, 0.03, 100.0, 0.01, 0.017)
    assert ex2.parameters["beta2"] == (20.0, 20.0)
    assert ex2.parameters["convergence"] == (20.0, 20.0, 10.0, 10.0)
    assert ex3.initial_state[0] == pytest.approx(5 * math.pi / 4)
    assert ex3.parameters["beta1"] == (1.0, 0.001, 1.0, 1.0, 1.0, 1.0)
    # docs/corrections.md#typos: Table 4's target row is (p1c1, p1c2), robot 2's row
    # b21 = b22 = b23 = 2.0
    assert ex4.parameters["p1"] == (0.0, 0.6)
    assert ex4.parameters["beta2"][:3] == (2.0, 2.0, 2.0)
    assert ex4.parameters["b1"] == (-1.0, 0.0) and ex4.parameters["b2"] == (1.0, 0.0)


def test_scenarios_are_immutable():
    scenario = load_scenario("example1")
    with pytest.raises(dataclasses.FrozenInstanceError):
        scenario.dt = 0.1
    with pytest.raises(TypeError):
        scenario.parameters["rp1"] = 1.0
    with pytest.raises(ValueError):
        scenario.params[0] = 1.0


def _broken(raw, name, path, value, delete=False):
    data = copy.deepcopy(raw[name])
    node = data
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


BAD = [
    # (example, path, value, message fragment)
    ("example1", ("colour",), "red", "unknown key(s) ['colour']"),
    ("example1", ("parameters", "rp3"), 1.0, "unknown key(s) ['rp3'] in parameters"),
    ("example1", ("safety", "radius"), 1.0, "unknown key(s) ['radius'] in safety"),
    ("example1", ("dt",), "fast", "dt must be a number"),
    ("example1", ("dt",), 0.0, "dt must be > 0"),
    ("example1", ("t_final",), -1.0, "t_final must be > 0"),
    ("example1", ("dt",), 50.0, "dt must be <= t_final"),
    ("example1", ("arrival_tolerance",), True, "arrival_tolerance must be a number"),
    ("example1", ("parameters", "rp1"), -6.0, "parameters.rp1 must be > 0"),
    ("example1", ("parameters", "rap2"), 0.0, "parameters.rap2 must be > 0"),
    ("example1", ("parameters", "beta1"), [5.0, 0.0], "parameters.beta1[1] must be > 0"),
    ("example1", ("parameters", "beta1"), [5.0], "parameters.beta1 must be a list of 2 numbers"),
    ("example1", ("parameters", "convergence"), [5, 5, -5, 5], "parameters.convergence[2] must be > 0"),
    ("example1", ("parameters", "p1"), [12.0, "zero"], "parameters.p1[1] must be a number"),
    ("example1", ("parameters", "p1"), [-10.0, 0.0], "targets overlap"),
    ("example1", ("control_bound",), [1, 1, 1], "control_bound must be a list of 4 numbers"),
    ("example1", ("initial_state",), [0.0] * 7, "initial_state must be a list of 8 numbers"),
    ("example1", ("initial_state",), [float("nan")] + [0.0] * 7, "initial_state[0] must be finite"),
    ("example1", ("initial_state",), [-12, 0, 0, 5, 25, 1, 0, 5], "V1 (object 1 vs target T2)"),
    ("example1", ("initial_state",), [20, 0, 0, 5, 22, 1, 0, 5], "V2 (object 1 vs object 2's avoidance disk)"),
    ("example1", ("system",), "boat", "system must be one of ['arm', 'kinematic', 'point'], got 'boat'"),
    ("example1", ("name",), "", "name must be a non-empty string"),
    ("example3", ("parameters", "link_centre"), "middle", "parameters.link_centre must be one of"),
    ("example3", ("parameters", "saturation"), "yes", "parameters.saturation must be true or false"),
    ("example3", ("parameters", "m2"), 0.0, "parameters.m2 must be > 0"),
    ("example3", ("parameters", "eps1"), -0.01, "parameters.eps1 must be > 0"),
    ("example3", ("parameters", "beta2"), [1, 1, 1, 1, 1], "parameters.beta2 must be a list of 6 numbers"),
    ("example3", ("parameters", "max_extension"), 0.5, "min_extension must be < parameters.max_extension"),
    ("example3", ("initial_state",), [3.9, 1.5, 1.8, 0.1, 0.78, 0.1, 1.8, 0.1], "V4 (robot 1 angular speed limit)"),
    ("example3", ("initial_state",), [3.9, 0.1, 2.5, 0.1, 0.78, 0.1, 1.8, 0.1], "V5 (robot 1 extension limits)"),
    ("example3", ("initial_state",), [3.9, 0.1, 1.8, 0.1, 0.78, 0.1, 1.8, -1.0], "W6 (robot 2 linear speed limit)"),
    ("example3", ("safety", "link_radius"), -1.0, "safety.link_radius must be >= 0"),
]


@pytest.mark.parametrize("name,path,value,message", BAD, ids=[f"{b[1][-1]}-{i}" for i, b in enumerate(BAD)])
def test_bad_field_gives_its_own_error(raw, name, path, value, message):
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(_broken(raw, name, path, value))
    assert message in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("key", ["dt", "parameters", "initial_state", "control_bound"])
def test_missing_required_key(raw, key):
    with pytest.raises(ScenarioError, match=f"missing required key.*{key}"):
        Scenario.from_dict(_broken(raw, "example3", (key,), None, delete=True))


def test_missing_parameter(raw):
    with pytest.raises(ScenarioError, match=r"parameters.rap1 is required"):
        Scenario.from_dict(_broken(raw, "example1", ("parameters", "rap1"), None, delete=True))


def test_arm_optional_parameters_default_to_the_paper(raw):
    data = copy.deepcopy(raw["example3"])
    for key in ("link_centre", "saturation", "accel_limit", "max_extension"):
        del data["parameters"][key]
    scenario = Scenario.from_dict(data)
    assert scenario.parameters["link_centre"] == "paper" and scenario.parameters["saturation"] is True
    np.testing.assert_array_equal(scenario.params, load_scenario("example3").params)


def test_saturation_off_is_an_infinite_acceleration_limit():
    off = load_scenario("example3").replace(parameters={"saturation": False})
    assert off.params[35] == math.inf


def test_files(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="must be a mapping"):
        load_scenario(listy)
    with pytest.raises(ScenarioError, match="valid names: .*example1"):
        load_scenario("example9")
    good = tmp_path / "mine.yaml"
    good.write_text(yaml.safe_dump(load_scenario("example2").to_dict()))
    assert load_scenario(good).params.tolist() == load_scenario("example2").params.tolist()


def test_check_state_names_the_constraint():
    scenario = load_scenario("example4")
    s = np.array(scenario.initial_state)
    s[3] = 1.0
    with pytest.raises(ScenarioError, match=r"V6 \(robot 1 linear speed limit\)"):
        scenario.check_state(s)
    with pytest.raises(ScenarioError, match="8 components"):
        scenario.check_state(s[:5])


@pytest.mark.parametrize("system", ["point", "arm"])
def test_one_admissibility_for_the_sampler_resets_and_expert_map(system):
    """The sampler's compiled test, :func:`admissible` (expert-map) and
    :meth:`Scenario.check_state` (episode resets) agree row by row, on candidates of which some
    leave the domain or move the targets onto each other or out of reach (the real-geometry
    message: tests/test_bad_input.py)."""
    from agents.expert_map import admissible as expert_map_admissible
    from findpath_env.envs.base import scenario_state
    from findpath_env.random_scenarios import load_random_scenario
    from findpath_env.scenario import admissible

    random = load_random_scenario(system)
    rng = np.random.default_rng(5)
    params, states = random._candidates(rng.random((400, random.param_low.size + 8)))
    states = states + rng.normal(0.0, 1.0, states.shape) * (random.state_high - random.state_low + 0.1)
    params[::5, 2:4] = params[::5, 0:2] + rng.normal(0.0, 1.5, (len(params[::5]), 2))
    radius = random.base.safety_radius
    ok = admissible(system, states, params, radius)
    assert 0.05 < ok.mean() < 0.95
    assert np.array_equal(random.admissible(states, params), ok)
    base = random.base
    assert np.array_equal(expert_map_admissible(base, states), admissible(system, states, base.params, radius))
    P = get_system(system).spec.P
    disjoint = params[:, P.rp1] + params[:, P.rp2] < np.hypot(params[:, P.p1c1] - params[:, P.p2c1],
                                                             params[:, P.p1c2] - params[:, P.p2c2])
    assert not disjoint.all()  # (overlapping targets: Scenario.from_dict refuses them first)
    for k in np.flatnonzero(disjoint):
        try:
            scenario_state(base, params[k], states[k], "state")
            accepted = True
        except ScenarioError as exc:
            accepted = False
            assert "must be > 0" in str(exc)
        assert accepted == ok[k], k
