"""How much training the committed results cost: wall time from the runs' TensorBoard logs.

Every training process writes one TensorBoard event file (a resumed run writes a new one), so a
file's span (its last event's wall time minus its first) is one segment of training, EvalCallback
evaluations included; the gaps between a run's segments do not count. A file copied into a second
folder (a probe run reused in the benchmark's layout) counts once. The held-out evaluations, BC and
DAgger (no TensorBoard log) come on top. It is wall time on shared cores, not CPU time.

    python benchmarks/training_compute.py DIR [DIR ...]

with the directories ``findpath benchmark --runs-dir`` and ``findpath train --out`` wrote (not part
of the repository). Writes ``results/training_compute.md`` (one row per folder given).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402
from tqdm import tqdm  # noqa: E402

from findpath_env.records import atomic_write, provenance  # noqa: E402


def segment(event_file: Path) -> tuple[float, float] | None:
    """``(first, last)`` wall time of the scalars in one event file, None if it has none."""
    events = EventAccumulator(str(event_file), size_guidance={"scalars": 0})
    events.Reload()
    times = [e.wall_time for tag in events.Tags()["scalars"] for e in events.Scalars(tag)]
    return (min(times), max(times)) if times else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+", help="run folders (searched recursively for tb/)")
    ap.add_argument("--out", type=Path, default=Path("results"))
    args = ap.parse_args()
    seen: set[tuple[float, float]] = set()
    rows = []
    for folder in args.folders:
        if not folder.is_dir():
            ap.error(f"folders: {str(folder)!r} is not a directory")
        files = sorted(folder.glob("**/tb/*/events.out.tfevents.*"))
        hours, counted = 0.0, 0
        for f in tqdm(files, desc=str(folder), unit="file"):
            span = segment(f)
            if span is None or span in seen:
                continue
            seen.add(span)
            hours += (span[1] - span[0]) / 3600
            counted += 1
        rows.append((folder.as_posix(), counted, hours))
    prov = provenance(" ".join(["python", "benchmarks/training_compute.py", *sys.argv[1:]]))
    lines = ["# Training wall time of the runs", "",
             "Per TensorBoard event file (one training process), last minus first event; a file "
             "copied into two folders counts once (see the script's docstring).", "",
             "| runs | event files | wall time (h) |", "|---|---|---|"]
    lines += [f"| `{name}` | {n} | {h:.2f} |" for name, n, h in rows]
    lines += [f"| total | {sum(r[1] for r in rows)} | {sum(r[2] for r in rows):.2f} |", "",
              prov["markdown"]]
    atomic_write(args.out / "training_compute.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
