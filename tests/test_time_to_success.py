"""benchmarks/time_to_success.py at smoke size: reports with provenance, runs in the benchmark's
layout with the settings they name, finished runs kept on a rerun, PAUSE honoured."""

import importlib.util
import json
from pathlib import Path

import pytest
import yaml

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "time_to_success.py"
spec = importlib.util.spec_from_file_location("time_to_success", SCRIPT)
tts = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tts)


def test_crossing_is_the_first_evaluation_at_the_threshold():
    curve = [{"timesteps": t, "success_rate": s} for t, s in
             [(10, 0.0), (20, 0.94), (30, 0.95), (40, 0.5), (50, 1.0)]]
    assert tts.crossing(curve, 0.95)["timesteps"] == 30
    assert tts.crossing(curve, 0.90)["timesteps"] == 20
    assert tts.crossing(curve[:2], 0.95) is None


def test_median_counts_a_seed_that_never_got_there_as_slowest():
    assert tts._median([10.0, None, 30.0]) == 30.0
    assert tts._median([10.0, None, None]) is None
    assert tts._median([40.0, 10.0, 20.0]) == 20.0


def test_per_algo_values():
    keys = ["ppo", "sac", "FindPath2Arm-v0"]
    values = tts.per_algo("100,sac=5,FindPath2Arm-v0=7", keys, "--eval-freq")
    assert tts._pick(values, "ppo", "FindPath2Point-v0") == 100
    assert tts._pick(values, "ppo", "FindPath2Arm-v0") == 7      # the env's over the default
    assert tts._pick(values, "sac", "FindPath2Arm-v0") == 5      # the policy's over the env's
    assert tts._pick(tts.per_algo("", keys, "--timesteps"), "ppo", "FindPath2Arm-v0") is None


def smoke_args(runs: Path, out: Path, seeds: int, timesteps: int) -> list[str]:
    """Smoke-size PPO runs on the points: an evaluation and a checkpoint every 128 steps."""
    return ["--algos", "ppo", "--envs", "FindPath2Point-v0", "--seeds", str(seeds),
            "--timesteps", str(timesteps), "--eval-freq", "128", "--callback-episodes", "2",
            "--eval-episodes", "2", "--save-freq", "128", "--runs-dir", str(runs), "--out",
            str(out), "--no-progress-bar", "--hyperparams", "ppo.n_envs=2", "ppo.n_steps=64",
            "ppo.batch_size=64", "ppo.n_epochs=1"]


def test_smoke_run_reports_and_resumes(tmp_path, monkeypatch):
    monkeypatch.setattr("sys.argv", ["time_to_success.py"])
    runs, out = tmp_path / "runs", tmp_path / "out" / "tts"
    args = smoke_args(runs, out, seeds=2, timesteps=256)
    (runs).mkdir()
    (runs / tts.PAUSE_NAME).write_text("")
    assert tts.main(args) == 0
    assert not out.with_suffix(".json").exists()  # paused before the first run
    (runs / tts.PAUSE_NAME).unlink()
    assert tts.main(args) == 0
    report = json.loads(out.with_suffix(".json").read_text())
    assert report["provenance"]["machine"] and report["settings"]["runs_done"] == 2
    (row,) = report["rows"]
    assert row["seeds"] == [0, 1] and row["budget"] == 256 and row["n_envs"] == 2
    assert row["updates_per_transition"] == 1 / 64  # 1 epoch x 2 minibatches of 64 per 128
    label = row["label"]
    assert label.startswith("ppo+")  # the packaged file with the overrides, written beside the runs
    derived = yaml.safe_load((runs / f"{label}.yml").read_text())
    for seed in (0, 1):
        run_dir = runs / label / "ppo" / "FindPath2Point-v0" / "random" / f"seed{seed}"
        trained = yaml.safe_load((run_dir / "config.yml").read_text())["hyperparams"]
        assert trained == derived["FindPath2Point-v0"]
        record = json.loads((run_dir / tts.RECORD_NAME).read_text())
        assert [p["timesteps"] for p in record["curve"]] == [128, 256]
        assert all(0 <= p["wall_s_without_evaluations"] <= p["wall_s"] for p in record["curve"])
        assert all(p["cpu_s"] > 0 for p in record["curve"])
        assert record["heldout_episodes"] == 2
    md = out.with_suffix(".md").read_text()
    assert "Command: `python benchmarks/time_to_success.py" in md and "| ppo | FindPath2Point-v0 |" in md
    assert out.with_suffix(".png").stat().st_size > 0
    stamp = (run_dir / tts.RECORD_NAME).stat().st_mtime_ns
    assert tts.main(args) == 0  # finished runs are kept, not run again
    assert (run_dir / tts.RECORD_NAME).stat().st_mtime_ns == stamp


class _Killed(Exception):
    """Stands for the process being killed right after a checkpoint."""


def test_an_interrupted_run_continues_from_its_last_checkpoint(tmp_path, monkeypatch):
    from agents.sweeps.benchmark import trial

    monkeypatch.setattr("sys.argv", ["time_to_success.py"])
    runs, out = tmp_path / "runs", tmp_path / "out" / "tts"
    args = smoke_args(runs, out, seeds=1, timesteps=384)
    real = trial.run_trial

    def killed_at_256(spec, run_dir, on_checkpoint=None, on_evaluation=None):
        def checkpoint(steps):
            on_checkpoint(steps)
            if steps >= 256:
                raise _Killed
        return real(spec, run_dir, on_checkpoint=checkpoint, on_evaluation=on_evaluation)

    monkeypatch.setattr(trial, "run_trial", killed_at_256)
    with pytest.raises(_Killed):
        tts.main(args)
    (run_dir,) = [p.parent for p in runs.rglob("checkpoint.json")]
    partial = json.loads((run_dir / tts.PARTIAL_NAME).read_text())
    assert partial["checkpoint"]["timesteps"] == 256 and partial["segments"] == 1
    assert [p["timesteps"] for p in partial["curve"]] == [128, 256]
    assert tts.resumable(run_dir) == partial

    monkeypatch.setattr(trial, "run_trial", real)
    assert tts.main(args) == 0
    record = json.loads((run_dir / tts.RECORD_NAME).read_text())
    assert record["segments"] == 2
    assert [p["timesteps"] for p in record["curve"]] == [128, 256, 384]
    assert record["curve"][:2] == partial["curve"]  # the first segment's evaluations, kept
    walls = [p["wall_s"] for p in record["curve"]]
    assert walls == sorted(walls) and record["trial_wall_s"] > partial["checkpoint"]["wall_s"]
    assert record["trial_cpu_s"] > partial["checkpoint"]["cpu_s"]
    assert not (run_dir / tts.PARTIAL_NAME).exists()
    assert "| 2 |" in out.with_suffix(".md").read_text().split("Per seed")[1]


def test_a_checkpoint_newer_than_the_clocks_is_not_resumed(tmp_path):
    (tmp_path / "checkpoint.json").write_text(json.dumps({"timesteps": 256}))
    assert tts.resumable(tmp_path) is None  # no clocks at all
    (tmp_path / tts.PARTIAL_NAME).write_text(json.dumps(
        {"segments": 1, "curve": [], "checkpoint": {"timesteps": 128, "wall_s": 1.0}}))
    assert tts.resumable(tmp_path) is None  # killed between the checkpoint and the clocks
    (tmp_path / "checkpoint.json").write_text(json.dumps({"timesteps": 128}))
    assert tts.resumable(tmp_path)["checkpoint"]["wall_s"] == 1.0
