"""One policy shared by every object of ``FindPathNPoint-v0``, whose input does not depend on N.

Each object is one row: its own view of the scene (:func:`findpath_env.systems.point_masses.
npoint.observe_views`: its position relative to its target and its velocity, then per other
object ``j`` the relative position ``x_j - x_k``, the relative velocity and ``x_k - p_j``)
rearranged into a fixed-size input, the *agent row*::

    own (2 dim) | others, padded to MAX_OTHERS blocks of 3 dim | mask (MAX_OTHERS)

scaled by :data:`POSITION_SCALE` and :data:`VELOCITY_SCALE` (fixed, so the 0/1 mask and the
padding keep their meaning: no running observation statistics). In the plane every vector of a
row, and the row's action, is in the object's own frame (:func:`frames`: x towards its target):
the scene's law is the same in every rotated copy, so a frame-relative rule such as "veer left
of the way to the target when blocked" is one constant for the policy instead of a rotation it
would have to learn (a fixed veer of this kind already lifts the expert at N = 4 from 72 % to
82 %: ``docs/research/shared-policy.md``). In space the rows stay in the world frame. :class:`AgentSetExtractor`
embeds each other object with one shared MLP and pools the embeddings by masked mean and max
(Deep Sets, as GCBF+ and MACBF pool their neighbours): the policy's output does not depend on
the order of the others, nor its input size on N, so a policy trained at N <= 4 acts at any
N = 2..8.

:class:`AgentRowsVectorEnv` turns native ``FindPathNPoint-v0`` vector envs (one or several,
with different N: a mixture over N) into a Gymnasium vector env of agent rows, so SB3 trains
the shared policy with its own rollout buffers (every row a sub-env: parameter sharing, as
SuperSuit's ``pettingzoo_env_to_vec_env`` does for PettingZoo). Every object of a scene gets
the scene's reward (the team's: its success, its safety, its shaping of the whole Liapunov
function) and the scene's termination. The envs run in expert-in-the-loop mode: each row's
action is a residual on its object's part of the Liapunov law.

Training: the ``shared_policy`` key of a hyperparameter block (``configs/hyperparams/
ppo_shared.yml``): ``{objects: [3, 4]}`` trains on scenes of 3 and 4 objects (``n_envs``
scenes of each), ``true`` on the block's ``num_objects``. The model's ``findpath.json`` says
``shared_policy: true``; ``findpath eval`` then runs it at the env's N (``--env-kwargs
num_objects=6``) through :func:`shared_act`.
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from findpath_env.systems.point_masses import npoint

#: others an agent row has room for: N <= 8 (``FindPathNPoint-v0``'s range)
MAX_OTHERS = 7
#: positions (relative to targets and to each other) in units of this: the arena's scale
POSITION_SCALE = 20.0
#: velocities in units of this: the objects' speeds under the bound
VELOCITY_SCALE = 5.0


def row_size(dim: int) -> int:
    """Length of an agent row in ``dim`` dimensions."""
    return 2 * dim + MAX_OTHERS * (3 * dim + 1)


def row_space(dim: int) -> spaces.Box:
    """The observation space of an agent row (what a shared-policy model takes)."""
    return spaces.Box(-np.inf, np.inf, (row_size(dim),), dtype=np.float32)


def frames(obs: np.ndarray, num_objects: int, dim: int) -> np.ndarray | None:
    """Each object's own frame ``(R N, 2, 2)`` in the plane: rows ``e`` (the unit vector from it
    to its target) and ``e`` turned by +90 degrees, so ``frame @ v`` is ``v`` in the object's
    frame (the identity for an object at its target). None in space, whose rows stay in the
    world frame."""
    if dim != 2:
        return None
    n = int(num_objects)
    views = np.asarray(obs, dtype=np.float64).reshape(-1, n, 2 * (3 * n - 1))
    to_target = -views[..., :2].reshape(-1, 2)
    norm = np.linalg.norm(to_target, axis=-1, keepdims=True)
    e = np.where(norm > 1e-9, to_target / np.maximum(norm, 1e-9), [1.0, 0.0])
    return np.stack([e, np.stack([-e[:, 1], e[:, 0]], axis=-1)], axis=1)


def to_world(actions: np.ndarray, frame: np.ndarray | None) -> np.ndarray:
    """Actions ``(R N, dim)`` given in each object's frame (:func:`frames`) in the world's."""
    if frame is None:
        return actions
    return np.einsum("rji,rj->ri", frame, actions).astype(np.float32)


def agent_rows(obs: np.ndarray, num_objects: int, dim: int,
               frame: np.ndarray | None = None) -> np.ndarray:
    """Agent rows ``(R N, row_size(dim))`` float32 of centralised observations ``(R, N view)``:
    row ``r N + k`` is object ``k`` of scene ``r`` (see the module docstring), every vector
    turned into the object's own ``frame`` (:func:`frames`) if one is given."""
    n, D = int(num_objects), int(dim)
    if not 2 <= n <= MAX_OTHERS + 1:
        raise ValueError(f"num_objects must be in 2..{MAX_OTHERS + 1} for a shared policy, got {n}")
    views = np.asarray(obs, dtype=np.float32).reshape(-1, n, D * (3 * n - 1))
    if frame is not None:  # every dim-vector of a view into its object's frame
        vectors = views.reshape(-1, 3 * n - 1, D).astype(np.float64)
        views = np.einsum("rij,rvj->rvi", frame, vectors).astype(np.float32).reshape(views.shape)
    rows = np.zeros((views.shape[0], n, row_size(D)), dtype=np.float32)
    rows[..., :D] = views[..., :D] / POSITION_SCALE
    rows[..., D:2 * D] = views[..., D:2 * D] / VELOCITY_SCALE
    others = views[..., 2 * D:].reshape(views.shape[0], n, n - 1, 3, D)
    scale = np.array([POSITION_SCALE, VELOCITY_SCALE, POSITION_SCALE], dtype=np.float32)
    block = rows[..., 2 * D:2 * D + MAX_OTHERS * 3 * D].reshape(views.shape[0], n, MAX_OTHERS, 3, D)
    block[:, :, :n - 1] = others / scale[:, None]
    rows[..., 2 * D + MAX_OTHERS * 3 * D:2 * D + MAX_OTHERS * 3 * D + n - 1] = 1.0
    return rows.reshape(-1, row_size(D))


