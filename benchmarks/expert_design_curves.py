"""How the held expert's success depends on the two design choices of the RL task: the decision
interval (``frame_skip``, RK4 steps per decision) and the action bound (``control_bound``).

The expert policy here is :class:`agents.expert.LiapunovExpert` acting through the *plain* env, its
action held over each decision interval and clipped to the bound -- what any policy of the env
can do. For each value of the swept quantity it runs ``--episodes`` episodes of the default random
distribution (the same seeds for every value) and writes the success rate with its 95 %
bootstrap CI and the outcome rates to ``results/expert_<what>_<env>.json``/``.md``/``.png``.

    python benchmarks/expert_design_curves.py --what frame_skip --env FindPath2Arm-v0
    python benchmarks/expert_design_curves.py --what bound --env FindPath2Point-v0 --frame-skip 5
    python benchmarks/expert_design_curves.py --what frame_skip --env FindPathNPoint-v0 --num-objects 2 3 4 5 6 7 8

``--what bound`` scales the distribution's ``control_bound`` (all four entries) by each factor of
``--values``; ``--what frame_skip`` sweeps the decision interval at the distribution's bound.
``FindPathNPoint-v0`` (``--num-objects``: one or more N, its ``npoint_random`` distribution) has
the ``frame_skip`` sweep only, one row per N and value.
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
from findpath_env.envs.vector import template_env  # noqa: E402
from findpath_env.records import atomic_write, atomic_write_with, provenance  # noqa: E402
from findpath_env.render import stamp_provenance  # noqa: E402

NPOINT = "FindPathNPoint-v0"
DEFAULTS = {"frame_skip": [1, 2, 3, 5, 8, 10], "bound": [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.75, 1.0]}


def measure(env_id: str, what: str, values: list[float], episodes: int, seed: int,
            frame_skip: int | None, tier: str = "random", num_objects: int | None = None) -> list[dict]:
    """One row per value of the swept quantity (``num_objects``: N of ``FindPathNPoint-v0``)."""
    npoint = env_id == NPOINT
    dist = None if npoint else load_random_scenario("point" if "Point" in env_id else "arm", tier)
    rows = []
    for v in tqdm(values, desc=f"{env_id} {what}" + (f" N={num_objects}" if npoint else "")):
        kwargs: dict = {"frame_skip": int(v) if what == "frame_skip" else frame_skip}
        if npoint:
            kwargs["num_objects"] = num_objects
        elif what == "bound":
            from dataclasses import replace
            base = dist.base.replace(control_bound=[float(v) * b for b in dist.base.control_bound])
            kwargs["scenario"] = replace(dist, base=base)
        else:
            kwargs["scenario"] = dist
        venv = make_vector(env_id, min(episodes, 1000), **kwargs)
        expert = LiapunovExpert(venv)
        t0 = time.perf_counter()
        table = run_episodes(venv, lambda obs: expert.predict(obs, deterministic=True)[0], episodes, seed)
        s = summarize(table, seed=seed)
        rows.append({"value": v, "num_objects": num_objects, "control_bound": list(venv.unwrapped.control_bound),
                     "frame_skip": venv.unwrapped.frame_skip,
                     "decisions_per_episode": int(np.ceil(template_env(venv).config.max_steps
                                                         / venv.unwrapped.frame_skip)),
                     "wall_s": time.perf_counter() - t0,
                     **{k: s[k] for k in ("success_rate", "success_rate_ci", "violation_rate", "trap_rate",
                                          "timeout_rate", "violation_rate_by_type", "return")}})
        venv.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, choices=["FindPath2Point-v0", "FindPath2Arm-v0", NPOINT])
    ap.add_argument("--num-objects", type=int, nargs="+", default=[4], help=f"the N of {NPOINT} (2..8)")
    ap.add_argument("--what", required=True, choices=sorted(DEFAULTS))
    ap.add_argument("--values", type=float, nargs="+", default=None)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--seed", type=int, default=3_000_000)
    ap.add_argument("--frame-skip", type=int, default=None, help="for --what bound (default: the env's)")
    ap.add_argument("--tier", default="random", help="random (default) or random-hard")
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    npoint = args.env == NPOINT
    if npoint and (args.what != "frame_skip" or args.tier != "random"):
        ap.error(f"--env {NPOINT} takes --what frame_skip and --tier random only")
    if npoint:
        from findpath_env.systems.point_masses.npoint import check_num_objects
        try:
            for n in args.num_objects:
                check_num_objects(n)
        except ValueError as exc:
            ap.error(f"--num-objects: {exc}")
    values = args.values or DEFAULTS[args.what]
    groups = args.num_objects if npoint else [None]
    rows = [r for n in groups
            for r in measure(args.env, args.what, values, args.episodes, args.seed, args.frame_skip, args.tier, n)]
    prov = provenance(" ".join(["python", "benchmarks/expert_design_curves.py", *sys.argv[1:]]))
    stem = args.out / (f"expert_{args.what}_{args.env}" + ("" if args.tier == "random" else f"_{args.tier}"))
    atomic_write(stem.with_suffix(".json"), json.dumps({"provenance": prov, "rows": rows}, indent=1))
    label = "scale of control_bound" if args.what == "bound" else "frame_skip (RK4 steps per decision)"
    n_col = ("| N ", "|---") if npoint else ("", "")
    lines = [f"# Held expert vs {args.what}, {args.env}", "", f"{args.episodes} episodes per row, "
             f"seeds {args.seed}.., tier {args.tier!r}. Return: the env's mean episode return (idling "
             f"earns 0).", "",
             f"{n_col[0]}| {label} | bound | frame_skip | decisions/episode | success [95 % CI] | violation | trap "
             f"| timeout | return |",
             f"{n_col[1]}|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["success_rate_ci"]
        lines.append((f"| {r['num_objects']} " if npoint else "")
                     + f"| {r['value']:g} | {', '.join(f'{b:g}' for b in sorted(set(r['control_bound'])))} | "
                     f"{r['frame_skip']} | {r['decisions_per_episode']} | {r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | "
                     f"{r['violation_rate']:.3f} | {r['trap_rate']:.3f} | {r['timeout_rate']:.3f} | {r['return']:.2f} |")
    lines += ["", prov["markdown"]]
    atomic_write(stem.with_suffix(".md"), "\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in groups:
        part = [r for r in rows if r["num_objects"] == n]
        x = [r["value"] for r in part]
        y = [r["success_rate"] for r in part]
        err = np.array([[r["success_rate"] - r["success_rate_ci"][0] for r in part],
                        [r["success_rate_ci"][1] - r["success_rate"] for r in part]])
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=None if n is None else f"N = {n}")
    if npoint:
        ax.legend(fontsize=8)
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
