"""findpath: the Liapunov findpath problem as RL environments.

Importing the package registers every system's env id with Gymnasium, read off the system
folders (:mod:`findpath_env.systems`): ``FindPath2Point-v0``, ``FindPath2Arm-v0`` and
``FindPathNPoint-v0`` (``num_objects`` 2..8); ``gymnasium.make("findpath_env:FindPath2Arm-v0")``
imports it on the fly. Every id has a ``vector_entry_point``: ``gymnasium.make_vec(id,
num_envs=N)`` builds the native batched :class:`~findpath_env.envs.vector.FindPathVectorEnv`.
:func:`register_systems` adds a system folder from outside the package (docs/adding-a-system.md).
"""

from gymnasium.envs.registration import register, registry

from findpath_env._version import __version__
from findpath_env.systems import SPECS, SystemSpec, add_folder

__all__ = ["__version__", "register_systems"]


def _register(spec: SystemSpec) -> None:
    """Register ``spec``'s env id (once): its own env class if the spec names one, else the class
    :mod:`findpath_env.envs.from_spec` builds from the spec; the native vector env beside it."""
    if not spec.env_id or spec.env_id in registry:
        return
    stem = spec.class_stem
    if spec.env_entry_point:
        entry, vector = spec.env_entry_point, f"findpath_env.envs.vector:{stem}VectorEnv"
    else:
        entry = f"findpath_env.envs.from_spec:{stem}Env"
        vector = f"findpath_env.envs.from_spec:{stem}VectorEnv"
    register(id=spec.env_id, entry_point=entry, vector_entry_point=vector)


def register_systems(package: str) -> tuple[SystemSpec, ...]:
    """Add the system folder ``package`` (an importable package declaring ``SPECS``, as the
    folders of :mod:`findpath_env.systems` do) and register its env ids; its specs. What the
    folder does not bring (an env class, a PettingZoo module) the env layer builds from its
    spec, and every generic check of ``tests/test_systems_generic.py`` covers it."""
    specs = add_folder(package)
    for spec in specs:
        _register(spec)
    return specs


for _spec in SPECS.values():
    _register(_spec)
