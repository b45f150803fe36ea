"""N point masses in space (dim=3, docs/npoint3d.md): the maths (gradient, dL/dt, the plane
embedded bit for bit), the env and its vector env, n_point_v0, scenarios, bad input, drawing."""

from __future__ import annotations

import json
import warnings
import zipfile

import gymnasium as gym
import numpy as np
import pytest

from conftest import admissible_states, finite_difference_gradient
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test

import findpath_env  # noqa: F401  (registers the ids)
from findpath_env.integrate_npoint import O_OUTCOME, SUCCESS, rollouts, simulate
from findpath_env.npoint_scenarios import load_npoint_distribution
from findpath_env.pettingzoo import AgentExpert, n_point_v0
from findpath_env.scenario import ScenarioError
from findpath_env.systems.point_masses.npoint import (
    NPointSystem, maths, n_params, param_blocks, planar_in_space, view_size,
)

NS = range(2, 9)


def _random_params(n: int, rng: np.random.Generator) -> np.ndarray:
    """Targets spread over a sphere, every radius, beta and damping drawn."""
    m = maths(3)
    p = np.empty(n_params(n, 3))
    blocks = param_blocks(n, 3)
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    p[blocks.targets] = ((10.0 + 3.0 * n) * directions).ravel()
    radii = rng.uniform(2.0, 4.0, 2 * n)
    p[blocks.target_radii], p[blocks.avoidance_radii] = radii[:n], radii[n:]
    p[blocks.betas] = rng.uniform(1.0, 5.0, blocks.betas.stop - blocks.betas.start)
    p[blocks.damping] = rng.uniform(1.0, 5.0, 3 * n)
    assert m.damping_index(n, 0) == blocks.damping.start
    return p


@pytest.mark.parametrize("n", NS)
def test_gradient_matches_central_differences_in_space(n):
    rng = np.random.default_rng(n)
    system = NPointSystem(n, dim=3)
    params = _random_params(n, rng)
    states = admissible_states(system, params, 20, rng)
    grad = system.gradient(states, params)
    scale = np.maximum(np.linalg.norm(grad, axis=-1), 1.0)
    rel = np.abs(finite_difference_gradient(system, states, params) - grad) / scale[:, None]
    assert rel.max() < 1e-6, (np.unravel_index(rel.argmax(), rel.shape), rel.max())


@pytest.mark.parametrize("n", NS)
def test_liapunov_rate_is_minus_the_damped_kinetic_terms_in_space(n):
    rng = np.random.default_rng(100 + n)
    system = NPointSystem(n, dim=3)
    params = _random_params(n, rng)
    start = admissible_states(system, params, 1, rng, margin=5.0)[0]
    traj = simulate(n, start, params, h=0.005, n_steps=400, dim=3)
    assert np.all(np.isfinite(traj))
    controls = system.expert_control(traj, params)
    rate = system.liapunov_rate(traj, controls, params)
    damping = params[param_blocks(n, 3).damping]
    expected = -np.sum(damping * traj[:, 1::2] ** 2, axis=-1)
    size = np.sum(np.abs(system.gradient(traj, params) * system.dynamics(traj, controls)), axis=-1)
    np.testing.assert_array_less(np.abs(rate - expected), 1e-10 * np.maximum(size, 1.0))
    assert expected.min() < -1e-3
    L = system.liapunov(traj, params)
    assert np.all(np.diff(L) <= 1e-9 * L[0]) and L[-1] < L[0]


