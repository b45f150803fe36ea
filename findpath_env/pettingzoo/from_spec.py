"""The PettingZoo env of every system, found or built from its spec.

:func:`module_of` gives the module a system's PettingZoo env lives in: the hand-written one its
spec names (``pettingzoo_module``: :mod:`~findpath_env.pettingzoo.two_point_v0` and the
others) or, for a system folder that brings none, one built here with
:func:`~findpath_env.pettingzoo.base.define_module` over the id's env class: ``<name>_v0`` with
``parallel_env``, ``env`` and ``raw_env``, one agent per object named by the spec.
"""

from __future__ import annotations

import importlib
import sys
from functools import cache
from types import ModuleType

from findpath_env.envs.from_spec import env_class
from findpath_env.pettingzoo.base import define_module
from findpath_env.systems import spec as system_spec


def module_of(name: str) -> ModuleType:
    """The PettingZoo module of the system called ``name`` (one of
    :data:`findpath_env.systems.SPECS`)."""
    spec = system_spec(name)
    if spec.pettingzoo_module:
        return importlib.import_module(spec.pettingzoo_module)
    return _built(name)


@cache
def _built(name: str) -> ModuleType:
    spec = system_spec(name)
    single = env_class(spec)
    env_name = f"{name}_v0"
    module = ModuleType(f"{__name__}.{env_name}", f"``{env_name}``: the objects of "
                        f"``{spec.env_id}`` as agents (built from its spec).\n\n"
                        f"{single.__doc__ or ''}")
    parallel_class, raw_env, env, parallel_env = define_module(
        env_name, single, spec.agent_prefix, module.__name__, module.__doc__)
    module.__dict__.update(raw_env=raw_env, env=env, parallel_env=parallel_env,
                           __all__=[parallel_class.__name__, "env", "parallel_env", "raw_env"])
    module.__dict__[parallel_class.__name__] = parallel_class
    sys.modules[module.__name__] = module  # the classes pickle by reference within a process
    return module
