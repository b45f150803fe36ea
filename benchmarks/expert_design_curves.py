"""How the held expert's success depends on the two design choices of the RL task: the decision
interval (``frame_skip``, RK4 steps per decision) and the action bound (``control_bound``).

The expert policy here is :class:`agents.expert.LiapunovExpert` acting through the *plain* env, its
action held over each decision interval and clipped to the bound -- what any policy of the env
can do. For each value of the swept quantity it runs ``--episodes`` episodes of the default random
distribution (the same seeds for every value) and writes the success rate with its 95 %
bootstrap CI and the outcome rates to ``results/expert_<what>_<env>.json``/``.md``/``.png``.

    python benchmarks/expert_design_curves.py --what frame_skip --env FindPath2Arm-v0
    python benchmarks/expert_design_curves.py --what bound --env FindPath2Point-v0 --frame-skip 5

``--what bound`` scales the distribution's ``control_bound`` (all four entries) by each factor of
``--values``; ``--what frame_skip`` sweeps the decision interval at the distribution's bound.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from agents.evaluate import run_episodes  # noqa: E402
from agents.expert import LiapunovExpert  # noqa: E402
from agents.metrics import summarize  # noqa: E402
from agents.vec_adapter import make_vector  # noqa: E402
from findpath_env.random_scenarios import load_random_scenario  # noqa: E402
from findpath_env.records import atomic_write, atomic_write_with, provenance  # noqa: E402
from findpath_env.render import stamp_provenance  # noqa: E402

DEFAULTS = {"frame_skip": [1, 2, 3, 5, 8, 10], "bound": [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.75, 1.0]}


def measure(env_id: str, what: str, values: list[float], episodes: int, seed: int,
            frame_skip: int | None, tier: str = "random") -> list[dict]:
    system = "point" if "Point" in env_id else "arm"
    dist = load_random_scenario(system, tier)
    rows = []
    for v in tqdm(values, desc=f"{env_id} {what}"):
        kwargs: dict = {"frame_skip": int(v) if what == "frame_skip" else frame_skip}
        scenario = dist
        if what == "bound":
            from dataclasses import replace
            base = dist.base.replace(control_bound=[float(v) * b for b in dist.base.control_bound])
            scenario = replace(dist, base=base)
        venv = make_vector(env_id, min(episodes, 1000), scenario=scenario, **kwargs)
        expert = LiapunovExpert(venv)
        t0 = time.perf_counter()
        table = run_episodes(venv, lambda obs: expert.predict(obs, deterministic=True)[0], episodes, seed)
        s = summarize(table, seed=seed)
        rows.append({"value": v, "control_bound": list(venv.unwrapped.control_bound),
                     "frame_skip": venv.unwrapped.frame_skip,
                     "decisions_per_episode": int(np.ceil(scenario.base.n_steps / venv.unwrapped.frame_skip)),
                     "wall_s": time.perf_counter() - t0,
                     **{k: s[k] for k in ("success_rate", "success_rate_ci", "violation_rate", "trap_rate",
                                          "timeout_rate", "violation_rate_by_type")}})
        venv.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, choices=["FindPath2Point-v0", "FindPath2Arm-v0"])
    ap.add_argument("--what", required=True, choices=sorted(DEFAULTS))
    ap.add_argument("--values", type=float, nargs="+", default=None)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--seed", type=int, default=3_000_000)
    ap.add_argument("--frame-skip", type=int, default=None, help="for --what bound (default: the env's)")
    ap.add_argument("--tier", default="random", help="random (default) or random-hard")
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    values = args.values or DEFAULTS[args.what]
    rows = measure(args.env, args.what, values, args.episodes, args.seed, args.frame_skip, args.tier)
    prov = provenance(" ".join(["python", "benchmarks/expert_design_curves.py", *sys.argv[1:]]))
    stem = args.out / (f"expert_{args.what}_{args.env}" + ("" if args.tier == "random" else f"_{args.tier}"))
    atomic_write(stem.with_suffix(".json"), json.dumps({"provenance": prov, "rows": rows}, indent=1))
    label = "scale of control_bound" if args.what == "bound" else "frame_skip (RK4 steps per decision)"
    lines = [f"# Held expert vs {args.what}, {args.env}", "", f"{args.episodes} episodes per row, "
             f"seeds {args.seed}.., tier {args.tier!r}.", "",
             f"| {label} | bound | frame_skip | decisions/episode | success [95 % CI] | violation | trap | timeout |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["success_rate_ci"]
        lines.append(f"| {r['value']:g} | {', '.join(f'{b:g}' for b in r['control_bound'])} | {r['frame_skip']} | "
                     f"{r['decisions_per_episode']} | {r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | "
                     f"{r['violation_rate']:.3f} | {r['trap_rate']:.3f} | {r['timeout_rate']:.3f} |")
    lines += ["", prov["markdown"]]
    atomic_write(stem.with_suffix(".md"), "\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    x = [r["value"] for r in rows]
    y = [r["success_rate"] for r in rows]
    err = np.array([[r["success_rate"] - r["success_rate_ci"][0] for r in rows],
                    [r["success_rate_ci"][1] - r["success_rate"] for r in rows]])
    ax.errorbar(x, y, yerr=err, marker="o", capsize=3)
    ax.set_xlabel(label)
    ax.set_ylabel("held expert success rate")
    ax.set_title(f"{args.env}: held expert vs {args.what}")
    ax.grid(alpha=0.3)
    stamp_provenance(fig, prov)
    fig.tight_layout()
    atomic_write_with(stem.with_suffix(".png"), lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
