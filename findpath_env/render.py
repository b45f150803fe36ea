"""Drawing of both systems with matplotlib (Agg): one routine for everything.

* :func:`draw_scene` draws targets, antitargets, the objects / arms and their trails on a given
  ``Axes`` — used by the paper-reproduction figures (``findpath reproduce``);
* :func:`render_frame` renders one RGB frame ``(H, W, 3)`` uint8 for the environments'
  ``rgb_array`` mode, reusing one cached figure and canvas per frame size;
* :func:`scene_figure` (a titled :func:`draw_scene` figure) and :func:`series_figure` (stacked
  time-series :class:`Panel` s) build the report figures.

Colours: object / robot 1 is blue, 2 is orange (N point masses: matplotlib's ``tab10`` cycle,
:func:`colour`); everything is drawn in its owner's colour. The
antitargets of one object are the other's things: its target (filled disk), its avoidance disk
(points, dashed), its base disk (arms, hatched) and its moving link disk (arms, dashed). What
differs between the systems is read from their specs (:class:`findpath_env.systems.SystemSpec`:
``bases``, ``workspace_radius``, ``moving_disks``, ``moving_disk_name``, ``scene_instants``,
``object_label``); N point masses have their own scene (:func:`draw_npoint_scene`). Pure NumPy + matplotlib; nothing here imports the
agents or torch.
"""

from __future__ import annotations

import io
import textwrap
from dataclasses import dataclass
from typing import Callable, Sequence

import matplotlib

matplotlib.use("Agg")  # noqa: E402  (headless, before pyplot is touched anywhere)

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from findpath_env.records import footer
from findpath_env.systems import System, get_system
from findpath_env.systems.point_masses.npoint import dims_of, param_blocks

#: colour of object / robot 1 and 2
COLOURS = ("tab:blue", "tab:orange")
_BASE_GREY = "0.55"


def _param(system: System, params: np.ndarray, name: str) -> float:
    """One named entry of a ``(P,)`` parameter vector."""
    return float(params[system.param_names.index(name)])


def _pair(system: System, params: np.ndarray, a: str, b: str) -> np.ndarray:
    """The point ``(params[a], params[b])`` as a ``(2,)`` array."""
    return np.array([_param(system, params, a), _param(system, params, b)])


def positions(system_name: str, params: np.ndarray, states: np.ndarray) -> np.ndarray:
    """Object / gripper positions ``(T, 2, 2)``: ``[t, k]`` is object ``k``'s ``(x, y)``."""
    system = get_system(system_name)
    g = system.gripper(np.asarray(states, dtype=np.float64).reshape(-1, len(system.state_names)),
                       params)
    return g.reshape(-1, 2, 2)


def bases(system_name: str, params: np.ndarray) -> np.ndarray | None:
    """Base centres ``(K, 2)`` of the spec's ``bases`` (``None`` for a system without)."""
    system = get_system(system_name)
    if not system.spec.bases:
        return None
    return np.stack([_pair(system, params, cx, cy) for cx, cy, _ in system.spec.bases])