class AgentSetExtractor(BaseFeaturesExtractor):
    """Features of an agent row that do not depend on the number or order of the others: the
    own block, and the masked mean and max of one MLP's embeddings of the others."""

    def __init__(self, observation_space: spaces.Box, dim: int = 2, hidden: int = 64):
        super().__init__(observation_space, features_dim=2 * dim + 2 * hidden)
        if observation_space.shape != (row_size(dim),):
            raise ValueError(f"AgentSetExtractor(dim={dim}) needs agent rows of shape "
                             f"({row_size(dim)},), got {observation_space.shape}")
        self.dim, self.other = dim, 3 * dim
        self.embed = th.nn.Sequential(th.nn.Linear(self.other, hidden), th.nn.Tanh(),
                                      th.nn.Linear(hidden, hidden), th.nn.Tanh())

    def forward(self, rows: th.Tensor) -> th.Tensor:
        own = rows[:, :2 * self.dim]
        start = 2 * self.dim
        others = rows[:, start:start + MAX_OTHERS * self.other].reshape(-1, MAX_OTHERS, self.other)
        mask = rows[:, start + MAX_OTHERS * self.other:].unsqueeze(-1)
        h = self.embed(others) * mask
        mean = h.sum(1) / mask.sum(1).clamp(min=1.0)
        largest = (h - (1.0 - mask) * 1e6).max(1).values
        return th.cat([own, mean, largest], dim=1)


