"""The benchmark's learning curves: each policy's EvalCallback success rate (its reward if no
success is recorded) against env steps, mean over seeds with a bootstrap CI, one figure per env
and tier.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from agents.metrics import bootstrap_ci
from agents.sweeps.benchmark.runs import suffix
from findpath_env.records import atomic_write_bytes
from findpath_env.render import figure_png


def learning_curve(run_dirs: list[Path]) -> dict[str, list] | None:
    """EvalCallback success rate (reward if no success recorded) over seeds: mean and CI."""
    curves = []
    for d in run_dirs:
        log = d / "evaluations.npz"
        if not log.exists():
            continue
        with np.load(log) as data:
            key = "successes" if "successes" in data and data["successes"].size else "results"
            curves.append((data["timesteps"], data[key].mean(axis=1), key))
    if not curves:
        return None
    n = min(len(c[0]) for c in curves)
    steps = curves[0][0][:n]
    values = np.stack([c[1][:n] for c in curves])
    rng = np.random.default_rng(0)
    ci = [bootstrap_ci(values[:, j], rng) for j in range(n)] if len(curves) > 1 else \
        [(v, v) for v in values[0]]
    return {"timesteps": steps.tolist(), "mean": values.mean(axis=0).tolist(),
            "lo": [c[0] for c in ci], "hi": [c[1] for c in ci], "quantity": curves[0][2]}


def plot_curves(curves: dict, out: Path, envs: list[str], tiers: list[str], header: dict
                ) -> list[str]:
    """One figure per env and tier: each policy's EvalCallback curve with its CI band."""
    matplotlib.use("Agg")
    names = []
    for env in envs:
        for tier in tiers:
            if not any(c is not None and (e, t) == (env, tier) for (_, e, t), c in curves.items()):
                continue  # no policy with an EvalCallback (BC, DAgger): no figure
            fig, ax = plt.subplots(figsize=(7, 4.2))
            quantity = "success rate"
            for (policy, e, t), c in curves.items():
                if (e, t) != (env, tier) or c is None:
                    continue
                quantity = "success rate" if c["quantity"] == "successes" else "mean return"
                line, = ax.plot(c["timesteps"], c["mean"], label=policy)
                ax.fill_between(c["timesteps"], c["lo"], c["hi"], alpha=0.2, color=line.get_color())
            ax.set_xlabel("env steps")
            ax.set_ylabel(f"EvalCallback {quantity}")
            ax.set_title(f"{env} ({tier})", fontsize=10)
            ax.legend(fontsize=8)
            name = f"learning_curves_{suffix(env, tier)}.png"
            atomic_write_bytes(out / name, figure_png(fig, header, dpi=110))
            names.append(name)
    return names
