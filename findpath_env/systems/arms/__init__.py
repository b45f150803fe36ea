"""Two planar revolute–prismatic arms (the paper's Section 4), with joint and speed limits:
:mod:`~findpath_env.systems.arms.arm` holds the maths (dynamics, the antitargets V1-V6 / W1-W6,
L, its gradient, the control law with its speed barriers and saturation), the task's view and the
``KernelMaths`` the compiled kernels inline; ``FindPath2Arm-v0`` / ``two_arm_v0``.
"""

from findpath_env.systems.arms import arm

#: the systems of this folder (discovered by findpath_env.systems.registry)
SPECS = (arm.SPEC,)
