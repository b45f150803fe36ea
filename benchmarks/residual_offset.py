"""Why off-policy residuals collapse: how much a *constant* residual offset costs the expert.

The env runs in its expert-in-the-loop mode (the residual mode of ``findpath train --residual``)
and the "policy" outputs the same residual ``c`` on all four actions, every step -- what an actor
whose mean has drifted by ``c`` does deterministically. For each ``c`` in ``--offsets`` and each
env, ``--episodes`` episodes of the env's default tier (the same seeds for every ``c``) give the
success rate with its 95 % bootstrap CI and the outcome rates.

    python benchmarks/residual_offset.py --episodes 500

Writes ``results/residual_offset.json`` / ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from agents.envs import make_vector, residual_env_kwargs  # noqa: E402
from agents.evaluate import run_episodes  # noqa: E402
from agents.metrics import summarize  # noqa: E402
from findpath_env.records import atomic_write, provenance  # noqa: E402

ENVS = ("FindPath2Point-v0", "FindPath2Arm-v0")
RESIDUAL_SCALE = 0.3  # configs/hyperparams/*.yml, residual blocks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--offsets", type=float, nargs="+", default=[0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.4])
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--seed", type=int, default=6_000_000)
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    rows = []
    for env_id in ENVS:
        for c in tqdm(args.offsets, desc=env_id):
            venv = make_vector(env_id, min(args.episodes, 1000), **residual_env_kwargs(RESIDUAL_SCALE))
            bound = np.asarray(venv.unwrapped.control_bound, dtype=float)
            table = run_episodes(venv, lambda obs: np.full((obs.shape[0], 4), c, dtype=np.float32),
                                 args.episodes, args.seed)
            venv.close()
            s = summarize(table, seed=args.seed)
            rows.append({"env": env_id, "offset": c, "offset_in_control_units": (c * RESIDUAL_SCALE * bound).tolist(),
                         **{k: s[k] for k in ("success_rate", "success_rate_ci", "violation_rate",
                                              "trap_rate", "timeout_rate")}})
    prov = provenance(" ".join(["python", "benchmarks/residual_offset.py", *sys.argv[1:]]))
    atomic_write(args.out / "residual_offset.json", json.dumps({"provenance": prov, "residual_scale": RESIDUAL_SCALE,
                                                                "rows": rows}, indent=1))
    lines = ["# The expert in the loop with a constant residual offset", "",
             f"{args.episodes} episodes per row on each env's default tier (reset seeds {args.seed}..), "
             f"residual scale {RESIDUAL_SCALE}: the applied control is "
             f"`clip(expert(s) + {RESIDUAL_SCALE} * c * bound, -bound, bound)` with the same `c` on all four actions.", "",
             "| env | offset c | in control units | success [95 % CI] | violation | trap | timeout |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["success_rate_ci"]
        units = ", ".join(f"{u:.3g}" for u in r["offset_in_control_units"][:2])
        lines.append(f"| {r['env']} | {r['offset']:g} | {units} | {r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | "
                     f"{r['violation_rate']:.3f} | {r['trap_rate']:.3f} | {r['timeout_rate']:.3f} |")
    lines += ["", prov["markdown"]]
    atomic_write(args.out / "residual_offset.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