@pytest.mark.parametrize("n", NS)
def test_the_plane_inside_space_is_the_planar_system_to_the_last_bit(n):
    """Every z, z' and target z 0: the 3-D closed loop never leaves the plane and its x, y
    components are the planar trajectory bit for bit, and so are whole episodes' outcomes."""
    d = load_npoint_distribution(n)
    params, states = d.sample(np.random.default_rng(n), 12)
    s3, p3 = planar_in_space(states, params)
    planar = simulate(n, states[0], params[0], d.dt, 300, d.control_bound)
    spatial = simulate(n, s3[0], p3[0], d.dt, 300, d.control_bound, dim=3).reshape(301, n, 6)
    assert np.array_equal(spatial[:, :, :4].reshape(301, 4 * n), planar)
    assert not np.any(spatial[:, :, 4:])
    kw = dict(h=d.dt, n_steps=d.n_steps, frame_skip=d.frame_skip, bound=d.control_bound,
              radius=d.object_radius, arena_radius=d.arena_radius,
              success_tolerance=d.success_tolerance, success_speed=d.success_speed,
              trap_speed=0.05, trap_duration=3.0)
    assert np.array_equal(rollouts(n, s3, p3, dim=3, **kw), rollouts(n, states, params, **kw))
    # the envs' observation: the planar views with a zero z in every vector
    system2, system3 = NPointSystem(n), NPointSystem(n, dim=3)
    v2 = system2.observation(states, params).reshape(12, n, -1, 2)
    v3 = system3.observation(s3, p3).reshape(12, n, -1, 3)
    assert np.array_equal(v3[..., :2], v2) and not np.any(v3[..., 2])