def scene_limits(system_name: str, params: np.ndarray, states: np.ndarray, pad: float = 0.08,
                 aspect: float | None = None,
                 workspace: bool = False) -> tuple[float, float, float, float]:
    """``(xmin, xmax, ymin, ymax)`` of a view holding the targets, the arms' base disks and the
    paths of ``states (T, 8)``, widened to width/height ``aspect`` if given (else tight). With
    ``workspace`` the arms' whole workspace (bases +- max extension) replaces the paths, so the
    view does not move from frame to frame."""
    system = get_system(system_name)
    p = np.asarray(params, dtype=np.float64)
    boxes = [np.stack([_pair(system, p, f"p{k}c1", f"p{k}c2"), np.full(2, _param(system, p, f"rp{k}"))])
             for k in (1, 2)]
    fixed_view = workspace and bool(system.spec.workspace_radius)
    reach = system.spec.workspace_radius if workspace else None
    base_centres = bases(system_name, p) if system.spec.bases else ()
    for (_, _, radius), b in zip(system.spec.bases, base_centres):
        boxes.append(np.stack([b, np.full(2, _param(system, p, reach or radius))]))
    if not fixed_view:
        xy = positions(system_name, p, states).reshape(-1, 2)
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        boxes += [np.stack([q, np.zeros(2)]) for q in (xy.min(0), xy.max(0))] if len(xy) else []
    lo = np.min([c - r for c, r in boxes], axis=0)
    hi = np.max([c + r for c, r in boxes], axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * (1.0 + pad)
    if aspect is not None:
        half = np.maximum(half, [half[1] * aspect, half[0] / aspect])
    return centre[0] - half[0], centre[0] + half[0], centre[1] - half[1], centre[1] + half[1]


def _default_instants(n: int, count: int) -> np.ndarray:
    """``count`` sample indices spread evenly over ``[0, n)`` including both ends."""
    return np.unique(np.linspace(0, n - 1, max(count, 1)).round().astype(int))


def _draw_targets(ax: Axes, system: System, params: np.ndarray, labels: bool) -> None:
    """Target disks T1 (blue) and T2 (orange); each is also the other's antitarget."""
    for k in range(2):
        centre = _pair(system, params, f"p{k + 1}c1", f"p{k + 1}c2")
        r = _param(system, params, f"rp{k + 1}")
        ax.add_patch(Circle(centre, r, facecolor=COLOURS[k], alpha=0.18, edgecolor=COLOURS[k],
                            lw=1.5, label=f"target T{k + 1}" if labels else None, zorder=1))
        ax.plot(*centre, marker="+", color=COLOURS[k], ms=8, zorder=2)


def _draw_bases(ax: Axes, system: System, params: np.ndarray, labels: bool) -> None:
    """Base disks (link 1, radius r): an antitarget of the other robot's gripper."""
    centres = bases(system.name, params)
    for k, (centre, (_, _, radius)) in enumerate(zip(centres, system.spec.bases)):
        r = _param(system, params, radius)
        ax.add_patch(Circle(centre, r, facecolor="none", edgecolor=COLOURS[k], hatch="//",
                            lw=1.0, alpha=0.45, zorder=1,
                            label=f"base disk {k + 1} (antitarget of {2 - k})" if labels else None))
        ax.plot(*centre, marker="s", color=_BASE_GREY, ms=6, zorder=4)


def colour(k: int):
    """Object ``k``'s colour (0-based): matplotlib's ``tab10`` cycle, whose first two are
    :data:`COLOURS`."""
    return COLOURS[k] if k < len(COLOURS) else matplotlib.colormaps["tab10"](k % 10)


def _draw_moving_disks(ax: Axes, centres: np.ndarray, radii: np.ndarray, label: str | None,
                       alpha: float) -> None:
    """Dashed moving antitarget disks: ``centres (I, K, 2)``, ``radii (I, K)`` of K objects."""
    for i in range(len(centres)):
        for k in range(centres.shape[1]):
            ax.add_patch(Circle(centres[i, k], radii[i, k], facecolor="none", edgecolor=colour(k),
                                ls="--", lw=0.8, alpha=alpha, zorder=2,
                                label=label.format(k=k + 1, o=2 - k) if label and i == 0 else None))


def _draw_arms(ax: Axes, base: np.ndarray, grip: np.ndarray, alphas: np.ndarray,
               labels: bool) -> None:
    """Base-to-gripper segments at the drawn instants: ``grip (I, 2, 2)``, ``alphas (I,)``."""
    for i in range(len(grip)):
        for k in range(2):
            seg = np.stack([base[k], grip[i, k]])
            ax.plot(seg[:, 0], seg[:, 1], color=COLOURS[k], lw=2.2, alpha=alphas[i],
                    solid_capstyle="round", zorder=5,
                    label=f"arm {k + 1}" if labels and i == len(grip) - 1 else None)


def _annotate_times(ax: Axes, xy: np.ndarray, times: np.ndarray, spacing: float) -> None:
    """Label the drawn instants ``xy (I, 2, 2)`` with ``times (I,)``, skipping a label closer
    than ``spacing`` to an earlier one of the same object (the objects rest at the end)."""
    for k in range(2):
        placed: list[np.ndarray] = []
        for point, t in zip(xy[:, k], times):
            if all(np.linalg.norm(point - q) >= spacing for q in placed):
                ax.annotate(f"t={t:.3g}", point, textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color=COLOURS[k], zorder=7)
                placed.append(point)


def draw_scene(ax: Axes, system_name: str, params: np.ndarray, states: np.ndarray, *,
               instants: Sequence[int] | None = None, trail: bool = True, labels: bool = True,
               times: np.ndarray | None = None, annotate: bool = False,
               limits: tuple[float, float, float, float] | None = None) -> None:
    """Draw one scene on ``ax``.

    ``params`` is the ``(P,)`` parameter vector of ``system_name``; ``states`` ``(T, 8)`` the
    trajectory. ``instants`` are sample indices at which the objects (points: a dot and the
    avoidance disk; arms: base-to-gripper segments and link disks) are drawn, earlier ones
    fainter; by default the last sample (points) or 6 evenly spread samples (arms). ``trail``
    draws the paths of the objects / grippers. ``times`` ``(T,)`` with ``annotate`` labels the
    instants with their time. ``limits`` fixes the view (default :func:`scene_limits`).
    """
    system = get_system(system_name)
    p = np.asarray(params, dtype=np.float64)
    s = np.asarray(states, dtype=np.float64).reshape(-1, len(system.state_names))
    system_spec = system.spec
    if instants is None:
        instants = (_default_instants(len(s), system_spec.scene_instants)
                    if system_spec.scene_instants > 1 else np.array([len(s) - 1]))
    idx = np.asarray(instants, dtype=int)
    alphas = np.linspace(0.35, 1.0, len(idx)) if len(idx) > 1 else np.ones(1)
    xy = positions(system_name, p, s)
    _draw_targets(ax, system, p, labels)
    if system_spec.bases:
        _draw_bases(ax, system, p, labels)
    centres, radii = system_spec.moving_disks(s[idx], p)
    label = system_spec.moving_disk_name + " {k} (antitarget of {o})" if labels else None
    _draw_moving_disks(ax, centres, radii, label, system_spec.moving_disk_alpha)
    if system_spec.bases:
        _draw_arms(ax, bases(system_name, p), xy[idx], alphas, labels)
    if trail:
        for k in range(2):
            ax.plot(xy[:, k, 0], xy[:, k, 1], color=COLOURS[k], lw=1.2, zorder=3,
                    label=system_spec.object_label + f" {k + 1} path" if labels else None)
    for j, i in enumerate(idx):
        for k in range(2):
            ax.plot(*xy[i, k], "o", color=COLOURS[k], ms=5, alpha=alphas[j], zorder=6,
                    mec="k", mew=0.5)
    x0, x1, y0, y1 = limits if limits is not None else scene_limits(system_name, p, s)
    if annotate and times is not None:
        _annotate_times(ax, xy[idx], times[idx], 0.04 * max(x1 - x0, y1 - y0))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")


def draw_npoint_scene(ax: Axes, params: np.ndarray, states: np.ndarray, aspect: float = 1.0,
                      pad: float = 0.08) -> None:
    """N point masses (:mod:`findpath_env.systems.point_masses.npoint`) as :func:`draw_scene` draws two:
    target disks, the objects at the last state with their (dashed) avoidance disks, and their
    paths, object ``k`` in :func:`colour` ``(k)``; ``states`` ``(T, 4N)``, ``params``
    ``(2N^2 + 4N,)``. The view holds the targets and the paths."""
    s = np.asarray(states, dtype=np.float64)
    p = np.asarray(params, dtype=np.float64)
    if dims_of(p)[1] == 3:
        return draw_npoint_scene_3d(ax, p, s)
    n = s.shape[-1] // 4
    xy = np.stack([s[:, 0::4], s[:, 2::4]], axis=-1)  # (T, N, 2)
    blocks = param_blocks(n)
    targets = p[blocks.targets].reshape(n, 2)
    rp, rap = p[blocks.target_radii], p[blocks.avoidance_radii]
    for k in range(n):
        ax.add_patch(Circle(targets[k], rp[k], facecolor=colour(k), alpha=0.18,
                            edgecolor=colour(k), lw=1.5, zorder=1))
        ax.plot(*targets[k], marker="+", color=colour(k), ms=8, zorder=2)
    _draw_moving_disks(ax, xy[-1:], rap[None], None, 0.6)
    for k in range(n):
        if len(s) > 1:
            ax.plot(xy[:, k, 0], xy[:, k, 1], color=colour(k), lw=1.2, zorder=3)
        ax.plot(*xy[-1, k], "o", color=colour(k), ms=5, zorder=6, mec="k", mew=0.5)
    finite = xy.reshape(-1, 2)[np.all(np.isfinite(xy.reshape(-1, 2)), axis=1)]
    lo = np.minimum((targets - rp[:, None]).min(0), finite.min(0) if len(finite) else np.inf)
    hi = np.maximum((targets + rp[:, None]).max(0), finite.max(0) if len(finite) else -np.inf)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * (1.0 + pad)
    half = np.maximum(half, [half[1] * aspect, half[0] / aspect])
    ax.set_xlim(centre[0] - half[0], centre[0] + half[0])
    ax.set_ylim(centre[1] - half[1], centre[1] + half[1])
    ax.set_aspect("equal")


def _sphere(centre: np.ndarray, radius: float, resolution: int = 14):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, resolution), np.linspace(0, np.pi, resolution // 2 + 1))
    return (centre[0] + radius * np.cos(u) * np.sin(v), centre[1] + radius * np.sin(u) * np.sin(v),
            centre[2] + radius * np.cos(v))


def draw_npoint_scene_3d(ax, params: np.ndarray, states: np.ndarray, labels: bool = True) -> None:
    """N point masses in space on 3-D axes (``projection="3d"``): each target a translucent
    sphere (``+`` its centre), each object at the last state with its avoidance sphere
    (wireframe) and its path, object ``k`` in :func:`colour` ``(k)``; ``states`` ``(T, 6N)``.
    ``labels``: "target k" / "object k" next to them. Equal scales on the three axes."""
    s = np.asarray(states, dtype=np.float64)
    p = np.asarray(params, dtype=np.float64)
    n = s.shape[-1] // 6
    xyz = np.stack([s[:, 0::6], s[:, 2::6], s[:, 4::6]], axis=-1)  # (T, N, 3)
    blocks = param_blocks(n, 3)
    targets = p[blocks.targets].reshape(n, 3)
    rp, rap = p[blocks.target_radii], p[blocks.avoidance_radii]
    for k in range(n):
        ax.plot_surface(*_sphere(targets[k], rp[k]), color=colour(k), alpha=0.15, linewidth=0)
        ax.scatter(*targets[k], marker="+", color=colour(k), s=40)
        ax.plot_wireframe(*_sphere(xyz[-1, k], rap[k], 10), color=colour(k), lw=0.4, alpha=0.35)
        if len(s) > 1:
            ax.plot(xyz[:, k, 0], xyz[:, k, 1], xyz[:, k, 2], color=colour(k), lw=1.2)
        ax.scatter(*xyz[-1, k], color=colour(k), s=18, edgecolors="k", linewidths=0.5)
        if labels:
            ax.text(*(targets[k] + rp[k]), f"target {k + 1}", color=colour(k), fontsize=7)
            ax.text(*xyz[-1, k], f" object {k + 1}", color=colour(k), fontsize=7)
    finite = xyz.reshape(-1, 3)[np.all(np.isfinite(xyz.reshape(-1, 3)), axis=1)]
    lo = np.minimum((targets - rp[:, None]).min(0), finite.min(0) if len(finite) else np.inf)
    hi = np.maximum((targets + rp[:, None]).max(0), finite.max(0) if len(finite) else -np.inf)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo).max() * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def npoint_paths_figure(params: np.ndarray, states: np.ndarray, title: str,
                        size: tuple[float, float] = (6.5, 6.0)) -> Figure:
    """A titled figure of N point masses' paths: 3-D axes in space
    (:func:`draw_npoint_scene_3d`), plain axes in the plane (:func:`draw_npoint_scene`)."""
    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    space = dims_of(params)[1] == 3
    ax = fig.add_subplot(projection="3d" if space else None)
    draw_npoint_scene(ax, params, states)
    ax.set_title(title, fontsize=9)
    return fig


