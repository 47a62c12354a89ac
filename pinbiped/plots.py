"""Figures with matplotlib (imported lazily, drawn off-screen)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .model import Biped
    from .walker import Step

__all__ = ["walk_figure"]

_LINK_LABELS = ("θ1 stance shank", "θ2 stance thigh", "θ3 swing thigh", "θ4 swing shank")


def _pyplot():  # type: ignore[no-untyped-def]
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise ImportError("pinbiped's figures need matplotlib: pip install matplotlib") from exc
    return plt


def _stick(ax, biped: Biped, theta: np.ndarray, foot: np.ndarray, colors: tuple[str, str]) -> None:  # type: ignore[no-untyped-def]
    pts = biped.points(theta) + foot
    ax.plot(pts[:3, 0], pts[:3, 1], "-", color=colors[0], lw=1.2, alpha=0.8)
    ax.plot(pts[2:, 0], pts[2:, 1], "-", color=colors[1], lw=1.2, alpha=0.8)


def walk_figure(biped: Biped, steps: list[Step], path: Path) -> Path:
    """Link angles over the simulated steps, and stick figures of the first and last steps."""
    plt = _pyplot()
    fig, (ax_a, ax_s) = plt.subplots(2, 1, figsize=(8.0, 7.0), constrained_layout=True)
    t0, foot = 0.0, np.zeros(2)
    feet = []
    for k, step in enumerate(steps):
        for i in range(4):
            ax_a.plot(
                t0 + step.t,
                step.theta[:, i],
                color=f"C{i}",
                label=_LINK_LABELS[i] if k == 0 else None,
            )
        ax_a.axvline(t0 + step.duration, color="0.85", lw=0.8, zorder=0)
        feet.append(foot.copy())
        t0 += step.duration
        foot = foot + step.landing
    ax_a.set_xlabel("time [s]")
    ax_a.set_ylabel("absolute link angle [rad]")
    ax_a.set_title(f"{len(steps)} simulated step(s); grey lines: impacts")
    ax_a.legend(loc="upper right", fontsize=8, ncol=2)
    shown = [0] if len(steps) == 1 else [0, len(steps) - 1]
    palette = {0: ("tab:blue", "tab:orange"), 1: ("tab:green", "tab:red")}
    for n, k in enumerate(shown):
        step = steps[k]
        for j in range(0, len(step.t), 6):
            _stick(ax_s, biped, step.theta[j], feet[k], palette[n])
        ax_s.plot([], [], color=palette[n][0], label=f"step {k + 1}: stance leg")
        ax_s.plot([], [], color=palette[n][1], label=f"step {k + 1}: swing leg")
    x_max = max(f[0] for f in feet) + 0.6
    ax_s.axhline(0.0, color="k", lw=0.8)
    ax_s.set_xlim(-0.5, x_max)
    ax_s.set_aspect("equal")
    ax_s.set_xlabel("x [m]")
    ax_s.set_ylabel("z [m]")
    ax_s.set_title("stick figures of the first and last steps (every 0.1 of a step)")
    ax_s.legend(loc="upper left", fontsize=8, ncol=2)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
