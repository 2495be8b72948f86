"""Energy against distance: yardsticks and a figure that keeps speed and cost apart.

The paper's energy index (Eq. 3) is summed over a fixed-length episode, so a faster run pays
more in total even when it is cheaper per metre. :func:`plot_energy_vs_distance` draws
energy against distance with lines of equal cost per metre; :func:`open_loop_energy` gives
yardsticks that need no training (the hand-made rhythms at several amplitudes), and
:func:`standing_hip_height` the leg length of the Froude number (from
:mod:`quadlab.measure.body`, where the energy-speed analysis reads it too).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from quadlab.measure.body import standing_hip_height
from quadlab.sim.constants import G
from quadlab.sim.model import build_model, total_mass


def open_loop_energy(
    amplitudes: Sequence[float] = (0.7, 0.85, 1.0),
    gaits: Sequence[str] = ("gallop", "trot"),
    episode_steps: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """Distance and energy of the hand-made rhythms of :data:`quadlab.studies.controllers.RHYTHMS`,
    played at several amplitudes with the gallop and trot mappings (one episode each, reset
    seed ``seed``). Columns ``name, gait, amplitude, distance, mean_speed, energy_index,
    energy_index_per_metre, positive_work, energy_per_metre, cost_of_transport``; the
    per-metre values are NaN when the body did not move forward."""
    from quadlab.measure.metrics import rollout_metrics
    from quadlab.measure.rollout import run_episode
    from quadlab.sim.env import PlanarQuadrupedEnv
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    rows = []
    for gait in gaits:
        env = PlanarQuadrupedEnv(gait=gait, episode_steps=episode_steps)
        for amp in amplitudes:
            rhythm = {**RHYTHMS[gait], "amplitude": float(amp)}
            r, _ = run_episode(sine_policy(env, **rhythm), env, seed=seed)
            m = rollout_metrics(r)
            d = m["distance"]
            rows.append(
                {
                    "name": f"{gait} rhythm, amplitude {amp:g}",
                    "gait": gait,
                    "amplitude": float(amp),
                    "distance": d,
                    "mean_speed": m["mean_speed"],
                    "energy_index": m["energy_index"],
                    "energy_index_per_metre": m["energy_index"] / d if d > 0 else math.nan,
                    "positive_work": m["positive_work"],
                    "energy_per_metre": m["energy_per_metre"],
                    "cost_of_transport": m["cost_of_transport"],
                }
            )
        env.close()
    return pd.DataFrame(rows)


def _nice_slopes(slopes: np.ndarray, count: int = 3) -> list[float]:
    slopes = slopes[np.isfinite(slopes) & (slopes > 0)]
    if slopes.size == 0:
        return []
    picks = np.quantile(slopes, np.linspace(0, 1, count)) if slopes.size > 1 else slopes
    out = []
    for s in picks:
        digits = -int(math.floor(math.log10(s))) + 1
        out.append(round(float(s), digits))
    return sorted(set(out))


def plot_energy_vs_distance(
    per_run: pd.DataFrame | None = None,
    yardsticks: pd.DataFrame | None = None,
    labels: Mapping[str, str] | None = None,
    colors: Mapping[str, str] | None = None,
    mass: float | None = None,
    title: str | None = None,
) -> Figure:
    """Left: energy index (paper Eq. 3) against distance; right: positive joint work against
    distance. Dashed lines through the origin are lines of equal energy index per metre
    (left) and of equal cost of transport (right): a point further along a line is faster,
    not cheaper per metre.

    ``per_run`` has one row per trained run (:func:`~quadlab.analysis.tables.per_run_final`: ``condition, distance,
    energy_index, positive_work``), drawn as coloured dots per condition; ``yardsticks`` (e.g.
    :func:`open_loop_energy`: ``gait, distance, energy_index, positive_work``) as grey
    markers, one kind per ``gait``. Conditions are drawn in the order of ``labels`` (condition
    -> legend label), then any others. Rows that did not move forward are left out.
    ``mass`` (kg) sets the cost of transport lines (default: the default body's 52.04 kg).
    """
    mass = float(mass) if mass is not None else total_mass(build_model())
    fig = Figure(figsize=(10, 4.0), layout="constrained")
    ax_index, ax_work = fig.subplots(1, 2)
    frames = [f[f["distance"] > 0] for f in (per_run, yardsticks) if f is not None and not f.empty]
    drawn = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    if per_run is not None and not per_run.empty:
        moving = per_run[per_run["distance"] > 0]
        present = list(dict.fromkeys(moving["condition"]))
        order = [c for c in (labels or {}) if c in present] + [c for c in present if c not in (labels or {})]
        for i, cond in enumerate(order):
            g = moving[moving["condition"] == cond]
            colour = (colors or {}).get(cond, f"C{i % 10}")
            label = f"{(labels or {}).get(cond, cond)} (n = {len(g)})"
            for ax, y in ((ax_index, "energy_index"), (ax_work, "positive_work")):
                ax.scatter(g["distance"], g[y], color=colour, s=28, label=label, zorder=3)
    if yardsticks is not None and not yardsticks.empty:
        moving = yardsticks[yardsticks["distance"] > 0]
        groups = moving.groupby("gait", sort=False) if "gait" in moving else [("", moving)]
        for (gait, g), marker in zip(groups, ("x", "+", "1", "2")):
            label = f"hand-made {gait} rhythm (no learning)" if gait else "yardsticks (no learning)"
            for ax, y in ((ax_index, "energy_index"), (ax_work, "positive_work")):
                ax.scatter(g["distance"], g[y], marker=marker, color="0.35", s=36, label=label, zorder=3)

    if not drawn.empty:
        d_max = float(drawn["distance"].max()) * 1.1
        cot = (drawn["positive_work"] / (mass * G * drawn["distance"])).to_numpy(dtype=float)
        per_metre = (drawn["energy_index"] / drawn["distance"]).to_numpy(dtype=float)
        for ax, y, slopes, scale, fmt in (
            (ax_index, "energy_index", _nice_slopes(per_metre), 1.0, "{:g} per m"),
            (ax_work, "positive_work", _nice_slopes(cot), mass * G, "CoT {:g}"),
        ):
            y_max = float(drawn[y].max()) * 1.2
            for s in slopes:
                slope = s * scale
                x_end = min(d_max, y_max / slope)
                ax.plot([0.0, x_end], [0.0, slope * x_end], ls="--", lw=0.8, color="0.6", zorder=1)
                ax.annotate(
                    fmt.format(s),
                    (x_end, slope * x_end),
                    xytext=(-4, -2),
                    textcoords="offset points",
                    fontsize="small",
                    color="0.4",
                    ha="right",
                    va="top",
                    annotation_clip=True,
                )
            ax.set_xlim(0, d_max)
            ax.set_ylim(0, y_max)
        ax_index.legend(fontsize="small", loc="lower right")
    else:
        for ax in (ax_index, ax_work):
            ax.text(0.5, 0.5, "nothing to draw", transform=ax.transAxes, ha="center", va="center", color="0.45")
    ax_index.set_ylabel("energy index, Eq. 3")
    ax_work.set_ylabel("positive joint work (J)")
    for ax in (ax_index, ax_work):
        ax.set_xlabel("distance in one episode, Eq. 2 (m)")
        ax.grid(alpha=0.3)
    ax_index.set_title("paper's index; dashed: equal index per metre", fontsize="medium")
    ax_work.set_title("mechanical work; dashed: equal cost of transport", fontsize="medium")
    if title:
        fig.suptitle(title)
    return fig


__all__ = [
    "G",
    "standing_hip_height",
    "open_loop_energy",
    "plot_energy_vs_distance",
]
