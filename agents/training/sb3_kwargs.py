"""A hyperparameter block as the constructor arguments of its SB3 class: zoo's ``policy_kwargs``
strings parsed with :mod:`ast` (never evaluated), ``lin_<x>`` schedules, action noise.
"""

from __future__ import annotations

import ast
import inspect
import math
from typing import Any, Mapping

import numpy as np
import torch as th
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

from agents.model_io import algo_class
from agents.sbx_state import is_sbx, jax_policy_kwargs
from agents.training.hyperparams import SPECIAL_KEYS, check_values
from agents.user_input import UserError


def schedule(value):
    """Zoo's ``lin_<x>``: linear decay from ``x`` to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            start = float(value[4:])
        except ValueError:
            raise UserError(f"schedule {value!r} must be lin_<number>") from None
        return lambda progress: progress * start
    return value


#: the torch classes a zoo ``policy_kwargs`` string may name, as ``nn.X``, ``th.nn.X`` or
#: ``torch.nn.X`` (activations) and ``th.optim.X`` / ``torch.optim.X`` (optimisers)
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Mish", "Sigmoid", "Softplus",
               "SELU", "Identity")
OPTIMIZERS = ("Adam", "AdamW", "RMSprop", "SGD")


def _torch_name(dotted: str):
    """The torch class a whitelisted dotted name means, or None."""
    for prefix in ("nn.", "th.nn.", "torch.nn."):
        if dotted.startswith(prefix) and dotted[len(prefix):] in ACTIVATIONS:
            return getattr(th.nn, dotted[len(prefix):])
    for prefix in ("th.optim.", "torch.optim."):
        if dotted.startswith(prefix) and dotted[len(prefix):] in OPTIMIZERS:
            return getattr(th.optim, dotted[len(prefix):])
    return None


def _literal(node: ast.AST):
    """The value of one node of a zoo kwargs string: literals (numbers, strings, booleans, None,
    lists, tuples, dicts), ``dict(key=value, ...)`` and the whitelisted torch names; a
    ``ValueError`` naming the first fragment that is anything else. Nothing is executed."""
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)) \
            and isinstance(node.operand, ast.Constant) and type(node.operand.value) in (int, float):
        return -node.operand.value if isinstance(node.op, ast.USub) else node.operand.value
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_literal(e) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict) and None not in node.keys:
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" \
            and not node.args and all(k.arg is not None for k in node.keywords):
        return {k.arg: _literal(k.value) for k in node.keywords}
    if isinstance(node, (ast.Name, ast.Attribute)):
        found = _torch_name(ast.unparse(node))
        if found is not None:
            return found
        raise ValueError(f"unknown name {ast.unparse(node)!r} (allowed: nn.<activation>, "
                         f"th.nn.<activation> with <activation> one of {list(ACTIVATIONS)}, "
                         f"th.optim.<optimiser> one of {list(OPTIMIZERS)})")
    raise ValueError(f"{ast.unparse(node)!r} is not a literal, dict(...) or an allowed torch name")


def parse_policy_kwargs(value, key: str = "policy_kwargs") -> dict[str, Any]:
    """A block's ``policy_kwargs`` (or ``normalize``, named by ``key``) as a dict: a dict as is,
    zoo's string form (``"dict(net_arch=[64, 64], activation_fn=nn.ReLU)"``) parsed with
    :mod:`ast` into literals, ``dict(...)`` calls and whitelisted torch classes
    (:data:`ACTIVATIONS`, :data:`OPTIMIZERS`), never evaluated; a :class:`UserError` otherwise."""
    if value is None:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    try:
        out = _literal(ast.parse(str(value).strip(), mode="eval").body)
    except SyntaxError as exc:
        raise UserError(f"{key} {value!r} cannot be parsed: {exc.msg}") from None
    except ValueError as exc:
        raise UserError(f"{key} {value!r} cannot be parsed: {exc}") from None
    if not isinstance(out, dict):
        raise UserError(f"{key} must be a dict, got {value!r}")
    return out


def algo_kwargs(algo: str, block: dict[str, Any], n_actions: int) -> dict[str, Any]:
    """Constructor arguments of the SB3 (or SBX) class from a hyperparameter block; unknown keys
    and bad values are :class:`UserError`s naming them."""
    cls = algo_class(algo)
    check_values(block)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "env"}
    kwargs = {k: v for k, v in block.items() if k not in SPECIAL_KEYS}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise UserError(f"unknown hyperparameter(s) {unknown} for {algo}")
    kwargs.setdefault("policy", "MlpPolicy")
    kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs.get("policy_kwargs"))
    if block.get("shared_policy"):  # one policy per object: the others are a set, pooled
        from agents.shared_policy import AgentSetExtractor

        dim = int((block.get("env_kwargs") or {}).get("dim", 2))
        kwargs["policy_kwargs"] = {"features_extractor_class": AgentSetExtractor,
                                   "features_extractor_kwargs": {"dim": dim},
                                   **kwargs["policy_kwargs"]}
    if is_sbx(cls):
        kwargs["policy_kwargs"] = jax_policy_kwargs(kwargs["policy_kwargs"], algo)
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = schedule(kwargs[key])
    if block.get("noise_type"):
        # the zoo's two noise types (rl_zoo3's TD3 sampler proposes both)
        noises = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if block["noise_type"] not in noises:
            raise UserError(f"noise_type must be one of {list(noises)}, got {block['noise_type']!r}")
        std = float(block.get("noise_std", 0.1))
        kwargs["action_noise"] = noises[block["noise_type"]](np.zeros(n_actions),
                                                             std * np.ones(n_actions))
    if "train_freq" in kwargs and isinstance(kwargs["train_freq"], list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    return kwargs


def updates_per_transition(algo: str, block: Mapping[str, Any], n_envs: int) -> float | None:
    """Gradient steps per collected transition of ``algo`` under the hyperparameter ``block``
    (SB3's defaults for keys it lacks): PPO and A2C ``n_epochs * ceil(n_steps n_envs / batch) /
    (n_steps n_envs)`` (A2C: one step per rollout), off-policy ``gradient_steps / (train_freq
    n_envs)`` (``gradient_steps = -1``: one per transition). None when it is not a fixed number
    (``train_freq`` counted in episodes)."""
    cls = algo_class(algo)
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()
                if p.default is not inspect.Parameter.empty}

    def get(key):
        return block.get(key, defaults.get(key))

    if "n_epochs" in defaults or algo == "a2c":
        rollout = int(get("n_steps")) * n_envs
        if algo == "a2c":
            return 1.0 / rollout
        minibatches = math.ceil(rollout / int(get("batch_size")))
        return int(get("n_epochs")) * minibatches / rollout
    freq = get("train_freq")
    if isinstance(freq, (list, tuple)):
        if str(freq[1]) != "step":
            return None
        freq = freq[0]
    steps = int(get("gradient_steps"))
    return 1.0 if steps < 0 else steps / (int(freq) * n_envs)
