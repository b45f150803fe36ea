"""``findpath expert-map``: where, over a grid of initial positions, the expert succeeds,
collides or gets trapped — the paper's open problem (no guarantee of reaching the target from
everywhere) made visible.

    findpath expert-map --env FindPath2Arm-v0 --scenario example3 --grid 72 25
    findpath expert-map --env FindPath2Point-v0 --scenario example1 --grid 61 41

The scenario fixes targets, parameters and the rest of the initial state; the grid varies object
1's initial position (points: ``x1, x3`` over ``--x-range``/``--y-range``) or robot 1's joint
position (arms: angle ``x1`` in ``[0, 2 pi)``, extension ``x3`` inside the joint limits). Every
admissible cell (outside all Liapunov antitargets and clear on real geometry) is one episode of
the expert in closed loop (expert-in-the-loop mode, zero residual), all in one vector env; the
outcome is classified by :mod:`agents.metrics` (success, violation, trap, timeout). Writes
``expert_map_<env>_<scenario>.png`` and ``.json`` (outcome grid, rates, provenance).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

from agents.user_input import UserError, at_least, output_dir
from agents.metrics import OUTCOMES
from findpath_env.systems import spec

#: cell value of a grid point that is not an admissible initial state
INADMISSIBLE = -1
COLOURS = {"inadmissible": "#ffffff", "success": "#4caf50", "violation": "#d62728",
           "trap": "#ff9800", "timeout": "#7f7f7f"}


def grid_states(system: str, base_state: np.ndarray, nx: int, ny: int,
                x_range: tuple[float, float], y_range: tuple[float, float]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axes ``(nx,)``, ``(ny,)`` and states ``(ny, nx, 8)``: ``base_state`` with object 1's
    position (points: x1, x3) or robot 1's joints (arms: x1 angle, x3 extension) on the grid
    (an angle, the spec's ``map_periodic_x``, without its endpoint)."""
    xs = np.linspace(*x_range, nx, endpoint=not spec(system).map_periodic_x)
    ys = np.linspace(*y_range, ny)
    states = np.broadcast_to(np.asarray(base_state, dtype=np.float64), (ny, nx, 8)).copy()
    states[..., 0] = xs[None, :]
    states[..., 2] = ys[:, None]
    return xs, ys, states


def admissible(scenario, states: np.ndarray) -> np.ndarray:
    """Boolean ``(...)`` of ``states`` ``(..., 8)``: :func:`findpath_env.scenario.admissible`
    under ``scenario``'s parameters and safety radius."""
    from findpath_env.scenario import admissible as admissible_states

    return admissible_states(scenario.system, states, scenario.params, scenario.safety_radius)


def expert_map(env_id: str, scenario_name: str, nx: int, ny: int,
               x_range: tuple[float, float] | None, y_range: tuple[float, float] | None,
               progress: bool = False) -> dict:
    """Outcome grid of the closed-loop expert; see the module docstring."""
    from agents.evaluate import run_episodes
    from agents.progress import episode_progress
    from agents.envs import residual_env_kwargs
    from agents.envs import make_vector, one_numba_thread
    from findpath_env.scenario import load_scenario

    scenario = load_scenario(scenario_name)
    system = scenario.system
    system_spec = spec(system)
    expected = system_spec.env_id
    if env_id != expected:
        raise UserError(f"scenario {scenario_name!r} is a {system} scenario: use --env {expected}")
    default_x, default_y = system_spec.map_ranges(scenario.parameters)
    x_range, y_range = x_range or default_x, y_range or default_y
    xs, ys, states = grid_states(system, np.array(scenario.initial_state), nx, ny, x_range, y_range)
    ok = admissible(scenario, states)
    start = states[ok]
    if len(start) == 0:
        raise UserError("no admissible initial state on the grid; widen --x-range/--y-range")
    one_numba_thread()
    venv = make_vector(env_id, len(start), scenario=scenario_name, **residual_env_kwargs(1.0))
    try:
        with episode_progress(len(start), f"expert-map {Path(scenario_name).stem}",
                              progress) as advance:
            table = run_episodes(venv, lambda o: np.zeros((o.shape[0], 4), dtype=np.float32),
                                 len(start), seed=0, initial_states=start, advance=advance)
    finally:
        venv.close()
    outcome = np.empty(len(start), dtype=np.int64)
    outcome[table.row] = table.outcome
    grid = np.full(ok.shape, INADMISSIBLE, dtype=np.int64)
    grid[ok] = outcome
    time = np.full(ok.shape, np.nan)
    time[ok] = np.where(outcome == 0, _by_row(table.time, table.row, len(start)), np.nan)
    rates = {name: float(np.mean(outcome == k)) for k, name in enumerate(OUTCOMES)}
    return {"env": env_id, "scenario": scenario_name, "system": system,
            "axes": {"x": xs.tolist(), "y": ys.tolist(),
                     "labels": list(system_spec.position_labels)},
            "outcomes": list(OUTCOMES), "inadmissible": INADMISSIBLE, "grid": grid.tolist(),
            "time_to_target": np.where(np.isnan(time), None, time).tolist(),
            "admissible_cells": int(ok.sum()), "rates": rates}


