"""A long randomised run of the expert through the native vector envs, counting non-finite values.

    OMP_NUM_THREADS=1 python benchmarks/robustness_run.py [--num-envs 512] [--steps 4500] [--seed 0]

Both systems, random scenarios (``scenario="random"``), ``--num-envs`` rows for ``--steps`` steps
in each of two modes (autoreset included):

* ``closed loop + random residuals``: ``expert_in_the_loop=True``, ``residual_scale=0.3``, each
  row a uniform random residual in ``[-1, 1]^4`` times a per-row factor drawn from ``[0, 1]``
  (from the pure expert to a heavily perturbed one);
* ``plain + LiapunovExpert``: the plain env driven by :class:`agents.expert.LiapunovExpert` (its
  control held over each step: zero-order hold).

Counts non-finite values in observations, rewards and infos (``arrival_time`` is ``inf`` until an
object arrives, as documented, so only NaN and ``-inf`` count there), violations by type,
successes and finished episodes. Writes ``results/robustness.json`` and ``results/robustness.md``
(atomically, with command, commit and machine); exits 1 if any non-finite value was seen.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import findpath_env  # noqa: F401  (registers the envs)
from agents.expert import LiapunovExpert
from findpath_env.records import atomic_write, provenance

RESULTS = Path(__file__).resolve().parents[1] / "results"
ENVS = {"point": "FindPath2Point-v0", "arm": "FindPath2Arm-v0"}
MODES = ("closed loop + random residuals", "plain + LiapunovExpert")
RESIDUAL_SCALE = 0.3


def _nonfinite(x) -> int:
    return int(np.size(x) - np.count_nonzero(np.isfinite(x)))


def count_info(info: dict, counts: Counter) -> None:
    """Add the non-finite values of a vector env's info to ``counts`` (per key)."""
    for key in ("time", "liapunov", "liapunov_rate"):
        counts[key] += _nonfinite(info[key])
    for name, value in info["clearance"].items():
        if not name.startswith("_"):
            counts[f"clearance.{name}"] += _nonfinite(value)
    for name, value in info["arrival_time"].items():
        if not name.startswith("_"):  # inf = not arrived yet (documented); NaN / -inf are bugs
            counts[f"arrival_time.{name}"] += int(np.count_nonzero(np.isnan(value) | (value == -np.inf)))


def run_config(system: str, mode: str, num_envs: int, steps: int, seed: int, bar) -> dict:
    loop = mode == MODES[0]
    venv = gym.make_vec(ENVS[system], num_envs=num_envs, scenario="random",
                        expert_in_the_loop=loop, residual_scale=RESIDUAL_SCALE)
    rng = np.random.default_rng(seed)
    expert = None if loop else LiapunovExpert(venv)
    row_scale = rng.uniform(0.0, 1.0, (num_envs, 1))
    obs, info = venv.reset(seed=seed)
    nonfinite: Counter = Counter()
    nonfinite["observation"] += _nonfinite(obs)
    count_info(info, nonfinite)
    violations: Counter = Counter()
    successes = episodes = 0
    start = time.perf_counter()
    for _ in range(steps):
        if loop:
            action = (rng.uniform(-1.0, 1.0, (num_envs, 4)) * row_scale).astype(np.float32)
        else:
            action = expert.predict(obs)[0]
            nonfinite["expert action"] += _nonfinite(action)
        obs, reward, terminated, truncated, info = venv.step(action)
        nonfinite["observation"] += _nonfinite(obs)
        nonfinite["reward"] += _nonfinite(reward)
        count_info(info, nonfinite)
        ended = terminated | truncated
        episodes += int(ended.sum())
        successes += int(np.count_nonzero(info["is_success"] & terminated))
        for name in info["violation"][terminated]:
            if name:
                violations[str(name)] += 1
        bar.update(num_envs)
    wall = time.perf_counter() - start
    venv.close()
    return {"system": system, "env": ENVS[system], "mode": mode, "num_envs": num_envs,
            "steps_per_row": steps, "expert_steps": num_envs * steps, "seed": seed,
            "episodes_finished": episodes, "successes": successes,
            "violations": dict(sorted(violations.items())),
            "non_finite": dict(sorted(nonfinite.items())),
            "non_finite_total": int(sum(nonfinite.values())),
            "wall_time_s": round(wall, 3), "steps_per_s": round(num_envs * steps / wall)}


def markdown(record: dict) -> str:
    lines = ["# Robustness run: the expert through the native vector envs", "",
             record["provenance"]["markdown"], "",
             f"Total expert steps: **{record['total_expert_steps']:,}**; non-finite values in "
             f"observations, rewards and infos: **{record['non_finite_total']}** "
             "(`arrival_time = inf` before arrival is documented and not counted). Random scenarios "
             "(`configs/scenarios/*_random.yaml`), autoreset on; closed loop: residual scale "
             f"{RESIDUAL_SCALE} times a per-row factor in [0, 1]; plain: `LiapunovExpert`, zero-order "
             "hold.", "",
             "| env | mode | expert steps | episodes finished | successes | violations by type | "
             "non-finite | steps/s |", "|---|---|---|---|---|---|---|---|"]
    for r in record["runs"]:
        v = ", ".join(f"{k} {n}" for k, n in r["violations"].items()) or "none"
        lines.append(f"| {r['env']} | {r['mode']} | {r['expert_steps']:,} | {r['episodes_finished']:,} "
                     f"| {r['successes']:,} | {v} | {r['non_finite_total']} | {r['steps_per_s']:,} |")
    lines += ["", "Episodes still running when the run stops are not counted as finished; a success "
              "is a terminating step with `is_success`; a violation is the `violation` of a "
              "terminating step (real geometry, docs/corrections.md#real-geometry)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=512)
    parser.add_argument("--steps", type=int, default=4500,
                        help="vector steps per configuration (4500: 1.5 arm, 3 point episodes)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(RESULTS), help="directory of robustness.json/.md")
    args = parser.parse_args(argv)
    if args.num_envs < 1 or args.steps < 1 or args.seed < 0:
        parser.error("--num-envs and --steps must be >= 1, --seed >= 0")
    command = "python benchmarks/robustness_run.py " + " ".join(sys.argv[1:] if argv is None else argv)
    configs = [(s, m) for s in ENVS for m in MODES]
    runs = []
    with tqdm(total=len(configs) * args.num_envs * args.steps, unit="step", unit_scale=True,
              desc="robustness") as bar:
        for k, (system, mode) in enumerate(configs):
            bar.set_postfix_str(f"{system}, {mode}")
            runs.append(run_config(system, mode, args.num_envs, args.steps, args.seed + k, bar))
    total = sum(r["non_finite_total"] for r in runs)
    record = {"provenance": provenance(command.strip()),
              "total_expert_steps": sum(r["expert_steps"] for r in runs),
              "non_finite_total": total, "runs": runs}
    out = Path(args.out)
    atomic_write(out / "robustness.json", json.dumps(record, indent=2) + "\n")
    atomic_write(out / "robustness.md", markdown(record))
    print(markdown(record))
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
