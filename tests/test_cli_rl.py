"""Bad input to train / eval / benchmark / expert-map: one clear line on stderr, exit 2."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

from agents.cli import main
from agents.model_io import META_NAME
from findpath_env.scenario import config_dir
from conftest import train_smoke_point_model

@pytest.fixture(scope="module")
def point_model(tmp_path_factory):
    return train_smoke_point_model(tmp_path_factory.mktemp("model"))


def one_line_error(capsys, argv, match):
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"findpath {argv[0]}: error: "), err
    assert match in err, err
    assert "Traceback" not in err


@pytest.mark.parametrize("argv, match", [
    (["train", "--algo", "dqn"], "unknown algorithm 'dqn'"),
    (["train", "--env", "Nope-v0"], "unknown env 'Nope-v0'"),
    (["eval", "--env", "Nope-v0"], "unknown env 'Nope-v0'"),
    (["train", "--env", "FindPath2Point-v0", "--hyperparams", "foo=1"], "unknown hyperparameter(s) ['foo']"),
    (["train", "--env", "FindPath2Point-v0", "--hyperparams", "gamma=2"], "gamma must be a number in [0, 1]"),
    (["train", "--env", "FindPath2Point-v0", "--hyperparams", "learning_rate=abc"], "learning_rate"),
    (["train", "--env", "FindPath2Point-v0", "--hyperparams", "n_steps=-5"], "n_steps must be a positive integer"),
    (["train", "--algo", "sac", "--env", "FindPath2Point-v0", "--hyperparams", "policy_kwargs=dict(net_arch=[64,"],
     "policy_kwargs"),
    (["train", "--env", "FindPath2Point-v0", "--hyperparams", "novalue"], "key=value"),
    (["train", "--env", "FindPath2Point-v0", "--conf-file", "/no/such.yml"], "does not exist"),
    (["train", "--resume", "--out", "/no/such/run"], "cannot resume"),
    (["eval", "--policy", "/no/such/model.zip", "--env", "FindPath2Point-v0"], "does not exist"),
    (["eval", "--policy", "greedy", "--env", "FindPath2Point-v0"], "--policy must be one of"),
    (["eval", "--env", "FindPath2Point-v0", "--scenario", "nowhere"], "unknown scenario 'nowhere'"),
    (["eval", "--env", "FindPath2Point-v0", "--episodes", "0"], "--episodes must be >= 1"),
    (["benchmark", "--algos", "ppo,dqn"], "unknown policy"),
    (["benchmark", "--envs", "Nope-v0"], "unknown env"),
    (["benchmark", "--local", "--report-only"], "--local trains here without Ray"),
    (["expert-map", "--env", "FindPath2Point-v0", "--scenario", "example3"], "use --env FindPath2Arm-v0"),
])
def test_bad_input_is_one_line(capsys, tmp_path, argv, match):
    if argv[0] == "train" and "--out" not in argv:
        argv = argv + ["--out", str(tmp_path / "run"), "-n", "64"]
    one_line_error(capsys, argv, match)


def test_not_a_model(capsys, tmp_path):
    bad = tmp_path / "plain.zip"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("data", "{}")
    one_line_error(capsys, ["eval", "--policy", str(bad), "--env", "FindPath2Point-v0"],
                   "cannot tell the algorithm of SB3 model")
    text = tmp_path / "text.zip"
    text.write_text("hello")
    one_line_error(capsys, ["eval", "--policy", str(text), "--env", "FindPath2Point-v0"],
                   "cannot be read")


def test_model_of_another_env(capsys, point_model, tmp_path):
    one_line_error(capsys, ["eval", "--policy", str(point_model), "--env", "FindPath2Arm-v0"],
                   "was trained on FindPath2Point-v0")
    # a model whose metadata lies about its env: the spaces do not match
    forged = tmp_path / "forged.zip"
    with zipfile.ZipFile(point_model) as src, zipfile.ZipFile(forged, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == META_NAME:
                data = json.dumps({**json.loads(data), "env": "FindPath2Arm-v0"})
            dst.writestr(item, data)
    one_line_error(capsys, ["eval", "--policy", str(forged), "--env", "FindPath2Arm-v0"],
                   "model observations have shape (14,)")


def test_existing_run_is_not_overwritten(capsys, point_model):
    out = point_model.parent
    (out / "checkpoint.json").write_text("{}")
    one_line_error(capsys, ["train", "--env", "FindPath2Point-v0", "--out", str(out)],
                   "already holds a run")


def test_console_script_prints_no_traceback(tmp_path):
    """End to end through a fresh interpreter, as a user runs it."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("FINDPATH_DEBUG", None)
    proc = subprocess.run([sys.executable, "-c", "import sys; from agents.cli import main; "
                           "sys.exit(main(sys.argv[1:]))", "train", "--algo", "ppo", "--env",
                           "FindPath2Point-v0", "--out", str(tmp_path / "r"), "--hyperparams",
                           "clip_range=abc"], capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr


def test_version_is_the_installed_distributions(capsys):
    from importlib import metadata

    import findpath_env

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"findpath {findpath_env.__version__}"
    assert findpath_env.__version__ == metadata.version("findpath")


def test_provenance_outside_a_checkout_names_the_package_version(monkeypatch, tmp_path):
    """An installed package (its directory no checkout's top level) records its version, not
    'unknown (no git)' nor the commit of whatever repository happens to contain the venv."""
    import findpath_env
    from findpath_env import records

    assert records.git_commit() != "unknown (no git)"
    expected = f"findpath {findpath_env.__version__} (installed package, no checkout)"
    # a venv inside the checkout: git answers, but for the checkout, not for the package's dir
    monkeypatch.setattr(records, "_REPO", Path(records.__file__).resolve().parent)
    assert records.git_commit() == expected
    monkeypatch.setattr(records, "_REPO", tmp_path)  # no repository at all
    assert records.git_commit() == expected


def test_benchmark_report_only_from_runs_trained_by_findpath_train(tmp_path, capsys):
    """Runs trained by ``findpath train`` into the benchmark's layout are reported without Ray:
    the row pools the seeds' held-out episodes, the committed model is the seed with the best
    EvalCallback success, and ``findpath eval`` of it reproduces the row's model metrics."""
    runs, out = tmp_path / "runs", tmp_path / "results"
    tiny = tmp_path / "tiny.yml"  # smoke-sized rollouts: a hyperparameter file of its own
    table = yaml.safe_load((config_dir() / "hyperparams" / "ppo.yml").read_text())
    table["FindPath2Point-v0"].update(n_envs=2, n_steps=32, batch_size=32)
    tiny.write_text(yaml.safe_dump(table))
    for seed in (0, 1):
        assert main(["train", "--algo", "ppo", "--env", "FindPath2Point-v0", "-n", "128",
                     "--seed", str(seed), "--eval-freq", "64", "--eval-episodes", "1",
                     "--conf-file", str(tiny), "--no-progress-bar",
                     "--out", str(runs / "ppo" / "FindPath2Point-v0" / "random" / f"seed{seed}")]) == 0
    argv = ["benchmark", "--report-only", "--algos", "ppo", "--envs", "FindPath2Point-v0",
            "--seeds", "2", "--eval-episodes", "4", "--out", str(out), "--runs-dir", str(runs)]
    # runs of another hyperparameter file are not reported as the packaged file's
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "other hyperparameters than configs/hyperparams/ppo.yml" in err, err
    assert "batch_size 32, not 256" in err and err.count("\n") == 1
    assert not (out / "benchmark.json").exists()
    argv += ["--conf-file", str(tiny)]
    assert main(argv) == 0
    report = json.loads((out / "benchmark.json").read_text())
    rows = {r["policy"]: r for r in report["rows"]}
    assert set(rows) == {"expert", "expert-zoh", "ppo"} and report["trials"] == []
    row = rows["ppo"]
    assert row["seeds"] == [0, 1] and row["episodes"] == 8 and len(row["success_rate_per_seed"]) == 2
    capsys.readouterr()
    assert main(["eval", "--policy", row["model"], "--episodes", "4",
                 "--seed", str(report["budget"]["heldout_seed"]), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    for key, value in row["model_metrics"].items():
        assert again[key] == value, key
    # the report names the hyperparameter file its rows were trained with
    assert report["budget"]["conf_file"] == tiny.resolve().as_posix()
    assert "Hyperparameters: `" + tiny.resolve().as_posix() in (out / "benchmark.md").read_text()
    # a run that is not finished is named, and nothing is written
    (out / "benchmark.json").unlink()
    assert main([*argv[:7], "3", *argv[8:]]) == 2
    assert "not finished" in capsys.readouterr().err and not (out / "benchmark.json").exists()


def test_benchmark_local_trains_only_missing_runs_and_pools_one_protocol(tmp_path, capsys):
    """``--local`` trains without Ray into the runs layout; a rerun with more seeds trains only the
    new seed (the finished one is not touched), BC rows are scored by their final model, a run
    trained with other settings is refused naming the setting, and a row whose seeds were
    trained differently is refused in ``--report-only``."""
    runs, out = tmp_path / "runs", tmp_path / "results"
    base = ["benchmark", "--local", "--algos", "ppo,bc", "--envs", "FindPath2Point-v0",
            "--timesteps", "128", "--eval-freq", "64", "--callback-episodes", "1",
            "--save-freq", "64", "--eval-episodes", "4", "--no-progress-bar",
            "--out", str(out), "--runs-dir", str(runs)]
    assert main([*base, "--seeds", "1"]) == 0
    seed0 = runs / "ppo" / "FindPath2Point-v0" / "random" / "seed0" / "final_model.zip"
    stamp = seed0.stat().st_mtime_ns
    assert main([*base, "--seeds", "2"]) == 0
    assert seed0.stat().st_mtime_ns == stamp
    report = json.loads((out / "benchmark.json").read_text())
    rows = {r["policy"]: r for r in report["rows"]}
    assert rows["ppo"]["seeds"] == [0, 1] and rows["bc"]["seeds"] == [0, 1]
    assert rows["ppo"]["callback"] == {"eval_freq": 64, "eval_episodes": 1}
    assert rows["bc"]["callback"] == {"eval_freq": None, "eval_episodes": None}
    assert (runs / "bc" / "FindPath2Point-v0" / "random" / "seed1" / "final_model.zip").exists()
    assert len(report["trials"]) == 4
    # other settings for finished runs: refused before anything trains
    capsys.readouterr()
    assert main([*base[:9], "32", *base[10:], "--seeds", "3"]) == 2
    err = capsys.readouterr().err
    assert "eval_freq 64, not eval_freq 32" in err and err.count("\n") == 1
    assert not (runs / "ppo" / "FindPath2Point-v0" / "random" / "seed2").exists()
    # a seed trained with another budget cannot be pooled into the row
    assert main(["train", "--algo", "ppo", "--env", "FindPath2Point-v0", "-n", "256", "--seed", "2",
                 "--eval-freq", "64", "--eval-episodes", "1", "--no-progress-bar",
                 "--out", str(runs / "ppo" / "FindPath2Point-v0" / "random" / "seed2")]) == 0
    capsys.readouterr()
    assert main(["benchmark", "--report-only", "--algos", "ppo", "--envs", "FindPath2Point-v0",
                 "--seeds", "3", "--eval-episodes", "4", "--out", str(out),
                 "--runs-dir", str(runs)]) == 2
    assert "trained differently" in capsys.readouterr().err
    # every policy's hyperparameters pass the checks (then the missing runs are named)
    assert main(["benchmark", "--report-only", "--algos", "bc,dagger,bc-ppo,residual-td3",
                 "--envs", "FindPath2Arm-v0", "--seeds", "1", "--out", str(out),
                 "--runs-dir", str(runs)]) == 2
    assert "4 run(s) not finished" in capsys.readouterr().err
