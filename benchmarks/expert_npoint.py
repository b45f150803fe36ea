"""The Liapunov expert's closed-loop outcome rates against the number of objects N (2..8): the
paper's open local-minimum problem (§3.5, Remark) measured as N grows (docs/npoint.md).

    python benchmarks/expert_npoint.py --episodes 1000 --seed 5000000

For every N, ``--episodes`` scenarios are drawn from ``configs/scenarios/npoint_random.yaml``
(:mod:`findpath_env.npoint_scenarios`, seed ``seed + N``), and each runs as one closed-loop
episode in numba (:func:`findpath_env.integrate_npoint.rollouts`): the law recomputed in every
RK4 stage and clipped to the control bound, as ``expert`` in ``benchmarks/expert_tiers.py``
(FindPath2Point-v0's expert-in-the-loop mode with a zero residual). Outcomes are those of
:mod:`agents.metrics` for two objects, with its point-mass trap thresholds (``TRAP_THRESHOLDS``):
success, violation, trap (an object slower than 0.05 for 3 time units outside its target
disk), timeout. Writes ``results/expert_npoint.json``, ``.md`` and ``.png``, each with its
command, commit and machine. Rates carry 95 % percentile-bootstrap CIs over episodes.

The plane against space (docs/npoint3d.md)::

    python benchmarks/expert_npoint.py --episodes 1000 --seed 5000000 --dims 2 3 3-ring \
        --lift 0 1e-9 1e-6 1e-3

runs the same for every listed variant (``2``: the plane, ``npoint_random.yaml``; ``3``: space,
``npoint3_random.yaml``, targets on a sphere; ``3-ring``: space with the plane's ring of targets
in ``z = 0``, the same scenarios as the plane but for the out-of-plane jitter) and writes them
side by side to ``results/expert_dimension.json``, ``.md`` and ``.png``; ``--lift`` adds the
plane's own scenarios lifted out of the plane by small ``z`` offsets (:func:`run_lifted`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from agents.metrics import TRAP_THRESHOLDS, bootstrap_ci  # noqa: E402
from findpath_env.integrate_npoint import (  # noqa: E402
    O_HOME, O_OUTCOME, O_TIME, O_VIOLATION, OUTCOMES, SUCCESS, TRAP, VIOLATIONS, rollouts,
)
from findpath_env.npoint_scenarios import NPointDistribution, npoint_distribution_from_dict  # noqa: E402
from findpath_env.records import atomic_write, atomic_write_with, provenance  # noqa: E402
from findpath_env.render import stamp_provenance  # noqa: E402
from findpath_env.systems.point_masses.npoint import planar_in_space  # noqa: E402
from findpath_env.scenario import load_yaml  # noqa: E402
from findpath_env.systems.point_masses.npoint import MAX_OBJECTS, MIN_OBJECTS  # noqa: E402

#: the checkout's file (what the wheel packages), not an editable install's other checkout
CONFIG = REPO / "configs" / "scenarios" / "npoint_random.yaml"
#: ``--dims`` variants: (config, overrides, label)
VARIANTS = {
    "2": (CONFIG, {}, "plane (ring)"),
    "3": (REPO / "configs" / "scenarios" / "npoint3_random.yaml", {}, "space (sphere)"),
    "3-ring": (REPO / "configs" / "scenarios" / "npoint3_random.yaml", {"layout": "ring"},
               "space (ring in z = 0)"),
}


def run(dist: NPointDistribution, episodes: int, seed: int, chunk: int, bar: tqdm) -> np.ndarray:
    """Outcome rows ``(episodes, N_OUT)`` of ``episodes`` closed-loop episodes."""
    params, states = dist.sample(np.random.default_rng(seed), episodes)
    return run_rows(dist, states, params, dist.dim, chunk, bar)


def run_rows(dist: NPointDistribution, states: np.ndarray, params: np.ndarray, dim: int,
             chunk: int, bar: tqdm) -> np.ndarray:
    """Outcome rows of closed-loop episodes from ``states`` / ``params`` under ``dist``'s
    settings, ``chunk`` episodes per compiled call (the bar advances per chunk)."""
    trap = TRAP_THRESHOLDS["point"]
    out = []
    for start in range(0, len(states), chunk):
        rows = slice(start, min(start + chunk, len(states)))
        out.append(rollouts(
            dist.num_objects, states[rows], params[rows], h=dist.dt, n_steps=dist.n_steps,
            frame_skip=dist.frame_skip, bound=dist.control_bound, radius=dist.object_radius,
            arena_radius=dist.arena_radius, success_tolerance=dist.success_tolerance,
            success_speed=dist.success_speed, trap_speed=trap.speed, trap_duration=trap.duration,
            dim=dim))
        bar.update(rows.stop - rows.start)
    return np.concatenate(out)


def summarize(n: int, dist: NPointDistribution, out: np.ndarray, seed: int, seconds: float) -> dict:
    rng = np.random.default_rng(seed)
    outcome = out[:, O_OUTCOME].astype(int)
    row = {"num_objects": n, "dim": dist.dim, "layout": dist.layout, "episodes": len(out),
           "ring_radius": dist.ring_radius,
           "arena_radius": dist.arena_radius, "seconds": round(seconds, 2)}
    for code, name in enumerate(OUTCOMES):
        hit = (outcome == code).astype(float)
        row[f"{name}_rate"] = float(hit.mean())
        row[f"{name}_rate_ci"] = list(bootstrap_ci(hit, rng))
    violation = out[:, O_VIOLATION].astype(int)
    row["violation_rate_by_type"] = {name: float(np.mean(violation == k))
                                     for k, name in enumerate(VIOLATIONS) if np.any(violation == k)}
    success = outcome == SUCCESS
    row["time_to_target"] = float(out[success, O_TIME].mean()) if success.any() else None
    trapped = outcome == TRAP  # how many objects had made it home when the others stalled
    row["home_when_trapped"] = float(out[trapped, O_HOME].mean()) if trapped.any() else None
    return row


def write(rows: list[dict], dist: NPointDistribution, args, prov: dict) -> list[str]:
    """The json, md and png of ``rows``; ``dist`` is one of the distributions (the settings
    shared by every N). Returns the md's lines."""
    stem = args.out / "expert_npoint"
    trap = TRAP_THRESHOLDS["point"]
    atomic_write(stem.with_suffix(".json"), json.dumps({"provenance": prov, "rows": rows}, indent=1))
    lines = [
        "# The expert against the number of objects", "",
        f"{args.episodes} closed-loop episodes per N, scenarios from "
        "`configs/scenarios/npoint_random.yaml` (targets on a ring of radius R, every object's "
        "straight path blocked by the target opposite its own; N = 2 is the FindPath2Point-v0 "
        f"`random` tier's distribution), seeds `{args.seed} + N`. The law is recomputed in every "
        f"RK4 stage (dt = {dist.dt:g}) and clipped to the bound {dist.control_bound:g} (`expert` in "
        "`results/expert_tiers.md`). Outcomes as `agents/metrics.py`: violation = real-geometry "
        "collision, an object's centre in another's target, out of the arena or non-finite; trap = "
        f"an object slower than {trap.speed:g} for {trap.duration:g} time units outside its target "
        f"disk; timeout = still moving at t = {dist.t_final:g} (docs/npoint.md). R: ring radius. "
        "Time to target: mean over successes. Objects home in a trap: mean number of objects "
        "inside their own target disk at the end of the trapped episodes.", "",
        "| N | R | success [95 % CI] | violation | trap [95 % CI] | timeout | violation types | "
        "time to target | objects home in a trap | seconds |",
        "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s_lo, s_hi = r["success_rate_ci"]
        t_lo, t_hi = r["trap_rate_ci"]
        types = ", ".join(f"{k} {v:.3f}" for k, v in r["violation_rate_by_type"].items()) or "-"
        ttt = "-" if r["time_to_target"] is None else f"{r['time_to_target']:.1f}"
        home = "-" if r["home_when_trapped"] is None else f"{r['home_when_trapped']:.1f} of {r['num_objects']}"
        lines.append(f"| {r['num_objects']} | {r['ring_radius']:.1f} | {r['success_rate']:.3f} "
                     f"[{s_lo:.3f}, {s_hi:.3f}] | {r['violation_rate']:.3f} | {r['trap_rate']:.3f} "
                     f"[{t_lo:.3f}, {t_hi:.3f}] | {r['timeout_rate']:.3f} | {types} | {ttt} | {home} | "
                     f"{r['seconds']:.1f} |")
    lines += ["", prov["markdown"]]
    atomic_write(stem.with_suffix(".md"), "\n".join(lines) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    x = [r["num_objects"] for r in rows]
    for name, marker in zip(OUTCOMES, "osv^"):
        y = np.array([r[f"{name}_rate"] for r in rows])
        ci = np.array([r[f"{name}_rate_ci"] for r in rows])
        ax.errorbar(x, y, yerr=[y - ci[:, 0], ci[:, 1] - y], marker=marker, capsize=3, label=name)
    ax.set_xlabel("number of objects N")
    ax.set_ylabel(f"rate over {args.episodes} episodes (95 % CI)")
    ax.set_title("Liapunov expert, closed loop, against N")
    ax.set_ylim(-0.03, 1.03)
    ax.set_xticks(x)
    ax.grid(alpha=0.3)
    ax.legend()
    stamp_provenance(fig, prov, width=150)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    atomic_write_with(stem.with_suffix(".png"), lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    plt.close(fig)
    return lines


def run_lifted(dist: NPointDistribution, episodes: int, seed: int, offset: float, chunk: int,
               bar: tqdm) -> np.ndarray:
    """The plane's own scenarios (``dist``, seed ``seed``: the ``2`` variant's episodes) run in
    space, each object lifted out of the plane by a uniform ``z`` in ``[-offset, offset]``
    (:func:`~findpath_env.systems.point_masses.npoint.planar_in_space`; offset 0 is the planar
    run to the last bit)."""
    params, states = dist.sample(np.random.default_rng(seed), episodes)
    s3, p3 = planar_in_space(states, params)
    s3[:, 4::6] += offset * np.random.default_rng(seed + 1).uniform(-1.0, 1.0, (episodes, dist.num_objects))
    return run_rows(dist, s3, p3, 3, chunk, bar)


def write_dimensions(table: dict[str, list[dict]], args, prov: dict,
                     lifted: list[dict] = ()) -> list[str]:
    """``results/expert_dimension.{json,md,png}``: the variants (``--dims``) side by side."""
    stem = args.out / "expert_dimension"
    trap = TRAP_THRESHOLDS["point"]
    atomic_write(stem.with_suffix(".json"), json.dumps(
        {"provenance": prov, "variants": {k: {"label": VARIANTS[k][2], "rows": rows}
                                          for k, rows in table.items()},
         "lifted": list(lifted)}, indent=1))
    labels = [VARIANTS[k][2] for k in table]
    lines = [
        "# The expert in the plane and in space", "",
        f"{args.episodes} closed-loop episodes per N and variant, seeds `{args.seed} + N`. "
        "Variants: " + "; ".join(f"**{VARIANTS[k][2]}** (`{k}`)" for k in table) + ". "
        "The plane is `configs/scenarios/npoint_random.yaml` (targets on a ring, every straight "
        "path blocked by the target opposite); space (sphere) is `configs/scenarios/"
        "npoint3_random.yaml` (the same radii, beta, damping, bound, start distance, jitters, "
        "decision interval and arena margin, targets on a Fibonacci sphere whose neighbours are "
        "`lane` apart as on the ring, every straight path blocked); space (ring) is that file "
        "with `layout: ring`: the plane's ring of targets in z = 0 and its scenarios, with the "
        "jitters also out of the plane (targets in a cube, starts and velocities across the path "
        "in a square). The law is recomputed in every RK4 stage and clipped to the bound, as "
        "`results/expert_npoint.md`; trap = an object slower than "
        f"{trap.speed:g} for {trap.duration:g} time units outside its target (docs/npoint3d.md). "
        "Rates with 95 % percentile-bootstrap CIs over episodes.", ""]
    for outcome in OUTCOMES:
        lines += [f"**{outcome}**", "", "| N | " + " | ".join(labels) + " |",
                  "|---|" + "---|" * len(labels)]
        for i, n in enumerate(r["num_objects"] for r in next(iter(table.values()))):
            cells = []
            for rows in table.values():
                r = rows[i]
                lo, hi = r[f"{outcome}_rate_ci"]
                cells.append(f"{r[f'{outcome}_rate']:.3f} [{lo:.3f}, {hi:.3f}]")
            lines.append(f"| {n} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["**time to target** (mean over successes)", "", "| N | " + " | ".join(labels) + " |",
              "|---|" + "---|" * len(labels)]
    for i, n in enumerate(r["num_objects"] for r in next(iter(table.values()))):
        cells = ["-" if rows[i]["time_to_target"] is None else f"{rows[i]['time_to_target']:.1f}"
                 for rows in table.values()]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    if lifted:
        lines += ["", "**Lifted out of the plane.** The plane's own scenarios (the `2` column's "
                  "episodes, same seeds) run in space with every object's start lifted by a "
                  "uniform z in [-offset, offset] (velocities, targets and the rest unchanged; "
                  "offset 0 is the planar run to the last bit, docs/npoint3d.md):", "",
                  "| N | z offset | success [95 % CI] | trap [95 % CI] | timeout | violation |",
                  "|---|---|---|---|---|---|"]
        for r in lifted:
            lines.append(f"| {r['num_objects']} | {r['z_offset']:g} | {r['success_rate']:.3f} "
                         f"[{r['success_rate_ci'][0]:.3f}, {r['success_rate_ci'][1]:.3f}] | "
                         f"{r['trap_rate']:.3f} [{r['trap_rate_ci'][0]:.3f}, {r['trap_rate_ci'][1]:.3f}] | "
                         f"{r['timeout_rate']:.3f} | {r['violation_rate']:.3f} |")
    lines += ["", "Target ring or sphere radius R per N (variants in the order above): " + "; ".join(
        f"N = {r['num_objects']}: " + " / ".join(f"{rows[i]['ring_radius']:.1f}" for rows in table.values())
        for i, r in enumerate(next(iter(table.values())))) + ".", "", prov["markdown"]]
    atomic_write(stem.with_suffix(".md"), "\n".join(lines) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(OUTCOMES), figsize=(13, 3.6), sharey=True)
    for ax, outcome in zip(axes, OUTCOMES):
        for (key, rows), marker in zip(table.items(), "osv^"):
            x = [r["num_objects"] for r in rows]
            y = np.array([r[f"{outcome}_rate"] for r in rows])
            ci = np.array([r[f"{outcome}_rate_ci"] for r in rows])
            ax.errorbar(x, y, yerr=[y - ci[:, 0], ci[:, 1] - y], marker=marker, capsize=3,
                        label=VARIANTS[key][2])
        ax.set_title(outcome)
        ax.set_xlabel("number of objects N")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"rate over {args.episodes} episodes (95 % CI)")
    axes[0].legend(fontsize=8)
    fig.suptitle("Liapunov expert, closed loop: the plane against space")
    stamp_provenance(fig, prov, width=200)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    atomic_write_with(stem.with_suffix(".png"), lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    plt.close(fig)
    return lines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=5_000_000)
    ap.add_argument("--num-objects", type=int, nargs="+",
                    default=list(range(MIN_OBJECTS, MAX_OBJECTS + 1)))
    ap.add_argument("--chunk", type=int, default=50, help="episodes per kernel call (progress bar step)")
    ap.add_argument("--threads", type=int, default=1, help="numba threads (the machine is shared)")
    ap.add_argument("--config", type=Path, default=CONFIG)
    ap.add_argument("--out", type=Path, default=REPO / "results")
    ap.add_argument("--dims", nargs="+", choices=sorted(VARIANTS), default=None,
                    help="variants side by side (results/expert_dimension.*): 2 = the plane, "
                         "3 = space (sphere), 3-ring = space with the plane's ring")
    ap.add_argument("--lift", type=float, nargs="*", default=[], metavar="OFFSET",
                    help="with --dims: also the plane's scenarios lifted out of the plane by "
                         "uniform z offsets of these sizes (at --lift-objects)")
    ap.add_argument("--lift-objects", type=int, nargs="+", default=[4, 6, 8])
    args = ap.parse_args(argv)
    if args.episodes < 1 or args.chunk < 1:
        ap.error("--episodes and --chunk must be >= 1")
    import numba

    numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    command = " ".join(["python", "benchmarks/expert_npoint.py", *(sys.argv[1:] if argv is None else argv)])
    if args.dims:
        table = {}
        with tqdm(total=args.episodes * len(args.num_objects) * len(args.dims), desc="expert vs N, dim",
                  unit="ep") as bar:
            for key in args.dims:
                path, overrides, _ = VARIANTS[key]
                raw = {**load_yaml(path, "npoint distribution file"), **overrides}
                table[key] = []
                for n in args.num_objects:
                    dist = npoint_distribution_from_dict(n, raw, str(path))
                    bar.set_postfix(variant=key, N=n)
                    start = time.perf_counter()
                    out = run(dist, args.episodes, args.seed + n, args.chunk, bar)
                    table[key].append(summarize(n, dist, out, args.seed + n, time.perf_counter() - start))
        lifted = []
        if args.lift:
            raw = load_yaml(CONFIG, "npoint distribution file")
            with tqdm(total=args.episodes * len(args.lift) * len(args.lift_objects), desc="lifted",
                      unit="ep") as bar:
                for n in args.lift_objects:
                    dist = npoint_distribution_from_dict(n, raw, str(CONFIG))
                    for offset in args.lift:
                        start = time.perf_counter()
                        out = run_lifted(dist, args.episodes, args.seed + n, offset, args.chunk, bar)
                        row = summarize(n, dist, out, args.seed + n, time.perf_counter() - start)
                        lifted.append({**row, "dim": 3, "z_offset": offset})
        print("\n".join(write_dimensions(table, args, provenance(command), lifted)))
        return
    raw = load_yaml(args.config, "npoint distribution file")
    try:
        dists = {n: npoint_distribution_from_dict(n, raw, str(args.config)) for n in args.num_objects}
    except ValueError as exc:
        ap.error(str(exc))
    rows = []
    with tqdm(total=args.episodes * len(dists), desc="expert vs N", unit="ep") as bar:
        for n, dist in dists.items():
            bar.set_postfix(N=n)
            start = time.perf_counter()
            out = run(dist, args.episodes, args.seed + n, args.chunk, bar)
            rows.append(summarize(n, dist, out, args.seed + n, time.perf_counter() - start))
    prov = provenance(command)
    print("\n".join(write(rows, dist, args, prov)))


if __name__ == "__main__":
    main()
