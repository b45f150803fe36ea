"""How much room a residual has on the arm hard tier: open-loop pushes against the expert's traps.

On ``FindPath2Arm-v0``'s ``random-hard`` tier the expert is trapped in about half the episodes
(both grippers stopped at an equilibrium of its flow). Residual PPO did not beat it
(``results/residual_explore/``). This asks whether the simplest residuals could: in the
expert-in-the-loop mode (``findpath train --residual``), each episode runs with the same constant
residual ``a`` (normalised, in ``[-1, 1]^4``) for the first ``--push`` seconds and zero afterwards,
for each of the 16 sign patterns of ``a`` at magnitudes 0.5 and 1 (32 pushes), at residual scale
``s`` (applied control ``clip(expert + s * bound * a)``). The same ``--episodes`` reset seeds for
every push. Per (scale, push duration): the expert's success, the best single push's, and the
success of an *oracle* that picks, per episode, any push that succeeds (an upper bound on what
these open-loop pushes can give a policy that does not know the future).

    python benchmarks/residual_escape.py --episodes 200
    python benchmarks/residual_escape.py --episodes 200 --residual-space acceleration --scales 3 10
    python benchmarks/residual_escape.py --episodes 200 --gate stalled

``--gate stalled`` asks the same of a residual that waits until the expert is stuck (the env's
``residual_gate="stalled"``): each push is held for ``push`` seconds from the decision the gate
opens (in the episodes where it opens; the others are the expert's), so the oracle is what a
gated residual of these shapes could rescue once the trap has happened.

Writes ``results/residual_escape.json`` / ``.md`` (``residual_escape_acceleration.*`` for
``--residual-space acceleration``: the residual added to the accelerations the law demands, in
units of acceleration, instead of to its control; the env's ``residual_space``), and
``residual_escape_stalled.*`` for ``--gate stalled``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from agents.envs import make_vector, one_numba_thread, residual_env_kwargs  # noqa: E402
from agents.metrics import bootstrap_ci  # noqa: E402
from findpath_env.envs.task import RESIDUAL_GATES, RESIDUAL_SPACES  # noqa: E402
from findpath_env.records import atomic_write, provenance  # noqa: E402

ENV, TIER = "FindPath2Arm-v0", "random-hard"
#: the pushes: every sign pattern of the four actions, at two magnitudes
PUSHES = [m * np.array(signs, dtype=np.float32)
          for m in (0.5, 1.0) for signs in itertools.product((-1.0, 1.0), repeat=4)]


def outcomes(venv, push: np.ndarray, seconds: float, seed: int, gated: bool = False
             ) -> tuple[np.ndarray, np.ndarray]:
    """``(episodes,)`` bools: each sub-env's first episode ended in success / in a violation,
    with ``push`` held for its first ``seconds`` (the env's ``time`` info; ``gated``: from the
    decision its residual gate opened) and the zero residual afterwards."""
    n = venv.num_envs
    _, info = venv.reset(seed=seed)
    done, won, bad = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    start = np.full(n, np.inf) if gated else np.zeros(n)  # when the push may begin
    while not done.all():
        if gated:  # the gate has just opened: the push starts now (it was gated out before)
            start = np.where(np.isinf(start) & np.asarray(info["residual_active"]),
                             np.asarray(info["time"]), start)
        early = ~(np.asarray(info["time"]) >= start + seconds)  # inf + s: not yet begun
        action = np.where(early[:, None], push[None, :], 0.0).astype(np.float32)
        _, _, term, trunc, info = venv.step(action)
        ended = (np.asarray(term) | np.asarray(trunc)) & ~done  # later episodes are not counted
        won |= ended & np.asarray(info["is_success"], dtype=bool)
        bad |= ended & (np.asarray(info["violation"]) != "")
        done |= ended
    return won, bad


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--scales", type=float, nargs="+", default=[0.3, 1.0])
    ap.add_argument("--push", type=float, nargs="+", default=[3.0, 8.0], help="push durations (s)")
    ap.add_argument("--seed", type=int, default=7_000_000)
    ap.add_argument("--residual-space", choices=RESIDUAL_SPACES, default="control",
                    help="where the residual enters the expert's law (the env's residual_space)")
    ap.add_argument("--gate", choices=RESIDUAL_GATES, default="always",
                    help="when the residual acts (the env's residual_gate)")
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    gated = args.gate != "always"
    stem = "residual_escape" + ("" if args.residual_space == "control" else "_" + args.residual_space)
    stem += f"_{args.gate}" if gated else ""
    one_numba_thread()
    rng = np.random.default_rng(0)
    rows = []
    for scale in args.scales:
        venv = make_vector(ENV, args.episodes, scenario=TIER, residual_space=args.residual_space,
                           residual_gate=args.gate, **residual_env_kwargs(scale))
        expert, _ = outcomes(venv, np.zeros(4, dtype=np.float32), 0.0, args.seed)
        for seconds in args.push:
            won, bad = (np.stack(x) for x in zip(*[
                outcomes(venv, p, seconds, args.seed, gated)
                for p in tqdm(PUSHES, desc=f"scale {scale}, push {seconds} s")]))
            best = int(np.argmax(won.mean(axis=1)))
            oracle = expert | won.any(axis=0)
            rows.append({"scale": scale, "push_s": seconds,
                         "expert": float(expert.mean()), "expert_ci": bootstrap_ci(expert, rng),
                         "best_push": PUSHES[best].tolist(), "best_push_success": float(won[best].mean()),
                         "best_push_ci": bootstrap_ci(won[best], rng),
                         "oracle": float(oracle.mean()), "oracle_ci": bootstrap_ci(oracle, rng),
                         "failures_rescued": float(won.any(axis=0)[~expert].mean()),
                         "best_push_violations": float(bad[best].mean()),
                         "mean_push_violations": float(bad.mean())})
        venv.close()
    prov = provenance(" ".join(["python", "benchmarks/residual_escape.py", *sys.argv[1:]]))
    atomic_write(args.out / f"{stem}.json", json.dumps(
        {"provenance": prov, "env": ENV, "tier": TIER, "episodes": args.episodes, "seed": args.seed,
         "residual_space": args.residual_space, "residual_gate": args.gate, "rows": rows},
        indent=1))
    pct = lambda v, ci: f"{100 * v:.1f} % [{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"  # noqa: E731
    lines = ["# Open-loop residual pushes against the expert's traps (arm hard tier)", "",
             f"{args.episodes} episodes of `{ENV}` `scenario={TIER}` (reset seeds {args.seed}..), "
             f"expert in the loop, `residual_space={args.residual_space}` (the residual "
             + ("added to the law's control, `scale * B * a`" if args.residual_space == "control"
                else "added to the accelerations the law demands, `scale * a`") +
             "), each of 32 constant residuals (16 sign patterns x magnitudes 0.5, 1) held for the "
             + ("first `push` seconds" if not gated else "`push` seconds from the decision the "
                "residual gate opens (`residual_gate=stalled`: after the expert has stalled, in "
                "the episodes where it does)") + ", then zero. Oracle: an episode counts if the expert or any push "
             "succeeds in it. Violations: the episode ended by one (any antitarget or limit). 95 % "
             "bootstrap CIs over episodes.", "",
             "| residual scale | push (s) | expert | best single push | its violations | oracle over "
             "the 32 pushes | expert's failures rescued | violations, mean over pushes |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scale']} | {r['push_s']} | {pct(r['expert'], r['expert_ci'])} | "
                     f"{pct(r['best_push_success'], r['best_push_ci'])} | "
                     f"{100 * r['best_push_violations']:.1f} % | {pct(r['oracle'], r['oracle_ci'])} | "
                     f"{100 * r['failures_rescued']:.1f} % | {100 * r['mean_push_violations']:.1f} % |")
    lines += ["", prov["markdown"]]
    atomic_write(args.out / f"{stem}.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
