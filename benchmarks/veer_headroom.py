"""What a residual on the expert can gain with N point masses: a fixed "veer" rule at every N.

    OMP_NUM_THREADS=1 python benchmarks/veer_headroom.py [--episodes 500] [--objects 2,...,8]

Every object adds a residual of size ``c`` (in units of the residual scale times the control
bound) turned 90 degrees left of the way to its target while it is farther than ``far`` from
the target's centre, nothing nearer: ``a_k = c * left(unit(p_k - x_k)) * [|p_k - x_k| > far]``
on ``FindPathNPoint-v0`` with ``expert_in_the_loop=True`` (the action is
``clip(expert + residual_scale * bound * a, -bound, bound)`` in every RK4 stage). No learning:
the rule measures how much of the expert's traps a residual of a given authority can free, so a
learned residual's hyperparameters (its ``residual_scale``) can be chosen on evidence
(docs/research/better-than-the-expert.md). The held-out episodes of the benchmark (reset seeds
from :data:`agents.sweeps.benchmark.heldout.HELDOUT_SEED`), the same for every rule and the
expert. Writes ``results/veer_headroom.{json,md}`` atomically (command, commit, machine).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

import findpath_env  # noqa: F401  (registers the envs)
from agents.envs import make_vector, one_numba_thread
from agents.evaluate import MAX_ENVS, run_episodes
from agents.metrics import summarize
from agents.sweeps.benchmark.heldout import HELDOUT_SEED
from findpath_env.records import atomic_write, provenance
from findpath_env.systems.point_masses.npoint import param_blocks

RESULTS = Path(__file__).resolve().parents[1] / "results"
ENV = "FindPathNPoint-v0"
RATES = ("success_rate", "trap_rate", "violation_rate", "timeout_rate")
#: (residual_scale, c, far): the expert (c = 0), the always-on veer at 0.3 of the bound (the
#: shared policy's authority), and the veer switched off within 15 of the target at three scales
RULES = ((0.3, 0.0, 0.0), (0.3, 1.0, 0.0), (0.3, 1.0, 15.0), (0.6, 1.0, 15.0), (1.0, 1.0, 15.0),
         (1.0, 1.0, 0.0))


def veer(venv, num_objects: int, c: float, far: float):
    """The rule's ``act(obs)`` on the native vector env ``venv`` (it reads the state: the rule
    is a probe, not a policy of the observation)."""
    u = venv.unwrapped
    targets = param_blocks(num_objects).targets

    def act(obs: np.ndarray) -> np.ndarray:
        rows = venv.num_envs
        positions = u.system.positions(u.state, u.params).reshape(rows, num_objects, 2)
        way = u.params[:, targets].reshape(rows, num_objects, 2) - positions
        distance = np.linalg.norm(way, axis=-1, keepdims=True)
        unit = way / np.maximum(distance, 1e-9)
        left = np.stack([-unit[..., 1], unit[..., 0]], axis=-1)
        return (c * left * (distance > far)).reshape(rows, -1)

    return act


def cell(num_objects: int, scale: float, c: float, far: float, episodes: int) -> dict:
    # as many sub-envs as `findpath eval` opens: the same episodes as the benchmark's held-out ones
    venv = make_vector(ENV, min(episodes, MAX_ENVS), num_objects=num_objects, expert_in_the_loop=True,
                       residual_scale=scale)
    try:
        table = run_episodes(venv, veer(venv, num_objects, c, far), episodes, HELDOUT_SEED)
    finally:
        venv.close()
    s = summarize(table, seed=0)
    return {**{k: s[k] for k in RATES}, **{f"{k}_ci": s[f"{k}_ci"] for k in RATES},
            "violation_rate_by_type": s["violation_rate_by_type"], "episodes": s["episodes"]}


def _fmt(row: dict, rate: str) -> str:
    lo, hi = row[f"{rate}_ci"]
    return f"{100 * row[rate]:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"


def _name(scale: float, c: float, far: float) -> str:
    if c == 0:
        return "expert"
    where = "always" if far == 0 else f"farther than {far:g}"
    return f"veer c = {c:g}, {where}, residual scale {scale:g}"


def markdown(rows: list[dict], header: dict, episodes: int) -> str:
    objects = sorted({r["num_objects"] for r in rows})
    lines = ["# What a residual can gain: a fixed veer at every N", "", header["markdown"], "",
             f"{episodes} held-out episodes per cell (reset seeds from {HELDOUT_SEED}), the same "
             "for every rule. Each object adds a residual of size c (units of the residual scale "
             "times the bound) turned 90 degrees left of the way to its target while farther "
             "than the given distance from it; the expert's law in every RK4 stage. Cells: "
             "success / trap / violation in %, success with its 95 % bootstrap CI. Trap: an "
             "object slower than 0.05 for 3 time units outside its target.", "",
             "| rule | " + " | ".join(f"N = {n}" for n in objects) + " |",
             "|---|" + "---|" * len(objects)]
    for rule in RULES:
        cells = {r["num_objects"]: r for r in rows if tuple(r["rule"]) == rule}
        lines.append(f"| {_name(*rule)} | " + " | ".join(
            f"{_fmt(cells[n], 'success_rate')} / {100 * cells[n]['trap_rate']:.1f} / "
            f"{100 * cells[n]['violation_rate']:.1f}" for n in objects) + " |")
    return "\n".join(lines + [""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--objects", default="2,3,4,5,6,7,8")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    objects = [int(n) for n in args.objects.split(",")]
    header = provenance("python benchmarks/veer_headroom.py " + " ".join(sys.argv[1:]))
    one_numba_thread()
    rows = []
    for rule in tqdm(RULES, desc="rules", unit="rule"):
        for n in objects:
            rows.append({"rule": list(rule), "num_objects": n, **cell(n, *rule, args.episodes)})
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.out / "veer_headroom"
    atomic_write(stem.with_suffix(".json"), json.dumps(
        {"provenance": header, "episodes": args.episodes, "heldout_seed": HELDOUT_SEED,
         "rules": [list(r) for r in RULES], "rows": rows}, indent=1))
    atomic_write(stem.with_suffix(".md"), markdown(rows, header, args.episodes))
    print(f"wrote {stem}.json, .md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
