"""The env classes of a system that brings none of its own: built from its spec.

A system folder (docs/adding-a-system.md) declares its spec and kernel maths; its Gymnasium id
(registered by :mod:`findpath_env`) then points here, at ``FindPath<Stem>Env`` and
``FindPath<Stem>VectorEnv`` for the id ``FindPath<Stem>-v0``, which this module builds on first
use (a module ``__getattr__``, as Gymnasium's entry points and pickle look classes up by name):
:class:`~findpath_env.envs.base.FindPathEnv` and
:class:`~findpath_env.envs.vector.FindPathVectorEnv` with the system's name, success defaults
and the folder's docstring. The paper's systems keep their hand-written classes (the ids'
documentation pages, :mod:`~findpath_env.envs.point` and friends) and the spec names them.
"""

from __future__ import annotations

import importlib
from functools import cache

from findpath_env.envs.base import FindPathEnv
from findpath_env.envs.vector import FindPathVectorEnv
from findpath_env.systems import SPECS, SystemSpec


def _spec_of(stem: str) -> SystemSpec | None:
    return next((s for s in SPECS.values() if s.env_id and s.class_stem == stem), None)


def env_class(spec: SystemSpec) -> type[FindPathEnv]:
    """The single env class of ``spec``'s id: the one its ``env_entry_point`` names, else the
    one built here."""
    if spec.env_entry_point:
        module, _, name = spec.env_entry_point.partition(":")
        return getattr(importlib.import_module(module), name)
    return _built_env_class(spec.name)


@cache
def _built_env_class(name: str) -> type[FindPathEnv]:
    spec = SPECS[name]
    if spec.variable_objects:
        raise TypeError(f"system {name!r} has a per-N layout: its family needs an env class "
                        f"of its own (env_entry_point), as npoint has")
    stem = spec.class_stem
    doc = (f"``{spec.env_id}``: the {name!r} system "
           f"(:mod:`{spec.maths.__name__}`), built from its spec.\n\n{spec.maths.__doc__ or ''}")
    return type(f"{stem}Env", (FindPathEnv,), {
        "__doc__": doc, "__module__": __name__, "__qualname__": f"{stem}Env",
        "system_name": name, "default_success": spec.success_defaults})


def vector_env_class(single: type[FindPathEnv]) -> type[FindPathVectorEnv]:
    """The native vector class of the single env class ``single``: the one defined for it (the
    paper's systems') or one built here."""
    for cls in FindPathVectorEnv.__subclasses__():
        if cls.single_env_class is single:
            return cls
    return _built_vector_class(single)


@cache
def _built_vector_class(single: type[FindPathEnv]) -> type[FindPathVectorEnv]:
    name = single.__name__[:-len("Env")] + "VectorEnv"
    return type(name, (FindPathVectorEnv,), {
        "__doc__": f"Native vector env of :class:`{single.__name__}`.", "__module__": __name__,
        "__qualname__": name, "single_env_class": single})


def __getattr__(attr: str):
    """``FindPath<Stem>Env`` / ``FindPath<Stem>VectorEnv`` of a registered system's id."""
    for suffix, vector in (("VectorEnv", True), ("Env", False)):
        if attr.endswith(suffix):
            spec = _spec_of(attr[:-len(suffix)])
            if spec is not None:
                single = env_class(spec)
                return vector_env_class(single) if vector else single
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")
