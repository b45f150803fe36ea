"""`findpath benchmark` and `findpath tune` on Ray Tune (the `sweep` extra), smoke budgets.

One local Ray is shared by the in-process tests (module fixture); the kill-and-resume test runs
the command in subprocesses, each with its own local Ray, as a user would.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.cli import main
from conftest import one_line_error

POINT = "FindPath2Point-v0"
#: PPO at smoke size: 2 sub-envs x 32-step rollouts, one epoch
SMOKE_PPO = {"n_steps": 32, "batch_size": 32, "n_epochs": 1, "n_envs": 2}
CLI = [sys.executable, "-c", "import sys; from agents.cli import main; sys.exit(main(sys.argv[1:]))"]


@pytest.fixture(scope="module")
def local_ray():
    from agents.sweeps.ray_session import ray_session

    with ray_session(None):
        yield


@pytest.fixture(scope="module")
def smoke_conf(tmp_path_factory) -> Path:
    """configs/hyperparams/ppo.yml with the point block at smoke size."""
    from agents.training.hyperparams import resolve_config

    path = tmp_path_factory.mktemp("conf") / "ppo_smoke.yml"
    block = {**resolve_config("ppo", POINT, False, None, {}), **SMOKE_PPO}
    path.write_text(yaml.safe_dump({POINT: block}))
    return path


@pytest.fixture(scope="module")
def short_tier(tmp_path_factory) -> Path:
    """Example 1 stopped at t = 0.3 (10 env steps): a tier whose episodes take no time."""
    from findpath_env.scenario import load_scenario

    path = tmp_path_factory.mktemp("tier") / "short.yaml"
    path.write_text(yaml.safe_dump({**load_scenario("example1").to_dict(), "t_final": 0.3}))
    return path


def bench_argv(conf: Path, root: Path, seeds: int = 2, timesteps: int = 64, save_freq: int = 64,
               eval_freq: int = 64, **flags) -> list[str]:
    argv = ["benchmark", "--algos", "ppo", "--envs", POINT, "--seeds", str(seeds),
            "--timesteps", str(timesteps), "--eval-episodes", "2", "--eval-freq", str(eval_freq),
            "--callback-episodes", "1", "--save-freq", str(save_freq), "--conf-file", str(conf),
            "--out", str(root / "results"), "--runs-dir", str(root / "runs")]
    for flag, value in flags.items():
        argv += [f"--{flag.replace('_', '-')}", str(value)]
    return argv


def tables_equal(a: Path, b: Path) -> None:
    """Two held-out evaluations (per-episode tables) identical, bit for bit."""
    from agents.evaluate import load_table

    (sa, ta), (sb, tb) = load_table(a), load_table(b)
    for field in ta.__dataclass_fields__:
        assert np.array_equal(np.asarray(getattr(ta, field)), np.asarray(getattr(tb, field))), field
    assert sa["success_rate"] == sb["success_rate"] and sa["return"] == sb["return"]


# ---------------------------------------------------------------------- benchmark
def test_benchmark_on_ray_equals_the_trials_without_ray(local_ray, smoke_conf, tmp_path, capsys):
    """A 2-trial sweep on local Ray: table, curves, models and per-trial Tune results; each
    trial's held-out episodes and EvalCallback log equal those of the same trial run in this
    process without Ray; `findpath eval` of a committed model reproduces its row."""
    from agents.sweeps.benchmark.heldout import HELDOUT_SEED, heldout_name
    from agents.sweeps.benchmark.trial import run_trial

    assert main(bench_argv(smoke_conf, tmp_path)) == 0
    out = tmp_path / "results"
    report = json.loads((out / "benchmark.json").read_text())
    rows = {r["policy"]: r for r in report["rows"]}
    assert set(rows) == {"expert", "expert-zoh", "ppo"}
    assert rows["ppo"]["seeds"] == [0, 1] and rows["ppo"]["tier"] == "random"
    assert (out / "learning_curves_FindPath2Point-v0.png").stat().st_size > 1000
    assert "| tier |" in (out / "benchmark.md").read_text()
    aggregate = json.loads((out / "aggregate.json").read_text())  # rliable, next to benchmark.json
    # trained with its own --conf-file: aggregated as that file's variant of ppo
    ppo = aggregate["aggregates"]["success"]["groups"]["all tasks"][f"ppo@{smoke_conf.stem}"]
    assert ppo["scores"] == [rows["ppo"]["success_rate_per_seed"]] and ppo["seeds"] == [0, 1]
    assert ppo["IQM_ci"][0] <= ppo["IQM"] <= ppo["IQM_ci"][1]
    assert (out / "aggregate.png").stat().st_size > 1000 and (out / "aggregate.md").exists()
    trials = {t["seed"]: t for t in report["trials"]}
    assert sorted(trials) == [0, 1]
    for seed, trial in trials.items():
        assert trial["result"]["finished"] == 1
        assert (Path(trial["tune_trial_dir"]) / "result.json").is_file()  # Tune's own record
        spec = {"policy": "ppo", "env": POINT, "tier": "random", "seed": seed, "timesteps": 64,
                "eval_freq": 64, "callback_episodes": 1, "save_freq": 64,
                "conf_file": str(smoke_conf), "eval_episodes": 2}
        direct = tmp_path / "direct" / f"seed{seed}"
        summary = run_trial(spec, direct)
        assert summary["success_rate"] == trial["result"]["heldout_success_rate"]
        gathered = Path(trial["run_dir"])
        tables_equal(gathered / heldout_name(2, HELDOUT_SEED), direct / heldout_name(2, HELDOUT_SEED))
        with np.load(gathered / "evaluations.npz") as a, np.load(direct / "evaluations.npz") as b:
            for key in ("timesteps", "results", "ep_lengths"):
                assert np.array_equal(a[key], b[key]), key
    capsys.readouterr()
    row = rows["ppo"]
    assert main(["eval", "--policy", row["model"], "--episodes", "2",
                 "--seed", str(report["budget"]["heldout_seed"]), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    for key, value in row["model_metrics"].items():
        assert again[key] == value, key


def _trial_results(tune_dir: Path) -> dict[str, list[dict]]:
    """Each Tune trial directory's reported results so far."""
    out = {}
    for trial in tune_dir.glob("ppo_*"):  # <policy>_<env>_<tier>_seed<k>_<id>
        lines = (trial / "result.json").read_text().splitlines() if (trial / "result.json").exists() else []
        out[trial.name] = [json.loads(line) for line in lines if line.strip()]
    return out


