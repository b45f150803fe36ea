"""The RL task's design (RL that learns from scratch): an honest reward, the decision
interval (``frame_skip``), the point masses' arena, and the difficulty tiers."""

from __future__ import annotations

import numpy as np
import pytest

import gymnasium as gym
import findpath_env  # noqa: F401  (registers the ids)
from agents.evaluate import run_episodes
from agents.expert import LiapunovExpert
from agents.metrics import is_collision
from agents.vec_adapter import make_vector
from findpath_env.random_scenarios import MixtureScenario, load_random_scenario, tiers
from findpath_env.scenario import ScenarioError, load_scenario
from findpath_env.systems.arms.arm import OBSERVATION as ARM_OBSERVATION
from findpath_env.systems.point_masses.point import OBSERVATION as POINT_OBSERVATION

ENVS = {"FindPath2Point-v0": "point", "FindPath2Arm-v0": "arm"}
#: every packaged tier (a mixture of tiers is scored on its components)
TIERED = [(env_id, tier) for env_id, system in ENVS.items() for tier in tiers(system)
          if not isinstance(load_random_scenario(system, tier), MixtureScenario)]


# ---------------------------------------------------------------------- degenerate policies
def _obs_index(names: tuple[str, ...], *wanted: str) -> list[int]:
    return [names.index(w) for w in wanted]


def flee(system: str):
    """Full bound, each object / gripper pushed straight away from its own target."""
    if system == "point":
        own = _obs_index(POINT_OBSERVATION, "x1-p1c1", "x3-p1c2", "y1-p2c1", "y3-p2c2")

        def act(obs: np.ndarray) -> np.ndarray:
            d = obs[:, own]
            return np.sign(d + (d == 0)).astype(np.float32)  # each axis: away from the target
        return act
    o = ARM_OBSERVATION
    robots = [(_obs_index(o, "cos x1", "sin x1", "x3"), _obs_index(o, "P0-p1c1", "P1-p1c2")),
              (_obs_index(o, "cos y1", "sin y1", "y3"), _obs_index(o, "Q0-p2c1", "Q1-p2c2"))]

    def act(obs: np.ndarray) -> np.ndarray:
        a = np.empty((obs.shape[0], 4), dtype=np.float32)
        for k, ((c, s, ext), (dx, dy)) in enumerate(robots):
            rel = obs[:, [dx, dy]]  # gripper minus its target
            # d|G - p|^2 / d(angle) and / d(extension), G = base + ext (cos, sin)
            d_angle = rel[:, 0] * -obs[:, ext] * obs[:, s] + rel[:, 1] * obs[:, ext] * obs[:, c]
            d_ext = rel[:, 0] * obs[:, c] + rel[:, 1] * obs[:, s]
            a[:, 2 * k], a[:, 2 * k + 1] = np.sign(d_angle), np.sign(d_ext)
        return a
    return act


def _mean_return(env_id: str, tier: str, act_factory, episodes: int = 20, seed: int = 11) -> np.ndarray:
    venv = make_vector(env_id, episodes, scenario=tier)
    try:
        table = run_episodes(venv, act_factory(venv), episodes, seed)
    finally:
        venv.close()
    return table


@pytest.mark.parametrize("env_id,tier", TIERED)
def test_the_expert_out_earns_idle_random_and_flee(env_id, tier):
    """No degenerate policy earns more than the expert on the finite, truncated episodes."""
    system = ENVS[env_id]
    rng = np.random.default_rng(5)

    def expert(venv):
        policy = LiapunovExpert(venv)
        return lambda obs: policy.predict(obs, deterministic=True)[0]

    policies = {
        "expert": expert,
        "zero": lambda venv: (lambda obs: np.zeros((obs.shape[0], 4), dtype=np.float32)),
        "random": lambda venv: (lambda obs: rng.uniform(-1, 1, (obs.shape[0], 4)).astype(np.float32)),
        "flee": lambda venv: flee(system),
    }
    tables = {name: _mean_return(env_id, tier, make) for name, make in policies.items()}
    returns = {name: float(t.ret.mean()) for name, t in tables.items()}
    for name in ("zero", "random", "flee"):
        assert returns["expert"] > returns[name], returns
    # fleeing is never a success, and the flee policy really leaves (or breaks a limit)
    assert tables["flee"].outcome.tolist().count(0) == 0


