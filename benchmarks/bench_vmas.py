"""Speed of ``FindPathNPoint-v0`` against VMAS ``navigation``, and how its step cost grows with N.

    pip install "findpath[bench]"      # vmas (not a core dependency)
    OMP_NUM_THREADS=1 python benchmarks/bench_vmas.py [--quick]

In one process, on CPU with torch and numba at one thread each:

* env-steps/s of ``gym.make_vec("FindPathNPoint-v0", num_objects=8, num_envs=4096,
  frame_skip=10)`` (native
  vector env, random actions, its NEXT_STEP autoreset included) against VMAS ``navigation`` with
  ``n_agents=8``, ``num_envs=4096``, ``device="cpu"``, random actions (``max_steps=None``: no
  resets on VMAS's side, its most favourable setting), timed in alternating rounds; the ratio is
  the median of the per-round ratios (on this shared machine speeds drift within a run);
* the same rate counted in RK4 steps (``frame_skip`` RK4 steps per env step, fewer when an
  episode ends inside a step: the mean ``substeps`` under random actions is measured), next to
  what one VMAS step does (``dt``, physics substeps, lidar rays);
* the same env in space (``dim=3``, N = 8, 4096 envs) in the same alternating rounds;
* FindPathNPoint-v0's cost per env step for N = 2..8 (4096 envs), alternating rounds, each N's
  cost relative to N = 2 as the median of per-round ratios.

Writes ``results/bench_vmas.json`` and ``results/bench_vmas.md`` with command, commit, machine
and the load average at the start and the end of the run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import findpath_env  # noqa: E402,F401  (registers the ids)
from benchmarks.bench_envs import VectorTimer, alternate_rounds  # noqa: E402
from findpath_env.records import atomic_write, provenance  # noqa: E402

RESULTS = Path(__file__).resolve().parents[1] / "results"
NUM_ENVS = 4096
ENV_ID = "FindPathNPoint-v0"
#: the decision interval timed: the two-point tier's 10 RK4 steps, twice the N-point default's 5,
#: so the rates below are per step of the more expensive setting (results/bench_vmas.md's runs)
FRAME_SKIP = 10
OBJECTS = range(2, 9)


def import_vmas():
    """``vmas`` and ``torch`` (at one thread), or a clear exit if vmas is not installed."""
    try:
        import vmas
    except ImportError:
        raise SystemExit("benchmarks/bench_vmas.py needs VMAS, which findpath does not install by "
                         "default: pip install \"findpath[bench]\" (or pip install vmas)") from None
    import torch

    torch.set_num_threads(1)
    return vmas, torch


class VmasTimer:
    """Env-steps/s of a VMAS scenario (all ``num_envs`` in one batched ``step``), one round at a
    time, random actions from ``get_random_action``."""

    def __init__(self, vmas, scenario: str, num_envs: int, n_steps: int, **kwargs):
        self.num_envs, self.n_steps = num_envs, n_steps
        self.env = vmas.make_env(scenario, num_envs=num_envs, device="cpu",
                                 continuous_actions=True, max_steps=None, seed=0, **kwargs)
        self.env.reset()
        self.actions = [[self.env.get_random_action(a) for a in self.env.agents] for _ in range(4)]
        for a in self.actions:
            self.env.step(a)  # warm-up

    def round(self) -> float:
        step, actions = self.env.step, self.actions
        t0 = time.perf_counter()
        for k in range(self.n_steps):
            step(actions[k % len(actions)])
        return self.num_envs * self.n_steps / (time.perf_counter() - t0)

    def describe(self) -> dict:
        world = self.env.world
        agent = self.env.agents[0]
        rays = [s._angles.shape[-1] for s in agent.sensors or [] if hasattr(s, "_angles")]  # Lidar
        return {"dt": float(world.dt), "substeps": int(world._substeps),
                "sub_dt": float(world.dt / world._substeps), "agents": len(self.env.agents),
                "lidar_rays_per_agent": int(sum(rays)), "collisions": bool(self.env.scenario.collisions)}


def random_action_substeps(num_objects: int, steps: int) -> dict[str, float]:
    """Mean RK4 steps per env step and episode ends per row-step of FindPathNPoint-v0 under random
    actions (measured outside the timed rounds: the counting would cost time)."""
    env = gym.make_vec(ENV_ID, num_envs=NUM_ENVS, vectorization_mode="vector_entry_point",
                       num_objects=num_objects, frame_skip=FRAME_SKIP)
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    substeps, ends = [], []
    for _ in range(steps):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        _, _, term, trunc, info = env.step(action)
        substeps.append(float(info["substeps"].mean()))
        ends.append(float(np.mean(term | trunc)))
    frame_skip = int(env.unwrapped.frame_skip)
    env.close()
    return {"frame_skip": frame_skip, "mean_substeps": float(np.mean(substeps)),
            "episode_ends_per_row_step": float(np.mean(ends))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and rounds (a smoke run)")
    args = parser.parse_args(argv)
    vmas, torch = import_vmas()
    numba.set_num_threads(1)
    load_start = os.getloadavg()
    fp_steps, vmas_steps, scan_steps, rounds = (10, 3, 5, 2) if args.quick else (100, 20, 40, 7)

    head = {"FindPathNPoint-v0 N=8": VectorTimer(ENV_ID, NUM_ENVS, fp_steps, num_objects=8,
                                                    frame_skip=FRAME_SKIP),
            "FindPathNPoint-v0 N=8 dim=3": VectorTimer(ENV_ID, NUM_ENVS, fp_steps, num_objects=8,
                                                          dim=3, frame_skip=FRAME_SKIP),
            "VMAS navigation n_agents=8": VmasTimer(vmas, "navigation", NUM_ENVS, vmas_steps,
                                                    n_agents=8)}
    rates = alternate_rounds(head, rounds, "FindPathNPoint vs VMAS rounds")
    fp, vm = np.array(rates["FindPathNPoint-v0 N=8"]), np.array(rates["VMAS navigation n_agents=8"])
    ratios = fp / vm
    fp3 = np.array(rates["FindPathNPoint-v0 N=8 dim=3"])
    ratios3, cost3 = fp3 / vm, fp / fp3
    count_steps = 20 if args.quick else 100
    sub = random_action_substeps(8, count_steps)
    vmas_step = head["VMAS navigation n_agents=8"].describe()
    n_obs = head["FindPathNPoint-v0 N=8"].env.single_observation_space.shape[0]

    scan = {n: VectorTimer(ENV_ID, NUM_ENVS, scan_steps, num_objects=n, frame_skip=FRAME_SKIP) for n in OBJECTS}
    scan_rates = alternate_rounds(scan, rounds, "N = 2..8 rounds")
    base = np.array(scan_rates[2])
    by_n = {}
    for n in OBJECTS:
        r = np.array(scan_rates[n])
        counted = random_action_substeps(n, count_steps)
        by_n[str(n)] = {"steps_per_s": float(np.median(r)),
                        "us_per_row_step": float(np.median(1e6 / r)),
                        "cost_relative_to_n2": float(np.median(base / r)),
                        "mean_substeps": counted["mean_substeps"],
                        "us_per_rk4_step": float(np.median(1e6 / r)) / counted["mean_substeps"],
                        "rounds_steps_per_s": r.tolist()}

    record = {
        **provenance("python benchmarks/bench_vmas.py " + " ".join(argv or sys.argv[1:])),
        "num_envs": NUM_ENVS, "rounds": rounds, "threads": {"torch": torch.get_num_threads(),
                                                            "numba": numba.get_num_threads()},
        "versions": {"vmas": vmas.__version__, "torch": torch.__version__},
        "findpath_steps_per_s": float(np.median(fp)), "vmas_steps_per_s": float(np.median(vm)),
        "rounds_steps_per_s": rates, "round_ratios": ratios.tolist(),
        "ratio_median": float(np.median(ratios)),
        "space_steps_per_s": float(np.median(fp3)), "space_round_ratios": ratios3.tolist(),
        "space_ratio_median": float(np.median(ratios3)),
        "space_cost_relative_to_plane": float(np.median(cost3)),
        "load_average": {"start": list(load_start), "end": list(os.getloadavg())},
        "findpath_step": {**sub, "dt": 0.03, "rk4_steps_per_s":
                          float(np.median(fp)) * sub["mean_substeps"]},
        "vmas_step": vmas_step,
        "scaling_with_n": by_n,
    }
    RESULTS.mkdir(exist_ok=True)
    atomic_write(RESULTS / "bench_vmas.json", json.dumps(record, indent=2) + "\n")
    lines = ["# FindPathNPoint-v0 against VMAS navigation", "", record["markdown"], "",
             f"{NUM_ENVS} envs, CPU, torch and numba at one thread each, random actions, "
             f"{rounds} alternating rounds. " + (
                 "The machine was loaded during the run (other jobs: the load average below, "
                 "this run's own share about 1): absolute rates are low and drift between "
                 "rounds, which hits both envs of a round alike, so the per-round ratios are the "
                 "fair comparison."
                 if load_start[0] > 0.5 or record["load_average"]["end"][0] > 1.5 else
                 "The machine ran nothing else (load average below: about 1 is this run's own); "
                 "the per-round ratios are the fair comparison all the same."), "",
             f"| env | env-steps / s, median of {rounds} rounds | min - max |", "|---|---|---|"]
    lines += [f"| {k} | {np.median(v):.4g} | {min(v):.4g} - {max(v):.4g} |" for k, v in rates.items()]
    load = record["load_average"]
    lines += ["", f"**FindPathNPoint-v0 / VMAS: {record['ratio_median']:.2f}x** (median of the "
              "per-round ratios " + ", ".join(f"{r:.2f}" for r in ratios) + "; the target: >= 10x).",
              "", f"**In space (dim=3, N = 8) / VMAS: {record['space_ratio_median']:.2f}x** "
              "(per-round ratios " + ", ".join(f"{r:.2f}" for r in ratios3) + "); a step in space "
              f"costs {record['space_cost_relative_to_plane']:.2f}x one in the plane (median of the "
              "per-round ratios; the same N, envs and frame_skip, 6N state and 3N controls, the "
              f"observation {8 * 3 * 23} numbers instead of {8 * 2 * 23}).",
              "", "Load average (1, 5, 15 min) at the start: " + ", ".join(f"{x:.2f}" for x in load["start"])
              + "; at the end: " + ", ".join(f"{x:.2f}" for x in load["end"]) + " (2 cores).",
              "", "What one step is:", "",
              f"* FindPathNPoint-v0: one decision of `frame_skip` = {sub['frame_skip']} RK4 steps "
              f"(dt 0.03; 4 stages of the N-body dynamics each, plus the expert's gradient in "
              f"every stage in residual mode, not timed here), after every RK4 step the Liapunov "
              f"function, the clearances (swept collisions of all pairs) and the shaping reward, "
              f"then the {n_obs}-number observation; autoreset included. Under random actions an "
              f"episode often ends on a violation inside a step, so a step is "
              f"{sub['mean_substeps']:.2f} RK4 steps on average "
              f"({sub['episode_ends_per_row_step']:.3f} episode ends per row-step): "
              f"**{record['findpath_step']['rk4_steps_per_s']:.4g} RK4 steps / s**.",
              f"* VMAS navigation: dt {vmas_step['dt']}, {vmas_step['substeps']} physics substeps "
              f"(semi-implicit Euler, sub-dt {vmas_step['sub_dt']}) with pairwise collision forces "
              f"among {vmas_step['agents']} agents, {vmas_step['lidar_rays_per_agent']} lidar rays "
              "per agent, observations and rewards; `max_steps=None`, and VMAS never resets by "
              "itself (its `done` only flags envs whose agents are all on their goals), so no "
              "resets are timed: VMAS's most favourable setting.",
              "", f"## Step cost against N ({NUM_ENVS} envs, frame_skip {FRAME_SKIP}, random actions)", "",
              "| N | env-steps / s | µs per row-step | cost / cost at N = 2 (median of per-round "
              "ratios) | RK4 steps per step (random actions) | µs per row RK4 step |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {n} | {v['steps_per_s']:.4g} | {v['us_per_row_step']:.3g} | "
              f"{v['cost_relative_to_n2']:.2f} | {v['mean_substeps']:.2f} | "
              f"{v['us_per_rk4_step']:.3g} |" for n, v in by_n.items()]
    lines += ["", "The barrier terms are pairwise (`T_ij`, `O_ij` for i != j: N (N - 1) pairs, 2 "
              "at N = 2 and 56 at N = 8), the observation N (6N - 2) numbers; the RK4-steps "
              "column is counted in separate, untimed runs (seed 1)."]
    atomic_write(RESULTS / "bench_vmas.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
