"""The figure of one screwing run (the paper's Figure "best_results": a) to d)), as a PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hrsf_drake.diagrams.screwing_runs import ScrewingRun


def plot_run(run_: ScrewingRun, path) -> Path:
    """The paper's Figure of a run: joint angles, joint velocities, separation, speed cap."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = run_.table()
    t = columns["time"]
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.2))
    joints = sum(1 for name in columns if name.startswith("q") and name[1:].isdigit())
    for i in range(joints):
        axes[0].plot(t, np.degrees(columns[f"q{i + 1}"]), label=f"$q_{i + 1}$")
        axes[1].plot(t, np.degrees(columns[f"q{i + 1}d"]), label=rf"$\dot q_{i + 1}$")
    axes[0].set(xlabel="Time [s]", ylabel="Robot Joint Angle [°]", title="a)")
    axes[1].set(xlabel="Time [s]", ylabel="Robot Joint Velocity [°/s]", title="b)")
    axes[2].plot(t, columns["separation_distance"], label="perceived, to the hull")
    axes[2].plot(t, columns["true_separation"], label="true, to the robot", alpha=0.7)
    if run_.protective_distance is not None:
        axes[2].axhline(run_.protective_distance, color="k", ls="--", label="$S_p$")
    axes[2].set(xlabel="Time [s]", ylabel="Separation Distance [m]", title="c)")
    axes[3].plot(t, columns["speed_cap"], label="speed cap")
    axes[3].plot(t, columns["robot_speed"], label="robot speed (largest point)", alpha=0.8)
    axes[3].set(xlabel="Time [s]", ylabel="Cartesian speed [m/s]", title="d)")
    for ax in axes:
        ax.grid(True, ls="--", alpha=0.4)
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"{run_.method.title}, seed {run_.seed}")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