@pytest.mark.parametrize("n", [2, 5, 8])
def test_env_in_space_passes_check_env_and_its_vector_env_steps_the_same(n):
    env = gym.make("FindPathNPoint-v0", num_objects=n, dim=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (n * view_size(n, 3),)
    assert env.action_space.shape == (3 * n,)
    vec = gym.make_vec("FindPathNPoint-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       num_objects=n, dim=3)
    obs, _ = vec.reset(seed=[7, 8])
    single, _ = env.reset(seed=7)
    assert np.array_equal(obs[0], single)
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(-1, 1, (2, 3 * n)).astype(np.float32)
        obs, r, term, trunc, info = vec.step(a)
        o1, r1, t1, tr1, i1 = env.step(a[0])
        if term[0] or trunc[0]:
            break
        assert np.array_equal(obs[0], o1) and r[0] == r1 and info["distance"].shape == (2, n)


def test_expert_in_the_loop_reaches_every_target_in_space():
    env = gym.make("FindPathNPoint-v0", num_objects=4, dim=3, expert_in_the_loop=True)
    env.reset(seed=3)
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(np.zeros(12, dtype=np.float32))
        if terminated or truncated:
            break
    assert info["is_success"] and info["violation"] == ""
    assert np.all(info["distance"] < 1.4)


@pytest.mark.parametrize("n", [2, 5, 8])
def test_n_point_v0_in_space_passes_pettingzoo_api_tests(n):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parallel_api_test(n_point_v0.parallel_env(num_objects=n, dim=3), num_cycles=30)
        api_test(n_point_v0.env(num_objects=n, dim=3), num_cycles=30)
    env = n_point_v0.parallel_env(num_objects=n, dim=3)
    assert env.action_space("object_0").shape == (3,)
    assert env.observation_space("object_0").shape == (view_size(n, 3),)


def test_each_agent_half_of_the_expert_equals_the_centralised_expert_in_space():
    env = n_point_v0.parallel_env(num_objects=4, dim=3)
    obs, _ = env.reset(seed=2)
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    central = env.unwrapped.state()
    for k, a in enumerate(env.possible_agents):
        np.testing.assert_allclose(experts[a].actions(obs[a]),
                                   experts[a].from_centralised(central), atol=1e-5)
    for _ in range(300):
        if not env.agents:
            break
        obs, _, _, _, info = env.step({a: experts[a].actions(obs[a]) for a in env.agents})
    assert all(info[a]["is_success"] for a in info)


@pytest.mark.parametrize("n", NS)
def test_space_scenarios_block_every_straight_path_and_are_admissible(n):
    d = load_npoint_distribution(n, dim=3)
    params, states = d.sample(np.random.default_rng(1), 50)
    assert params.shape == (50, n_params(n, 3)) and states.shape == (50, 6 * n)
    assert np.all(d.admissible(states, params))
    targets = params[:, param_blocks(n, 3).targets].reshape(50, n, 3)
    assert np.ptp(targets[..., 2]) > 1.0  # a sphere, not a ring
    # without its blockers (the other targets moved far away) no path is blocked
    far = params.copy()
    far[:, param_blocks(n, 3).targets] = (targets * 0 + 1e3 * np.arange(n)[None, :, None]).reshape(50, -1)
    assert not np.any(d.admissible(states, far))


@pytest.mark.parametrize("kwargs, fragment", [
    ({"dim": 4}, "dim must be one of 2, 3"),
    ({"dim": 3, "scenario": {"dim": 2}}, "the scenario is of dim=2, but the env has dim=3"),
    ({"dim": 2, "scenario": {"layout": "sphere"}}, "layout must be one of ('ring',) for dim=2"),
    ({"dim": 3, "scenario": load_npoint_distribution(3)}, "distribution of dim=2, but dim=3"),
])
def test_bad_dimension_is_a_one_line_error(kwargs, fragment):
    with pytest.raises(ValueError) as err:
        gym.make("FindPathNPoint-v0", num_objects=3, **kwargs)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_wrong_state_length_in_space_is_a_one_line_error():
    env = gym.make("FindPathNPoint-v0", num_objects=3, dim=3)
    with pytest.raises(ScenarioError, match=r"must have 18 components for num_objects=3, dim=3 "
                                            r"\(x, x', y, y', z, z' per object\)"):
        env.reset(options={"state": np.zeros(12)})
    with pytest.raises(ValueError, match=r"states must have shape \(\.\.\., 18\) for num_objects=3, dim=3"):
        NPointSystem(3, dim=3).liapunov(np.zeros(12), np.zeros(n_params(3, 3)))
    assert NPointSystem(3, dim=3).param_names[:3] == ("p1c1", "p1c2", "p1c3")


def test_render_in_space_draws_a_frame_that_changes_with_the_state():
    env = gym.make("FindPathNPoint-v0", num_objects=3, dim=3, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        env.step(np.ones(9, dtype=np.float32))
    frame = env.render()
    assert frame.shape == first.shape and frame.dtype == np.uint8 and frame.shape[-1] == 3
    assert np.any(frame != first)


def test_train_records_env_kwargs_and_eval_of_the_model_rebuilds_the_3d_env(tmp_path, capsys):
    import json

    import yaml

    from agents.cli import main
    from agents.model_io import read_meta
    from conftest import PPO_SMOKE, one_line_error

    out = tmp_path / "run"
    assert main(["train", "--algo", "ppo", "--env", "FindPathNPoint-v0", "--env-kwargs",
                 "num_objects=2", "dim=3", "-n", "64", "--n-envs", "2", "--eval-freq", "64",
                 "--eval-episodes", "1", "--out", str(out), "--no-progress-bar",
                 "--hyperparams", *PPO_SMOKE]) == 0
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["hyperparams"]["env_kwargs"] == {"num_objects": 2, "dim": 3}
    assert read_meta(out / "final_model.zip")["env_options"] == {"num_objects": 2, "dim": 3}
    capsys.readouterr()
    assert main(["eval", "--policy", str(out / "final_model.zip"), "--episodes", "2",
                 "--no-progress-bar", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["episodes"] == 2
    one_line_error(capsys, ["train", "--algo", "ppo", "--env", "FindPathNPoint-v0",
                            "--env-kwargs", "dim=4", "--out", str(tmp_path / "bad")],
                   "dim must be one of 2, 3")


def test_benchmark_local_runs_in_space_with_env_kwargs_and_refuses_other_ones(tmp_path, capsys):
    import json

    import yaml

    from agents.cli import main

    runs, out = tmp_path / "runs", tmp_path / "results"
    base = ["benchmark", "--local", "--algos", "residual-ppo", "--envs", "FindPathNPoint-v0",
            "--timesteps", "64", "--eval-freq", "64", "--callback-episodes", "1",
            "--save-freq", "64", "--eval-episodes", "4", "--seeds", "1", "--no-progress-bar",
            "--out", str(out), "--runs-dir", str(runs)]
    assert main([*base, "--env-kwargs", "num_objects=2", "dim=3"]) == 0
    run = runs / "residual-ppo" / "FindPathNPoint-v0" / "random" / "seed0"
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["hyperparams"]["env_kwargs"]["dim"] == 3
    report = json.loads((out / "benchmark.json").read_text())
    assert report["budget"]["env_kwargs"] == {"num_objects": 2, "dim": 3}
    expert = next(r for r in report["rows"] if r["policy"] == "expert")
    assert expert["success_rate"] == 1.0  # in space the expert has no trap on this tier
    capsys.readouterr()
    assert main([*base, "--env-kwargs", "num_objects=2"]) == 2
    err = capsys.readouterr().err
    assert "env_kwargs" in err and err.count("\n") == 1


def test_tune_settings_carry_env_kwargs_into_every_trial_block():
    import argparse

    from agents.commands import tune

    parser = argparse.ArgumentParser()
    tune.add_arguments(parser)
    args = parser.parse_args(["--algo", "ppo", "--env", "FindPathNPoint-v0", "--trials", "2",
                              "--budget", "64", "--env-kwargs", "num_objects=2", "dim=3"])
    settings = tune.build_settings(args)
    assert settings["overrides"]["env_kwargs"] == {"num_objects": 2, "dim": 3}
    assert settings["n_actions"] == 6


def test_paths_figure_in_space_has_3d_axes_spheres_and_labels():
    from findpath_env.render import npoint_paths_figure

    d = load_npoint_distribution(3, dim=3)
    params, states = d.sample(np.random.default_rng(0), 1)
    traj = simulate(3, states[0], params[0], d.dt, 200, d.control_bound, dim=3)
    fig = npoint_paths_figure(params[0], traj, "three objects in space")
    ax = fig.axes[0]
    assert ax.name == "3d" and ax.get_title() == "three objects in space"
    texts = {t.get_text().strip() for t in ax.texts}
    assert {"target 1", "target 3", "object 1", "object 3"} <= texts
    assert len(ax.collections) >= 6  # a target sphere and an avoidance sphere per object
    assert [ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()] == ["x", "y", "z"]


def test_imitation_collects_its_demonstrations_in_the_runs_env(tmp_path, capsys):
    """``findpath train --algo bc --env-kwargs dim=3``: the expert's demonstrations are recorded
    in space (the dataset's env options), the model records them, and demonstrations of another
    env are refused naming the options."""
    from agents.cli import main

    out = tmp_path / "bc"
    argv = ["train", "--algo", "bc", "--env", "FindPathNPoint-v0", "--env-kwargs", "num_objects=3",
            "dim=3", "--hyperparams", "demo_episodes=2", "n_epochs=1", "--no-progress-bar"]
    assert main([*argv, "--out", str(out)]) == 0
    from agents.demos import load_dataset

    spec = load_dataset(out / "demos").spec.env_spec
    assert (spec.kwargs["num_objects"], spec.kwargs["dim"]) == (3, 3)
    meta = json.loads(zipfile.ZipFile(out / "final_model.zip").read("findpath.json"))
    assert meta["env_options"] == {"num_objects": 3, "dim": 3}
    capsys.readouterr()
    assert main(["train", "--algo", "bc", "--env", "FindPathNPoint-v0", "--env-kwargs",
                 "num_objects=3", "--demos", str(out / "demos"), "--hyperparams", "n_epochs=1",
                 "--no-progress-bar", "--out", str(tmp_path / "other")]) == 2
    err = capsys.readouterr().err
    assert "was recorded with" in err and err.count("\n") == 1, err
