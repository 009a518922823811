"""Figures of an identification: measured vs model signals and residuals (matplotlib, Agg).

One figure per compared trace (fit, validation): for every channel (position, speed,
force) a panel with the measured and the model signal over time, and under it a panel with
the residual measured − model, in the channel's SI unit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wristdyn.identification.result import Comparison

_LABELS = {"position": "position", "velocity": "speed", "force": "force / input"}


def comparison_figure(cmp: Comparison, title: str, path: Path) -> Path:
    """Draw ``cmp`` (module doc) and save it as PNG at ``path``. Returns the path."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    names = list(cmp.model)
    fig, axes = plt.subplots(
        2 * len(names), 1, figsize=(9, 2.6 * 2 * len(names)), sharex=True, squeeze=False
    )
    t = cmp.time
    for i, name in enumerate(names):
        meas = np.asarray(cmp.measured[name]).reshape(len(t), -1)
        mod = np.asarray(cmp.model[name]).reshape(len(t), -1)
        ax, axr = axes[2 * i, 0], axes[2 * i + 1, 0]
        unit = cmp.units.get(name, "")
        for j in range(meas.shape[1]):
            suffix = f" [{j}]" if meas.shape[1] > 1 else ""
            ax.plot(t, meas[:, j], lw=0.8, label=f"measured{suffix}")
            ax.plot(t, mod[:, j], lw=0.8, ls="--", label=f"model{suffix}")
            axr.plot(t, meas[:, j] - mod[:, j], lw=0.6, label=f"residual{suffix}")
        ax.set_ylabel(f"{_LABELS.get(name, name)} [{unit}]")
        axr.set_ylabel(f"residual [{unit}]")
        ax.legend(loc="upper right", fontsize=7, ncol=2)
        ax.grid(alpha=0.3)
        axr.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
