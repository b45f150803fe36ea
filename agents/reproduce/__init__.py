"""``findpath reproduce``: the paper's four examples with the closed-loop RK4 (the control
recomputed in every RK4 stage), checked against the paper and against the findings in
docs/findings.md.

Writes to ``--out`` (default ``results/paper/``), each file atomically:

* ``reproduction.json`` — per example ``arrival_time``, ``paper_arrival_time``,
  ``final_distance``, ``min_margin`` (per antitarget), ``max_dLdt``, ``steps_L_increased`` and
  more (real-geometry clearances, zero-order-hold arrivals); the findings (docs/findings.md) under
  ``findings``;
* ``reproduction.md`` — the paper's numbers beside ours and each finding confirmed or refuted;
* PNG figures in the paper's spirit (Figs 3, 4, 5, 6, 10, 11) and ``README_SNIPPET.md``.

One module per job: :mod:`~agents.reproduce.simulate` (the closed loop, its zero-order-hold
twin, the real-geometry clearances), :mod:`~agents.reproduce.findings` (the summaries and the
findings' verdicts), :mod:`~agents.reproduce.figures` and :mod:`~agents.reproduce.report` (the
markdown and the README snippet); this module is the command.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from tqdm import tqdm

from agents.reproduce.figures import FIGURES, write_figures
from agents.reproduce.findings import analyse
from agents.reproduce.report import markdown, readme_snippet
from agents.reproduce.simulate import simulate_all, warm_up
from agents.user_input import output_dir
from findpath_env import records
from findpath_env.scenario import PAPER_EXAMPLES

DEFAULT_OUT = "results/paper/"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help=f"output directory (default {DEFAULT_OUT})")
    parser.add_argument("--no-progress", action="store_true", help="do not show a progress bar")


def provenance(out: Path) -> dict[str, str]:
    """Command, commit (``+uncommitted`` when code or configs differ from it), machine, date."""
    return records.provenance(f"findpath reproduce --out {out}")


def _progress_bar(total: int, enabled: bool):
    """A tqdm bar (or a no-op) and its update function ``step(description)``."""
    bar = tqdm(total=total, disable=not enabled, desc="reproduce", unit="step", leave=False)

    def step(description: str) -> None:
        bar.set_postfix_str(description)
        bar.update(1)

    return bar, step


def run(args: argparse.Namespace) -> int:
    out = output_dir(args.out)
    prov = provenance(out)
    bar, step = _progress_bar(len(PAPER_EXAMPLES) * 2 + 5 + len(FIGURES),
                              not getattr(args, "no_progress", False))
    try:
        jit = warm_up()
        step("numba kernels loaded")
        runs, wall = simulate_all(step)
        start = time.perf_counter()
        rep = analyse(runs, step)
        timing = {"simulations_s": round(wall, 4), "jit_load_s": round(jit, 4),
                  "analysis_s": round(time.perf_counter() - start, 4)}
        data = {**prov, "timing": timing, **rep.data}
        rep.data.update(data)
        start = time.perf_counter()
        write_figures(rep, out, prov, step)
        timing["figures_s"] = round(time.perf_counter() - start, 4)
        records.atomic_write(out / "reproduction.json", json.dumps(data, indent=2) + "\n")
        records.atomic_write(out / "reproduction.md", markdown(data))
        records.atomic_write(out / "README_SNIPPET.md", readme_snippet(data, out))
        step("reports")
    finally:
        bar.close()
    print(f"findpath reproduce: four simulations in {wall:.3f} s; wrote {out}/reproduction.json, "
          f"reproduction.md, README_SNIPPET.md and {len(FIGURES)} figures")
    return 0