@pytest.mark.parametrize("env_id", ENVS)
def test_reaching_the_target_raises_the_return(env_id):
    """The same episode's return just before and at the success step: the success step adds the
    bonus (and the last shaping), and the return of a success beats every truncated episode."""
    env = gym.make(env_id)
    obs, _ = env.reset(seed=3)
    expert = LiapunovExpert(env)
    ret, rewards = 0.0, []
    while True:
        obs, r, terminated, truncated, info = env.step(expert.predict(obs, deterministic=True)[0])
        rewards.append(r)
        if terminated or truncated:
            break
    assert info["is_success"] and terminated
    bonus = env.unwrapped.config.reward.success_bonus
    assert rewards[-1] > bonus - 1.0  # the bonus, nearly all of it kept
    assert sum(rewards) > sum(rewards[:-1]) + bonus - 1.0


@pytest.mark.parametrize("env_id", ENVS)
@pytest.mark.parametrize("potential", [{}, {"liapunov_scale": 0.01}, {"potential": "distance"},
                                       {"potential": "distance", "distance_scale": 0.5}])
def test_shaping_telescopes_over_an_episode(env_id, potential):
    """With the default undiscounted shaping the episode's shaping is Phi(s_T) - Phi(s_0),
    whatever the policy and potential: the return of random actions minus its control cost, bonus
    and penalty. Phi is recomputed here from the system's maths, not read from the env."""
    env = gym.make(env_id, reward={"control_cost": 0.0, "success_bonus": 0.0,
                                   "violation_penalty": 0.0, **potential})
    u = env.unwrapped
    r = u.config.reward
    cap = r.liapunov_cap
    if r.potential == "distance":
        floor = -2 * np.log1p(cap)
    else:
        floor = -np.log1p(cap / r.liapunov_scale)

    def phi(state) -> float:
        if r.potential == "distance":
            d = u.system.target_distance(state, u.params)
            return -sum(np.log1p(min(x * x / (2 * r.distance_scale ** 2), cap)) for x in d)
        inside = (u.system.barriers(state, u.params) > 0).all()
        L = float(u.system.liapunov(state, u.params))
        return -np.log1p(min(L, cap) / r.liapunov_scale) if inside else floor

    rng = np.random.default_rng(0)
    for seed in range(3):
        env.reset(seed=seed)
        phi0, total = phi(u.state), 0.0
        for _ in range(60):
            *_, rew, terminated, truncated, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
            total += rew
            if terminated or truncated:
                break
        phi_t = floor if info["violation"] else phi(u.state)
        assert total == pytest.approx(phi_t - phi0, rel=1e-9, abs=1e-9)
        assert phi_t >= floor and phi0 >= floor


# ---------------------------------------------------------------------- decision interval
@pytest.mark.parametrize("env_id", ENVS)
def test_default_episodes_are_short(env_id):
    env = gym.make(env_id)
    n = env.unwrapped.scenario.n_steps
    k = env.unwrapped.frame_skip
    limit = 300 if env_id == "FindPath2Point-v0" else 600  # arms: measured, k <= 5 (docs/environments.md)
    assert k > 1 and int(np.ceil(n / k)) <= limit


@pytest.mark.parametrize("env_id", ENVS)
def test_frame_skip_equals_repeating_the_action(env_id):
    """Plain mode: one decision of frame_skip k is k decisions of frame_skip 1 with the same
    action, bit for bit in the state, the rewards summed."""
    k = 4
    held = gym.make(env_id, frame_skip=k)
    single = gym.make(env_id, frame_skip=1)
    held.reset(seed=9)
    single.reset(seed=9)
    rng = np.random.default_rng(1)
    for _ in range(10):
        a = rng.uniform(-0.3, 0.3, 4).astype(np.float32)
        _, r, te, tr, info = held.step(a)
        total = 0.0
        for _ in range(info["substeps"]):
            _, r1, te1, tr1, _ = single.step(a)
            total += r1
        assert np.array_equal(held.unwrapped.state, single.unwrapped.state)
        assert r == pytest.approx(total, rel=1e-12, abs=1e-12)
        assert (te, tr) == (te1, tr1)
        if te or tr:
            break


