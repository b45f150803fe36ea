"""Point masses (the paper's Section 3): double integrators that must reach their own target disks
while avoiding the other objects and their targets.

* :mod:`~findpath_env.systems.point_masses.npoint` — N = 2..8 objects (docs/npoint.md): the maths
  once, for any N (``NPointSystem(n)``, the ``npoint`` spec, the N views of the observation), and
  the ``KernelMaths`` the compiled kernels inline; ``FindPathNPoint-v0`` / ``n_point_v0``.
* :mod:`~findpath_env.systems.point_masses.point` — the paper's two objects with its own names
  (``V1, V2, W1, W2``; the scenario YAML's ``p1, p2, rap1, ...``) and the 14-number observation of
  ``FindPath2Point-v0``; the compiled kernels run it as the N-point maths with N = 2 (the same
  floating-point operations in the same order).
"""

from findpath_env.systems.point_masses import npoint, point

#: the systems of this folder (discovered by findpath_env.systems.registry)
SPECS = (point.SPEC, npoint.SPEC)
