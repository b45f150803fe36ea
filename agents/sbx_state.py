"""SBX (JAX implementations of SB3's algorithms, the ``sbx`` extra) in findpath's model files.

An SBX model saves through SB3's ``save``, but its parameters are no ``*.pth`` member: they are
flax ``TrainState`` s (parameters, target parameters, batch statistics, optimiser state) inside
the policy object, which SB3 stores as a base64 cloudpickle in the JSON member ``data``
(``"policy"``, and ``"ent_coef_state"`` for SAC and CrossQ), together with the PRNG key. So the
file holds them only as a pickle, and a pickle can run any code.

findpath's model zips therefore carry them a second time, as data: the member
:data:`STATE_MEMBER`, flax's msgpack serialisation (:func:`flax.serialization.msgpack_serialize`)
of every ``TrainState`` and PRNG key of the model and its policy (:func:`state_bytes`). Loading
(:func:`agents.safe_load.load_sb3_zip`) builds a fresh model from the JSON settings and the
env's spaces and restores that state into it (:func:`restore_state`): msgpack decodes to
numbers, strings and arrays only, and every array must have the shape and dtype of the fresh
model's. The pickled policy stays in ``data`` for plain ``sbx.SAC.load`` of a file one trusts.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from typing import Any

import numpy as np

from agents.user_input import UserError

#: the one-line hint when SBX (or JAX) is missing
SBX_EXTRA_HINT = "pip install 'findpath[sbx]'"
#: findpath's algorithm names of the SBX algorithms -> their classes in ``sbx``
SBX_CLASSES = {"sbx-sac": "SAC", "sbx-td3": "TD3", "sbx-crossq": "CrossQ", "sbx-ppo": "PPO"}
SBX_ALGOS = tuple(SBX_CLASSES)
SBX_PREFIX = "sbx-"
#: the model zip member holding the SBX state as data
STATE_MEMBER = "sbx_state.msgpack"
#: the model's serialized settings that SBX's ``_setup_model`` builds afresh when ``policy`` is
#: None (the networks and their states, restored from :data:`STATE_MEMBER` afterwards)
REBUILT_BY_SBX = ("policy", "actor", "qf", "vf", "ent_coef", "ent_coef_state", "key")
#: XLA on one thread, as torch and numba are (:func:`agents.training.loop.one_thread`)
XLA_ONE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def require_sbx(what: str):
    """The ``sbx`` module, or a one-line :class:`UserError` saying ``what`` needs the ``sbx``
    extra. JAX is told to use the CPU (no accelerator probing) on one thread unless the
    environment already says otherwise (``JAX_PLATFORMS``, ``XLA_FLAGS``)."""
    if "jax" not in sys.modules:
        os.environ.setdefault("JAX_PLATFORMS", "cpu")
        os.environ.setdefault("XLA_FLAGS", XLA_ONE_THREAD)
    try:
        return importlib.import_module("sbx")
    except ImportError as exc:
        raise UserError(f"{what} needs the 'sbx' extra ({exc.name} is missing): "
                        f"{SBX_EXTRA_HINT}") from None


def is_sbx(obj: Any) -> bool:
    """Whether ``obj`` (an algorithm class or a model) is one of SBX's."""
    cls = obj if isinstance(obj, type) else type(obj)
    return cls.__module__.split(".")[0] == "sbx"


def jax_policy_kwargs(policy_kwargs: dict[str, Any], algo: str) -> dict[str, Any]:
    """``policy_kwargs`` parsed for SB3 (torch classes) as an SBX policy takes them: a torch
    activation class as the ``jax.nn`` function of the same name (``nn.ReLU`` ->
    ``jax.nn.relu``); a torch optimiser is a :class:`UserError` (SBX's are optax functions)."""
    import jax
    import torch as th

    out = dict(policy_kwargs)
    activation = out.get("activation_fn")
    if isinstance(activation, type) and issubclass(activation, th.nn.Module):
        name = re.sub(r"(?<!^)(?=[A-Z][a-z])", "_", activation.__name__).lower()
        if not hasattr(jax.nn, name):
            raise UserError(f"{algo}: activation_fn {activation.__name__} has no jax.nn twin")
        out["activation_fn"] = getattr(jax.nn, name)
    if "optimizer_class" in out:
        raise UserError(f"{algo}: optimizer_class names a torch optimiser; SBX's are optax "
                        "functions (leave it out: Adam)")
    return out


