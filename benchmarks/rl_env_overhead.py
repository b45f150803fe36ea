"""How much of SB3's training wall time is the environment (target: < 10 % for PPO).

    OMP_NUM_THREADS=1 python benchmarks/rl_env_overhead.py [--algo ppo] [--steps 40960]

Trains with the env's hyperparameters (``configs/hyperparams/<algo>.yml``) and times, around
every call, the native vector env's ``step`` (the simulation), the SB3 adapter
(:class:`agents.vec_adapter.GymnasiumVecEnv`: info conversion, row resets) and the whole
wrapper stack (adapter + ``VecMonitor`` + ``VecNormalize``), against the wall time of ``learn``.
Prints one line per env and writes ``results/rl_env_overhead.json`` (with its provenance).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def _timed(obj, name: str, bucket: list[float]) -> None:
    fn = getattr(obj, name)

    def wrapper(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            bucket[0] += time.perf_counter() - t
    setattr(obj, name, wrapper)


def measure(algo: str, env_id: str, steps: int) -> dict:
    from agents.model_io import algo_class
    from agents.run_config import RunConfig
    from agents.training.hyperparams import resolve_config
    from agents.training.loop import one_thread
    from agents.training.sb3_env import make_sb3_env
    from agents.training.sb3_kwargs import algo_kwargs

    one_thread()
    block = resolve_config(algo, env_id, False, None, {})
    cfg = RunConfig(algo=algo, env=env_id, scenario=None, seed=0, residual=False,
                    n_envs=block["n_envs"], n_timesteps=steps, eval_freq=steps,
                    eval_episodes=1, save_freq=steps, device="cpu", hyperparams=block,
                    command="benchmarks/rl_env_overhead.py")
    env = make_sb3_env(cfg, block["n_envs"], 0)
    model = algo_class(algo)(env=env, seed=0, verbose=0, **algo_kwargs(algo, block, 4))
    model.learn(1000)  # compile, warm up
    native, adapter, stack = [0.0], [0.0], [0.0]
    inner = env
    while hasattr(inner, "venv"):
        inner = inner.venv
    _timed(inner.env, "step", native)
    _timed(inner, "step_wait", adapter)
    _timed(env, "step_wait", stack)
    t = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    wall = time.perf_counter() - t
    return {"algo": algo, "env": env_id, "n_envs": block["n_envs"], "steps": steps,
            "wall_s": wall, "steps_per_s": steps / wall, "native_step_share": native[0] / wall,
            "adapter_share": adapter[0] / wall, "wrapper_stack_share": stack[0] / wall}


def main(argv=None) -> int:
    from findpath_env.records import atomic_write, provenance

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument("--steps", type=int, default=40960)
    p.add_argument("--out", default="results/rl_env_overhead.json")
    args = p.parse_args(argv)
    rows = []
    for env_id in ("FindPath2Point-v0", "FindPath2Arm-v0"):
        r = measure(args.algo, env_id, args.steps)
        rows.append(r)
        print(f"{r['algo']} {r['env']}: {r['steps_per_s']:.0f} steps/s; native env.step "
              f"{100 * r['native_step_share']:.1f} %, + adapter {100 * r['adapter_share']:.1f} %, "
              f"+ VecMonitor/VecNormalize {100 * r['wrapper_stack_share']:.1f} % of learn()")
    command = "python benchmarks/rl_env_overhead.py " + " ".join(sys.argv[1:])
    atomic_write(Path(args.out), json.dumps({"provenance": provenance(command), "rows": rows},
                                            indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
