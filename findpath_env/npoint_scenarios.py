r"""Seeded random scenarios of N point masses (N = 2..8), generalising Example 1 and the
``point_random`` tier (docs/npoint.md#random-scenarios-for-every-n).

:func:`load_npoint_distribution` builds an :class:`NPointDistribution` for ``num_objects`` from
the packaged ``configs/scenarios/npoint_random.yaml``, with optional overrides (a mapping or a
YAML path, validated field by field). :meth:`NPointDistribution.sample` draws ``n`` scenarios at
once: parameters ``(n, 2N^2 + 4N)`` (:mod:`findpath_env.systems.point_masses.npoint` layout) and initial
states ``(n, 4N)``; inadmissible candidates are redrawn (:meth:`NPointDistribution.admissible`),
so every sample is inside the Liapunov domain, clear on real geometry, has disjoint targets, lies
inside the arena and has every object's straight path to its target blocked by another target.

Geometry: targets at angles ``2 pi i / N`` on a ring of radius ``ring_radius``; object ``i``
starts ``start_distance`` beyond the target of ``blocker(i) = (i + N // 2) mod N`` on the line
from its own target through that one. For N = 2 these are Example 1's ``(-25, 0)``, ``(25, 0)``
and ``(12, 0)``, ``(-12, 0)``, and the jitter boxes are the ``point_random`` tier's.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from findpath_env.geometry import point_segment_distance
from findpath_env.random_scenarios import rejection_sample
from findpath_env.scenario import (
    ScenarioError, check_frame_skip, check_known_keys, check_mapping, check_number, config_dir,
    load_yaml, step_count,
)
from findpath_env.systems.point_masses.npoint import (
    NPointSystem, beta_index, check_num_objects, damping_index, n_params, param_blocks,
)

#: per-object fields: name -> values per object (convergence: a pair)
PER_OBJECT = {"target_radius": 1, "avoidance_radius": 1, "beta_target": 1, "beta_object": 1,
              "convergence": 2}
#: scalar fields that must be > 0 (the jitters may be 0)
POSITIVE = ("dt", "t_final", "control_bound", "object_radius", "success_tolerance",
            "success_speed", "ring_radius_min", "lane", "start_distance", "arena_margin")
PAIRS = ("start_jitter", "velocity_jitter")  # (along, across) the nominal path, >= 0
KEYS = {"name", "description", "frame_skip", "target_jitter", "max_tries", *PER_OBJECT,
        *POSITIVE, *PAIRS}


def default_path() -> Path:
    return config_dir() / "scenarios" / "npoint_random.yaml"


def _per_object(value: Any, n: int, width: int, field: str) -> np.ndarray:
    """``(n,)`` (``width`` 1) or ``(n, width)`` positive numbers from one value or one per
    object; a ScenarioError naming ``field`` and the expected length otherwise."""
    one = "a number" if width == 1 else f"a list of {width} numbers"
    expected = f"{one} or a list of {n} such values (one per object, num_objects={n})"
    if width == 1 and not isinstance(value, (list, tuple)):
        values = [value] * n
    elif width > 1 and isinstance(value, (list, tuple)) and len(value) == width and \
            not any(isinstance(v, (list, tuple)) for v in value):
        values = [value] * n
    elif isinstance(value, (list, tuple)) and len(value) == n:
        values = list(value)
    else:
        got = f"a list of {len(value)}" if isinstance(value, (list, tuple)) else repr(value)
        raise ScenarioError(f"{field} must be {expected}, got {got}")
    out = np.empty((n, width))
    for i, v in enumerate(values):
        row = v if width > 1 else [v]
        if not isinstance(row, (list, tuple)) or len(row) != width:
            raise ScenarioError(f"{field}[{i}] must be {one}, got {v!r}")
        for k, x in enumerate(row):
            out[i, k] = check_number(x, f"{field}[{i}]")
            if not out[i, k] > 0:
                raise ScenarioError(f"{field}[{i}] must be > 0, got {x!r}")
    return out[:, 0] if width == 1 else out


@dataclass(frozen=True)
class NPointDistribution:
    """A seeded distribution of N-point scenarios; build it with :func:`load_npoint_distribution`.
    Arrays are per object: ``target_radius`` ... ``beta_object`` ``(N,)``, ``convergence``
    ``(N, 2)``."""

    name: str
    num_objects: int
    target_radius: np.ndarray
    avoidance_radius: np.ndarray
    beta_target: np.ndarray
    beta_object: np.ndarray
    convergence: np.ndarray
    ring_radius: float
    start_distance: float
    arena_radius: float
    target_jitter: float
    start_jitter: tuple[float, float]
    velocity_jitter: tuple[float, float]
    dt: float
    t_final: float
    frame_skip: int
    control_bound: float
    object_radius: float
    success_tolerance: float
    success_speed: float
    max_tries: int = 1000
    description: str = ""

    @property
    def n_steps(self) -> int:
        """RK4 steps in ``[0, t_final]``."""
        return step_count(self.t_final, self.dt)

    @property
    def system(self) -> NPointSystem:
        return NPointSystem(self.num_objects)

    @staticmethod
    def blocker(i: int, n: int) -> int:
        """The object whose target lies across object ``i``'s nominal straight path."""
        return (i + n // 2) % n

    def nominal(self) -> tuple[np.ndarray, np.ndarray]:
        """Target centres and start positions ``(N, 2)`` each, before the jitter."""
        n = self.num_objects
        angle = 2 * np.pi * np.arange(n) / n
        targets = self.ring_radius * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        blocking = targets[[self.blocker(i, n) for i in range(n)]]
        away = blocking - targets
        starts = blocking + self.start_distance * away / np.linalg.norm(away, axis=-1, keepdims=True)
        return targets, starts

    def params(self, targets: np.ndarray) -> np.ndarray:
        """Parameter vectors ``(k, 2N^2 + 4N)`` for target centres ``(k, N, 2)``."""
        n = self.num_objects
        targets = np.asarray(targets, dtype=np.float64)
        if targets.ndim != 3 or targets.shape[1:] != (n, 2):
            raise ValueError(f"targets must have shape (k, {n}, 2) for num_objects={n}, "
                             f"got {targets.shape}")
        p = np.empty((targets.shape[0], n_params(n)))
        blocks = param_blocks(n)
        p[:, blocks.targets] = targets.reshape(-1, 2 * n)
        p[:, blocks.target_radii] = self.target_radius
        p[:, blocks.avoidance_radii] = self.avoidance_radius
        for i in range(n):
            for j in range(n):
                if j != i:
                    k = beta_index(n, i, j)
                    p[:, k], p[:, k + 1] = self.beta_target[i], self.beta_object[i]
            d = damping_index(n, i)
            p[:, d:d + 2] = self.convergence[i]
        return p

    def _candidates(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Parameters and states of candidates from uniforms ``u`` ``(k, 6N)`` in [0, 1)."""
        n = self.num_objects
        k = u.shape[0]
        sym = 2.0 * u.reshape(k, 3, n, 2) - 1.0  # (k, field, object, component) in [-1, 1)
        targets0, starts0 = self.nominal()
        along = targets0 - starts0
        along /= np.linalg.norm(along, axis=-1, keepdims=True)  # (N, 2) unit, start -> target
        across = np.stack([-along[:, 1], along[:, 0]], axis=-1)
        targets = targets0 + self.target_jitter * sym[:, 0]
        pos = starts0 + self.start_jitter[0] * sym[:, 1, :, :1] * along \
            + self.start_jitter[1] * sym[:, 1, :, 1:] * across
        vel = self.velocity_jitter[0] * sym[:, 2, :, :1] * along \
            + self.velocity_jitter[1] * sym[:, 2, :, 1:] * across
        states = np.stack([pos[..., 0], vel[..., 0], pos[..., 1], vel[..., 1]], axis=-1)
        return self.params(targets), states.reshape(k, 4 * n)

    @property
    def safety_radius(self) -> float:
        """The real geometry's object radius (the task's ``safety_radius``)."""
        return self.object_radius

    @property
    def arrival_tolerance(self) -> float:
        """``arrival_time`` counts from the first time within this of the target centre: the
        success tolerance (as Example 1, whose arrival tolerance is FindPath2Point-v0's 1.4)."""
        return self.success_tolerance

    @property
    def base_params(self) -> np.ndarray:
        """The parameter vector ``(P,)`` at the nominal (unjittered) targets: its fixed entries
        (radii, beta, damping) are every sample's."""
        return self.params(self.nominal()[0][None])[0]

    def sample(self, rng: np.random.Generator, n: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """``n`` admissible samples: parameters ``(n, P)`` and initial states ``(n, 4N)``.
        Deterministic given ``rng``'s state; one batched draw per round, failed rows redrawn."""
        width = 6 * self.num_objects
        return self._until_admissible(n, lambda todo: self._candidates(rng.random((todo.size, width))))

    def sample_each(self, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """One admissible sample per generator: row ``k`` equals ``sample(rngs[k], 1)`` (the
        same draws in the same order), admissibility checked for all rows at once (the vector
        env's resets)."""
        width = 6 * self.num_objects

        def draw(todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            u = np.empty((todo.size, width))
            for j, k in enumerate(todo.tolist()):
                rngs[k].random(out=u[j])  # the same draws as rngs[k].random((1, width))
            return self._candidates(u)

        return self._until_admissible(len(rngs), draw)

    def _until_admissible(self, n: int, draw) -> tuple[np.ndarray, np.ndarray]:
        return rejection_sample(
            n, draw, self.admissible, (n_params(self.num_objects), 4 * self.num_objects),
            self.max_tries,
            f"{self.name} (num_objects={self.num_objects}): no admissible sample in "
            f"max_tries={self.max_tries} rounds; widen the ring (lane, ring_radius_min) or shrink "
            f"the radii and jitter")

    def admissible(self, states, params) -> np.ndarray:
        """Boolean ``(k,)`` for states ``(k, 4N)`` and parameters ``(k, P)``: every
        ``T_ij, O_ij > 0``, object discs apart, targets disjoint, inside the arena, and every
        object's straight path to its target centre through another object's target disk."""
        n = self.num_objects
        system = self.system
        ok = np.all(system.barriers(states, params) > 0.0, axis=-1)  # validates the shapes
        s = np.asarray(states, dtype=np.float64).reshape(-1, n, 4)
        p = np.asarray(params, dtype=np.float64)
        blocks = param_blocks(n)
        pos, targets = s[:, :, [0, 2]], p[:, blocks.targets].reshape(-1, n, 2)
        rp = p[:, blocks.target_radii]
        pairs = [(i, j) for i in range(n) for j in range(n) if j > i]
        for i, j in pairs:
            ok &= np.hypot(*(pos[:, i] - pos[:, j]).T) > 2.0 * self.object_radius
            ok &= np.hypot(*(targets[:, i] - targets[:, j]).T) > rp[:, i] + rp[:, j]
        centroid = targets.mean(axis=1)
        ok &= np.all(np.hypot(*np.moveaxis(pos - centroid[:, None], -1, 0)) < self.arena_radius,
                     axis=-1)
        for i in range(n):
            blocked = np.zeros_like(ok)
            for j in range(n):
                if j != i:
                    d = point_segment_distance(targets[:, j, 0], targets[:, j, 1], pos[:, i, 0],
                                               pos[:, i, 1], targets[:, i, 0], targets[:, i, 1])
                    blocked |= d < rp[:, j]
            ok &= blocked
        return ok


def _positive(data: Mapping, key: str) -> float:
    v = check_number(data[key], key)
    if not v > 0:
        raise ScenarioError(f"{key} must be > 0, got {data[key]!r}")
    return v


def _jitter_pair(data: Mapping, key: str) -> tuple[float, float]:
    v = data[key]
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ScenarioError(f"{key} must be a list of 2 numbers (along, across the path), got {v!r}")
    out = tuple(check_number(x, f"{key}[{k}]") for k, x in enumerate(v))
    if min(out) < 0:
        raise ScenarioError(f"{key} must be >= 0, got {v!r}")
    return out


def npoint_distribution_from_dict(num_objects, data: Mapping[str, Any],
                                  source: str = "npoint distribution") -> NPointDistribution:
    """Validate a complete mapping (the YAML's keys) for ``num_objects`` objects."""
    n = check_num_objects(num_objects)
    data = check_mapping(data, source)
    check_known_keys(data, KEYS, source)
    missing = sorted(KEYS - {"description"} - set(data))
    if missing:
        raise ScenarioError(f"{source}: missing key(s) {missing}")
    per = {k: _per_object(data[k], n, w, k) for k, w in PER_OBJECT.items()}
    pos = {k: _positive(data, k) for k in POSITIVE}
    jitter = check_number(data["target_jitter"], "target_jitter")
    if jitter < 0:
        raise ScenarioError(f"target_jitter must be >= 0, got {jitter!r}")
    max_tries = data["max_tries"]
    if isinstance(max_tries, bool) or not isinstance(max_tries, int) or max_tries < 1:
        raise ScenarioError(f"max_tries must be an integer >= 1, got {max_tries!r}")
    rp = float(per["target_radius"].max())
    ring = max(pos["ring_radius_min"], (rp + pos["lane"] / 2) / math.sin(math.pi / n))
    return NPointDistribution(
        name=str(data["name"]), num_objects=n, **per, ring_radius=ring,
        start_distance=pos["start_distance"], arena_radius=ring + pos["arena_margin"],
        target_jitter=jitter, start_jitter=_jitter_pair(data, "start_jitter"),
        velocity_jitter=_jitter_pair(data, "velocity_jitter"), dt=pos["dt"],
        t_final=pos["t_final"],
        frame_skip=check_frame_skip(data["frame_skip"], step_count(pos["t_final"], pos["dt"])),
        control_bound=pos["control_bound"], object_radius=pos["object_radius"],
        success_tolerance=pos["success_tolerance"], success_speed=pos["success_speed"],
        max_tries=max_tries, description=str(data.get("description", "")),
    )


def load_npoint_distribution(num_objects, overrides: Mapping[str, Any] | str | os.PathLike | None = None
                             ) -> NPointDistribution:
    """The packaged distribution (``configs/scenarios/npoint_random.yaml``) for ``num_objects``
    (an integer in 2..8), with ``overrides`` (a mapping or a YAML path of some of its keys)
    applied on top. Per-object fields take one value for all objects or a list of N."""
    n = check_num_objects(num_objects)
    data = dict(check_mapping(load_yaml(default_path(), "npoint distribution file"), str(default_path())))
    source = str(default_path())
    if overrides is not None:
        if isinstance(overrides, (str, os.PathLike)):
            source = str(overrides)
            overrides = load_yaml(overrides, "npoint distribution file")
        overrides = check_mapping(overrides, source)
        check_known_keys(overrides, KEYS, source)
        data.update(overrides)
    return npoint_distribution_from_dict(n, data, source)
