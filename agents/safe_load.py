"""Loading SB3 files without executing code from them.

An SB3 model zip holds its weights as ``*.pth`` members (read here with
``torch.load(weights_only=True)``, which builds tensors only) and its settings as the JSON member
``data``. SB3 stores every setting that is not plain JSON as a base64 cloudpickle
(``":serialized:"``), next to readable fields: a class's method names (``'<function
SACPolicy._build at ...>'``), a schedule's ``repr``, a space's ``_shape`` and ``dtype``, the items
of a dict. ``SB3.load`` un-pickles those, and a pickle can run any code. :func:`load_sb3_zip`
instead rebuilds each serialized setting from its readable fields (:func:`rebuild_setting`) and
hands them to SB3 as ``custom_objects``, which SB3 then uses *instead of* un-pickling; a setting
it cannot rebuild is refused (:class:`PickleRefused`) unless the caller trusts the file.

An SBX model (the ``sbx`` extra) keeps its parameters only in the pickled policy of ``data``;
findpath's SBX zips carry them as data too (:mod:`agents.sbx_state`), and :func:`load_sb3_zip`
builds the model afresh from the JSON and restores that state into it. An SBX zip without it
is refused unless the caller trusts the file.

Classes are only ever looked up by name in an allow-list of installed modules
(:data:`CLASS_MODULES`) and must subclass what the setting needs (a policy, a buffer, a torch
module or optimiser): nothing from the file is imported or called.

The same allow-list serves the two pickle files SB3 users hand around:

* a policy saved with ``policy.save()`` (``BasePolicy.save``: ``torch.save`` of the constructor
  arguments and the ``state_dict``) is read with torch's weights-only unpickler, with the
  allow-listed classes added (:func:`load_policy_file`);
* rl-baselines3-zoo's ``vecnormalize.pkl`` is read by :class:`RestrictedUnpickler` (the standard
  library's "restricting globals" recipe), which turns the ``VecNormalize`` object into a plain
  attribute record (:func:`read_vecnormalize_stats`).
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import io
import json
import pickle
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from agents import sbx_state
from agents.user_input import UserError

TRUST_FLAG = "--trust-pickle"
#: modules whose classes a file may name (looked up by name, checked by base class)
CLASS_MODULES = (
    "stable_baselines3.common.policies", "stable_baselines3.sac.policies",
    "stable_baselines3.td3.policies", "stable_baselines3.common.buffers",
    "stable_baselines3.common.torch_layers", "torch.nn.modules.activation", "torch.optim",
    "sbx.sac.policies", "sbx.td3.policies", "sbx.crossq.policies", "sbx.ppo.policies",
    "agents.shared_policy",
)
#: serialized settings that only matter while training and are rebuilt by SB3 when absent
#: (``_setup_learn`` / ``_setup_model`` recreate them from None)
REBUILT_BY_SB3 = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
                  "ep_success_buffer", "lr_schedule")
_CLASS_REPR = re.compile(r"<class '([\w.]+)'>")
_METHOD_REPR = re.compile(r"<function (\w+)\.\w+ at ")
_SCHEDULE_REPR = re.compile(r"(ConstantSchedule|LinearSchedule)\(([^()]*)\)")


#: numpy's own constructors of arrays, scalars and random-generator states (a gymnasium space
#: pickles its generator): all a pickle of spaces and statistics needs from numpy
NUMPY_GLOBALS = {
    ("numpy", "ndarray"), ("numpy", "dtype"), ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "scalar"),
    ("numpy.core.multiarray", "scalar"), ("numpy.random._pickle", "__generator_ctor"),
    ("numpy.random._pickle", "__bit_generator_ctor"), ("numpy.random._pcg64", "PCG64"),
    ("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence"),
    ("numpy.random.bit_generator", "SeedSequence"),
}


class PickleRefused(UserError):
    """A file that could only be loaded by un-pickling part of it (and the user did not trust it)."""


def _refuse(path: str | Path, what: str) -> PickleRefused:
    return PickleRefused(f"{str(path)!r}: {what} can only be loaded by un-pickling it, which can run "
                         f"code from the file; pass {TRUST_FLAG} if you trust its source")


# ---------------------------------------------------------------------- classes by name
def allowed_class(qualified: str, base: type | tuple[type, ...]) -> type | None:
    """The class ``module.Name`` if its module is in :data:`CLASS_MODULES` (or a submodule of
    ``torch.optim``) and it subclasses ``base``; else None."""
    module, _, name = qualified.rpartition(".")
    if not any(module == m or module.startswith(m + ".") for m in CLASS_MODULES):
        return None
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        return None
    return cls if isinstance(cls, type) and issubclass(cls, base) else None


def _class_of_serialized(item: dict[str, Any], base: type | tuple[type, ...]) -> type | None:
    """The class a serialized *class* setting names: its ``__module__`` and the class name in
    its methods' reprs (``'<function SACPolicy._build at 0x..>'``)."""
    module = item.get("__module__")
    names = {m.group(1) for v in item.values() if isinstance(v, str)
             for m in [_METHOD_REPR.match(v)] if m}
    if not isinstance(module, str) or len(names) != 1:
        return None
    return allowed_class(f"{module}.{names.pop()}", base)


