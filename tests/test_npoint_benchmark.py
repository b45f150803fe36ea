"""benchmarks/expert_npoint.py at smoke size: its three files, with provenance, in the out dir."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "expert_npoint.py"


def test_expert_npoint_writes_table_json_and_plot(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, str(SCRIPT), "--episodes", "6", "--chunk", "4",
                           "--num-objects", "2", "3", "--out", str(tmp_path)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "expert_npoint.json").read_text())
    assert [r["num_objects"] for r in data["rows"]] == [2, 3]
    for r in data["rows"]:
        assert r["episodes"] == 6
        rates = [r[f"{k}_rate"] for k in ("success", "violation", "trap", "timeout")]
        assert abs(sum(rates) - 1.0) < 1e-12
        assert r["home_when_trapped"] is None or 0 <= r["home_when_trapped"] < r["num_objects"]
    assert "expert_npoint.py --episodes 6" in data["provenance"]["command"]
    md = (tmp_path / "expert_npoint.md").read_text()
    assert "| 3 | 12.0 |" in md and "Command: `python benchmarks/expert_npoint.py" in md
    assert (tmp_path / "expert_npoint.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "expert_npoint.json", "expert_npoint.md", "expert_npoint.png"]  # no temporary files left


def test_expert_npoint_rejects_a_bad_num_objects(tmp_path):
    done = subprocess.run([sys.executable, str(SCRIPT), "--episodes", "2", "--num-objects", "9",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert "num_objects must be an integer in 2..8, got 9" in done.stderr
    assert not list(tmp_path.iterdir())