# ---------------------------------------------------------------------------- env frames
_FRAME_DPI = 100
_FIGURES: dict[tuple[int, int, str | None], tuple[Figure, FigureCanvasAgg, Axes]] = {}


def _frame_figure(size: tuple[int, int], projection: str | None = None
                  ) -> tuple[Figure, FigureCanvasAgg, Axes]:
    """The cached figure, canvas and (frameless, full-size) axes for a ``(W, H)`` pixel size
    (``projection="3d"``: 3-D axes)."""
    key = (int(size[0]), int(size[1]), projection)
    if key[0] <= 0 or key[1] <= 0:
        raise ValueError(f"size must be two positive pixel counts (W, H), got {size!r}")
    if key not in _FIGURES:
        fig = Figure(figsize=(key[0] / _FRAME_DPI, key[1] / _FRAME_DPI), dpi=_FRAME_DPI)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0), projection=projection)
        _FIGURES[key] = (fig, canvas, ax)
    return _FIGURES[key]


def _frame(size: tuple[int, int], space: bool, draw: Callable[[Axes], None]) -> np.ndarray:
    """One RGB frame ``(H, W, 3)`` uint8 of what ``draw(ax)`` draws on the cached figure of
    ``size = (W, H)`` (3-D axes if ``space``)."""
    fig, canvas, ax = _frame_figure(size, "3d" if space else None)
    ax.clear()
    if not space:
        ax.set_axis_off()
    draw(ax)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., :3])