def _by_row(values: np.ndarray, rows: np.ndarray, n: int) -> np.ndarray:
    out = np.empty(n)
    out[rows] = values
    return out


def plot(result: dict, header: dict) -> bytes:
    """The map as PNG bytes: one colour per outcome, the paper's initial position marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from findpath_env.render import figure_png
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from findpath_env.scenario import load_scenario

    names = ["inadmissible"] + result["outcomes"]
    cmap = ListedColormap([COLOURS[n] for n in names])
    grid = np.asarray(result["grid"]) + 1  # -1..3 -> 0..4
    xs, ys = np.asarray(result["axes"]["x"]), np.asarray(result["axes"]["y"])
    fig, ax = plt.subplots(figsize=(9, 5))
    ax.pcolormesh(xs, ys, grid, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5, shading="nearest")
    s0 = load_scenario(result["scenario"]).initial_state
    ax.plot(s0[0], s0[2], marker="*", color="k", markersize=12, linestyle="none")
    ax.set_xlabel(result["axes"]["labels"][0])
    ax.set_ylabel(result["axes"]["labels"][1])
    r = result["rates"]
    ax.set_title(f"expert (closed loop) on {result['scenario']}, varying object/robot 1's start: "
                 f"success {r['success']:.1%}, violation {r['violation']:.1%}, trap {r['trap']:.1%}, "
                 f"timeout {r['timeout']:.1%} of {result['admissible_cells']} cells", fontsize=8)
    ax.legend(handles=[Patch(facecolor=COLOURS[n], edgecolor="0.6", label=n) for n in names] +
              [plt.Line2D([], [], marker="*", color="k", linestyle="none", label="paper's start")],
              fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return figure_png(fig, header)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default="FindPath2Arm-v0")
    parser.add_argument("--scenario", default=None, help="default example3 (arm) / example1 (point)")
    parser.add_argument("--grid", type=int, nargs=2, default=(72, 25), metavar=("NX", "NY"))
    parser.add_argument("--x-range", type=float, nargs=2, default=None)
    parser.add_argument("--y-range", type=float, nargs=2, default=None)
    parser.add_argument("--out", default="results")
    parser.add_argument("--no-progress-bar", action="store_true")


def run(args: argparse.Namespace) -> int:
    from agents.envs import check_env_id
    from findpath_env.records import atomic_write, atomic_write_bytes, provenance

    check_env_id(args.env)
    scenario = args.scenario or ("example1" if "Point" in args.env else "example3")
    nx, ny = args.grid
    if nx < 2 or ny < 2:
        raise UserError(f"--grid needs at least 2 x 2 cells, got {nx} x {ny}")
    for flag, bounds in (("--x-range", args.x_range), ("--y-range", args.y_range)):
        if bounds is not None:
            for value in bounds:
                at_least(value, -float("inf"), flag)
            if not bounds[0] < bounds[1]:
                raise UserError(f"{flag} must be LOW HIGH with LOW < HIGH, got {bounds[0]} {bounds[1]}")
    out = output_dir(args.out, create=False)  # written only once the map is done
    result = expert_map(args.env, scenario, nx, ny, args.x_range, args.y_range,
                        progress=not args.no_progress_bar)
    header = provenance("findpath expert-map " + " ".join(shlex.quote(a) for a in sys.argv[2:]))
    stem = f"expert_map_{args.env}_{Path(scenario).stem}"
    atomic_write_bytes(out / f"{stem}.png", plot(result, header))
    atomic_write(out / f"{stem}.json", json.dumps({"provenance": header, **result}))
    r = result["rates"]
    print(f"expert map {args.env} {scenario}: {result['admissible_cells']} cells, "
          + ", ".join(f"{k} {v:.1%}" for k, v in r.items()) + f" -> {out / stem}.png")
    return 0
