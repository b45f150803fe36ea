"""The reports of ``findpath reproduce``: the markdown beside the paper's numbers, the findings
with their verdicts, and the README snippet."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.reproduce.figures import FIGURES
from agents.reproduce.findings import verdict


def _fmt(x: Any) -> str:
    """A number, list of numbers or ``None`` for a Markdown cell."""
    if x is None:
        return "—"
    if isinstance(x, (list, tuple)):
        return " / ".join(_fmt(v) for v in x)
    if isinstance(x, float):
        return f"{x:.4g}" if abs(x) < 1e-3 or abs(x) >= 1e4 else f"{x:.4f}".rstrip("0").rstrip(".")
    return str(x)


def comparison_table(data: dict[str, Any]) -> str:
    """Paper vs ours, one row per example."""
    rows = ["| example | system | paper arrival | ours | ours − paper | final distance | "
            "smallest margin (antitarget) | max dL/dt | steps L increased |",
            "|---|---|---|---|---|---|---|---|---|"]
    for name, s in data["examples"].items():
        key = min(s["min_margin"], key=s["min_margin"].get)
        rows.append(f"| {name} | {s['system']} | {_fmt(s['paper_arrival_time'])} | "
                    f"{_fmt(s['arrival_time'])} | {_fmt(s['arrival_minus_paper'])} | "
                    f"{_fmt(s['final_distance'])} | {_fmt(s['min_margin'][key])} "
                    f"({key}: {s['antitargets'][key]}) | {_fmt(s['max_dLdt'])} | "
                    f"{s['steps_L_increased']} |")
    return "\n".join(rows)


def _findings_md(f: dict[str, Any]) -> list[str]:
    ex2, sat, gap = f["example2_below"], f["example3_saturation"], f["example4_gap"]
    zoh, link = f["zero_order_hold"], f["link_centre"]["examples"]
    paper2 = ex2["paper_initial_state"]
    sweep = ", ".join(f"x4(0) = {_fmt(r['x4_0'])}: {r['object1_passes_T2']}" for r in ex2["sweep_x4_0"])
    lines = [
        f"1. *{gap['spec']}* — {verdict(gap)}: ours {_fmt(gap['ours'])}, paper {_fmt(gap['paper'])}, "
        f"gap {_fmt(gap['paper_minus_ours'])}; at the paper's time gripper 2 is "
        f"{_fmt(gap['distance_at_paper_time'])} m from its target centre.",
        f"2. *{ex2['spec']}* — {verdict(ex2)}: with the paper's initial state object 1 passes "
        f"**{paper2['object1_passes_T2']}** T2; {paper2['first_to_arrive']} arrives first "
        f"(arrivals {_fmt(paper2['arrival_time'])}, entering the target disks at "
        f"{_fmt(paper2['enters_target_disk'])}). Sweep of object 1's initial upward speed: {sweep}.",
        f"3. *{sat['spec']}* — {verdict(sat)}: max dL/dt = {_fmt(sat['max_dLdt'])} at "
        f"t = {_fmt(sat['time_of_max_dLdt'])}; dL/dt > 0 last at t = "
        f"{_fmt(sat['last_time_dLdt_positive'])} ({_fmt(sat['time_dLdt_positive'])} time units in all); "
        f"demanded accelerations at t = 0: "
        + ", ".join(f"{k} = {_fmt(v)}" for k, v in sat["demanded_acceleration_at_0"].items())
        + f" (limit {_fmt(sat['accel_limit'])}). Without saturation: arrivals "
        f"{_fmt(sat['without_saturation']['arrival_time'])}, max dL/dt = "
        f"{_fmt(sat['without_saturation']['max_dLdt'])}.",
        f"4. *{zoh['spec']}* — {verdict(zoh)}: largest shift Example 1 "
        f"{_fmt(zoh['max_shift_example1'])}, arms {_fmt(zoh['max_shift_arms'])}. "
        + "; ".join(f"{n}: {_fmt(v['zero_order_hold'])} (shift {_fmt(v['shift'])})"
                    for n, v in zoh["examples"].items()) + ".",
        f"5. *{f['domain']['spec']}* — {verdict(f['domain'])}: smallest barrier value per example "
        + ", ".join(f"{n} {_fmt(v)}" for n, v in f["domain"]["min_barrier"].items()) + ".",
        "6. *Link-disk centre* (an interpretation choice, docs/corrections.md#link-disk-centre; "
        "`paper` (x3 − r)/2 vs `link` (x3 + r)/2): "
        + "; ".join(f"{n}: paper {_fmt(v['paper'])}, link {_fmt(v['link'])}"
                    + (f" (shift {_fmt(v['link_minus_paper'])}, smallest margin "
                       f"{_fmt(v['link_min_margin'])})" if v.get("link") else f" ({v.get('error')})")
                    for n, v in link.items()) + ".",
    ]
    return lines


def _clearance_table(data: dict[str, Any]) -> str:
    rows = ["| example | clearance (length units; < 0 is a contact) |", "|---|---|"]
    for name, s in data["examples"].items():
        rows.append(f"| {name} | " + ", ".join(f"{k} {_fmt(v)}" for k, v in s["clearance"].items())
                    + " |")
    return "\n".join(rows)


def markdown(data: dict[str, Any]) -> str:
    """The ``reproduction.md`` report."""
    tm = data["timing"]
    figures = "\n".join(f"![{name}]({name})" for name in FIGURES)
    return "\n".join([
        "# Reproduction of Vanualailai, Ha & Nakagiri (1998)", "",
        f"- command: `{data['command']}`", f"- commit: `{data['commit']}`",
        f"- machine: {data['machine']}", f"- date: {data['date']}",
        f"- wall time of the four closed-loop simulations: {tm['simulations_s']:.3f} s "
        f"(plus {tm['jit_load_s']:.3f} s loading the numba kernels; analyses "
        f"{tm['analysis_s']:.3f} s; figures {tm['figures_s']:.3f} s)", "",
        "Closed-loop RK4 with the control recomputed in every stage "
        "(docs/corrections.md#per-stage-control). Arrival = first "
        "sample within the scenario's `arrival_tolerance` of the target centre (1.4 for the "
        "points, 0.001 m for the arms). dL/dt is grad L · f(s, u) with the applied control. "
        "Margins are signed distances outside each Liapunov antitarget (`System.margins`).", "",
        "## Paper vs ours", "", comparison_table(data), "",
        "## Real-geometry clearance (docs/corrections.md#real-geometry)", "",
        "From `findpath_env.geometry` (smallest over the trajectory; < 0 is a violation). Points: "
        "`collision` = centre distance − 2 · object radius, `target` = outside the other's target "
        "disk. Arms (capsules of the link radius around base→gripper): `base` gripper vs the other "
        "base disk, `segment` gripper vs the other arm's segment, `links` segment vs segment, then "
        "the extension (m), angular (rad/s) and linear (m/s) speed limits.", "", _clearance_table(data), "",
        "## Findings (docs/findings.md)", "", *_findings_md(data["findings"]), "",
        "## Figures", "", figures, "",
    ])


def readme_snippet(data: dict[str, Any], out: Path) -> str:
    """The table and one figure for the README."""
    return "\n".join([
        "| example | paper arrival | ours (closed-loop RK4) |", "|---|---|---|",
        *(f"| {n} | {_fmt(s['paper_arrival_time'])} | {_fmt(s['arrival_time'])} |"
          for n, s in data["examples"].items()), "",
        f"![Example 4, the arms at several instants]({Path(out).as_posix().rstrip('/')}/example4_arms.png)",
        "", f"Full report: [{Path(out).as_posix().rstrip('/')}/reproduction.md]"
        f"({Path(out).as_posix().rstrip('/')}/reproduction.md)", ""])


