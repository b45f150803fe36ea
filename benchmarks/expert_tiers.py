"""The expert's outcome rates on every packaged tier of both envs: the closed-loop law
(``expert``: recomputed in every RK4 stage, the env's expert-in-the-loop mode with a zero
residual) and the held law (``expert-zoh``: :class:`agents.expert.LiapunovExpert` through the
plain env, its action held over each decision interval, what any policy can do).

    python benchmarks/expert_tiers.py --episodes 1000 --seed 4000000

Writes ``results/expert_tiers.json`` and ``.md``: success, violation, trap and timeout rates with
95 % bootstrap CIs (:mod:`agents.metrics`), and the violation types.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tqdm import tqdm  # noqa: E402

from agents.evaluate import evaluate  # noqa: E402
from findpath_env.random_scenarios import MixtureScenario, load_random_scenario, tiers  # noqa: E402
from findpath_env.records import atomic_write, provenance  # noqa: E402

ENVS = {"FindPath2Point-v0": "point", "FindPath2Arm-v0": "arm"}
RATES = ("success_rate", "violation_rate", "trap_rate", "timeout_rate")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=4_000_000)
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    # a mixture of tiers (random-mix) is no tier of its own: its rates are its components'
    runs = [(env, tier, policy) for env, system in ENVS.items() for tier in tiers(system)
            if not isinstance(load_random_scenario(system, tier), MixtureScenario)
            for policy in ("expert", "expert-zoh")]
    rows = []
    for env, tier, policy in tqdm(runs, desc="expert tiers"):
        summary, _ = evaluate(policy, env, tier, args.episodes, args.seed)
        rows.append({"env": env, "tier": tier, "policy": policy,
                     **{k: summary[k] for k in RATES}, **{f"{k}_ci": summary[f"{k}_ci"] for k in RATES},
                     "violation_rate_by_type": summary["violation_rate_by_type"],
                     "time_to_target": summary.get("time_to_target")})
    prov = provenance(" ".join(["python", "benchmarks/expert_tiers.py", *sys.argv[1:]]))
    atomic_write(args.out / "expert_tiers.json", json.dumps({"provenance": prov, "rows": rows}, indent=1))
    lines = ["# The expert on every tier", "",
             f"{args.episodes} episodes per row (reset seeds {args.seed}..). `expert`: the closed-loop "
             "law (every RK4 stage); `expert-zoh`: the law held over each decision interval.", "",
             "| env | tier | policy | success [95 % CI] | violation | trap | timeout | violation types |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["success_rate_ci"]
        types = ", ".join(f"{k} {v:.3f}" for k, v in r["violation_rate_by_type"].items()) or "-"
        lines.append(f"| {r['env']} | {r['tier']} | {r['policy']} | {r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | "
                     f"{r['violation_rate']:.3f} | {r['trap_rate']:.3f} | {r['timeout_rate']:.3f} | {types} |")
    lines += ["", prov["markdown"]]
    atomic_write(args.out / "expert_tiers.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