# ---------------------------------------------------------------------- settings from the JSON
def _schedule(item: dict[str, Any]):
    """An SB3 schedule from its serialized fields: ``FloatSchedule`` (``value_schedule`` =
    ``'ConstantSchedule(val=0.2)'``), ``ConstantSchedule`` (``val``) or ``LinearSchedule``
    (``start``, ``end``, ``end_fraction``); None if it is none of these."""
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule

    kind = item.get(":type:", "")
    try:
        if kind.endswith(".FloatSchedule'>"):
            m = _SCHEDULE_REPR.fullmatch(str(item.get("value_schedule", "")))
            if not m:
                return None
            fields = {k.strip(): float(v) for k, v in (p.split("=") for p in m.group(2).split(","))}
            inner = ConstantSchedule(**fields) if m.group(1) == "ConstantSchedule" else \
                LinearSchedule(**fields)
            return FloatSchedule(inner)
        if kind.endswith(".ConstantSchedule'>"):
            return ConstantSchedule(float(item["val"]))
        if kind.endswith(".LinearSchedule'>"):
            return LinearSchedule(float(item["start"]), float(item["end"]),
                                  float(item["end_fraction"]))
    except (TypeError, ValueError, KeyError):
        return None
    return None


def _policy_kwargs(item: dict[str, Any]) -> dict[str, Any] | None:
    """A serialized ``policy_kwargs`` dict from its readable items: plain values as they are,
    ``"<class 'torch.nn.modules.activation.Tanh'>"`` as the allow-listed class; None if an item
    is neither."""
    import torch as th
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    out: dict[str, Any] = {}
    for key, value in item.items():
        if key.startswith(":"):
            continue
        if isinstance(value, str) and _CLASS_REPR.fullmatch(value):
            cls = allowed_class(_CLASS_REPR.fullmatch(value).group(1),
                                (th.nn.Module, th.optim.Optimizer, BaseFeaturesExtractor))
            if cls is None:
                return None
            out[key] = cls
        elif isinstance(value, (int, float, bool, list, dict)) or value is None:
            out[key] = value
        else:
            return None
    return out


def _shape(item: dict[str, Any]) -> tuple[int, ...] | None:
    """A serialized space's readable ``_shape`` (a JSON list, or its string)."""
    shape = item.get("_shape")
    try:
        shape = json.loads(shape) if isinstance(shape, str) else shape
        return tuple(int(n) for n in shape)
    except (TypeError, ValueError):
        return None


