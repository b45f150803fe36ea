"""This checkout's speed against an earlier commit's, side by side on one machine.

    OMP_NUM_THREADS=1 python benchmarks/bench_against.py --commit 49e13fd [--rounds 7] [--quick]

Checks out ``--commit`` into a temporary git worktree and times both trees in alternating
rounds, each round a fresh interpreter per tree (``PYTHONPATH`` and working directory the tree,
its own numba cache, compiled before the timed round), so that drift in the machine's speed
hits both alike. Timed, in CPU time of one process on one numba and one BLAS thread (so another
job on the other core does not count against either tree), through calls both trees have:

* ``single``: µs per ``step`` of ``gymnasium.make(id, frame_skip=1)`` (one RK4 step), random
  actions, resets excluded;
* ``vector``: ns per row-step of ``gymnasium.make_vec(id, num_envs=8192, frame_skip=1)``,
  autoreset included;
* ``npoint8``: ns per row-step of ``FindPathNPoint-v0`` with 8 objects at its default decision
  interval, 4096 envs;
* ``core``: ns per state of one closed-loop RK4 step (the Liapunov law recomputed in every
  stage, ``get_stepper(system).step``) on 100,000 states along the paper's Example 1 (points)
  and Example 3 (arms).

Each number is the median over the rounds of the best of three repeats in a round; the ratio
column is this checkout's over the commit's (below 1: faster now). The serial kernels are the
same code as the parallel ones (``prange`` over rows that are independent), so a serial ratio
is the parallel one's, without the second core's noise. Writes
``results/bench_against_<commit>.json`` and ``.md`` with command, commit and machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from tqdm import tqdm

from findpath_env.records import atomic_write, provenance

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"

#: what one round measures, run by each tree's own interpreter (public calls only, which both
#: trees have); prints one JSON line of {metric: value}
PROBE = r"""
import json, os, sys, time
import numpy as np, gymnasium as gym
import findpath_env
from findpath_env.integrate import get_stepper
from findpath_env.scenario import load_scenario

quick = sys.argv[1] == "1"
# the tree being timed is the one imported (PYTHONPATH and working directory)
assert os.path.dirname(os.path.dirname(findpath_env.__file__)) == os.getcwd(), findpath_env.__file__
rng = np.random.default_rng(0)
out = {}

def best(fn, reps):
    fn(5)  # warm: compiled, caches filled
    times = []
    for _ in range(3):
        t0 = time.process_time()
        fn(reps)
        times.append(time.process_time() - t0)
    return min(times)

for env_id in ("FindPath2Point-v0", "FindPath2Arm-v0"):
    env = gym.make(env_id, frame_skip=1)
    env.reset(seed=0)
    actions = rng.uniform(-1, 1, (256,) + env.action_space.shape).astype(np.float32)
    def single(reps):
        for k in range(reps):
            _, _, te, tr, _ = env.step(actions[k % 256])
            if te or tr:
                env.reset()
    reps = 2000 if quick else 20000
    out[f"single {env_id} (us / step)"] = best(single, reps) / reps * 1e6

for env_id, kwargs, rows in (("FindPath2Point-v0", {"frame_skip": 1}, 8192),
                             ("FindPath2Arm-v0", {"frame_skip": 1}, 8192),
                             ("FindPathNPoint-v0", {"num_objects": 8}, 4096)):
    vec = gym.make_vec(env_id, num_envs=rows, **kwargs)
    vec.reset(seed=0)
    actions = rng.uniform(-1, 1, (16,) + vec.action_space.shape).astype(np.float32)
    def vector(reps):
        for k in range(reps):
            vec.step(actions[k % 16])
    reps = 5 if quick else 40
    label = "npoint8 FindPathNPoint-v0 N=8" if "num_objects" in kwargs else f"vector {env_id}"
    out[f"{label} (ns / row-step)"] = best(vector, reps) / reps / rows * 1e9

