"""Same seed, same trajectory, bit for bit — single, vector and PettingZoo envs and evaluation —
in this interpreter and in a fresh one; different seeds differ.

Every trajectory runs on a short random distribution (so episodes end and autoreset draws new
scenarios from the seeded generators), with seeded random actions (plain mode) or random
residuals (expert-in-the-loop mode) and, in plain mode, the Liapunov expert at times, and is
reduced to a SHA-256 digest of every observation, reward, flag and info value.
``python tests/test_determinism.py`` prints the digests (used to compare across interpreters).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import findpath_env  # noqa: F401  (registers the envs)
from findpath_env.pettingzoo import two_arm_v0, two_point_v0
from findpath_env.random_scenarios import load_random_scenario
from findpath_env.scenario import config_dir

SYSTEMS = {"point": ("FindPath2Point-v0", two_point_v0), "arm": ("FindPath2Arm-v0", two_arm_v0)}
STEPS = 300  # single and PettingZoo; the vector env steps N_ENVS rows STEPS // 2 times
N_ENVS = 3
REPO = Path(__file__).resolve().parents[1]


def short_distribution(system: str):
    """The packaged random distribution with 60 RK4 steps per episode."""
    random = load_random_scenario(system)
    return dataclasses.replace(random, base=random.base.replace(t_final=60 * random.base.dt))


def feed(h, x) -> None:
    """Add ``x`` (nested dicts, arrays, numbers, strings) to the hash ``h``, exactly."""
    if isinstance(x, dict):
        for key in sorted(x):
            h.update(repr(key).encode())
            feed(h, x[key])
    elif isinstance(x, np.ndarray):
        h.update(f"{x.dtype}{x.shape}".encode())
        h.update(repr(x.tolist()).encode() if x.dtype == object else np.ascontiguousarray(x).tobytes())
    elif isinstance(x, (float, np.floating)):
        h.update(struct.pack("<d", float(x)))
    else:
        h.update(repr(x).encode())


def actions_for(rng: np.random.Generator, shape, expert=None, obs=None) -> np.ndarray:
    """Uniform actions, a tenth outside [-1, 1] (clipped by the env); in plain mode every third
    step the expert's own action, when given."""
    if expert is not None and rng.random() < 1 / 3:
        return expert.predict(obs)[0]
    return rng.uniform(-1.2, 1.2, shape).astype(np.float32)


def single_digest(system: str, loop: bool, seed: int) -> str:
    from agents.expert import LiapunovExpert

    env = gym.make(SYSTEMS[system][0], scenario=short_distribution(system), expert_in_the_loop=loop)
    expert = None if loop else LiapunovExpert(env)
    rng, h = np.random.default_rng(seed), hashlib.sha256()
    obs, info = env.reset(seed=seed)
    feed(h, [obs, info])
    for _ in range(STEPS):
        out = env.step(actions_for(rng, 4, expert, obs))
        feed(h, list(out))
        obs = out[0]
        if out[2] or out[3]:
            obs, info = env.reset()
            feed(h, [obs, info])
    return h.hexdigest()


def vector_digest(system: str, loop: bool, seed: int) -> str:
    from agents.expert import LiapunovExpert

    venv = gym.make_vec(SYSTEMS[system][0], num_envs=N_ENVS, scenario=short_distribution(system),
                        expert_in_the_loop=loop)
    expert = None if loop else LiapunovExpert(venv)
    rng, h = np.random.default_rng(seed), hashlib.sha256()
    obs, info = venv.reset(seed=seed)
    feed(h, [obs, info])
    for _ in range(STEPS // 2):
        out = venv.step(actions_for(rng, (N_ENVS, 4), expert, obs))
        feed(h, list(out))
        obs = out[0]
    return h.hexdigest()


def parallel_digest(system: str, loop: bool, seed: int) -> str:
    from findpath_env.pettingzoo import AgentExpert

    env = SYSTEMS[system][1].parallel_env(scenario=short_distribution(system), expert_in_the_loop=loop)
    experts = {a: AgentExpert(env, a) for a in env.possible_agents}
    rng, h = np.random.default_rng(seed), hashlib.sha256()
    obs, info = env.reset(seed=seed)
    feed(h, [obs, info])
    for _ in range(STEPS):
        if not env.agents:
            obs, info = env.reset()
            feed(h, [obs, info])
        actions = {a: actions_for(rng, 2, None if loop else experts[a], obs[a]) for a in env.agents}
        out = env.step(actions)
        feed(h, list(out))
        obs = out[0]
    return h.hexdigest()


KINDS = {"single": single_digest, "vector": vector_digest, "parallel": parallel_digest}
CASES = [(kind, system, loop) for kind in KINDS for system in SYSTEMS for loop in (False, True)]


def case_id(kind: str, system: str, loop: bool) -> str:
    return f"{kind}-{system}-{'loop' if loop else 'plain'}"


def all_digests(seed: int) -> dict[str, str]:
    return {case_id(*c): KINDS[c[0]](c[1], c[2], seed) for c in CASES}


@pytest.fixture(scope="module")
def fresh_interpreter_digests() -> dict[str, str]:
    """Seed 21's digests computed by another Python process (numba kernels from the cache)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, __file__, "21"], capture_output=True, text=True,
                          env=env, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("kind, system, loop", CASES, ids=[case_id(*c) for c in CASES])
def test_same_seed_same_trajectory_other_seed_another(kind, system, loop, fresh_interpreter_digests):
    digest = KINDS[kind]
    first = digest(system, loop, 21)
    assert digest(system, loop, 21) == first  # the same process, fresh env
    assert fresh_interpreter_digests[case_id(kind, system, loop)] == first  # another process
    assert digest(system, loop, 22) != first


def test_reset_without_seed_continues_the_generator():
    """Seeding once then resetting without a seed is as reproducible as seeding each episode, and
    successive episodes differ (the generator moves on)."""
    env_id = SYSTEMS["arm"][0]
    a, b = gym.make(env_id), gym.make(env_id)
    starts_a = [a.reset(seed=5)[0]] + [a.reset()[0] for _ in range(3)]
    starts_b = [b.reset(seed=5)[0]] + [b.reset()[0] for _ in range(3)]
    assert all(np.array_equal(x, y) for x, y in zip(starts_a, starts_b))
    assert len({x.tobytes() for x in starts_a}) == 4


# =============================================================================== evaluation
def _eval_json(argv: list[str], capsys) -> dict:
    from agents.cli import main

    capsys.readouterr()
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("policy, system", [("expert-zoh", "point"), ("expert", "arm")])
def test_eval_json_is_reproducible(tmp_path, capsys, policy, system):
    """``findpath eval --json`` with the same seed: the same numbers, in this process and in a
    fresh one; another seed: other numbers."""
    raw = yaml.safe_load((config_dir() / "scenarios" / f"{system}_random.yaml").read_text())
    dist = tmp_path / "short.yaml"
    dist.write_text(yaml.safe_dump({**raw, "t_final": 1.0}))
    argv = ["eval", "--policy", policy, "--env", SYSTEMS[system][0], "--scenario", str(dist),
            "--episodes", "6", "--json"]
    first = _eval_json(argv + ["--seed", "3"], capsys)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-m", "agents.cli", *argv, "--seed", "3"],
                          capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout) == first
    other = _eval_json(argv + ["--seed", "4"], capsys)
    assert other["return"] != first["return"] and other["seed"] == 4
    assert {k: v for k, v in other.items() if k != "seed"} != {k: v for k, v in first.items() if k != "seed"}


if __name__ == "__main__":
    print(json.dumps(all_digests(int(sys.argv[1]))))