def test_killed_sweep_resumes_keeping_finished_trials(smoke_conf, short_tier, tmp_path):
    """SIGKILL the driver once one trial has finished and the other has a checkpoint; the same
    command then finishes the sweep: the finished trial is not run again, the interrupted one
    continues from its checkpoint, and the results are complete."""
    argv = bench_argv(smoke_conf, tmp_path, timesteps=4096, save_freq=512, eval_freq=1024, jobs=1,
                      tiers=short_tier)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    tune_dir = tmp_path / "runs" / "tune"
    log = open(tmp_path / "first.log", "w")
    proc = subprocess.Popen(CLI + argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    finished = None
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            results = _trial_results(tune_dir) if tune_dir.exists() else {}
            done = [n for n, rs in results.items() if rs and rs[-1].get("finished") == 1]
            # a trial whose checkpoint the driver has processed (its result names it)
            running = [n for n in results if n not in done
                       and any(r.get("checkpoint_dir_name") for r in results[n])]
            if done and running:
                finished = (done[0], results[done[0]][-1])
                # Tune snapshots its experiment state right after registering a checkpoint;
                # one it had not recorded yet would be lost by the kill (Tune's semantics)
                time.sleep(1.0)
                os.kill(proc.pid, signal.SIGKILL)
                break
            time.sleep(0.1)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        log.close()
    assert finished is not None, (tmp_path / "first.log").read_text()[-3000:]
    assert proc.returncode == -signal.SIGKILL
    assert not (tmp_path / "results" / "benchmark.json").exists()
    time.sleep(2)  # the killed driver's Ray processes follow it (fate sharing)

    again = subprocess.run(CLI + argv, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-3000:]
    report = json.loads((tmp_path / "results" / "benchmark.json").read_text())
    assert len(report["trials"]) == 2
    by_seed = {t["seed"]: t["result"] for t in report["trials"]}
    name, before = finished
    seed = before["config"]["seed"]
    # the finished trial: its final result is the one reported before the kill, not a rerun's
    assert by_seed[seed]["finished_at"] == before["finished_at"]
    assert by_seed[seed]["resumed_from_timesteps"] == 0
    other = by_seed[1 - seed]
    assert other["finished"] == 1 and other["resumed_from_timesteps"] > 0  # from its checkpoint
    row = next(r for r in report["rows"] if r["policy"] == "ppo")
    assert row["seeds"] == [0, 1] and len(row["success_rate_per_seed"]) == 2


# ---------------------------------------------------------------------- tune
TUNE_ARGV = ["tune", "--algo", "ppo", "--env", POINT, "--trials", "3", "--budget", "128",
             "--n-evaluations", "2", "--eval-episodes", "1", "--hyperparams",
             *(f"{k}={v}" for k, v in SMOKE_PPO.items())]


def test_tune_writes_a_yaml_that_findpath_train_reads(local_ray, short_tier, tmp_path, capsys):
    """3 trials through OptunaSearch on Ray: the best block in the zoo layout, loadable by
    `findpath train --conf-file`; the same 3 trials without Ray (Optuna's own study) sample the
    same parameters (same TPE seed) and score the same."""
    from agents.training.hyperparams import check_values, resolve_config
    from agents.training.sb3_kwargs import algo_kwargs

    argv = TUNE_ARGV + ["--tier", str(short_tier)]
    out = tmp_path / "ray"
    assert main(argv + ["--out", str(out)]) == 0
    assert "success" in capsys.readouterr().out  # the progress table's column
    best = out / "ppo.yml"
    table = yaml.safe_load(best.read_text())
    assert list(table) == [POINT] and "residual" not in table[POINT]
    block = resolve_config("ppo", POINT, False, str(best), {})
    check_values(block)
    assert isinstance(block["policy_kwargs"], str) and "net_arch" in block["policy_kwargs"]
    assert {k: block[k] for k in SMOKE_PPO} == SMOKE_PPO  # fixed keys are written as fixed
    algo_kwargs("ppo", block, 4)
    assert main(["train", "--algo", "ppo", "--env", POINT, "--conf-file", str(best), "-n", "64",
                 "--eval-freq", "64", "--eval-episodes", "1", "--out", str(tmp_path / "train"),
                 "--no-progress-bar"]) == 0
    ray_trials = json.loads((out / "trials.json").read_text())["trials"]
    assert len(ray_trials) == 3 and all(t["state"] == "COMPLETE" for t in ray_trials)

    plain = tmp_path / "optuna"
    assert main(argv + ["--no-ray", "--out", str(plain)]) == 0
    assert (plain / "optuna.db").is_file()
    optuna_trials = json.loads((plain / "trials.json").read_text())["trials"]
    for a, b in zip(ray_trials, optuna_trials):
        assert a["params"] == b["params"]
        assert (a["success_rate"], a["mean_reward"]) == (b["success_rate"], b["mean_reward"])
    assert yaml.safe_load((plain / "ppo.yml").read_text()) == table


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("flag, value", [("--trials", "0"), ("--budget", "0"), ("--budget", "-5"),
                                         ("--trials", "-1")])
def test_tune_counts_must_be_positive(capsys, tmp_path, flag, value):
    argv = [a for a in TUNE_ARGV] + ["--out", str(tmp_path / "t")]
    argv[argv.index(flag) + 1] = value
    one_line_error(capsys, argv, f"{flag} must be >= 1", value)
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize("command", ["benchmark", "tune"])
@pytest.mark.parametrize("address", ["127.0.0.1:1", "ray://127.0.0.1:1"])
def test_unreachable_address_is_a_quick_error(capsys, smoke_conf, tmp_path, command, address):
    argv = bench_argv(smoke_conf, tmp_path) if command == "benchmark" else \
        TUNE_ARGV + ["--out", str(tmp_path / "t")]
    start = time.monotonic()
    one_line_error(capsys, argv + ["--address", address], f"--address {address}",
                   "cannot reach a Ray cluster at 127.0.0.1:1")
    assert time.monotonic() - start < 30


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def test_foreign_or_corrupt_sweep_directories_are_refused_untouched(capsys, smoke_conf, tmp_path):
    from agents.sweeps.sweep_dir import MARKER

    runs = tmp_path / "runs"
    # a directory of another command
    (runs).mkdir()
    (runs / MARKER).write_text(json.dumps({"format": 1, "command": "tune", "spec": {}}))
    before = _snapshot(runs)
    one_line_error(capsys, bench_argv(smoke_conf, tmp_path), "holds a 'findpath tune' sweep")
    assert _snapshot(runs) == before
    # a corrupt marker
    (runs / MARKER).write_text("{not json")
    before = _snapshot(runs)
    one_line_error(capsys, bench_argv(smoke_conf, tmp_path), "unreadable", "corrupt")
    assert _snapshot(runs) == before
    # files but no marker (an old-style runs directory, anything else)
    (runs / MARKER).unlink()
    (runs / "notes.txt").write_text("mine")
    before = _snapshot(runs)
    one_line_error(capsys, bench_argv(smoke_conf, tmp_path), "not a findpath sweep directory")
    assert _snapshot(runs) == before
    # the same command, other settings
    (runs / "notes.txt").unlink()
    from agents.commands.benchmark import check_arguments
    from agents.sweeps.benchmark.ray_sweep import sweep_spec
    from agents.cli import build_parser
    from agents.sweeps.sweep_dir import claim_sweep_dir

    args = build_parser().parse_args(bench_argv(smoke_conf, tmp_path))
    check_arguments(args)
    assert claim_sweep_dir(runs, "benchmark", sweep_spec(args), "--runs-dir") is False
    before = _snapshot(runs)
    one_line_error(capsys, bench_argv(smoke_conf, tmp_path, seeds=3), "other settings", "seeds")
    assert _snapshot(runs) == before
    # its Tune experiment damaged: Tune's state unreadable
    (runs / "tune").mkdir()
    (runs / "tune" / "tuner.pkl").write_bytes(b"garbage")
    (runs / "tune" / "experiment_state-x.json").write_text("{garbage")
    before = _snapshot(runs)
    one_line_error(capsys, bench_argv(smoke_conf, tmp_path), "no readable experiment state", "corrupt")
    assert _snapshot(runs) == before
    # trials whose experiment state is gone
    (runs / "tune" / "tuner.pkl").unlink()
    (runs / "tune" / "experiment_state-x.json").unlink()
    (runs / "tune" / "ppo_trial").mkdir()
    (runs / "tune" / "ppo_trial" / "params.json").write_text("{}")
    before = _snapshot(runs)
    one_line_error(capsys, bench_argv(smoke_conf, tmp_path), "no readable experiment state", "corrupt")
    assert _snapshot(runs) == before


@pytest.mark.parametrize("command, missing", [("benchmark", "ray.tune"), ("tune", "optuna"),
                                              ("tune", "ray.tune")])
def test_without_the_sweep_extra_both_commands_say_what_to_install(
        capsys, monkeypatch, smoke_conf, tmp_path, command, missing):
    monkeypatch.setitem(sys.modules, missing, None)  # `import <missing>` now fails
    argv = bench_argv(smoke_conf, tmp_path) if command == "benchmark" else \
        TUNE_ARGV + ["--out", str(tmp_path / "t")]
    one_line_error(capsys, argv, "pip install 'findpath[sweep]'")


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "a2c"])
def test_every_zoo_sample_is_a_block_findpath_train_accepts(algo):
    """20 draws of rl_zoo3's space per algorithm, written as zoo keys: each block passes
    `findpath train`'s checks and builds the SB3 constructor arguments the sampler meant
    (policy_kwargs through its string, action noise through noise_type / noise_std)."""
    import optuna

    from agents.training.hyperparams import check_values, resolve_config
    from agents.training.sb3_kwargs import parse_policy_kwargs, algo_kwargs
    from agents.sweeps.tuning.space import sample, zoo_block

    base = resolve_config(algo, POINT, False, None, {})
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(20):
        trial = study.ask()
        sampled = sample(algo, trial, 4, base.get("n_envs", 1))
        block = zoo_block(base, sampled, trial.params, {})
        yaml.safe_load(yaml.safe_dump(block))  # plain YAML values only
        check_values(block)
        kwargs = algo_kwargs(algo, block, 4)
        expected = {**parse_policy_kwargs(base.get("policy_kwargs")), **sampled["policy_kwargs"]}
        assert kwargs["policy_kwargs"] == expected
        if "action_noise" in sampled:
            assert type(kwargs["action_noise"]) is type(sampled["action_noise"])
            assert kwargs["action_noise"]._sigma[0] == pytest.approx(sampled["action_noise"]._sigma[0])
        for key, value in sampled.items():
            if key not in ("policy_kwargs", "action_noise"):
                assert kwargs[key] == value, key
        study.tell(trial, 0.0)