def _states(model) -> dict[str, dict[str, Any]]:
    """``{"model": {...}, "policy": {...}}``: the model's and its policy's flax ``TrainState`` s
    and JAX arrays (the PRNG keys), by attribute name."""
    import jax
    from flax.training.train_state import TrainState

    def pick(obj) -> dict[str, Any]:
        return {name: value for name, value in sorted(vars(obj).items())
                if isinstance(value, (TrainState, jax.Array))}
    return {"model": pick(model), "policy": pick(model.policy)}


def state_bytes(model) -> bytes:
    """The SBX ``model``'s state (:func:`_states`) as flax msgpack: its pytree leaves as arrays,
    nothing else (``apply_fn`` and the optimiser's functions are not data and are rebuilt)."""
    from flax import serialization

    state = {part: {name: serialization.to_state_dict(value) for name, value in found.items()}
             for part, found in _states(model).items()}
    if isinstance(getattr(model, "target_entropy", None), (float, np.floating)):
        state["target_entropy"] = float(model.target_entropy)
    return serialization.msgpack_serialize(state)


def rebuilt_settings(raw: bytes, where: str) -> dict[str, Any]:
    """What replaces the pickled settings of an SBX model's ``data`` before its state is
    restored: None for those ``_setup_model`` builds afresh (:data:`REBUILT_BY_SBX`), and the
    target entropy stored with the state (SAC, CrossQ; the default ``"auto"`` would need an env)."""
    settings: dict[str, Any] = dict.fromkeys(REBUILT_BY_SBX)
    value = _decode(raw, where).get("target_entropy")
    if value is not None:
        settings["target_entropy"] = np.float32(value)
    return settings


def _decode(raw: bytes, where: str) -> dict[str, Any]:
    from flax import serialization

    try:
        state = serialization.msgpack_restore(raw)
    except Exception as exc:  # noqa: BLE001  (whatever msgpack raises on a damaged member)
        raise UserError(f"{where}: {STATE_MEMBER} cannot be read: {exc}".splitlines()[0]) from None
    if not isinstance(state, dict) or not {"model", "policy"} <= set(state):
        raise UserError(f"{where}: {STATE_MEMBER} is not an SBX state written by findpath")
    return state


def restore_state(model, raw: bytes, where: str) -> None:
    """Put the state of :func:`state_bytes` (``raw``) into the freshly built SBX ``model``: the
    same names, and every array of the shape and dtype the fresh model has; a
    :class:`UserError` naming the first difference otherwise."""
    import jax
    import jax.numpy as jnp
    from flax import serialization

    state = _decode(raw, where)
    for part, fresh in _states(model).items():
        saved = state[part]
        if not isinstance(saved, dict) or set(saved) != set(fresh):
            raise UserError(f"{where}: the SBX state has {part} entries "
                            f"{sorted(saved) if isinstance(saved, dict) else saved!r}, the "
                            f"model {sorted(fresh)}")
        owner = model if part == "model" else model.policy
        for name, target in fresh.items():
            try:
                restored = serialization.from_state_dict(target, saved[name])
            except (ValueError, TypeError, KeyError) as exc:
                raise UserError(f"{where}: the SBX state's {part}.{name} does not fit the model: "
                                f"{exc}".splitlines()[0]) from None
            want = jax.tree_util.tree_leaves_with_path(target)
            got = jax.tree_util.tree_leaves(restored)
            if len(want) != len(got):
                raise UserError(f"{where}: the SBX state's {part}.{name} has {len(got)} arrays, "
                                f"the model {len(want)}")
            for (path, a), b in zip(want, got):
                if not _fits(a, b):
                    raise UserError(
                        f"{where}: {part}.{name}{jax.tree_util.keystr(path)} has shape "
                        f"{np.shape(b)} ({np.asarray(b).dtype}), the model "
                        f"{np.shape(a)} ({np.asarray(a).dtype})")
            setattr(owner, name, jax.tree_util.tree_map(jnp.asarray, restored))


def _fits(fresh, saved) -> bool:
    """Whether the saved array can stand for the fresh model's leaf: the same shape and dtype; a
    Python number or weakly typed JAX scalar (a step counter before the first update) takes
    any dtype of its kind (integer, float)."""
    if np.shape(fresh) != np.shape(saved):
        return False
    loose = isinstance(fresh, (bool, int, float)) or getattr(fresh, "weak_type", False)
    if loose:
        return np.asarray(fresh).dtype.kind == np.asarray(saved).dtype.kind
    return np.asarray(fresh).dtype == np.asarray(saved).dtype
