"""Gymnasium environments and their native vector versions.

``FindPath2Point-v0`` (:class:`FindPath2PointEnv`), ``FindPath2Arm-v0`` (:class:`FindPath2ArmEnv`)
and ``FindPathNPoint-v0`` (:class:`FindPathNPointEnv`, N = 2..8), vectorised by
:class:`~findpath_env.envs.vector.FindPathVectorEnv`; they step through the task kernels of
:mod:`findpath_env.envs.task` (one kernel for every system and number of objects).
"""

from findpath_env.envs.arm import FindPath2ArmEnv
from findpath_env.envs.npoint import FindPathNPointEnv
from findpath_env.envs.point import FindPath2PointEnv

__all__ = ["FindPath2ArmEnv", "FindPath2PointEnv", "FindPathNPointEnv"]
