"""A finished benchmark run against the settings asked for: its step budget, EvalCallback and
hyperparameters must be the ones the sweep gives it (a row pools only runs of one protocol).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.sweeps.benchmark.runs import Run, protocol, read_yaml
from agents.training.hyperparams import hyperparams_path, resolve_config
from agents.user_input import UserError


def budget(run: Run, spec: dict[str, Any]) -> int | None:
    """The env steps ``spec`` gives ``run``: ``--timesteps``, else its hyperparameter block's."""
    if not run.steps_sized:
        return None
    if spec["timesteps"]:
        return int(spec["timesteps"])
    if run.policy == "bc-ppo":
        block = resolve_config("bc", run.env, False, None, {}).get("ppo") or {}
        if "n_timesteps" in block:
            return int(block["n_timesteps"])
    return int(resolve_config(run.algo, run.env, run.residual, spec["conf_file"], {})["n_timesteps"])


def check_settings(run: Run, run_dir: Path, spec: dict[str, Any]) -> None:
    """A :class:`UserError` if the finished run in ``run_dir`` was trained with other settings
    than ``spec`` asks for (its ``config.yml``): a row pools only runs of one protocol."""
    if not run.steps_sized:
        return  # no step budget, no EvalCallback: nothing of spec applies
    config = protocol(run_dir)
    wanted = {"n_timesteps": budget(run, spec), "eval_freq": spec["eval_freq"],
              "eval_episodes": spec["callback_episodes"]}
    other = {k: (config[k], v) for k, v in wanted.items() if config[k] != v}
    if other:
        raise UserError(f"{run_dir} was trained with {', '.join(f'{k} {a}' for k, (a, _) in other.items())}"
                        f", not {', '.join(f'{k} {b}' for k, (_, b) in other.items())}: use its "
                        "settings or another --runs-dir")
    check_hyperparameters(run, run_dir, spec["conf_file"], spec.get("env_kwargs"))


def with_env_kwargs(block: dict[str, Any], env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """``block`` with ``--env-kwargs`` over its ``env_kwargs`` (as ``findpath train`` records them)."""
    if not env_kwargs:
        return block
    return {**block, "env_kwargs": {**(block.get("env_kwargs") or {}), **env_kwargs}}


def check_hyperparameters(run: Run, run_dir: Path, conf_file: str | None,
                          env_kwargs: dict[str, Any] | None = None) -> None:
    """A :class:`UserError` if the run in ``run_dir`` was trained with other hyperparameters than
    ``conf_file`` (None: the packaged YAML) gives it, the step budget aside (``check_settings``
    checks that): a report names the file its rows were trained with. BC, DAgger and BC + PPO
    take theirs from ``bc.yml`` whatever ``--conf-file`` says, and are not checked."""
    if run.imitation:
        return
    trained = dict(read_yaml(run_dir / "config.yml").get("hyperparams") or {})
    wanted = with_env_kwargs(resolve_config(run.algo, run.env, run.residual, conf_file, {}), env_kwargs)
    other = sorted(k for k in set(trained) | set(wanted)
                   if k != "n_timesteps" and trained.get(k) != wanted.get(k))
    if other:
        source = conf_file_label(conf_file) or \
            f"configs/hyperparams/{hyperparams_path(run.algo).name}"
        found = ", ".join(f"{k} {trained.get(k)!r}, not {wanted.get(k)!r}" for k in other)
        raise UserError(f"{run_dir} was trained with other hyperparameters than {source} gives "
                        f"{run.policy} on {run.env}: {found} (pass its --conf-file, or use "
                        "another --runs-dir)")


def conf_file_label(conf_file: str | None) -> str | None:
    """``--conf-file`` as the report names it: relative to the working directory when inside it
    (``configs/hyperparams/ppo_steered.yml``), else as resolved; None for the packaged files."""
    if not conf_file:
        return None
    path = Path(conf_file)
    try:
        return path.relative_to(Path.cwd()).as_posix()
    except ValueError:
        return path.as_posix()
