"""``findpath tune``'s search space: rl-baselines3-zoo's samplers (``rl_zoo3.hyperparams_opt``, the
zoo's ``--optimize`` space) on top of the env's block, and a trial's block in zoo keys (what
``findpath train --conf-file`` reads back).
"""

from __future__ import annotations

from typing import Any

from agents.training.sb3_kwargs import parse_policy_kwargs


#: rl_zoo3 samplers' extra arguments (no hindsight replay here)
SAMPLER_ARGS = {"using_her_replay_buffer": False, "her_kwargs": {}}


def sample(algo: str, trial, n_actions: int, n_envs: int) -> dict[str, Any]:
    """rl_zoo3's sampled constructor arguments for ``algo`` (``trial``: an Optuna trial, or an
    ``optuna.trial.FixedTrial`` replaying sampled parameters)."""
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    return HYPERPARAMS_SAMPLER[algo](trial, n_actions, n_envs, SAMPLER_ARGS)


def define_space(trial, algo: str, n_actions: int, n_envs: int) -> None:
    """Define-by-run search space for ``OptunaSearch``: the zoo sampler's suggestions."""
    sample(algo, trial, n_actions, n_envs)


def _python(value: Any) -> str:
    """``value`` as the Python source ``findpath train`` parses back (classes as ``nn.X``)."""
    if isinstance(value, type):
        return f"nn.{value.__name__}"
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{k}={_python(v)}" for k, v in value.items()) + ")"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_python(v) for v in value) + "]"
    return repr(value)


def _plain(value: Any) -> Any:
    """NumPy scalars as Python numbers (YAML writes those plainly)."""
    return value.item() if hasattr(value, "item") else value


def zoo_block(base: dict[str, Any], sampled: dict[str, Any], params: dict[str, Any],
              overrides: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameter block of one trial in zoo keys: ``base`` (the env's block), then the
    sampled arguments, then ``overrides``. ``policy_kwargs`` are merged into the base's and
    written as a string; an action-noise object as the zoo's ``noise_type``/``noise_std``
    (taken from the raw parameters ``params``)."""
    block = {k: v for k, v in base.items() if k != "residual"}
    for key, value in sampled.items():
        if key == "policy_kwargs":
            block[key] = _python({**parse_policy_kwargs(base.get(key)), **value})
        elif key == "action_noise":
            block["noise_type"], block["noise_std"] = params["noise_type"], float(params["noise_std"])
        elif callable(value):
            raise TypeError(f"sampled {key} is a schedule; findpath tune writes constants only")
        else:
            block[key] = _plain(value)
    block.update(overrides)
    return block


def trial_block(settings: dict[str, Any], trial) -> dict[str, Any]:
    """The block a trial trains with (``trial``: a live Optuna trial or a FixedTrial)."""
    sampled = sample(settings["algo"], trial, settings["n_actions"], settings["n_envs"])
    return zoo_block(settings["base"], sampled, dict(trial.params), settings["overrides"])
