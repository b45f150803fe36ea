"""Speed of the core: one batched closed-loop RK4 expert step (control recomputed in every stage)
at N = 1, 1e3, 1e5 states, numba kernels against the pure-NumPy reference on the same source,
plus the four paper simulations and numba's start-up (cold compile and warm cache load).

    OMP_NUM_THREADS=1 python benchmarks/bench_core.py [--out results]

Writes ``results/bench_core.json`` and ``results/bench_core.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from findpath_env.integrate import get_stepper, rk4_step_numpy
from findpath_env.records import atomic_write, provenance
from findpath_env.scenario import PAPER_EXAMPLES, load_scenario
from findpath_env.systems import get_system

SIZES = (1, 1_000, 100_000)
TARGET = {"point": 7e6, "arm": 2e6}  # trajectory-steps/s at N = 1e5: the targets


def _states(scenario, n: int, rng) -> np.ndarray:
    """``n`` admissible states scattered along the example's closed-loop trajectory."""
    traj, _ = get_stepper(scenario.system).simulate(
        scenario.initial_state, scenario.params, scenario.dt, scenario.n_steps)
    return traj[rng.integers(0, len(traj), size=n)]


def _rate(fn, n: int, min_time: float = 1.0) -> float:
    """Best of 5 repeats of ``fn``, in state-steps per second."""
    fn()
    reps = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        dt = time.perf_counter() - t0
        if dt > min_time / 5:
            break
        reps *= 2
    best = dt / reps
    for _ in range(4):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t0) / reps)
    return n / best


def _startup(system: str) -> dict[str, float]:
    """Seconds to import, compile (empty cache) and run a first closed-loop step, then the same
    with the cache warm, each in a fresh interpreter."""
    code = (
        "import time; t=time.perf_counter(); import numpy as np;"
        "from findpath_env.integrate import get_stepper; from findpath_env.scenario import load_scenario;"
        f"sc=load_scenario({'example1' if system == 'point' else 'example3'!r}); st=get_stepper(sc.system);"
        "st.step(np.array([sc.initial_state]), sc.params, h=sc.dt); print(time.perf_counter()-t)"
    )
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("cold_s", "warm_s"):
            res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            out[label] = float(res.stdout.strip().splitlines()[-1])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    rows = []
    for name in ("example1", "example3"):
        scenario = load_scenario(name)
        system = get_system(scenario.system)
        stepper = get_stepper(system)
        for n in SIZES:
            states = _states(scenario, n, rng)
            numba_rate = _rate(lambda: stepper.step(states, scenario.params, h=scenario.dt), n)
            numpy_rate = _rate(lambda: rk4_step_numpy(system, states, scenario.params, h=scenario.dt), n)
            rows.append({"system": system.name, "scenario": name, "N": n,
                         "numba_steps_per_s": numba_rate, "numpy_steps_per_s": numpy_rate})
            print(f"{system.name:6s} N={n:>7d}  numba {numba_rate:10.3g}/s  numpy {numpy_rate:10.3g}/s")
    t0 = time.perf_counter()
    for name in PAPER_EXAMPLES:
        sc = load_scenario(name)
        get_stepper(sc.system).simulate(sc.initial_state, sc.params, sc.dt, sc.n_steps)
    paper_s = time.perf_counter() - t0
    startup = {s: _startup(s) for s in ("point", "arm")}
    result = {"provenance": provenance("python benchmarks/bench_core.py"), "closed_loop_step": rows,
              "paper_simulations_s": paper_s, "numba_startup_s": startup, "targets_at_1e5": TARGET}
    out = Path(args.out)
    atomic_write(out / "bench_core.json", json.dumps(result, indent=2))
    lines = [
        "# Core speed: batched closed-loop expert RK4 step", "",
        result["provenance"]["markdown"], "",
        "One RK4 step with the Liapunov control recomputed in each of its four stages, per state. "
        "`numba` is `Stepper.step` (compiled, `prange` over the batch); `numpy` is "
        "`rk4_step_numpy`, the same source run on NumPy arrays (the straightforward implementation).",
        "", "| system | N | numba (steps/s) | NumPy (steps/s) | speed-up | target at N = 1e5 |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        target = f"{TARGET[r['system']]:.0e}" if r["N"] == SIZES[-1] else ""
        lines.append(f"| {r['system']} | {r['N']:,} | {r['numba_steps_per_s']:.3g} | "
                     f"{r['numpy_steps_per_s']:.3g} | {r['numba_steps_per_s'] / r['numpy_steps_per_s']:.1f}x | {target} |")
    lines += ["", f"All four paper simulations (closed loop, {sum(load_scenario(n).n_steps for n in PAPER_EXAMPLES)} "
              f"RK4 steps, kernels already compiled): **{paper_s:.3f} s**.", "",
              "numba start-up, each in a fresh interpreter (import, compile or load, first step):", "",
              "| system | empty cache (compile) | warm on-disk cache |", "|---|---:|---:|"]
    for s, v in startup.items():
        lines.append(f"| {s} | {v['cold_s']:.2f} s | {v['warm_s']:.2f} s |")
    atomic_write(out / "bench_core.md", "\n".join(lines) + "\n")
    print(f"wrote {out / 'bench_core.md'}")


if __name__ == "__main__":
    main()
