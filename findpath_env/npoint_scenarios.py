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
    DIMS, NPointSystem, check_dim, check_num_objects, maths, n_params, param_blocks,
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
#: optional keys: ``dim`` (2 when absent; a file of one dimension serves only that dimension)
OPTIONAL = {"description", "dim", "layout"}
#: where the targets lie: on a ring (in the plane z = 0 in space) or on a sphere (space only)
LAYOUTS = {2: ("ring",), 3: ("sphere", "ring")}


#: the packaged distribution of each dimension (``configs/scenarios/``)
FILES = {2: "npoint_random.yaml", 3: "npoint3_random.yaml"}


def default_path(dim: int = 2) -> Path:
    """The packaged distribution of ``dim`` dimensions: :data:`FILES`."""
    return config_dir() / "scenarios" / FILES[check_dim(dim)]


def sphere_directions(n: int) -> np.ndarray:
    """``n`` unit vectors spread over the sphere (the Fibonacci lattice), ordered from the top
    down, so that direction ``(i + n // 2) mod n`` lies across the sphere from ``i``."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - np.sqrt(5.0)) * k
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def _min_separation(directions: np.ndarray) -> float:
    d = np.linalg.norm(directions[:, None] - directions[None], axis=-1)
    return float(d[~np.eye(len(directions), dtype=bool)].min())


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
    ``(N, dim)``. ``dim`` 2: targets on a ring of radius ``ring_radius``; 3: on a sphere of
    that radius (:func:`sphere_directions`)."""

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
    dim: int = 2
    layout: str = "ring"

    @property
    def n_steps(self) -> int:
        """RK4 steps in ``[0, t_final]``."""
        return step_count(self.t_final, self.dt)

    @property
    def system(self) -> NPointSystem:
        return NPointSystem(self.num_objects, self.dim)

    @staticmethod
    def blocker(i: int, n: int) -> int:
        """The object whose target lies across object ``i``'s nominal straight path."""
        return (i + n // 2) % n

    def nominal(self) -> tuple[np.ndarray, np.ndarray]:
        """Target centres and start positions ``(N, dim)`` each, before the jitter."""
        n = self.num_objects
        if self.layout == "ring":
            angle = 2 * np.pi * np.arange(n) / n
            targets = self.ring_radius * np.stack([np.cos(angle), np.sin(angle)]
                                                  + [np.zeros(n)] * (self.dim - 2), axis=-1)
        else:
            targets = self.ring_radius * sphere_directions(n)
        blocking = targets[[self.blocker(i, n) for i in range(n)]]
        away = blocking - targets
        starts = blocking + self.start_distance * away / np.linalg.norm(away, axis=-1, keepdims=True)
        return targets, starts

    def params(self, targets: np.ndarray) -> np.ndarray:
        """Parameter vectors ``(k, 2N^2 + 2 dim N)`` for target centres ``(k, N, dim)``."""
        n, dim = self.num_objects, self.dim
        m = maths(dim)
        targets = np.asarray(targets, dtype=np.float64)
        if targets.ndim != 3 or targets.shape[1:] != (n, dim):
            raise ValueError(f"targets must have shape (k, {n}, {dim}) for num_objects={n}, "
                             f"dim={dim}, got {targets.shape}")
        p = np.empty((targets.shape[0], n_params(n, dim)))
        blocks = param_blocks(n, dim)
        p[:, blocks.targets] = targets.reshape(-1, dim * n)
        p[:, blocks.target_radii] = self.target_radius
        p[:, blocks.avoidance_radii] = self.avoidance_radius
        for i in range(n):
            for j in range(n):
                if j != i:
                    k = m.beta_index(n, i, j)
                    p[:, k], p[:, k + 1] = self.beta_target[i], self.beta_object[i]
            d = m.damping_index(n, i)
            p[:, d:d + dim] = self.convergence[i]
        return p

    def _candidates(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Parameters and states of candidates from uniforms ``u`` ``(k, 3 dim N)`` in [0, 1).
        In space the across-path jitter is a square across the path (both perpendiculars)."""
        n, dim = self.num_objects, self.dim
        k = u.shape[0]
        sym = 2.0 * u.reshape(k, 3, n, dim) - 1.0  # (k, field, object, component) in [-1, 1)
        targets0, starts0 = self.nominal()
        along = targets0 - starts0
        along /= np.linalg.norm(along, axis=-1, keepdims=True)  # (N, dim) unit, start -> target
        if dim == 2:
            across = (np.stack([-along[:, 1], along[:, 0]], axis=-1),)
        else:  # two unit perpendiculars of the path
            ref = np.where(np.abs(along[:, 2:]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
            first = np.cross(along, ref)
            first /= np.linalg.norm(first, axis=-1, keepdims=True)
            across = (first, np.cross(along, first))
        targets = targets0 + self.target_jitter * sym[:, 0]
        pos = starts0 + self.start_jitter[0] * sym[:, 1, :, :1] * along
        vel = self.velocity_jitter[0] * sym[:, 2, :, :1] * along
        for c, direction in enumerate(across, start=1):
            pos = pos + self.start_jitter[1] * sym[:, 1, :, c:c + 1] * direction
            vel = vel + self.velocity_jitter[1] * sym[:, 2, :, c:c + 1] * direction
        states = np.stack([x for c in range(dim) for x in (pos[..., c], vel[..., c])], axis=-1)
        return self.params(targets), states.reshape(k, 2 * dim * n)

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
        width = 3 * self.dim * self.num_objects
        return self._until_admissible(n, lambda todo: self._candidates(rng.random((todo.size, width))))

    def sample_each(self, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """One admissible sample per generator: row ``k`` equals ``sample(rngs[k], 1)`` (the
        same draws in the same order), admissibility checked for all rows at once (the vector
        env's resets)."""
        width = 3 * self.dim * self.num_objects

        def draw(todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            u = np.empty((todo.size, width))
            for j, k in enumerate(todo.tolist()):
                rngs[k].random(out=u[j])  # the same draws as rngs[k].random((1, width))
            return self._candidates(u)

        return self._until_admissible(len(rngs), draw)

    def _until_admissible(self, n: int, draw) -> tuple[np.ndarray, np.ndarray]:
        return rejection_sample(
            n, draw, self.admissible, (n_params(self.num_objects, self.dim),
                                       2 * self.dim * self.num_objects),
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
        dim = self.dim
        s = np.asarray(states, dtype=np.float64).reshape(-1, n, 2 * dim)
        p = np.asarray(params, dtype=np.float64)
        blocks = param_blocks(n, dim)
        pos, targets = s[:, :, 0::2], p[:, blocks.targets].reshape(-1, n, dim)
        rp = p[:, blocks.target_radii]
        pairs = [(i, j) for i in range(n) for j in range(n) if j > i]
        if dim == 2:  # the planar sums as they always were (np.hypot)
            def norm(v):
                return np.hypot(*np.moveaxis(v, -1, 0))
        else:
            def norm(v):
                return np.linalg.norm(v, axis=-1)
        for i, j in pairs:
            ok &= norm(pos[:, i] - pos[:, j]) > 2.0 * self.object_radius
            ok &= norm(targets[:, i] - targets[:, j]) > rp[:, i] + rp[:, j]
        centroid = targets.mean(axis=1)
        ok &= np.all(norm(pos - centroid[:, None]) < self.arena_radius, axis=-1)
        for i in range(n):
            blocked = np.zeros_like(ok)
            for j in range(n):
                if j != i:
                    if dim == 2:
                        d = point_segment_distance(targets[:, j, 0], targets[:, j, 1], pos[:, i, 0],
                                                   pos[:, i, 1], targets[:, i, 0], targets[:, i, 1])
                    else:
                        d = _segment_gap(targets[:, j], pos[:, i], targets[:, i])
                    blocked |= d < rp[:, j]
            ok &= blocked
        return ok


def _segment_gap(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from the points ``q`` to the segments ``[a, b]`` (rows ``(k, dim)``)."""
    d = b - a
    t = np.clip(np.sum((q - a) * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300), 0, 1)
    return np.linalg.norm(q - (a + t[:, None] * d), axis=-1)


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


def scenario_dim(data: Mapping[str, Any], source: str) -> int:
    """A distribution mapping's ``dim`` (2 when absent), or a ScenarioError naming the allowed
    values."""
    dim = data.get("dim", 2)
    if isinstance(dim, bool) or not isinstance(dim, int) or dim not in DIMS:
        raise ScenarioError(f"{source}: dim must be one of {', '.join(map(str, DIMS))}, got {dim!r}")
    return dim


def npoint_distribution_from_dict(num_objects, data: Mapping[str, Any],
                                  source: str = "npoint distribution") -> NPointDistribution:
    """Validate a complete mapping (the YAML's keys) for ``num_objects`` objects."""
    n = check_num_objects(num_objects)
    data = check_mapping(data, source)
    check_known_keys(data, KEYS | OPTIONAL, source)
    missing = sorted(KEYS - OPTIONAL - set(data))
    if missing:
        raise ScenarioError(f"{source}: missing key(s) {missing}")
    dim = scenario_dim(data, source)
    widths = dict(PER_OBJECT, convergence=dim)
    per = {k: _per_object(data[k], n, w, k) for k, w in widths.items()}
    pos = {k: _positive(data, k) for k in POSITIVE}
    jitter = check_number(data["target_jitter"], "target_jitter")
    if jitter < 0:
        raise ScenarioError(f"target_jitter must be >= 0, got {jitter!r}")
    max_tries = data["max_tries"]
    if isinstance(max_tries, bool) or not isinstance(max_tries, int) or max_tries < 1:
        raise ScenarioError(f"max_tries must be an integer >= 1, got {max_tries!r}")
    rp = float(per["target_radius"].max())
    layout = data.get("layout", LAYOUTS[dim][0])
    if layout not in LAYOUTS[dim]:
        raise ScenarioError(f"{source}: layout must be one of {LAYOUTS[dim]} for dim={dim}, "
                            f"got {layout!r}")
    if layout == "ring":
        ring = max(pos["ring_radius_min"], (rp + pos["lane"] / 2) / math.sin(math.pi / n))
    else:  # neighbouring targets on the sphere at least `lane` apart, as on the ring
        ring = max(pos["ring_radius_min"], (2 * rp + pos["lane"]) / _min_separation(sphere_directions(n)))
    return NPointDistribution(
        name=str(data["name"]), num_objects=n, **per, ring_radius=ring,
        start_distance=pos["start_distance"], arena_radius=ring + pos["arena_margin"],
        target_jitter=jitter, start_jitter=_jitter_pair(data, "start_jitter"),
        velocity_jitter=_jitter_pair(data, "velocity_jitter"), dt=pos["dt"],
        t_final=pos["t_final"],
        frame_skip=check_frame_skip(data["frame_skip"], step_count(pos["t_final"], pos["dt"])),
        control_bound=pos["control_bound"], object_radius=pos["object_radius"],
        success_tolerance=pos["success_tolerance"], success_speed=pos["success_speed"],
        max_tries=max_tries, description=str(data.get("description", "")), dim=dim,
        layout=layout,
    )


def load_npoint_distribution(num_objects, overrides: Mapping[str, Any] | str | os.PathLike | None = None,
                             dim: int = 2) -> NPointDistribution:
    """The packaged distribution of ``dim`` dimensions (:func:`default_path`) for
    ``num_objects`` (an integer in 2..8), with ``overrides`` (a mapping or a YAML path of some
    of its keys) applied on top. Per-object fields take one value for all objects or a list of
    N. Overrides of another dimension (their ``dim``) are a ScenarioError."""
    n = check_num_objects(num_objects)
    dim = check_dim(dim)
    path = default_path(dim)
    data = dict(check_mapping(load_yaml(path, "npoint distribution file"), str(path)))
    source = str(path)
    if overrides is not None:
        if isinstance(overrides, (str, os.PathLike)):
            source = str(overrides)
            overrides = load_yaml(overrides, "npoint distribution file")
        overrides = check_mapping(overrides, source)
        check_known_keys(overrides, KEYS | OPTIONAL, source)
        if "dim" in overrides and scenario_dim(overrides, source) != dim:
            raise ScenarioError(f"{source}: the scenario is of dim={overrides['dim']}, but the env "
                                f"has dim={dim} (allowed: the env's dim)")
        data.update(overrides)
    return npoint_distribution_from_dict(n, data, source)
