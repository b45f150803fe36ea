"""The single environments FindPath2Point-v0 and FindPath2Arm-v0 through the public API."""

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import findpath_env  # noqa: F401  (registers the ids)
from findpath_env.integrate import get_stepper
from findpath_env.scenario import ScenarioError, load_scenario

IDS = ["FindPath2Point-v0", "FindPath2Arm-v0"]
PAPER = [("FindPath2Point-v0", "example1"), ("FindPath2Point-v0", "example2"),
         ("FindPath2Arm-v0", "example3"), ("FindPath2Arm-v0", "example4")]


def test_make_without_import_registers():
    code = ("import gymnasium as gym; e = gym.make('findpath_env:FindPath2Arm-v0'); "
            "e.reset(seed=0); print(type(e.unwrapped).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "FindPath2ArmEnv"


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("loop", [False, True])
def test_gymnasium_check_env_no_warnings(env_id, loop):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make(env_id, expert_in_the_loop=loop).unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


def _rollout(env, seed, n=200):
    obs, _ = env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1, 1, (n, 4)).astype(np.float32)
    traj = [obs]
    for a in actions:
        obs, r, te, tr, _ = env.step(a)
        traj.append(np.append(obs, r))
        if te or tr:
            obs, _ = env.reset()
    return traj


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_bit_identical_and_seeds_differ(env_id):
    a = _rollout(gym.make(env_id), 7)
    b = _rollout(gym.make(env_id), 7)
    c = _rollout(gym.make(env_id), 8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("env_id,example", PAPER)
def test_zero_residual_reproduces_closed_loop_bit_for_bit(env_id, example):
    sc = load_scenario(example)
    # a decision interval of several RK4 steps holds the residual, never the expert
    env = gym.make(env_id, scenario=example, expert_in_the_loop=True, success_tolerance=0.0,
                   frame_skip=5)
    env.reset()
    decisions = 60
    k = env.unwrapped.frame_skip
    ref, _ = get_stepper(sc.system).simulate(np.array(sc.initial_state), sc.params, sc.dt,
                                             decisions * k)
    for d in range(decisions):
        info = env.step(np.zeros(4, dtype=np.float32))[-1]
        assert info["substeps"] == k
        # the expert acts in every RK4 stage of every sub-step: the paper's closed loop, exactly
        assert np.array_equal(env.unwrapped.state, ref[(d + 1) * k])


def test_paper_arrival_times_through_env():
    env = gym.make("FindPath2Point-v0", scenario="example1", expert_in_the_loop=True)
    env.reset()
    done = False
    while not done:
        _, _, te, tr, info = env.step(np.zeros(4, dtype=np.float32))
        done = te or tr
    assert info["is_success"]
    assert info["arrival_time"]["object_0"] == pytest.approx(22.6, abs=0.05)
    assert info["arrival_time"]["object_1"] == pytest.approx(24.6, abs=0.05)
    # one definition of arrival: the env's times are the reproduction's (findpath reproduce)
    from agents.reproduce.simulate import closed_loop

    paper = closed_loop(load_scenario("example1")).arrival_times()
    assert [info["arrival_time"]["object_0"], info["arrival_time"]["object_1"]] == paper


def test_arrival_is_strictly_within_the_tolerance():
    from findpath_env.scenario import arrived

    assert not arrived(1.4, 1.4) and arrived(np.nextafter(1.4, 0.0), 1.4)
    assert arrived(np.array([[1.0, 1.4]]), 1.4).tolist() == [[True, False]]


# crafted (state, action, dt factor) -> the violation it must trigger (found by search;
# docs/corrections.md#real-geometry)
VIOLATIONS = [
    ("FindPath2Point-v0", "example1", [0, 0, 10, 40, 0, 0, 17, -40], [0, 1, 0, -1], 1, "collision"),
    ("FindPath2Point-v0", "example1", [-8.0115, -4.6388, -14.1504, -22.5430, 6.8250, 8.8314, 3.4616,
                                       -6.9793], [-1, 1, 1, 1], 1, "target"),
    ("FindPath2Arm-v0", "example4", [2.7931, -0.0079, 1.0587, -0.5943, 2.7220, 0.6201, 1.2145, 0.4959],
     [-1, -1, 1, -1], 5, "base"),
    ("FindPath2Arm-v0", "example3", [0.3309, -0.7727, 1.9794, -0.4902, 2.6858, 0.8273, 1.2985, 0.6806],
     [1, -1, -1, -1], 5, "segment"),
    ("FindPath2Arm-v0", "example3", [0.5342, -0.7721, 1.8118, 0.8183, 2.4841, 0.7653, 1.8193, -0.8201],
     [1, 1, -1, -1], 20, "links"),
    ("FindPath2Arm-v0", "example4", [2.8810, -0.1208, 1.0181, -0.5081, 0.3914, 0.6138, 1.2732, 0.9010],
     [1, 1, -1, -1], 5, "extension"),
    ("FindPath2Arm-v0", "example4", [2.7236, 0.9720, 1.6044, -0.6801, -1.3608, -0.1082, 1.8796, 0.8222],
     [1, -1, -1, 1], 5, "angular_speed"),
    ("FindPath2Arm-v0", "example4", [3.0724, -0.0449, 1.9889, -0.5764, 0.9192, -0.2373, 1.6293, 0.8632],
     [1, -1, 1, 1], 5, "linear_speed"),
]


@pytest.mark.parametrize("env_id,example,state,action,dt_factor,name", VIOLATIONS,
                         ids=[v[-1] for v in VIOLATIONS])
def test_crafted_states_trigger_each_violation(env_id, example, state, action, dt_factor, name):
    sc = load_scenario(example)
    env = gym.make(env_id, scenario=sc.replace(dt=sc.dt * dt_factor))
    _, info = env.reset(options={"state": state})
    assert info["violation"] == "" and min(info["clearance"].values()) > 0
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(np.array(action, dtype=np.float32))
        if terminated:
            break
    assert terminated and info["violation"] == name and not info["is_success"]
    assert info["clearance"][name] < 0
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert reward < -5  # the violation penalty (10 by default) dominates


def test_bad_inputs_name_the_problem():
    env = gym.make("FindPath2Point-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([0.0, np.nan, 0.0, 0.0], dtype=np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step(["a", "b", "c", "d"])
    with pytest.raises(ValueError, match="valid names.*example1"):
        gym.make("FindPath2Point-v0", scenario="example9")
    with pytest.raises(ValueError, match="'arm' scenario"):
        gym.make("FindPath2Point-v0", scenario="example3")
    with pytest.raises(ScenarioError, match="V2"):  # inside object 2's avoidance disk
        gym.make("FindPath2Point-v0", scenario="example1").reset(
            options={"state": [0, 0, 0, 0, 3, 0, 0, 0]})
    with pytest.raises(ScenarioError, match="V5"):  # extension beyond its limit
        gym.make("FindPath2Arm-v0", scenario="example3").reset(
            options={"state": [3.9, 0, 2.5, 0, 0.8, 0, 1.8, 0]})
    with pytest.raises(ValueError, match="reward.control_cost"):
        gym.make("FindPath2Arm-v0", reward={"control_cost": -1.0})


def test_state_property_and_reset_state_option():
    env = gym.make("FindPath2Arm-v0", scenario="example4")
    env.reset()
    assert np.array_equal(env.unwrapped.state, load_scenario("example4").initial_state)
    s = [4.0, 0.0, 1.5, 0.0, 2.0, 0.0, 1.3, 0.0]
    env.reset(options={"state": s})
    assert env.unwrapped.state.tolist() == s


def test_outputs_stay_finite_near_antitargets():
    """Full-thrust actions from many random starts: obs, reward, info never NaN."""
    env = gym.make("FindPath2Arm-v0")
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(1500):
        obs, reward, te, tr, info = env.step(rng.choice([-1.0, 1.0], 4).astype(np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        assert np.isfinite(info["liapunov"]) and np.isfinite(info["liapunov_rate"])
        assert env.observation_space.contains(obs)
        if te or tr:
            env.reset()


def test_rgb_array_render():
    env = gym.make("FindPath2Point-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(4, dtype=np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # something is drawn


def test_record_video_writes_an_mp4(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("FindPath2Arm-v0", scenario="example3", render_mode="rgb_array"),
                      video_folder=str(tmp_path / "videos"), episode_trigger=lambda k: True, video_length=12,
                      disable_logger=True)
    env.reset(seed=0)
    for _ in range(12):
        env.step(np.zeros(4, dtype=np.float32))
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_human_render_opens_a_window(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # a pygame window without a screen
    env = gym.make("FindPath2Point-v0", scenario="example1", render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.step(np.zeros(4, dtype=np.float32))
    assert env.unwrapped._window is not None
    env.close()
    assert env.unwrapped._window is None


def test_advance_steps_on_the_action_buffer_as_step_does():
    """The public entry of the PettingZoo env: ``action_buffer`` + ``advance()`` is ``step``
    on the same action, ``last_output`` the step's task output, and a non-finite action in the
    buffer is still refused."""
    stepped, advanced = gym.make("FindPath2Point-v0").unwrapped, gym.make("FindPath2Point-v0").unwrapped
    stepped.reset(seed=4)
    advanced.reset(seed=4)
    action = np.array([0.3, -0.2, 0.1, 0.5])
    for _ in range(3):
        expected = stepped.step(action)
        advanced.action_buffer[:] = action
        got = advanced.advance()
        assert np.array_equal(got[0], expected[0]) and got[1:4] == expected[1:4]
        assert advanced.last_output == stepped.task_output.tolist()
    advanced.action_buffer[0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        advanced.advance()
