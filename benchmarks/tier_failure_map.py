"""Where the expert fails on a tier: each episode's outcome against the scenario features it was
drawn with.

    python benchmarks/tier_failure_map.py --env FindPath2Arm-v0 --tier random-hard --episodes 1000
    python benchmarks/tier_failure_map.py --env FindPath2Point-v0 --tier random-hard --episodes 1000

The closed-loop expert (the env's expert-in-the-loop mode, zero residual) runs one episode per
sub-env; sub-env ``i``'s first episode is drawn from the generator seeded ``seed + i``, so the
drawn targets and start are recovered with the tier's own sampler
(:meth:`~findpath_env.random_scenarios.RandomScenario.sample`, the same draws). Features: arms,
the targets' x coordinates ``p1x``, ``p2x`` (the expert gets trapped when a target sits toward
the other robot's base); points, the targets' separation ``|p1 - p2|`` and the start's mirror
asymmetry ``x1(0) + y1(0)``. Writes ``results/tier_failure_map_<env>_<tier>.png`` and ``.json``
(per-episode features and outcomes, success by feature bin).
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
from gymnasium.utils import seeding  # noqa: E402

from agents.evaluate import run_episodes  # noqa: E402
from agents.expert_map import COLOURS  # noqa: E402
from agents.metrics import OUTCOMES  # noqa: E402
from agents.residual import residual_env_kwargs  # noqa: E402
from agents.vec_adapter import make_vector  # noqa: E402
from findpath_env.random_scenarios import load_random_scenario  # noqa: E402
from findpath_env.records import atomic_write, atomic_write_with, provenance  # noqa: E402
from findpath_env.render import stamp_provenance  # noqa: E402
from findpath_env.systems import spec  # noqa: E402


def features(system: str, params: np.ndarray, states: np.ndarray) -> tuple[dict[str, np.ndarray], tuple[str, str]]:
    """The two plotted features of each drawn episode (params ``(n, P)``, states ``(n, 8)``)."""
    P = spec(system).P
    if system == "arm":
        return {"p1x": params[:, P.p1c1], "p2x": params[:, P.p2c1]}, ("p1x", "p2x")
    sep = np.hypot(params[:, P.p1c1] - params[:, P.p2c1], params[:, P.p1c2] - params[:, P.p2c2])
    return {"target_separation": sep, "start_asymmetry": states[:, 0] + states[:, 4]}, \
        ("target_separation", "start_asymmetry")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, choices=["FindPath2Point-v0", "FindPath2Arm-v0"])
    ap.add_argument("--tier", default="random-hard")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=5_000_000)
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    system = "point" if "Point" in args.env else "arm"
    dist = load_random_scenario(system, args.tier)
    n = args.episodes
    venv = make_vector(args.env, n, scenario=args.tier, **residual_env_kwargs(1.0))
    table = run_episodes(venv, lambda obs: np.zeros((obs.shape[0], 4), dtype=np.float32), n, args.seed)
    venv.close()
    outcome = np.empty(n, dtype=np.int64)
    outcome[table.row] = table.outcome  # one episode per row
    drawn = [dist.sample(seeding.np_random(args.seed + i)[0], 1) for i in range(n)]
    params = np.concatenate([p for p, _ in drawn])
    states = np.concatenate([s for _, s in drawn])
    feats, (fx, fy) = features(system, params, states)
    bins = np.quantile(feats[fx], np.linspace(0, 1, 6))
    which = np.clip(np.searchsorted(bins, feats[fx], side="right") - 1, 0, 4)
    by_bin = [{"low": float(bins[k]), "high": float(bins[k + 1]), "episodes": int((which == k).sum()),
               "success_rate": float((outcome[which == k] == 0).mean())} for k in range(5)]
    prov = provenance(" ".join(["python", "benchmarks/tier_failure_map.py", *sys.argv[1:]]))
    stem = args.out / f"tier_failure_map_{args.env}_{args.tier}"
    rates = {name: float((outcome == k).mean()) for k, name in enumerate(OUTCOMES)}
    atomic_write(stem.with_suffix(".json"), json.dumps({
        "provenance": prov, "env": args.env, "tier": args.tier, "episodes": n, "seed": args.seed,
        "rates": rates, f"success_by_{fx}": by_bin,
        "episodes_table": {**{k: v.tolist() for k, v in feats.items()},
                           "outcome": [OUTCOMES[k] for k in outcome]}}, indent=1))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    for k, name in enumerate(OUTCOMES):
        sel = outcome == k
        if sel.any():
            ax.scatter(feats[fx][sel], feats[fy][sel], s=8, c=COLOURS[name], label=f"{name} {sel.mean():.1%}")
    ax.set_xlabel(fx)
    ax.set_ylabel(fy)
    ax.legend(fontsize=7)
    ax.set_title(f"{args.env} {args.tier}: closed-loop expert, {n} episodes", fontsize=9)
    mids = [(b["low"] + b["high"]) / 2 for b in by_bin]
    ax2.bar(mids, [b["success_rate"] for b in by_bin], width=np.diff(bins) * 0.9, color=COLOURS["success"])
    ax2.set_xlabel(f"{fx} (quintile bins)")
    ax2.set_ylabel("success rate")
    ax2.set_ylim(0, 1)
    stamp_provenance(fig, prov)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    atomic_write_with(stem.with_suffix(".png"), lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    print(json.dumps({"rates": rates, f"success_by_{fx}": by_bin}, indent=1))


if __name__ == "__main__":
    main()
