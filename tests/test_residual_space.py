"""``residual_space="acceleration"``: the residual enters the Liapunov law itself (added to the
accelerations it demands, the systems' ``steered_control``) instead of being added to its
control; the arms' speed barriers then scale it as they scale the law's own demand."""

from collections import Counter

import gymnasium as gym
import numpy as np
import pytest
import yaml

import findpath_env  # noqa: F401
from findpath_env.integrate import get_stepper
from findpath_env.scenario import load_scenario
from findpath_env.systems import get_system
from findpath_env.systems.arms import arm
from findpath_env.systems.point_masses import point
from conftest import train_smoke_arm_residual


@pytest.mark.parametrize("name", ["example1", "example3"])
def test_steering_by_nothing_is_the_law(name):
    scenario = load_scenario(name)
    system = get_system(scenario.system)
    traj, _ = get_stepper(system).simulate(scenario.initial_state, scenario.params, scenario.dt, 300)
    s, p = np.moveaxis(traj, -1, 0), scenario.params
    maths = point if scenario.system == "point" else arm
    np.testing.assert_array_equal(np.stack(maths.steered_control(s, p, np.zeros(4))),
                                  np.stack(maths.expert_control(s, p)))


def test_the_points_steered_law_adds_the_residual():
    scenario = load_scenario("example1")
    s, p, rho = np.asarray(scenario.initial_state), scenario.params, np.array([0.3, -0.2, 0.1, 0.5])
    np.testing.assert_allclose(np.stack(point.steered_control(s, p, rho)),
                               np.stack(point.expert_control(s, p)) + rho, rtol=0, atol=1e-15)


def test_the_arms_steered_law_divides_the_residual_by_the_speed_barrier():
    """At rest and far from the limits a residual acceleration rho_1 adds rho_1 / k_1 to the
    demanded x2' (k_1 = 1 + b14 F / V4^2 >= 1), realised through the joint's inertia."""
    scenario = load_scenario("example3")
    s, p = np.asarray(scenario.initial_state, dtype=float), scenario.params
    rho = np.array([0.2, 0.0, 0.0, 0.0])
    _, k = arm._partials(s, p)
    du = np.stack(arm.steered_control(s, p, rho)) - np.stack(arm.expert_control(s, p))
    P = arm.P
    inertia = p[P.m1] * p[P.r1] ** 2 + p[P.m2] * s[2] ** 2
    assert k[0] > 1.0
    np.testing.assert_allclose(du, [inertia * 0.2 / k[0], 0.0, 0.0, 0.0], rtol=1e-9, atol=1e-12)


def _violations(space: str, scale: float, signs, n: int = 20) -> Counter:
    env = gym.make_vec("FindPath2Arm-v0", num_envs=n, expert_in_the_loop=True,
                       residual_scale=scale, residual_space=space)
    env.reset(seed=0)
    action = np.tile(np.asarray(signs, dtype=np.float32), (n, 1))
    done, names = np.zeros(n, dtype=bool), []
    while not done.all():
        _, _, term, trunc, info = env.step(action)
        ended = (term | trunc) & ~done
        names += list(info["violation"][ended])
        done |= ended
    env.close()
    return Counter(names)


@pytest.mark.parametrize("signs", [(1, 1, 1, 1), (-1, 1, -1, 1)])
def test_a_steering_push_keeps_the_arms_within_their_speed_limits(signs):
    """A constant full push for the whole episode: added to the control (scale 1) it drives the
    joints through their speed limits; steering the law (scale 10, the acceleration limit's
    tenfold) never does, and leaves the extension range rarely (the law's saturation)."""
    added = _violations("control", 1.0, signs)
    steered = _violations("acceleration", 10.0, signs)
    assert added["angular_speed"] + added["linear_speed"] >= 4
    assert steered["angular_speed"] == steered["linear_speed"] == 0
    assert steered["extension"] <= 3 < added["extension"] + added["angular_speed"]


def test_the_vector_env_steers_as_the_single_env():
    kwargs = dict(scenario="random", expert_in_the_loop=True, residual_scale=5.0,
                  residual_space="acceleration")
    vec = gym.make_vec("FindPath2Arm-v0", num_envs=2, **kwargs)
    single = gym.make("FindPath2Arm-v0", **kwargs)
    obs_v, _ = vec.reset(seed=3)
    obs_s, _ = single.reset(seed=4)  # the vector env's row 1
    np.testing.assert_array_equal(obs_v[1], obs_s)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, (2, 4)).astype(np.float32)
        obs_v, r_v, *_ = vec.step(a)
        obs_s, r_s, *_ = single.step(a[1])
        np.testing.assert_array_equal(obs_v[1], obs_s)
        assert r_v[1] == r_s


def test_bad_residual_space_is_named():
    with pytest.raises(ValueError, match=r"^residual_space must be one of \['control', "
                                         r"'acceleration'\], got 'torque'$"):
        gym.make("FindPath2Arm-v0", expert_in_the_loop=True, residual_space="torque")
    with pytest.raises(ValueError, match=r"^residual_space must be one of"):  # every env's option
        gym.make("FindPathNPoint-v0", expert_in_the_loop=True, residual_space="torque")


def test_the_steering_hyperparameter_file_trains_a_steering_residual(tmp_path):
    """``configs/hyperparams/ppo_steered.yml`` (results/steer_arm_hard) trains residual PPO that
    steers the law, with the step size decaying linearly to 0; its model carries the option, so
    ``findpath eval`` rebuilds the steered env."""
    from agents.model_io import read_meta
    from agents.training.sb3_kwargs import algo_kwargs

    out = train_smoke_arm_residual(tmp_path / "run", "ppo_steered.yml")
    meta = read_meta(out / "final_model.zip")
    assert meta["env_options"]["residual_space"] == "acceleration"
    assert meta["env_options"]["residual_scale"] == 10
    block = yaml.safe_load((out / "config.yml").read_text())["hyperparams"]
    rate = algo_kwargs("ppo", block, 4)["learning_rate"]  # what training passed to PPO
    assert rate(1.0) == pytest.approx(2e-4) and rate(0.25) == pytest.approx(5e-5)