def _trail_rows(trail: np.ndarray, width: int | None) -> np.ndarray:
    """``trail`` as states ``(T, width)`` (``width`` None: one state per row as given)."""
    trail = np.asarray(trail, dtype=np.float64)
    s = trail.reshape(-1, width) if width else np.atleast_2d(trail)
    if s.size == 0:
        raise ValueError(f"trail must hold at least one state, got shape {trail.shape}")
    return s


def render_frame(system_name: str, params: np.ndarray, trail: np.ndarray,
                 size: tuple[int, int] = (600, 600)) -> np.ndarray:
    """One RGB frame ``(H, W, 3)`` uint8 of the scene of a two-object system: targets,
    antitargets, the current objects / arms (the last row of ``trail``) and the paths so far.

    ``params`` is the ``(P,)`` parameter vector, ``trail`` the ``(T, 8)`` states visited
    (``T >= 1``). Reuses one cached figure per ``size = (W, H)``.
    """
    s = _trail_rows(trail, 8)
    limits = scene_limits(system_name, params, s, aspect=size[0] / size[1], workspace=True)
    return _frame(size, False, lambda ax: draw_scene(
        ax, system_name, params, s, instants=[len(s) - 1], trail=len(s) > 1, labels=False,
        limits=limits))


def render_npoint_frame(params: np.ndarray, trail: np.ndarray,
                        size: tuple[int, int] = (600, 600)) -> np.ndarray:
    """:func:`render_frame` of N point masses: ``trail`` ``(T, 2 dim N)``, drawn by
    :func:`draw_npoint_scene` (3-D axes in space)."""
    s = _trail_rows(trail, None)
    return _frame(size, dims_of(params)[1] == 3,
                  lambda ax: draw_npoint_scene(ax, params, s, aspect=size[0] / size[1]))


