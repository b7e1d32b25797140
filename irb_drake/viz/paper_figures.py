"""Figures in the paper's arrangement (Section V, Figs. 4-10), written as PNG files.

Each figure compares runs drawn as the paper does (first run solid, second
dashed); singular-value panels show the controller's on-line estimate over the
true value from a full SVD, and shade the singular region ``sigma6_hat < eps``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from irb_drake.analysis.desired_path import singular_region
from irb_drake.analysis.summary import boolean_intervals
from irb_drake.model.robot import IRB2000

COLOURS = ("tab:blue", "tab:orange", "tab:green")
STYLES = ("-", "--", ":")


@dataclass
class Curve:
    """One run to draw: its legend label, logs and (optionally) the desired-path sigma6."""

    label: str
    logs: dict[str, np.ndarray]
    epsilon: float
    estimates_sigma5: bool = True
    desired_path_sigma6: np.ndarray | None = None


def _finish(fig, title: str, path: Path) -> Path:
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _joint_grid(title_unit: str):
    fig, axes = plt.subplots(3, 2, figsize=(9, 8), sharex=True)
    for j, ax in enumerate(axes.flat):
        ax.set_title(f"joint {j + 1}", fontsize=10)
        ax.set_ylabel(title_unit)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return fig, axes


def plot_joint_angles(curves: list[Curve], title: str, path: Path) -> Path:
    """Six panels of joint angles [rad] against time (paper Figs. 4, 6, 8)."""
    fig, axes = _joint_grid("angle [rad]")
    for i, c in enumerate(curves):
        for j, ax in enumerate(axes.flat):
            ax.plot(c.logs["t"], c.logs["q"][:, j], STYLES[i], color=COLOURS[i], label=c.label)
    axes.flat[0].legend(fontsize=8)
    return _finish(fig, title, path)


def plot_joint_velocities(curves: list[Curve], title: str, path: Path) -> Path:
    """Six panels of applied joint velocities [rad/s] with the speed limits (paper Fig. 9)."""
    fig, axes = _joint_grid("velocity [rad/s]")
    for i, c in enumerate(curves):
        t = c.logs["t"][:-1]  # the last sample's command acts after the run
        for j, ax in enumerate(axes.flat):
            ax.step(t, c.logs["qdot"][:-1, j], STYLES[i], where="post", color=COLOURS[i], label=c.label)
    for j, ax in enumerate(axes.flat):
        limit = IRB2000.speed_limits[j]
        for sign in (-1, 1):
            ax.axhline(sign * limit, color="tab:red", lw=0.8, ls="-.", label="speed limit" if sign > 0 else None)
        low, high = ax.get_ylim()
        ax.set_ylim(min(low, -1.1 * limit), max(high, 1.1 * limit))
    axes.flat[0].legend(fontsize=8)
    return _finish(fig, title, path)


def _shade_singular_region(ax, curves: list[Curve]) -> None:
    for i, c in enumerate(curves):
        period = float(c.logs["t"][1] - c.logs["t"][0])
        for n, (a, b) in enumerate(boolean_intervals(c.logs["t"], singular_region(c.logs, c.epsilon), period)):
            label = f"{c.label}: singular region" if n == 0 else None
            ax.axvspan(a, b, color=COLOURS[i], alpha=0.10, lw=0, label=label)


def plot_errors_and_singular_values(curves: list[Curve], title: str, path: Path) -> Path:
    """Error norms and the two smallest singular values, estimated and true (paper Figs. 5, 7, 10)."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax_t, ax_o, ax_5, ax_6 = axes.flat
    for i, c in enumerate(curves):
        t, logs = c.logs["t"], c.logs
        style = dict(color=COLOURS[i], ls=STYLES[i])
        ax_t.plot(t, np.linalg.norm(logs["translation_error"], axis=1), label=c.label, **style)
        ax_o.plot(t, np.linalg.norm(logs["orientation_error"], axis=1), label=c.label, **style)
        for ax, col, est_col, show_est in ((ax_5, 4, 0, c.estimates_sigma5), (ax_6, 5, 1, True)):
            ax.plot(t, logs["singular_values"][:, col], color=COLOURS[i], lw=4, alpha=0.3, label=f"{c.label}: true")
            if show_est:
                ax.plot(t, logs["sigma_estimates"][:, est_col], lw=1.3, label=f"{c.label}: estimate", **style)
        if c.desired_path_sigma6 is not None:
            ax_6.plot(
                t, c.desired_path_sigma6, color=COLOURS[i], lw=0.9, ls=(0, (1, 1)), label=f"{c.label}: on desired path"
            )
    eps = curves[0].epsilon
    for ax in (ax_5, ax_6):
        ax.axhline(eps, color="k", lw=0.7, ls=":", label="epsilon")
        _shade_singular_region(ax, curves)
    ax_t.set_ylabel("translation error norm [m]")
    ax_o.set_ylabel("orientation error norm [rad]")
    ax_5.set_ylabel("sigma5 of W J")
    ax_6.set_ylabel("sigma6 of W J")
    ax_6.set_ylim(bottom=0)
    ax_5.set_ylim(bottom=0)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return _finish(fig, title, path)
