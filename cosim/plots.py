"""Matplotlib figures: cable shapes, paths, time histories.

Figures are written to files with the non-interactive Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_equilibrium(solutions: Sequence, path: Path, title: str = "") -> Path:
    """Side view (radius against altitude) and top view of relative-equilibrium cable shapes.

    Parameters
    ----------
    solutions : sequence of RelativeEquilibrium
        Each has ``positions_m`` (n, 3), ``top_position_m`` (3,) in the co-rotating frame.
    path : Path
        PNG file to write.
    title : str
        Figure title.
    """
    fig, (side, top) = plt.subplots(1, 2, figsize=(11, 5.5))
    for sol in solutions:
        chain = np.vstack([sol.top_position_m[None, :], sol.positions_m])
        radius = np.hypot(chain[:, 0], chain[:, 1])
        label = f"R_d = {sol.drogue_radius_m:.2f} m, R_t = {sol.towplane_radius_m:.1f} m"
        side.plot(radius, chain[:, 2], ".-", label=label)
        top.plot(chain[:, 0], chain[:, 1], ".-", label=label)
        top.plot(chain[0, 0], chain[0, 1], "k^")
        top.plot(chain[-1, 0], chain[-1, 1], "ro")
    side.set_xlabel("distance from orbit axis [m]")
    side.set_ylabel("altitude [m]")
    side.set_title("side view (co-rotating)")
    side.grid(True, alpha=0.3)
    top.set_xlabel("x [m] (co-rotating, drogue on +x)")
    top.set_ylabel("y [m]")
    top.set_title("top view: tow point ^, drogue o")
    top.set_aspect("equal", adjustable="datalim")
    top.grid(True, alpha=0.3)
    side.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
