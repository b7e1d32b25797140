"""The figure of one run (``irb-drake run``'s ``run.png``): the pose errors, the singular-value estimates against
the exact values, and each joint's speed against its limit, the joints named by the model."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from irb_drake.viz.palette import COLOURS


def plot_run(logs: dict, joint_names, speed_limits_rad_s, title: str, path: Path) -> None:
    """Draw a run's ``logs`` (as :func:`irb_drake.sim.simulation.simulate` gives them) into ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(logs["t"])
    fig, axes = plt.subplots(3, 1, figsize=(9.0, 8.0), sharex=True)
    errors = axes[0]
    errors.plot(t, 1e3 * np.linalg.norm(logs["translation_error"], axis=1), color=COLOURS[0], label="translation [mm]")
    errors.plot(
        t, 1e3 * np.linalg.norm(logs["orientation_error"], axis=1), color=COLOURS[3], label="orientation [mrad]"
    )
    errors.set_ylabel("pose error")
    sigma = axes[1]
    exact = np.asarray(logs["singular_values"])
    estimates = np.asarray(logs["sigma_estimates"])
    sigma.plot(t, exact[:, -2], color=COLOURS[1], label="sigma5, exact")
    sigma.plot(t, estimates[:, 0], color=COLOURS[1], ls="--", label="sigma5, estimate")
    sigma.plot(t, exact[:, -1], color=COLOURS[2], label="sigma6, exact")
    sigma.plot(t, estimates[:, 1], color=COLOURS[2], ls="--", label="sigma6, estimate")
    sigma.set_ylabel("singular values of W J")
    speeds = axes[2]
    fraction = np.asarray(logs["qdot"]) / np.asarray(speed_limits_rad_s, dtype=float)
    for j, name in enumerate(joint_names):
        speeds.plot(t, fraction[:, j], color=COLOURS[j % len(COLOURS)], label=str(name))
    for bound in (-1.0, 1.0):
        speeds.axhline(bound, color="0.4", ls=":", lw=1)
    speeds.set_ylabel("joint speed / its limit")
    speeds.set_xlabel("t [s]")
    for ax in axes:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