def test_a_violation_inside_the_interval_ends_the_episode_there():
    """A collision course: the frame_skip-10 env stops at the RK4 step where the frame_skip-1 env
    first reports the violation, and says how many sub-steps ran."""
    state = [0, 0, 10, 40, 0, 0, 17, -40]  # the objects fly at each other
    action = np.array([0, 1, 0, -1], dtype=np.float32)
    single = gym.make("FindPath2Point-v0", scenario="example1", frame_skip=1)
    single.reset(options={"state": state})
    for n in range(1, 11):
        *_, te, _, info1 = single.step(action)
        if te:
            break
    assert te and info1["violation"] == "collision" and n < 10
    held = gym.make("FindPath2Point-v0", scenario="example1", frame_skip=10)
    held.reset(options={"state": state})
    *_, te, tr, info = held.step(action)
    assert te and info["violation"] == "collision" and info["substeps"] == n
    assert np.array_equal(held.unwrapped.state, single.unwrapped.state)


@pytest.mark.parametrize("bad", [0, -3, 2.5, 3.0, "5", True, 10 ** 9])
def test_bad_frame_skip_names_the_range(bad):
    with pytest.raises(ValueError, match=r"frame_skip must be an integer in \[1, \d+\]"):
        gym.make("FindPath2Point-v0", frame_skip=bad)


def test_one_rk4_step_per_decision_is_still_reachable():
    env = gym.make("FindPath2Point-v0", scenario="example1", frame_skip=1)
    env.reset()
    *_, info = env.step(np.zeros(4, dtype=np.float32))
    assert info["substeps"] == 1 and info["time"] == pytest.approx(load_scenario("example1").dt)


# ---------------------------------------------------------------------- arena
def test_leaving_the_arena_is_an_out_of_bounds_violation():
    env = gym.make("FindPath2Point-v0", scenario="example1")
    env.reset()
    radius = env.unwrapped.scenario.safety["arena_radius"]
    terminated = False
    for _ in range(200):
        _, reward, terminated, truncated, info = env.step(np.array([-1, 0, 0, 0], dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and info["violation"] == "out_of_bounds"
    assert info["clearance"]["out_of_bounds"] < 0
    x, y = env.unwrapped.state[0], env.unwrapped.state[2]
    p = env.unwrapped.params
    assert np.hypot(x - (p[0] + p[2]) / 2, y - (p[1] + p[3]) / 2) > radius
    assert not is_collision("out_of_bounds")  # the metrics count it as a limit, not a collision


def test_the_expert_stays_well_inside_the_arena():
    env = gym.make("FindPath2Point-v0", scenario="example2", expert_in_the_loop=True)
    env.reset()
    margins = []
    while True:
        *_, te, tr, info = env.step(np.zeros(4, dtype=np.float32))
        margins.append(info["clearance"]["out_of_bounds"])
        if te or tr:
            break
    assert info["is_success"] and min(margins) > 10.0


def test_arena_radius_must_be_positive():
    sc = load_scenario("example1")
    with pytest.raises(ValueError, match="arena_radius must be > 0"):
        gym.make("FindPath2Point-v0", scenario=sc.replace(safety={"object_radius": 0.5, "arena_radius": 0.0}))


# ---------------------------------------------------------------------- tiers
@pytest.mark.parametrize("system", ENVS.values())
def test_every_system_has_a_default_and_a_hard_tier(system):
    assert {"random", "random-hard"} <= set(tiers(system))
    hard = load_random_scenario(system, "random-hard")
    params, states = hard.sample(np.random.default_rng(0), 50)
    assert hard.admissible(states, params).all()


def test_unknown_tier_lists_the_valid_names():
    with pytest.raises(ScenarioError,
                       match=r"unknown tier 'random-easy'.*valid: \['random', 'random-anywhere', "
                             r"'random-hard', 'random-mix', 'random-plus-anywhere'\]"):
        gym.make("FindPath2Point-v0", scenario="random-easy")


def test_an_unsampleable_tier_fails_after_max_tries(tmp_path):
    """A box that lies entirely inside the other object's target disk: every draw is
    inadmissible, and sampling stops with an error after max_tries instead of hanging."""
    path = tmp_path / "impossible.yaml"
    path.write_text(
        "name: impossible\nsystem: point\nbase: example1\nmax_tries: 5\n"
        "sample:\n  initial_state:\n"
        "    low: [-12.5, 0, -0.5, 0, 25, 0, 0, 0]\n    high: [-11.5, 0, 0.5, 0, 25, 0, 0, 0]\n")
    with pytest.raises(ScenarioError, match="no admissible sample in max_tries=5"):
        gym.make("FindPath2Point-v0", scenario=str(path)).reset(seed=0)
