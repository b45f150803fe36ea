"""Where a stall-gated residual may act: how often the gate of ``residual_gate="stalled"`` opens
under the expert alone (a zero residual), per env and tier, and in how many of those episodes the
expert still succeeds (where a gated residual could change an expert success).

    python benchmarks/gate_openings.py --episodes 1000

Writes ``results/gate_openings.json`` and ``.md``. Every row runs the native vector env with the
expert in the loop, one episode per sub-env from reset seed ``--seed``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import findpath_env  # noqa: E402,F401  (registers the ids)
from agents.envs import one_numba_thread  # noqa: E402
from findpath_env.random_scenarios import MixtureScenario, load_random_scenario, tiers  # noqa: E402
from findpath_env.records import atomic_write, provenance  # noqa: E402

ENVS = {"FindPath2Point-v0": "point", "FindPath2Arm-v0": "arm"}


def openings(env_id: str, tier: str, episodes: int, seed: int) -> dict:
    """The shares of episodes whose gate opened, that the expert completed, and both."""
    venv = gym.make_vec(env_id, num_envs=episodes, scenario=tier, expert_in_the_loop=True,
                        residual_gate="stalled")
    _, info = venv.reset(seed=seed)
    zero = np.zeros(venv.action_space.shape, dtype=np.float32)
    done, opened, won = (np.zeros(episodes, dtype=bool) for _ in range(3))
    while not done.all():
        _, _, term, trunc, info = venv.step(zero)
        ended = (term | trunc) & ~done  # later episodes (autoreset) are not counted
        opened |= ended & info["residual_active"]
        won |= ended & info["is_success"]
        done |= ended
    venv.close()
    return {"env": env_id, "tier": tier, "opened": float(opened.mean()),
            "expert_success": float(won.mean()), "opened_and_success": float((opened & won).mean())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=4_000_000)
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    one_numba_thread()
    # a mixture of tiers is no tier of its own: its rows are its components'
    runs = [(env, tier) for env, system in ENVS.items() for tier in tiers(system)
            if not isinstance(load_random_scenario(system, tier), MixtureScenario)]
    rows = [openings(env, tier, args.episodes, args.seed) for env, tier in tqdm(runs, desc="tiers")]
    prov = provenance(" ".join(["python", "benchmarks/gate_openings.py", *sys.argv[1:]]))
    atomic_write(args.out / "gate_openings.json", json.dumps(
        {"provenance": prov, "episodes": args.episodes, "seed": args.seed, "rows": rows}, indent=1))
    lines = ["# Where a stall-gated residual may act", "",
             f"{args.episodes} episodes per row (reset seeds {args.seed}..), the expert in the loop "
             "with a zero residual and `residual_gate=\"stalled\"`: the share of episodes whose gate "
             "opened (some object, away from its target, slower than the system's trap speed for "
             "its trap duration), the expert's success, and the episodes with both (where a gated "
             "residual acts in an episode the expert completes).", "",
             "| env | tier | gate opened | expert success | opened, expert succeeded |",
             "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['env']} | {r['tier']} | {100 * r['opened']:.1f} % | "
                     f"{100 * r['expert_success']:.1f} % | {100 * r['opened_and_success']:.1f} % |")
    lines += ["", prov["markdown"]]
    atomic_write(args.out / "gate_openings.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
