"""Speed of the findpath envs side by side with Gymnasium's Pendulum-v1 and CartPole-v1.

    OMP_NUM_THREADS=1 python benchmarks/bench_envs.py [--quick]

Measures, in one process: µs per wrapped ``step`` of single envs made by ``gymnasium.make``
(Pendulum-v1, FindPath2Point-v0, FindPath2Arm-v0), and env-steps/s of native vector envs
(CartPole-v1 at N=1024, FindPath2Point-v0 / FindPath2Arm-v0 at N=8192, autoreset included).
Each findpath env is timed twice: with its default decision interval (one step = ``frame_skip``
RK4 steps: 10 for the points, 5 for the arms) and with ``frame_skip=1`` (one RK4 step per env
step, the unit of the speed targets). Each
group is timed in alternating rounds and every ratio is the median of the per-round ratios,
because on this shared 2-core machine speeds drift by up to 1.5x within a run.
Writes ``results/bench_envs.json`` and ``results/bench_envs.md`` with command, commit, machine.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import findpath_env  # noqa: F401
from findpath_env.records import atomic_write, provenance

RESULTS = Path(__file__).resolve().parents[1] / "results"


class SingleTimer:
    """µs per wrapped ``step`` of one ``gymnasium.make`` env (resets excluded), one round at a
    time."""

    def __init__(self, env_id: str, n_steps: int, **kwargs):
        self.n_steps = n_steps
        self.env = gym.make(env_id, **kwargs)
        self.env.reset(seed=0)
        self.actions = [self.env.action_space.sample() for _ in range(256)]

    def round(self) -> float:
        env, actions, total = self.env, self.actions, 0.0
        for k in range(self.n_steps):
            a = actions[k % 256]
            t0 = time.perf_counter()
            _, _, te, tr, _ = env.step(a)
            total += time.perf_counter() - t0
            if te or tr:
                env.reset()
        return total / self.n_steps * 1e6


class VectorTimer:
    """Env-steps/s of one ``gymnasium.make_vec`` env (native vector entry point), one round at a
    time, so that several envs can be timed in alternating rounds."""

    def __init__(self, env_id: str, num_envs: int, n_steps: int, **kwargs):
        self.num_envs, self.n_steps = num_envs, n_steps
        self.env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                                **kwargs)
        self.env.reset(seed=0)
        self.actions = [self.env.action_space.sample() for _ in range(8)]
        for a in self.actions:
            self.env.step(a)  # warm-up (compilation, thread pool)

    def round(self) -> float:
        step, actions = self.env.step, self.actions
        t0 = time.perf_counter()
        for k in range(self.n_steps):
            step(actions[k % 8])
        return self.num_envs * self.n_steps / (time.perf_counter() - t0)


def alternate_rounds(timers: dict[str, SingleTimer | VectorTimer], rounds: int,
                     desc: str) -> dict[str, list[float]]:
    """``rounds`` alternating rounds over all ``timers``: a slow spell of the machine then hits
    every env of a round alike, and the per-round ratios are fair comparisons."""
    values: dict[str, list[float]] = {name: [] for name in timers}
    for _ in tqdm(range(rounds), desc=desc, leave=False):
        for name, timer in timers.items():
            values[name].append(timer.round())
    return values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps (a smoke run)")
    args = parser.parse_args(argv)
    n_single, n_vec, rounds = (2000, 20, 3) if args.quick else (20000, 200, 9)
    one = {"frame_skip": 1}
    single_us = alternate_rounds({
        "Pendulum-v1": SingleTimer("Pendulum-v1", n_single),
        "FindPath2Point-v0": SingleTimer("FindPath2Point-v0", n_single, **one),
        "FindPath2Arm-v0": SingleTimer("FindPath2Arm-v0", n_single, **one),
        "FindPath2Point-v0 default frame_skip": SingleTimer("FindPath2Point-v0", n_single // 4),
        "FindPath2Arm-v0 default frame_skip": SingleTimer("FindPath2Arm-v0", n_single // 4),
    }, rounds, "single-env rounds")
    single = {name: float(np.median(v)) for name, v in single_us.items()}
    pend_rounds = np.array(single_us["Pendulum-v1"])
    timers = {
        "CartPole-v1 N=1024": VectorTimer("CartPole-v1", 1024, n_vec * 4),
        "FindPath2Point-v0 N=8192": VectorTimer("FindPath2Point-v0", 8192, n_vec, **one),
        "FindPath2Arm-v0 N=8192": VectorTimer("FindPath2Arm-v0", 8192, n_vec, **one),
        "FindPath2Point-v0 N=8192 default frame_skip": VectorTimer("FindPath2Point-v0", 8192, max(n_vec // 4, 2)),
        "FindPath2Arm-v0 N=8192 default frame_skip": VectorTimer("FindPath2Arm-v0", 8192, max(n_vec // 4, 2)),
    }
    rates = alternate_rounds(timers, rounds, "vector rounds")
    vector = {name: float(np.median(r)) for name, r in rates.items()}
    round_ratios = np.array(rates["FindPath2Point-v0 N=8192"]) / np.array(rates["CartPole-v1 N=1024"])
    targets = {
        "FindPath2Point-v0 step / Pendulum-v1 step, median over rounds (target <= 0.75)":
            float(np.median(np.array(single_us["FindPath2Point-v0"]) / pend_rounds)),
        "FindPath2Arm-v0 step / Pendulum-v1 step, median over rounds (target <= 1.25)":
            float(np.median(np.array(single_us["FindPath2Arm-v0"]) / pend_rounds)),
        "FindPath2Point-v0 N=8192 / CartPole-v1 N=1024 steps/s, median over rounds (target >= 0.75)":
            float(np.median(round_ratios)),
    }
    record = {**provenance("python benchmarks/bench_envs.py " + " ".join(argv or sys.argv[1:])),
              "single_step_us": single, "single_rounds_us": single_us, "vector_steps_per_s": vector,
              "vector_rounds_steps_per_s": rates, "vector_round_ratios": round_ratios.tolist(),
              "ratios": targets}
    RESULTS.mkdir(exist_ok=True)
    atomic_write(RESULTS / "bench_envs.json", json.dumps(record, indent=2) + "\n")
    lines = ["# Environment speed", ""]
    lines += [record["markdown"]]
    lines += ["", "Rows without \"default frame_skip\" run at `frame_skip=1` (one RK4 step per env step).",
              "", f"| single env (gymnasium.make) | µs / step, median of {rounds} rounds | min - max |",
              "|---|---|---|"]
    lines += [f"| {k} | {v:.2f} | {min(single_us[k]):.2f} - {max(single_us[k]):.2f} |"
              for k, v in single.items()]
    lines += ["", f"| native vector env | env-steps / s, median of {rounds} rounds | min - max |",
              "|---|---|---|"]
    lines += [f"| {k} | {v:.3g} | {min(rates[k]):.3g} - {max(rates[k]):.3g} |"
              for k, v in vector.items()]
    lines += ["", "Point / CartPole ratio per round: "
              + ", ".join(f"{r:.2f}" for r in round_ratios)]
    lines += ["", "| ratio | value |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in targets.items()]
    atomic_write(RESULTS / "bench_envs.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
