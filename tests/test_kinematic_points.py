"""The third system, one folder (``tests/kinematic_points``, registered by ``conftest.py``): its
own numbers beside the generic checks it gets by being registered, and what registering a folder
does (docs/adding-a-system.md)."""

from __future__ import annotations

import pickle
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import findpath_env
from agents.evaluate import evaluate
from findpath_env.envs.from_spec import FindPath2KinematicEnv, FindPath2KinematicVectorEnv
from findpath_env.integrate import Stepper
from findpath_env.pettingzoo import module_of
from findpath_env.random_scenarios import load_random_scenario, tiers
from findpath_env.scenario import ScenarioError, load_scenario
from findpath_env._numba import sources_stamp
from findpath_env.systems import SPECS, get_system
from findpath_env.systems.base import folder_stamp
from findpath_env.systems.point_masses import point

from kinematic_points import kinematic

FOLDER = kinematic.SPEC.scenario_dir
EXAMPLE = f"{FOLDER}/kinematic_example.yaml"


def test_the_folder_is_registered_with_its_id_envs_and_tiers():
    assert SPECS["kinematic"] is kinematic.SPEC
    assert findpath_env.register_systems("kinematic_points") == (kinematic.SPEC,)  # once
    env = gym.make("FindPath2Kinematic-v0")
    assert type(env.unwrapped) is FindPath2KinematicEnv and env.action_space.shape == (4,)
    assert env.observation_space.shape == (10,) and env.unwrapped.state.shape == (4,)
    assert type(gym.make_vec("FindPath2Kinematic-v0", num_envs=3)) is FindPath2KinematicVectorEnv
    assert tiers("kinematic") == ("random",)  # the fixed example beside it is no tier
    # the classes are looked up by name, so they pickle by reference
    assert pickle.loads(pickle.dumps(FindPath2KinematicEnv)) is FindPath2KinematicEnv
    assert module_of("kinematic").parallel_env().possible_agents == ["object_0", "object_1"]


def test_its_kernels_are_cached_on_its_own_sources():
    """The package's sources key the package's kernels; a folder outside it adds the stamp of
    its own files, so editing its maths compiles afresh instead of running the old code."""
    assert kinematic.KERNEL_MATHS.tag == "kinematic_" + sources_stamp(Path(kinematic.__file__).parent)
    assert folder_stamp(kinematic) != "" and folder_stamp(point) == ""
    assert get_system("point").kernel_maths.tag == "point"


def test_a_name_another_folder_holds_is_refused(tmp_path, monkeypatch):
    folder = tmp_path / "clash_folder"
    folder.mkdir()
    (folder / "__init__.py").write_text(textwrap.dedent("""
        import dataclasses
        from kinematic_points import kinematic
        SPECS = (dataclasses.replace(kinematic.SPEC, env_id="FindPathClash-v0"),)
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ValueError, match=r"\['kinematic'\] .* already registered"):
        findpath_env.register_systems("clash_folder")
    sys.modules.pop("clash_folder", None)
    assert "FindPathClash-v0" not in gym.registry


def test_a_folder_without_specs_is_named(tmp_path, monkeypatch):
    (tmp_path / "empty_folder").mkdir()
    (tmp_path / "empty_folder" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(TypeError, match="empty_folder must define SPECS"):
        findpath_env.register_systems("empty_folder")


def test_the_law_brings_both_objects_home_around_each_other():
    """The example (the paper's Example 1 arrangement): the gradient law, in closed loop,
    takes both objects into their arrival tolerance while L falls and every antitarget and the
    real geometry stay clear."""
    sc = load_scenario(EXAMPLE)
    system = get_system("kinematic")
    traj, _ = Stepper(system).simulate(np.array(sc.initial_state), sc.params, sc.dt, sc.n_steps)
    distance = system.target_distance(traj, sc.params)
    assert np.all(distance[-1] < sc.arrival_tolerance)
    assert np.all(np.diff(system.liapunov(traj, sc.params)) <= 0.0)
    assert np.all(system.margins(traj, sc.params) > 0.0)
    # they pass each other: object 1 starts left of object 2 and ends right of it
    assert traj[0, 0] < traj[0, 2] and traj[-1, 0] > traj[-1, 2]


def test_the_expert_succeeds_on_its_random_tier_through_the_evaluation():
    summary, _ = evaluate("expert", "FindPath2Kinematic-v0", None, 20, 0)
    assert summary["success_rate"] == 1.0 and summary["violation_rate"] == 0.0, summary


def test_the_vector_env_is_the_single_env_row_for_row():
    vec = gym.make_vec("FindPath2Kinematic-v0", num_envs=2, expert_in_the_loop=True)
    singles = [gym.make("FindPath2Kinematic-v0", expert_in_the_loop=True) for _ in range(2)]
    obs, _ = vec.reset(seed=3)
    for i, env in enumerate(singles):
        assert np.array_equal(env.reset(seed=3 + i)[0], obs[i])
    rng = np.random.default_rng(0)
    for _ in range(30):
        actions = rng.uniform(-0.3, 0.3, (2, 4)).astype(np.float32)
        obs, reward, *_ = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, *_ = env.step(actions[i])
            assert np.array_equal(o, obs[i]) and r == reward[i]


def test_its_scenarios_are_checked_against_its_sizes():
    sc = load_scenario(EXAMPLE)
    with pytest.raises(ScenarioError, match="initial_state must be a list of 4 numbers"):
        sc.replace(initial_state=[0.0] * 8)
    with pytest.raises(ScenarioError, match=r"must have 4 components \(x1, x2, y1, y2\)"):
        sc.check_state(np.zeros(3))
    with pytest.raises(ScenarioError, match="outside the domain: V1"):
        sc.check_state([-12.0, 0.0, 25.0, 0.0])  # object 1 on target 2
    assert load_random_scenario("kinematic").sample(np.random.default_rng(0), 4)[1].shape == (4, 4)


def test_it_renders():
    env = gym.make("FindPath2Kinematic-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(4, dtype=np.float32))
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8 and frame.std() > 0
