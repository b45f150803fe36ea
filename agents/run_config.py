"""The resolved configuration of one SB3 training run: :class:`RunConfig`, typed and frozen.

:func:`agents.training.configure.build_config` makes it from the command line,
:func:`agents.training.loop.train` runs it, and the run folder keeps it as ``config.yml`` (what ``findpath train --resume`` and the
sweeps' resume read back). The file's layout is :meth:`RunConfig.to_dict`: the same keys, in the
same order, as the plain dict findpath wrote before this class existed, so the run folders of
earlier versions load unchanged, and a ``config.yml`` is still readable without findpath::

    algo: ppo
    env: FindPath2Arm-v0
    scenario: null            # random, or exampleN / a tier / a YAML path
    seed: 0
    residual: false           # --residual: the env's expert-in-the-loop mode
    n_envs: 8
    n_timesteps: 1500000
    eval_freq: 50000
    eval_episodes: 50
    save_freq: 50000
    device: cpu
    hyperparams: {...}        # the resolved rl-baselines3-zoo block (agents.training.hyperparams.resolve_config)
    command: findpath train ...
    warm_start: {model: ..., log_std: ...}   # bc-ppo only

Loading checks every field and raises a :class:`agents.user_input.UserError` naming it and what
it may be, so a hand-edited or truncated file fails before any training starts.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from agents.model_io import TRAIN_ALGOS
from agents.user_input import UserError


def _count(name: str, value: Any) -> int:
    """``value`` as an int >= 1, else a :class:`UserError` naming the field."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise UserError(f"run config {name} must be an integer >= 1, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """One training run. ``hyperparams`` is the resolved hyperparameter block (read-only view);
    ``warm_start`` (bc-ppo) is ``{"model": BC model path, "log_std": float or None}``."""

    algo: str
    env: str
    scenario: str | None
    seed: int
    residual: bool
    n_envs: int
    n_timesteps: int
    eval_freq: int
    eval_episodes: int
    save_freq: int
    device: str
    hyperparams: Mapping[str, Any]
    command: str
    warm_start: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.algo not in TRAIN_ALGOS:
            raise UserError(f"run config algo must be one of {list(TRAIN_ALGOS)}, got {self.algo!r}")
        if not isinstance(self.env, str) or not self.env:
            raise UserError(f"run config env must be an env id, got {self.env!r}")
        if self.scenario is not None and (not isinstance(self.scenario, str) or not self.scenario):
            raise UserError(f"run config scenario must be null (random) or a scenario name, "
                            f"got {self.scenario!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise UserError(f"run config seed must be an integer >= 0, got {self.seed!r}")
        if not isinstance(self.residual, bool):
            raise UserError(f"run config residual must be true or false, got {self.residual!r}")
        for name in ("n_envs", "n_timesteps", "eval_freq", "eval_episodes", "save_freq"):
            _count(name, getattr(self, name))
        if not isinstance(self.device, str) or not self.device:
            raise UserError(f"run config device must be a torch device name, got {self.device!r}")
        if not isinstance(self.hyperparams, Mapping):
            raise UserError(f"run config hyperparams must be a mapping of hyperparameters, got "
                            f"{type(self.hyperparams).__name__}")
        if not isinstance(self.command, str):
            raise UserError(f"run config command must be a string, got {self.command!r}")
        if self.warm_start is not None and (not isinstance(self.warm_start, Mapping)
                                            or not isinstance(self.warm_start.get("model"), str)):
            raise UserError(f"run config warm_start must be null or {{model: PATH, log_std: "
                            f"number or null}}, got {self.warm_start!r}")
        # frozen all the way to the first level: a private deep copy behind a read-only view
        object.__setattr__(self, "hyperparams", MappingProxyType(copy.deepcopy(dict(self.hyperparams))))
        if self.warm_start is not None:
            object.__setattr__(self, "warm_start",
                               MappingProxyType(copy.deepcopy(dict(self.warm_start))))

    def __reduce__(self):  # a read-only view does not pickle: rebuild from the plain form
        return (type(self).from_dict, (self.to_dict(),))

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The env options of the run (``findpath train --env-kwargs``, recorded in the block's
        ``env_kwargs``, hence in ``config.yml`` and the model's ``findpath.json``)."""
        return dict(self.hyperparams.get("env_kwargs") or {})

    def replace(self, **changes: Any) -> RunConfig:
        """A copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The ``config.yml`` form: plain dicts and values, ``warm_start`` only when set."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["hyperparams"] = copy.deepcopy(dict(self.hyperparams))
        if self.warm_start is None:
            del out["warm_start"]
        else:
            out["warm_start"] = copy.deepcopy(dict(self.warm_start))
        return out

    @classmethod
    def from_dict(cls, data: Any, source: str = "run config") -> RunConfig:
        """The config of a ``config.yml`` mapping (this version's or an earlier one's: the same
        keys); a :class:`UserError` naming ``source`` and the missing, unknown or bad field."""
        if not isinstance(data, Mapping):
            raise UserError(f"{source} must be a mapping of run settings, got "
                            f"{type(data).__name__}")
        names = [f.name for f in dataclasses.fields(cls)]
        optional = {f.name for f in dataclasses.fields(cls)
                    if f.default is not dataclasses.MISSING}
        missing = [k for k in names if k not in data and k not in optional]
        unknown = sorted(set(data) - set(names))
        if missing or unknown:
            raise UserError(f"{source}: " + "; ".join(
                ([f"missing {missing}"] if missing else []) + ([f"unknown {unknown}"] if unknown else []))
                + f" (a run config has {names})")
        try:
            return cls(**{k: data[k] for k in names if k in data})
        except UserError as exc:
            raise UserError(f"{source}: {exc}") from None