def rebuild_setting(key: str, item: dict[str, Any], algo_class: type, spaces: dict[str, Any]
                    ) -> tuple[bool, Any]:
    """``(ok, value)``: the serialized setting ``key`` of a model's ``data`` rebuilt from its
    readable fields (``spaces``: the env's ``observation_space`` / ``action_space``, which the
    model's must match in shape and dtype)."""
    from stable_baselines3.common.buffers import BaseBuffer
    from stable_baselines3.common.policies import BasePolicy

    kind = item.get(":type:", "")
    if key in REBUILT_BY_SB3:
        return True, None
    if key in spaces:
        space = spaces[key]
        if _shape(item) != space.shape or item.get("dtype") != str(space.dtype):
            what = "observations" if key == "observation_space" else "actions"
            raise UserError(f"model {what} have shape {_shape(item)} ({item.get('dtype')}), the "
                            f"env's {space.shape} ({space.dtype})")
        return True, space
    if key == "policy_class":
        cls = _class_of_serialized(item, BasePolicy)
        return cls is not None, cls
    if key in ("rollout_buffer_class", "replay_buffer_class"):
        cls = _class_of_serialized(item, BaseBuffer)
        return cls is not None, cls
    if key == "policy_kwargs":
        kwargs = _policy_kwargs(item)
        return kwargs is not None, kwargs
    if "Schedule" in kind:
        schedule = _schedule(item)
        return schedule is not None, schedule
    default = inspect.signature(algo_class.__init__).parameters.get(key)
    if default is not None and default.default is not inspect.Parameter.empty:
        # an unreadable training setting (a train_freq, action noise, a custom schedule): the
        # algorithm's default, which acting does not use (callers that train on pass the run's
        # own values as ``settings``)
        return True, default.default
    return False, None


def read_data(path: str | Path) -> dict[str, Any]:
    """The JSON ``data`` member of an SB3 zip (no un-pickling), or a :class:`UserError`."""
    try:
        with zipfile.ZipFile(path) as zf:
            return json.loads(zf.read("data"))
    except KeyError:
        raise UserError(f"{str(path)!r} is not an SB3 model (no 'data' member)") from None
    except (zipfile.BadZipFile, json.JSONDecodeError, UnicodeDecodeError, OSError) as exc:
        raise UserError(f"model file {str(path)!r} cannot be read: {exc}") from None


def detect_algo(data: dict[str, Any]) -> str | None:
    """The algorithm name (``ppo``, ``a2c``, ``sac``, ``td3``, or an SBX one such as
    ``sbx-sac``) of a model's ``data``, from its policy class and the settings only one
    algorithm has; None if unknown."""
    item = data.get("policy_class")
    names = " ".join(str(v) for v in item.values()) if isinstance(item, dict) else ""
    module = str(item.get("__module__", "")).split(".") if isinstance(item, dict) else []
    if module and module[0] == "sbx":
        name = f"sbx-{module[1]}" if len(module) > 1 else None
        return name if name in sbx_state.SBX_ALGOS else None
    if "SACPolicy." in names:
        return "sac"
    if "TD3Policy." in names and "policy_delay" in data:
        return "td3"
    if "ActorCriticPolicy." in names:
        return "ppo" if "clip_range" in data else "a2c"
    return None


def load_sb3_zip(path: str | Path, algo_class: type, observation_space, action_space,
                 device: str = "cpu", env=None, settings: dict[str, Any] | None = None,
                 trust_pickle: bool = False, **load_kwargs):
    """``algo_class.load(path)`` without un-pickling: every serialized setting of ``data`` is
    ``settings[key]`` if given (a resumed run passes its own learning rate, noise, ...), else
    rebuilt by :func:`rebuild_setting`; weights are read weights-only. A setting that cannot be
    rebuilt is a :class:`PickleRefused` unless ``trust_pickle``.

    An SBX class (:mod:`agents.sbx_state`) is built afresh from the same settings (its networks
    and states by its own ``_setup_model``), then its state is restored from the zip's
    :data:`~agents.sbx_state.STATE_MEMBER`; an SBX zip without that member holds its parameters
    only in a pickle and is refused unless ``trust_pickle``."""
    data = read_data(path)
    settings = dict(settings or {})
    spaces = {"observation_space": observation_space, "action_space": action_space}
    custom: dict[str, Any] = {}
    state = None
    if sbx_state.is_sbx(algo_class):
        state = _member(path, sbx_state.STATE_MEMBER)
        if state is None:
            if not trust_pickle:
                raise _refuse(path, f"an SBX model without {sbx_state.STATE_MEMBER} (its "
                                    "parameters are only in the pickled policy)")
            return _load(algo_class, path, env, device, settings, load_kwargs)  # SBX's own
        rebuilt = sbx_state.rebuilt_settings(state, str(path))
        custom.update({k: v for k, v in rebuilt.items() if k in data})
    for key, item in data.items():
        if not (isinstance(item, dict) and ":serialized:" in item) or key in custom:
            continue
        if key in settings:
            custom[key] = settings[key]
            continue
        ok, value = rebuild_setting(key, item, algo_class, spaces)
        if ok:
            custom[key] = value
        elif not trust_pickle:
            raise _refuse(path, f"its setting {key!r} ({item.get(':type:', '?')})")
    model = _load(algo_class, path, env, device, custom, load_kwargs)
    if state is not None:
        sbx_state.restore_state(model, state, str(path))
    return model