# ---------------------------------------------------------------------------- report figures
@dataclass(frozen=True)
class Panel:
    """One axes of a time-series figure: ``series`` are ``(label, values (T,), colour,
    linestyle)``; ``shade`` ``(T,)`` bool marks intervals to highlight (labelled
    ``shade_label``); ``zero`` draws the line y = 0."""

    ylabel: str
    series: Sequence[tuple[str, np.ndarray, str, str]]
    yscale: str = "linear"
    zero: bool = False
    shade: np.ndarray | None = None
    shade_label: str = ""


def _shade(ax: Axes, times: np.ndarray, mask: np.ndarray, label: str) -> None:
    """Shade the time intervals where ``mask`` is true."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    for j, (a, b) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(times[a], times[min(b, len(times) - 1)], color="tab:red", alpha=0.15, lw=0,
                   label=label if j == 0 else None)


def series_figure(times: np.ndarray, panels: Sequence[Panel], title: str,
                  figsize: tuple[float, float] = (8.0, 6.0)) -> Figure:
    """Stacked time-series panels over a shared time axis ``times (T,)``."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, panel in zip(axes, panels):
        for label, values, colour, ls in panel.series:
            ax.plot(times[: len(values)], values, color=colour, ls=ls, lw=1.3, label=label)
        if panel.zero:
            ax.axhline(0.0, color="0.3", lw=0.7)
        if panel.shade is not None and panel.shade.any():
            _shade(ax, times, panel.shade, panel.shade_label)
        ax.set_yscale(panel.yscale)
        ax.set_ylabel(panel.ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time t")
    fig.suptitle(title)
    fig.get_layout_engine().set(rect=(0, 0.055, 1, 0.945))
    return fig


def scene_figure(system_name: str, params: np.ndarray, states: np.ndarray, times: np.ndarray,
                 title: str, *, instants: Sequence[int] | None = None, width: float = 9.0,
                 xlabel: str = "z1", ylabel: str = "z3",
                 extra: Callable[[Axes], None] | None = None,
                 limits: tuple[float, float, float, float] | None = None) -> Figure:
    """A titled figure of :func:`draw_scene` (equal aspect, labelled axes, legend below), the
    instants annotated with their times; its height follows the scene's aspect ratio.
    ``extra(ax)`` may draw more (labelled) artists before the legend is made; ``limits``
    overrides the view of :func:`scene_limits`."""
    limits = scene_limits(system_name, params, states) if limits is None else limits
    ratio = (limits[3] - limits[2]) / (limits[1] - limits[0])
    fig = Figure(figsize=(width, float(np.clip(0.8 * width * ratio, 3.0, 8.0)) + 1.8),
                 layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_scene(ax, system_name, params, states, instants=instants, times=times, annotate=True,
               limits=limits)
    if extra is not None:
        extra(ax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    fig.suptitle(title)
    ax.grid(alpha=0.25)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8,
               frameon=False)
    fig.get_layout_engine().set(rect=(0, 0.055, 1, 0.945))
    return fig


def stamp_provenance(fig, prov: dict[str, str], fontsize: float = 5, width: int | None = None
                     ) -> None:
    """Write the provenance footer of every figure in the repository along the bottom edge of
    ``fig``: :func:`findpath_env.records.footer` of ``prov`` (a
    :func:`~findpath_env.records.provenance`), wrapped at ``width`` characters if given."""
    text = footer(prov) if width is None else textwrap.fill(footer(prov), width)
    fig.text(0.5, 0.005, text, ha="center", va="bottom", fontsize=fontsize, color="0.4")


def figure_png(fig, header: dict[str, str], dpi: int = 120) -> bytes:
    """``fig`` (a pyplot figure) with the provenance footer (:func:`stamp_provenance` of
    ``header``, a :func:`findpath_env.records.provenance`) as PNG bytes; the figure is closed."""
    import matplotlib.pyplot as plt

    stamp_provenance(fig, header)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()