class AgentRowsVectorEnv(gym.vector.VectorEnv):
    """Native ``FindPathNPoint-v0`` vector envs (expert in the loop) as one vector env of agent
    rows: ``sum(E_i N_i)`` rows, actions ``(rows, dim)``, each scene's reward and end on all its
    rows (see the module docstring)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, envs: Sequence[gym.vector.VectorEnv]):
        from findpath_env.envs.vector import template_env

        if not envs:
            raise ValueError("AgentRowsVectorEnv needs at least one vector env")
        self.envs = list(envs)
        templates = [template_env(e) for e in self.envs]
        if any(getattr(t, "system_name", None) != npoint.NAME for t in templates):
            raise ValueError("a shared policy acts on FindPathNPoint-v0 envs only")
        if not all(t.expert_in_the_loop for t in templates):
            raise ValueError("a shared policy is a residual on the expert: the envs must run "
                             "with expert_in_the_loop=True")
        dims = {t.dim for t in templates}
        if len(dims) != 1:
            raise ValueError(f"the envs of a shared policy must share dim, got {sorted(dims)}")
        self.dim = dims.pop()
        self.objects = [t.num_objects for t in templates]
        self.scenes = [e.num_envs for e in self.envs]
        self.num_envs = sum(n * e for n, e in zip(self.objects, self.scenes))
        self.single_observation_space = row_space(self.dim)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.dim,), dtype=np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space,
                                                              self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        # rows of env i: [start_i, start_i + E_i N_i)
        self._starts = np.cumsum([0] + [n * e for n, e in zip(self.objects, self.scenes)])
        self._frames: list[np.ndarray | None] = [None] * len(self.envs)

    def _rows(self, obs_list: list[np.ndarray]) -> np.ndarray:
        """The rows of the envs' observations, each in its object's frame (kept for the
        actions of the next step)."""
        self._frames = [frames(o, n, self.dim) for o, n in zip(obs_list, self.objects)]
        return np.concatenate([agent_rows(o, n, self.dim, f)
                               for o, n, f in zip(obs_list, self.objects, self._frames)])

    def _spread(self, values: list[np.ndarray]) -> np.ndarray:
        """Per-scene arrays ``(E_i, ...)`` of each env as per-row arrays (each scene's value on
        its N rows)."""
        return np.concatenate([np.repeat(np.asarray(v), n, axis=0)
                               for v, n in zip(values, self.objects)])

    def _info(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        """The envs' vector infos as one, each scene's entries on its rows (the entries all the
        envs have in the same shape: SB3 reads ``is_success`` and the episode's end)."""
        keys = set().union(*infos)
        out: dict[str, Any] = {}
        for key in keys:
            parts = [info.get(key) for info in infos]
            if any(p is None for p in parts):
                continue
            if all(isinstance(p, dict) for p in parts):
                common = set.intersection(*(set(p) for p in parts))
                out[key] = self._info([{k: p[k] for k in common} for p in parts])
            elif all(isinstance(p, np.ndarray) and p.ndim >= 1 and p.shape[1:] == parts[0].shape[1:]
                     for p in parts):  # per-object arrays of scenes of different N are left out
                out[key] = self._spread(parts)
        return out

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        mask = None if options is None else options.get("reset_mask")
        obs, infos = [], []
        offset = 0
        for i, env in enumerate(self.envs):
            env_seed = None if seed is None else int(seed) + offset
            offset += self.scenes[i]
            env_options = None
            if mask is not None:
                rows = np.asarray(mask)[self._starts[i]:self._starts[i + 1]]
                env_options = {"reset_mask": rows.reshape(self.scenes[i], -1).any(axis=1)}
            o, info = env.reset(seed=env_seed, options=env_options)
            obs.append(o)
            infos.append(info)
        return self._rows(obs), self._info(infos)

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, self.dim)
        obs, rewards, terms, truncs, infos = [], [], [], [], []
        for i, env in enumerate(self.envs):
            part = to_world(a[self._starts[i]:self._starts[i + 1]], self._frames[i])
            part = part.reshape(self.scenes[i], -1)
            o, r, te, tr, info = env.step(part)
            obs.append(o)
            rewards.append(r)
            terms.append(te)
            truncs.append(tr)
            infos.append(info)
        return (self._rows(obs), self._spread(rewards).astype(np.float64),
                self._spread(terms).astype(bool), self._spread(truncs).astype(bool),
                self._info(infos))

    def close(self, **kwargs) -> None:
        for env in self.envs:
            env.close()


def shared_act(model, num_objects: int, dim: int):
    """``act(central_obs (R, N view)) -> actions (R, dim N)`` of a shared-policy model on
    scenes of ``num_objects`` objects (every object's row through the one policy)."""
    def act(obs: np.ndarray) -> np.ndarray:
        frame = frames(obs, num_objects, dim)
        actions, _ = model.predict(agent_rows(obs, num_objects, dim, frame), deterministic=True)
        world = to_world(np.asarray(actions, dtype=np.float32), frame)
        return world.reshape(len(obs), num_objects * dim)
    return act
