"""The figures of ``findpath reproduce``, in the spirit of the paper's Figs 3-6, 10 and 11."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterable

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from agents.reproduce.findings import Reproduction, _passes_T2
from agents.reproduce.simulate import Trajectory
from findpath_env import records
from findpath_env.render import COLOURS as OBJECT_COLOURS
from findpath_env.render import Panel, scene_figure, scene_limits, series_figure, stamp_provenance
from findpath_env.systems import get_system


#: times at which the objects / arms are drawn in the path figures
INSTANTS = {"example1": (0.0, 6.0, 9.0, 12.0, 15.0, 30.0), "example2": (0.0, 6.0, 12.0, 30.0, 100.0),
            "example3": (0.0, 2.0, 5.0, 10.0, 15.0, 30.0),
            "example4": (0.0, 4.0, 10.0, 20.0, 36.3, 50.0)}


def _indices(traj: Trajectory, times: Iterable[float]) -> list[int]:
    """Sample indices nearest to ``times``."""
    return sorted({int(np.argmin(np.abs(traj.times - t))) for t in times})


def _paths(traj: Trajectory, title: str) -> Figure:
    sc = traj.scenario
    labels = get_system(sc.system).spec.scene_axis_labels
    return scene_figure(sc.system, sc.params, traj.states, traj.times, title,
                        instants=_indices(traj, INSTANTS[sc.name]), xlabel=labels[0],
                        ylabel=labels[1])


def _liapunov(traj: Trajectory, title: str) -> Figure:
    """L(t) (log scale) and dL/dt under the applied control, positive rates shaded."""
    ev = traj.evaluation
    rate = ev["liapunov_rate"]
    return series_figure(traj.times, [
        Panel("L(t)", [("L", ev["liapunov"], "k", "-")], yscale="log"),
        Panel("dL/dt", [("dL/dt = grad L . f(s, u)", rate, "tab:purple", "-")], zero=True,
              shade=rate > 0, shade_label="dL/dt > 0"),
    ], title)


def _controls(traj: Trajectory, title: str) -> Figure:
    """The applied controls over time, one panel per object."""
    names, u = get_system(traj.scenario.system).control_names, traj.controls
    return series_figure(traj.times, [
        Panel(f"object {k + 1} control", [(names[2 * k], u[:, 2 * k], OBJECT_COLOURS[k], "-"),
                                  (names[2 * k + 1], u[:, 2 * k + 1], OBJECT_COLOURS[k], "--")], zero=True)
        for k in range(2)], title)


def _sweep_paths(rep: "Reproduction") -> Figure:
    """Example 2's scene with object 1's path for every initial upward speed of the sweep."""
    traj = rep.runs["example2"]
    sc = traj.scenario
    cmap = matplotlib.colormaps["viridis"]

    def overlay(ax) -> None:
        for j, run in enumerate(rep.sweep):
            side = _passes_T2(run)
            ax.plot(run.states[:, 0], run.states[:, 2], color=cmap(j / max(len(rep.sweep) - 1, 1)),
                    lw=1.0, ls="-" if side == "above" else "--",
                    label=f"object 1, x4(0) = {run.scenario.initial_state[3]:g}: {side} T2")

    return scene_figure(sc.system, sc.params, traj.states, traj.times,
                        "Example 2: object 1's path vs its initial upward speed x4(0) "
                        "(the paper: 5, and 'below')", instants=[0], xlabel="x1 / y1",
                        ylabel="x3 / y3", extra=overlay,
                        limits=scene_limits(sc.system, sc.params,
                                            np.concatenate([r.states for r in rep.sweep])))




def _ex2_title(rep: Reproduction) -> str:
    side = rep.data["findings"]["example2_below"]["paper_initial_state"]["object1_passes_T2"]
    return f"Example 2 (paper Fig. 6): object 1 passes {side} T2 (the paper: 'below')"


#: (file, drawing function, example, title or title function of the Reproduction)
_FIGURE_SPECS = (
    ("example1_paths.png", _paths, "example1",
     "Example 1 (paper Fig. 3): each shortest path is blocked by the other's target"),
    ("example1_liapunov.png", _liapunov, "example1",
     "Example 1 (paper Fig. 4): Liapunov function and its rate of change"),
    ("example1_controls.png", _controls, "example1",
     "Example 1 (paper Fig. 5): the controls (accelerations) over time"),
    ("example2_paths.png", _paths, "example2", _ex2_title),
    ("example3_arms.png", _paths, "example3",
     "Example 3 (paper Fig. 10): the arms at several instants"),
    ("example3_liapunov.png", _liapunov, "example3",
     "Example 3: L and dL/dt with acceleration saturation"),
    ("example4_arms.png", _paths, "example4",
     "Example 4 (paper Fig. 11): each target blocked by the other's base"),
    ("example4_liapunov.png", _liapunov, "example4",
     "Example 4: L and dL/dt with acceleration saturation"),
)


def _figure(draw: Callable[[Trajectory, str], Figure], example: str,
            title: str | Callable[[Reproduction], str]) -> Callable[[Reproduction], Figure]:
    """A figure function drawing ``example`` of a Reproduction with ``draw``."""
    return lambda rep: draw(rep.runs[example], title if isinstance(title, str) else title(rep))


FIGURES: dict[str, Callable[[Reproduction], Figure]] = {
    **{name: _figure(*spec) for name, *spec in _FIGURE_SPECS},
    "example2_sweep.png": _sweep_paths,
}



def write_figures(rep: Reproduction, out: Path, prov: dict[str, str],
                  step: Callable[[str], None]) -> None:
    """Every figure of ``FIGURES``, with the provenance footer, atomically as PNG."""
    for name, draw in FIGURES.items():
        fig = draw(rep)
        stamp_provenance(fig, prov, fontsize=6)
        records.atomic_write_with(out / name, lambda tmp, f=fig: f.savefig(tmp, dpi=120, format="png"))
        step(name)

