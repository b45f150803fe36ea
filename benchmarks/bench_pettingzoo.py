"""Speed of the PettingZoo envs: one ``parallel_env`` step of ``two_point_v0`` / ``two_arm_v0``
against one step of the centralised Gymnasium env it wraps (target: at most 2x).

    OMP_NUM_THREADS=1 python benchmarks/bench_pettingzoo.py [--out results] [--steps 2000]
        [--rounds 21] [--repeats 3]

Both are stepped in the same process, in interleaved rounds, with the same fixed random
actions (one shared policy-free workload: the ``random`` scenario, seed 0, reset when an episode
ends); each number is the best round's mean time per step. The centralised env is timed both as
``gymnasium.make`` builds it (the reference of the 2x target: what a user steps) and as the raw
class. The whole measurement is repeated (``--repeats``, fresh envs) and the table gives the
median repeat with the range of the ratio, since on a shared machine a single run moves by a few
per cent. Writes ``results/bench_pettingzoo.json`` and ``results/bench_pettingzoo.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Callable

import gymnasium as gym
import numpy as np

import findpath_env  # noqa: F401  (registers the ids)
from findpath_env.pettingzoo import two_arm_v0, two_point_v0
from findpath_env.records import atomic_write, provenance

TARGET_RATIO = 2.0
MODULES = ((two_point_v0, "FindPath2Point-v0"), (two_arm_v0, "FindPath2Arm-v0"))


def _stepper_parallel(module, actions: np.ndarray) -> Callable[[int], None]:
    env = module.parallel_env(scenario="random")
    env.reset(seed=0)
    agents = env.possible_agents
    dicts = [{a: actions[i, 2 * k:2 * k + 2] for k, a in enumerate(agents)} for i in range(len(actions))]

    def run(n: int) -> None:
        for i in range(n):
            env.step(dicts[i % len(dicts)])
            if len(env.agents) < 2:  # an agent left: start a new episode (as the gym runner)
                env.reset()
    return run


def _stepper_gym(env: gym.Env, actions: np.ndarray) -> Callable[[int], None]:
    env.reset(seed=0)

    def run(n: int) -> None:
        for i in range(n):
            _, _, terminated, truncated, _ = env.step(actions[i % len(actions)])
            if terminated or truncated:
                env.reset()
    return run


def _time_rounds(runners: dict[str, Callable[[int], None]], steps: int, rounds: int) -> dict[str, float]:
    """Best mean seconds per step of each runner over interleaved rounds."""
    best = {name: float("inf") for name in runners}
    for run in runners.values():
        run(steps // 10)  # warm-up (numba caches, first-step checks)
    for _ in range(rounds):
        for name, run in runners.items():
            t = time.perf_counter()
            run(steps)
            best[name] = min(best[name], (time.perf_counter() - t) / steps)
    return best


def measure_once(steps: int, rounds: int) -> list[dict]:
    rows = []
    rng = np.random.default_rng(0)
    for module, env_id in MODULES:
        # small random actions: episodes last (a violation resets, which is not a step)
        actions = rng.uniform(-0.05, 0.05, size=(256, 4)).astype(np.float32)
        runners = {
            "parallel": _stepper_parallel(module, actions),
            "gym_make": _stepper_gym(gym.make(env_id, scenario="random"), actions),
            "gym_raw": _stepper_gym(gym.make(env_id, scenario="random").unwrapped, actions),
        }
        best = _time_rounds(runners, steps, rounds)
        ratio = best["parallel"] / best["gym_make"]
        rows.append({
            "module": module.__name__.rsplit(".", 1)[1], "centralised": env_id,
            "parallel_us": 1e6 * best["parallel"], "gym_make_us": 1e6 * best["gym_make"],
            "gym_raw_us": 1e6 * best["gym_raw"], "ratio_vs_gym_make": ratio,
            "ratio_vs_gym_raw": best["parallel"] / best["gym_raw"],
            "target": TARGET_RATIO, "meets_target": ratio <= TARGET_RATIO,
        })
    return rows


def measure(steps: int, rounds: int, repeats: int) -> list[dict]:
    """The median repeat of :func:`measure_once` per module, with every repeat's ratio."""
    runs = [measure_once(steps, rounds) for _ in range(repeats)]
    rows = []
    for i in range(len(MODULES)):
        ordered = sorted((run[i] for run in runs), key=lambda r: r["ratio_vs_gym_make"])
        row = dict(ordered[len(ordered) // 2])
        row["ratios_vs_gym_make"] = [r["ratio_vs_gym_make"] for r in ordered]
        rows.append(row)
    return rows


def markdown(rows: list[dict], info: dict[str, str]) -> str:
    lines = [
        "# PettingZoo step vs the centralised Gymnasium step", "", info["markdown"], "",
        "One `parallel_env(scenario=\"random\").step` (two agents' action dict in, five per-agent "
        "dicts out) against one `step` of the Gymnasium env it wraps, same process, interleaved "
        "rounds, best round; `gym.make` is the reference of the target, the raw class is shown "
        "for the wrapper cost. Median of the repeats; the range is the ratio over all repeats.",
        "",
        "| module | centralised env | parallel step (µs) | gym.make step (µs) | raw env step (µs) "
        "| ratio vs gym.make | range | target |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(f"| {r['module']} | {r['centralised']} | {r['parallel_us']:.2f} | "
                     f"{r['gym_make_us']:.2f} | {r['gym_raw_us']:.2f} | "
                     f"{r['ratio_vs_gym_make']:.2f}x {'(met)' if r['meets_target'] else '(MISSED)'} "
                     f"| {min(r['ratios_vs_gym_make']):.2f}-{max(r['ratios_vs_gym_make']):.2f}x "
                     f"| ≤ {r['target']:.0f}x |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results")
    p.add_argument("--steps", type=int, default=2000, help="steps per round")
    p.add_argument("--rounds", type=int, default=21)
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args(argv)
    rows = measure(args.steps, args.rounds, args.repeats)
    args_used = sys.argv[1:] if argv is None else list(argv)
    info = provenance(" ".join(["python benchmarks/bench_pettingzoo.py", *args_used]).strip())
    out = Path(args.out)
    atomic_write(out / "bench_pettingzoo.json",
                 json.dumps({"provenance": info, "rows": rows}, indent=1))
    atomic_write(out / "bench_pettingzoo.md", markdown(rows, info))
    print(markdown(rows, info))
    return 0


if __name__ == "__main__":
    sys.exit(main())