def _load(algo_class: type, path: str | Path, env, device: str, custom: dict[str, Any],
          load_kwargs: dict[str, Any]):
    """``algo_class.load`` with ``custom`` as its ``custom_objects``; its errors as one line."""
    try:
        return algo_class.load(str(path), env=env, device=device, custom_objects=custom,
                               **load_kwargs)
    except (ValueError, KeyError, RuntimeError, TypeError, AssertionError,
            zipfile.BadZipFile) as exc:
        raise UserError(f"model file {str(path)!r} cannot be loaded: {exc}".splitlines()[0]) from None


def _member(path: str | Path, name: str) -> bytes | None:
    """The bytes of the zip member ``name`` of ``path``, None if it has none."""
    with zipfile.ZipFile(path) as zf:
        return zf.read(name) if name in zf.namelist() else None


# ---------------------------------------------------------------------- policy.save() files
def _dummy_schedule_getattr(obj: Any, name: str):
    """``getattr`` as ``BasePolicy.save`` pickles it: only ``<policy class>._dummy_schedule``
    (SB3 replaces the learning-rate schedule by that method before saving)."""
    from stable_baselines3.common.policies import BasePolicy

    if name == "_dummy_schedule" and isinstance(obj, type) and issubclass(obj, BasePolicy):
        return getattr(obj, name)
    raise pickle.UnpicklingError(f"getattr({obj!r}, {name!r}) is not allowed")


def _policy_file_globals() -> list:
    """What ``torch.load(weights_only=True)`` may build from a ``policy.save()`` file besides
    tensors: numpy arrays, gymnasium Box spaces, allow-listed SB3 / torch classes."""
    import gymnasium as gym
    import torch as th
    from stable_baselines3.common import policies, torch_layers

    classes = [gym.spaces.Box] + [c for n, c in vars(np.dtypes).items() if n.endswith("DType")]
    classes += [getattr(importlib.import_module(m), n) for m, n in sorted(NUMPY_GLOBALS)
                if importlib.util.find_spec(m) is not None]
    for module in (policies, torch_layers, th.nn.modules.activation):
        classes += [c for c in vars(module).values() if isinstance(c, type)
                    and c.__module__ == module.__name__]
    classes += [c for c in vars(th.optim).values() if isinstance(c, type)
                and issubclass(c, th.optim.Optimizer)]
    return classes + [(_dummy_schedule_getattr, "builtins.getattr")]