for example in ("example1", "example3"):
    sc = load_scenario(example)
    stepper = get_stepper(sc.system)
    traj, _ = stepper.simulate(sc.initial_state, sc.params, sc.dt, sc.n_steps)
    states = traj[np.random.default_rng(1).integers(0, len(traj), size=100_000)]
    def core(reps):
        for _ in range(reps):
            stepper.step(states, sc.params, h=sc.dt)
    reps = 1 if quick else 5
    out[f"core {sc.system} closed-loop RK4 (ns / state)"] = best(core, reps) / reps / len(states) * 1e9

print(json.dumps(out))
"""


def git(*args: str, cwd: Path = ROOT) -> str:
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"git {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout.strip()


def probe(tree: Path, cache: Path, quick: bool) -> dict[str, float]:
    """One round in a fresh interpreter of ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "NUMBA_CACHE_DIR": str(cache), "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run([sys.executable, "-c", PROBE, "1" if quick else "0"], cwd=tree, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"the probe failed in {tree}:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def markdown(data: dict) -> str:
    ref, head = data["against"], data["head"]
    lines = [f"# Speed against commit `{ref}`", "", data["provenance"]["markdown"], "",
             f"This checkout (`{head}`) and commit `{ref}` timed in {data['rounds']} alternating "
             "rounds, each a fresh interpreter per tree, in CPU time on one numba thread "
             "(`benchmarks/bench_against.py` says what each row runs). Load average (1, 5, 15 min) "
             f"at the start {data['load_start']}, at the end {data['load_end']}.", "",
             f"| measurement | `{ref}` | this checkout | this / `{ref}` (median of per-round ratios) |",
             "|---|---|---|---|"]
    for name, row in data["rows"].items():
        lines.append(f"| {name} | {row['against']:.4g} | {row['head']:.4g} | {row['ratio']:.3f} |")
    lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commit", required=True, help="the commit to compare with (any git ref)")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="short rounds (a smoke run)")
    parser.add_argument("--out", default=None, help="output stem (default results/bench_against_<commit>)")
    args = parser.parse_args()
    if args.rounds < 1:
        raise SystemExit(f"--rounds must be an integer >= 1, got {args.rounds}")
    ref = git("rev-parse", "--short", args.commit)
    command = "python benchmarks/bench_against.py " + " ".join(sys.argv[1:])
    prov = provenance(command)
    load_start = [round(x, 2) for x in os.getloadavg()]
    with tempfile.TemporaryDirectory() as scratch:
        other = Path(scratch) / "tree"
        git("worktree", "add", "--detach", str(other), ref)
        try:
            trees = {"head": ROOT, "against": other}
            caches = {k: Path(scratch) / f"cache_{k}" for k in trees}
            for key in trees:  # compile both trees' kernels before any timed round
                probe(trees[key], caches[key], quick=True)
            rounds = []
            for r in tqdm(range(args.rounds), desc="rounds"):
                order = ("head", "against") if r % 2 == 0 else ("against", "head")
                rounds.append({key: probe(trees[key], caches[key], args.quick) for key in order})
        finally:
            git("worktree", "remove", "--force", str(other))
    rows = {}
    for name in rounds[0]["head"]:
        head = [r["head"][name] for r in rounds]
        against = [r["against"][name] for r in rounds]
        rows[name] = {"head": float(np.median(head)), "against": float(np.median(against)),
                      "ratio": float(np.median(np.divide(head, against))),
                      "rounds_head": head, "rounds_against": against}
    data = {"provenance": prov, "against": ref, "head": prov["commit"], "rounds": args.rounds,
            "quick": args.quick, "load_start": load_start,
            "load_end": [round(x, 2) for x in os.getloadavg()], "rows": rows}
    stem = Path(args.out) if args.out else RESULTS / f"bench_against_{ref}"
    atomic_write(stem.with_suffix(".json"), json.dumps(data, indent=2) + "\n")
    atomic_write(stem.with_suffix(".md"), markdown(data))
    print(markdown(data))


if __name__ == "__main__":
    main()
