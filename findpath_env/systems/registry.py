"""The systems are discovered, not listed: every sub-package of :mod:`findpath_env.systems` is one
system family (its maths, spec, layout and docstring page in one folder), and declares the
systems it holds as ``SPECS``, a tuple of :class:`~findpath_env.systems.spec.SystemSpec`. Adding a
family is adding its folder (as VMAS loads a scenario by its file name); ``docs/adding-a-system.md``
has the recipe. A folder outside the package (a user's system, or the minimal one the tests
carry) is added by its import name with :func:`findpath_env.register_systems`."""

from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType

from findpath_env.systems.spec import SystemSpec


def folder_specs(module: ModuleType) -> tuple[SystemSpec, ...]:
    """The ``SPECS`` a system folder (an imported package) declares; anything else than a
    tuple of :class:`SystemSpec` is an error naming the folder."""
    declared = getattr(module, "SPECS", None)
    if not isinstance(declared, tuple) or not all(isinstance(s, SystemSpec) for s in declared):
        raise TypeError(f"system folder {module.__name__} must define SPECS, a tuple of "
                        f"SystemSpec, got {declared!r}")
    return declared


def discover(package: str) -> list[SystemSpec]:
    """The specs of every sub-package of ``package`` (its ``SPECS``), in folder-name order; a
    sub-package without ``SPECS`` is an error naming it."""
    root = importlib.import_module(package)
    specs: list[SystemSpec] = []
    for info in sorted(pkgutil.iter_modules(root.__path__), key=lambda m: m.name):
        if info.ispkg:
            specs.extend(folder_specs(importlib.import_module(f"{package}.{info.name}")))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"system names must be unique across folders, got {names}")
    return specs
