"""One PPO policy shared by both agents of a findpath PettingZoo env (SuperSuit parameter sharing).

    OMP_NUM_THREADS=1 python examples/pettingzoo_shared_policy.py [--env two_point_v0]
        [--scenario random] [--timesteps 20000] [--copies 4]

SuperSuit turns the parallel env into a vector env with one row per agent
(``pettingzoo_env_to_vec_env_v1``) and stacks ``--copies`` of it (``concat_vec_envs_v1``) for
Stable-Baselines3, so one network acts for ``object_0`` and ``object_1`` alike from each agent's
own-first observation. ``agent_indicator_v0`` appends a one-hot agent id to the observation, so
the shared policy can still tell the two apart (their parameters, and hence their control laws,
differ). The env's defaults suit SuperSuit: an agent that arrives first stays in ``agents``
(held at its target by its half of the expert, reward 0) until the episode ends, so the number
of agents never varies; with ``remove_arrived=True`` wrap it in ``ss.black_death_v3`` first.

After training, the shared policy drives both agents of one episode; the script prints each
agent's return and whether it arrived. The defaults are a smoke-size run; the test suite calls
:func:`train` with a few hundred steps.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Any


def _seeded_sb3(venv):
    """SuperSuit's SB3 adapter of ``venv`` with a working ``seed``: SB3 >= 2 seeds every env it
    is given, and SuperSuit 3.11 forwards that to a vector env without ``seed``. The seed is
    applied at the next reset (``seed + i`` for copy ``i``, as SuperSuit does)."""
    from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

    class SeededSB3VecEnv(SB3VecEnvWrapper):
        _next_seed: int | None = None

        def seed(self, seed=None):
            self._next_seed = seed
            return [None if seed is None else seed + i for i in range(self.num_envs)]

        def reset(self, seed=None, options=None):
            seed, self._next_seed = (self._next_seed if seed is None else seed), None
            observations, self.reset_infos = self.venv.reset(seed=seed, options=options)
            return observations

    return SeededSB3VecEnv(venv)


def make_env(env_name: str, scenario: str, max_cycles: int | None = None, render_mode=None):
    """The parallel env as SuperSuit needs it (no agent leaves early) with an agent id in the
    observation."""
    import supersuit as ss

    module = importlib.import_module(f"findpath_env.pettingzoo.{env_name}")
    env = module.parallel_env(scenario=scenario, max_cycles=max_cycles, render_mode=render_mode)
    return ss.agent_indicator_v0(env, type_only=False)


def train(env_name: str = "two_point_v0", scenario: str = "random", timesteps: int = 20_000,
          copies: int = 4, seed: int = 0, max_cycles: int | None = None, n_steps: int = 256):
    """Train one shared PPO policy; returns the model (its ``env`` is the SB3 vector env)."""
    import supersuit as ss
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    vec = ss.pettingzoo_env_to_vec_env_v1(make_env(env_name, scenario, max_cycles))
    vec = _seeded_sb3(ss.concat_vec_envs_v1(vec, copies, num_cpus=0, base_class="gymnasium"))
    model = PPO("MlpPolicy", vec, n_steps=n_steps, batch_size=min(256, n_steps * vec.num_envs),
                n_epochs=2, seed=seed, verbose=0)
    model.learn(total_timesteps=timesteps)
    return model


def play(model, env_name: str = "two_point_v0", scenario: str = "random", seed: int = 0,
         max_cycles: int | None = None) -> dict[str, dict[str, Any]]:
    """One episode with the shared policy acting for every agent: per agent, its return, steps
    and whether it arrived."""
    env = make_env(env_name, scenario, max_cycles)
    obs, _ = env.reset(seed=seed)
    result = {a: {"return": 0.0, "steps": 0, "arrived": False} for a in env.possible_agents}
    while env.agents:
        actions = {a: model.predict(obs[a], deterministic=True)[0] for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        for a, r in rewards.items():
            result[a]["return"] += float(r)
            result[a]["steps"] += 1
            result[a]["arrived"] = bool(infos[a]["is_success"])
    env.close()
    return result


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="two_point_v0", choices=["two_point_v0", "two_arm_v0"])
    p.add_argument("--scenario", default="random")
    p.add_argument("--timesteps", type=int, default=20_000)
    p.add_argument("--copies", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    model = train(args.env, args.scenario, args.timesteps, args.copies, args.seed)
    for agent, r in play(model, args.env, args.scenario, args.seed).items():
        print(f"{agent}: return {r['return']:.3f} over {r['steps']} steps, arrived: {r['arrived']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