def load_policy_file(path: str | Path | io.BytesIO, device: str = "cpu",
                     trust_pickle: bool = False, name: str | None = None):
    """An SB3 policy saved with ``policy.save(path)`` (a path or its bytes), read weights-only
    (allow-listed classes); ``name`` is what messages call it (default: ``path``)."""
    import torch as th

    path_name = name or str(path)
    try:
        if trust_pickle:
            saved = th.load(path, map_location=device, weights_only=False)
        else:
            with th.serialization.safe_globals(_policy_file_globals()):
                saved = th.load(path, map_location=device, weights_only=True)
    except pickle.UnpicklingError as exc:
        found = re.search(r"Unsupported global: GLOBAL ([\w.]+)|but got <class '([\w.]+)'>",
                          str(exc))
        what = (found.group(1) or found.group(2)) if found else "globals outside the allow-list"
        raise _refuse(path_name, f"a policy file naming {what!r}") from None
    except (RuntimeError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise UserError(f"policy file {path_name!r} cannot be read: {exc}".splitlines()[0]) from None
    if not (isinstance(saved, dict) and {"data", "state_dict"} <= set(saved)):
        raise UserError(f"{path_name!r} is not a policy saved with SB3's policy.save()")
    data = saved["data"]
    cls = _policy_class_for(data)
    try:
        policy = cls(**data)
        policy.load_state_dict(saved["state_dict"])
    except (TypeError, RuntimeError, ValueError) as exc:
        raise UserError(f"policy file {path_name!r} cannot be loaded: {exc}".splitlines()[0]) from None
    return policy.to(device)


def _policy_class_for(data: dict[str, Any]) -> type:
    """The SB3 policy class whose constructor takes exactly ``data``'s arguments (a
    ``policy.save()`` file does not name its class; the arguments identify it)."""
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy
    from stable_baselines3.td3.policies import TD3Policy

    for cls in (ActorCriticPolicy, SACPolicy, TD3Policy):
        params = set(inspect.signature(cls.__init__).parameters) - {"self"}
        if set(data) <= params and {"observation_space", "action_space"} <= set(data):
            if cls is ActorCriticPolicy and "ortho_init" not in data:
                continue
            return cls
    raise UserError(f"policy file has constructor arguments {sorted(data)} of no known SB3 policy")


# ---------------------------------------------------------------------- zoo's vecnormalize.pkl
class _Record:
    """What an allow-listed object is unpickled into: its state as attributes, nothing run."""

    def __setstate__(self, state: dict[str, Any]) -> None:
        if isinstance(state, dict):
            self.__dict__.update(state)


class RestrictedUnpickler(pickle.Unpickler):
    """``pickle`` with an allow-list of globals (the standard library's "restricting globals"):
    numpy arrays and dtypes, and SB3's ``VecNormalize`` / ``RunningMeanStd`` and gymnasium's
    ``Box`` as :class:`_Record` attribute records. Anything else is an ``UnpicklingError``."""

    RECORDS = {("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
               ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
               ("gymnasium.spaces.box", "Box")}

    def find_class(self, module: str, name: str):
        if (module, name) in self.RECORDS:
            return _Record
        if (module, name) in NUMPY_GLOBALS:
            return getattr(importlib.import_module(module), name)
        if module == "numpy.dtypes" and name.endswith("DType"):
            return getattr(np.dtypes, name)
        if module == "copyreg" and name == "_reconstructor":
            return _reconstructor
        raise pickle.UnpicklingError(f"global '{module}.{name}' is not allowed")


def _reconstructor(cls: type, base: type, state: Any):
    """``copyreg._reconstructor`` for allow-listed classes only (it is how protocol-0/1 pickles
    rebuild objects); ``cls`` has already passed :meth:`RestrictedUnpickler.find_class`."""
    if base is object:
        return object.__new__(cls)
    raise pickle.UnpicklingError(f"reconstructing {cls!r} from {base!r} is not allowed")


def read_vecnormalize_stats(path: str | Path, trust_pickle: bool = False) -> dict[str, Any] | None:
    """The observation normalisation of a zoo ``vecnormalize.pkl`` as
    :func:`agents.model_io.obs_rms_meta` writes it (None if it does not normalise observations)."""
    raw = Path(path).read_bytes()
    try:
        if trust_pickle:
            vn = pickle.loads(raw)  # noqa: S301 (the user trusts the file)
        else:
            vn = RestrictedUnpickler(io.BytesIO(raw)).load()
    except pickle.UnpicklingError as exc:
        raise _refuse(path, f"a VecNormalize file with {exc}") from None
    except (EOFError, ValueError, TypeError, AttributeError) as exc:
        raise UserError(f"{str(path)!r} cannot be read: {exc}") from None
    try:
        if not vn.norm_obs:
            return None
        rms = vn.obs_rms
        return {"mean": np.asarray(rms.mean, dtype=np.float64).tolist(),
                "var": np.asarray(rms.var, dtype=np.float64).tolist(), "count": float(rms.count),
                "clip_obs": float(vn.clip_obs), "epsilon": float(vn.epsilon)}
    except AttributeError as exc:
        raise UserError(f"{str(path)!r} is not a VecNormalize file: {exc}") from None
