"""Two kinematic point masses (single integrators, ``x' = u``): the minimal system folder of
``docs/adding-a-system.md``, kept in the tests to prove the recipe. Registered by
``tests/conftest.py`` with :func:`findpath_env.register_systems`, it gets its Gymnasium id
(``FindPath2Kinematic-v0``, env and vector classes built from its spec), its PettingZoo env and
every check of ``tests/test_systems_generic.py`` by being this one folder: the maths and spec
(:mod:`kinematic_points.kinematic`) and its scenarios (``scenarios/``)."""

from kinematic_points import kinematic

#: the systems of this folder (read by findpath_env.register_systems)
SPECS = (kinematic.SPEC,)
