"""Figures with matplotlib (imported lazily, drawn off-screen)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .files import replacing

if TYPE_CHECKING:
    from .gait import Gait
    from .model import Biped
    from .walker import Step

__all__ = [
    "atlas_figures",
    "bracketed_minimum",
    "forward_figure",
    "gait_overview",
    "j_vs_t_figure",
    "objective_label",
    "passive_phase_figure",
    "series_panels",
    "stick_panels",
    "sticks",
    "walk_figure",
]

_LINK_LABELS = ("θ1 stance shank", "θ2 stance thigh", "θ3 swing thigh", "θ4 swing shank")


def _pyplot():  # type: ignore[no-untyped-def]
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise ImportError("pinbiped's figures need matplotlib: pip install matplotlib") from exc
    return plt


STANCE_COLOR, SWING_COLOR, TOE_COLOR = "tab:blue", "tab:orange", "tab:red"


def sticks(ax, frames: np.ndarray, toe: np.ndarray, slope: float) -> None:  # type: ignore[no-untyped-def]
    """Stick figures of one step (stance leg blue, swing leg orange), the swing toe's path
    and the ground along the slope, in the stance foot's frame; axes fitted to all of it.

    Args:
        frames: Ankle, knee, hip, knee, toe of each drawn instant (k x 5 x 2) [m].
        toe: The swing toe's path (n x 2) [m].
        slope: Ground slope, positive downhill [rad]: the ground is z = -x tan(slope).
    """
    for pts in frames:
        ax.plot(pts[:3, 0], pts[:3, 1], "-", color=STANCE_COLOR, lw=1.1, alpha=0.8)
        ax.plot(pts[2:, 0], pts[2:, 1], "-", color=SWING_COLOR, lw=1.1, alpha=0.8)
    ax.plot(toe[:, 0], toe[:, 1], ":", color=TOE_COLOR, lw=1.2, label="swing toe path")
    xy = np.vstack([frames.reshape(-1, 2), toe])
    pad = 0.05 * np.ptp(xy, axis=0).max()
    x = np.array([xy[:, 0].min() - pad, xy[:, 0].max() + pad])
    ground = -np.tan(slope) * x
    ax.plot(x, ground, "k", lw=0.8, label="ground" if slope == 0 else "ground (slope)")
    ax.plot([], [], color=STANCE_COLOR, label="stance leg")
    ax.plot([], [], color=SWING_COLOR, label="swing leg")
    ax.set_xlim(x)
    ax.set_ylim(min(xy[:, 1].min(), ground.min()) - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_ylabel("z [m]")


def walk_figure(biped: Biped, steps: list[Step], path: Path, slope: float = 0.0) -> Path:
    """Link angles over the simulated steps, and stick figures of the first and last steps
    (on the ground of slope ``slope`` [rad], positive downhill)."""
    plt = _pyplot()
    fig = plt.figure(figsize=(9.0, 7.0), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, height_ratios=[1.0, 1.1])
    ax_a = fig.add_subplot(grid[0, :])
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
    ax_a.set_xlabel("t [s]")
    ax_a.set_ylabel("absolute link angle [rad]")
    ax_a.set_title(f"{len(steps)} simulated step(s); grey lines: impacts")
    ax_a.legend(loc="center right", fontsize=8, ncol=2)
    shown = [0] if len(steps) == 1 else [0, len(steps) - 1]
    for n, k in enumerate(shown):
        ax = fig.add_subplot(grid[1, n])
        step = steps[k]
        frames = np.array([biped.points(th) for th in step.theta[::6]])
        toe = np.array([biped.toe(th) for th in step.theta])
        sticks(ax, frames, toe, slope)
        ax.set_xlabel("x from the stance foot [m]")
        end = f"\nfell: {step.fell}" if step.fell else ""
        ax.set_title(f"step {k + 1} (stance foot at x = {feet[k][0]:.2f} m){end}", fontsize=9)
        ax.legend(loc="upper left", fontsize=7)
    return _save(fig, plt, path)


_LOCK_LABELS = {
    "none": "knees free (with flexion)",
    "stance": "stance knee locked",
    "both": "both knees locked",
}


def objective_label(objective: str = "torque", weights: tuple[float, ...] = (1, 1, 1, 1)) -> str:
    """The minimised objective as an axis label, with its weights k_wi and unit."""
    terms = [f"{'' if w == 1 else f'{w:g} '}{{}}{i + 1}" for i, w in enumerate(weights) if w != 0]
    if objective == "torque":
        total = " + ".join(t.format("u") + "²" for t in terms)
        return f"J = ∫ ({total}) dt [N² m² s]"
    work = " + ".join(t.format("|p") + "|" for t in terms)  # p_i = u_i q_i'
    if objective == "work":
        return f"mechanical work ∫ ({work}) dt [J]"
    return f"cost of transport ∫ ({work}) dt / (m g s) [-]"


def bracketed_minimum(values: np.ndarray, ok: np.ndarray) -> int | None:
    """Index of the lowest converged value if converged neighbours on both sides are higher
    (a minimum the sweep brackets), else None (it lies at an end, or next to a failure)."""
    if not ok.any():
        return None
    best = int(np.argmin(np.where(ok, values, np.inf)))
    inside = 0 < best < len(values) - 1 and bool(ok[best - 1] and ok[best + 1])
    return best if inside else None


def j_vs_t_figure(
    runs: list[dict],
    path: Path,
    title: str = "",
    ylabel: str | None = None,
) -> Path:
    """The minimised objective against the period T for each knee mode (the paper's Fig. 9).

    ``runs`` are sweep.json's: period, lock_knee, success and ``objective``
    (or ``J``). Log scale with plain tick labels; filled marks converged,
    open marks did not; a star marks each mode's minimum where the sweep
    brackets it (converged neighbours on both sides), and the legend says
    so when the lowest value is at an end of the sweep instead.
    """
    from matplotlib.ticker import FuncFormatter, NullFormatter

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.2), constrained_layout=True)
    values = []
    for n, lock in enumerate(dict.fromkeys(r["lock_knee"] for r in runs)):
        sel = sorted((r for r in runs if r["lock_knee"] == lock), key=lambda r: r["period"])
        t = np.array([r["period"] for r in sel])
        j = np.array([r.get("objective", r["J"]) for r in sel])
        ok = np.array([r["success"] for r in sel], dtype=bool)
        values.append(j)
        label = _LOCK_LABELS.get(lock, lock)
        best = bracketed_minimum(j, ok)
        if best is not None:
            label += f": minimum at T = {t[best]:.3g} s"
            ax.plot(t[best], j[best], "*", color=f"C{n}", ms=12, mec="k", mew=0.5)
        elif ok.any():
            low = int(np.argmin(np.where(ok, j, np.inf)))
            label += f": lowest at T = {t[low]:.3g} s, no minimum bracketed"
        ax.plot(t, j, "-", color=f"C{n}", label=label)
        ax.plot(t[ok], j[ok], "o", color=f"C{n}", ms=4)
        if (~ok).any():
            ax.plot(t[~ok], j[~ok], "o", mfc="white", color=f"C{n}", ms=6)
    if not all(r["success"] for r in runs):
        ax.plot([], [], "o", mfc="white", color="0.3", ms=6, label="not converged")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    ax.yaxis.set_major_formatter(plain)
    positive = np.concatenate(values)[np.concatenate(values) > 0]
    narrow = positive.size and positive.max() / positive.min() < 30
    ax.yaxis.set_minor_formatter(plain if narrow else NullFormatter())
    ax.set_xlabel("step period T [s]")
    locked = any(r["lock_knee"] != "none" for r in runs)
    ax.set_ylabel(
        (ylabel or objective_label()) + ("\n(a locked knee's term left out)" if locked else "")
    )
    ax.set_title(title or "Objective against step period", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="best")
    return _save(fig, plt, path)


def _save(fig, plt, path: Path) -> Path:  # type: ignore[no-untyped-def]
    """Save atomically (a temporary file, then renamed) and close."""
    try:
        with replacing(path) as tmp:
            fig.savefig(tmp, dpi=120, format=Path(path).suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)
    return Path(path)


_U_LABELS = ("u1 stance ankle", "u2 stance knee", "u3 hip", "u4 swing knee")
_W_LABELS = ("θ1' stance shank", "θ2' stance thigh", "θ3' swing thigh", "θ4' swing shank")


def _stick_panel(ax, biped: Biped, gait: Gait, every: int = 10) -> None:  # type: ignore[no-untyped-def]
    frames = np.array([biped.points(th) for th in gait.samples["theta"][::every]])
    sticks(ax, frames, gait.samples["toe"], gait.problem["slope"])
    ax.set_xlabel("x from the stance foot [m]")


def _title(gait: Gait) -> str:
    return f"T = {gait.problem['period']:.2f} s, J = {gait.J:.3f} N² m² s"


def stick_panels(biped: Biped, gaits: list[Gait], path: Path, title: str) -> Path:
    """Stick figures of one step per gait, every 1/12 of the step, with the toe path (Fig. 5)."""
    plt = _pyplot()
    fig, axes = plt.subplots(
        1, len(gaits), figsize=(3.2 * len(gaits), 3.6), squeeze=False, constrained_layout=True
    )
    for ax, gait in zip(axes[0], gaits, strict=True):
        _stick_panel(ax, biped, gait)
        ax.set_title(_title(gait), fontsize=9)
    lo = np.min([ax.get_xlim()[0] for ax in axes[0]]), np.min([ax.get_ylim()[0] for ax in axes[0]])
    hi = np.max([ax.get_xlim()[1] for ax in axes[0]]), np.max([ax.get_ylim()[1] for ax in axes[0]])
    for ax in axes[0]:  # one scale for every panel (the ground drawn over the widest)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    axes[0, 0].legend(loc="upper left", fontsize=7)
    fig.suptitle(title)
    return _save(fig, plt, path)


def series_panels(gaits: list[Gait], key: str, path: Path, title: str) -> Path:
    """Joint torques (``key="torque"``) or link rates (``"dtheta"``) over the step, per gait."""
    plt = _pyplot()
    labels, unit = (
        (_U_LABELS, "joint torque [N m]")
        if key == "torque"
        else (_W_LABELS, "link angular velocity [rad/s]")
    )
    fig, axes = plt.subplots(
        1,
        len(gaits),
        figsize=(3.4 * len(gaits), 3.4),
        squeeze=False,
        sharey=True,
        constrained_layout=True,
    )
    for ax, gait in zip(axes[0], gaits, strict=True):
        t, y = gait.samples["t"], gait.samples[key]
        for i in range(4):
            ax.plot(t, y[:, i], color=f"C{i}", label=labels[i])
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_title(_title(gait), fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(unit)
    axes[0, -1].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return _save(fig, plt, path)


def gait_overview(biped: Biped, gait: Gait, path: Path, title: str) -> Path:
    """Stick figure, joint torques and link rates of one gait (the paper's Fig. 8)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.8), constrained_layout=True)
    _stick_panel(axes[0], biped, gait)
    axes[0].set_title("(a) stick figure", fontsize=9)
    axes[0].legend(loc="upper left", fontsize=7)
    for ax, key, labels, unit, tag in (
        (axes[1], "torque", _U_LABELS, "joint torque [N m]", "(b) joint torques"),
        (axes[2], "dtheta", _W_LABELS, "link angular velocity [rad/s]", "(c) angular velocities"),
    ):
        for i in range(4):
            ax.plot(gait.samples["t"], gait.samples[key][:, i], color=f"C{i}", label=labels[i])
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(unit)
        ax.set_title(tag, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{title} ({_title(gait)})")
    return _save(fig, plt, path)


def forward_figure(gait: Gait, simulated: np.ndarray, path: Path, title: str) -> Path:
    """Planned (lines) against forward-simulated (dots) angles and rates (the paper's Fig. 10)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 3.8), constrained_layout=True)
    t = gait.samples["t"]
    for ax, key, off, unit in (
        (axes[0], "theta", 0, "absolute link angle [rad]"),
        (axes[1], "dtheta", 4, "link angular velocity [rad/s]"),
    ):
        for i in range(4):
            ax.plot(t, gait.samples[key][:, i], color=f"C{i}", label=f"θ{i + 1} planned")
            ax.plot(t[::4], simulated[::4, off + i], "o", ms=3, mfc="none", color=f"C{i}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    axes[0].plot([], [], "o", mfc="none", color="0.3", label="forward simulation")
    axes[0].legend(fontsize=7, ncol=2)
    v = gait.verification
    fig.suptitle(
        f"{title}\nlargest difference: {v['forward_max_angle_error']:.1e} rad in angle, "
        f"{v['forward_max_velocity_error']:.1e} rad/s in rate"
    )
    return _save(fig, plt, path)


def passive_phase_figure(docs: list[dict], path: Path, title: str = "") -> Path:
    """Passive limit cycles (``passive.json`` documents) in the phase plane, with a stick figure.

    Per document, left: each shank's angle from the slope normal (the stance
    shank θ1 - γ; the swing shank, toe to knee, θ4 - π - γ) against its rate
    over one step; dashed, the rate jumps at the impact, where the stance leg
    becomes the swing leg and the other way round, closing the cycle of one
    leg over two steps. Right: the step as a stick figure every 1/10 of the
    period, the swing toe's path and the slope.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(docs), 2, figsize=(10.0, 3.9 * len(docs)), squeeze=False, constrained_layout=True
    )
    for row, doc in zip(axes, docs, strict=True):
        gamma = doc["slope"]
        theta = np.asarray(doc["samples"]["theta"])
        rate = np.asarray(doc["samples"]["dtheta"])
        stance, swing = theta[:, 0] - gamma, theta[:, 3] - np.pi - gamma
        ax = row[0]
        ax.plot(stance, rate[:, 0], color="tab:blue", label="stance shank θ1 - γ")
        ax.plot(swing, rate[:, 3], color="tab:orange", label="swing shank θ4 - π - γ")
        after = doc["fixed_point"]["dtheta"]
        before = doc["before_impact"]["dtheta"]
        # Impact: the stance shank (end of step) becomes the swing shank (start), and back.
        ax.plot([stance[-1]] * 2, [before[0], after[3]], "--", color="0.5", lw=1.0)
        ax.plot([swing[-1]] * 2, [before[3], after[0]], "--", color="0.5", lw=1.0)
        ax.plot([stance[0], swing[0]], [rate[0, 0], rate[0, 3]], "o", color="k", ms=4)
        ax.plot([], [], "--", color="0.5", label="impact (foot exchange)")
        ax.plot([], [], "o", color="k", ms=4, label="just after impact")
        ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)
        ax.axvline(0.0, color="0.85", lw=0.8, zorder=0)
        ax.set_xlabel("shank angle from the slope normal [rad]")
        ax.set_ylabel("shank angular velocity [rad/s]")
        radius = doc["return_map"]["spectral_radius"]
        ax.set_title(
            f"{doc['model']['name']}: slope {doc['slope_deg']:.4g}°, T = {doc['period']:.4g} s, "
            f"step {doc['step_length']:.4g} m\nspectral radius {radius:.4g} "
            f"({'stable' if radius < 1 else 'unstable'})",
            fontsize=9,
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        _passive_sticks(row[1], doc, theta)
    if title:
        fig.suptitle(title)
    return _save(fig, plt, path)


def _passive_sticks(ax, doc: dict, theta: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    """Stick figures from the link lengths and absolute angles; toe path; the slope line."""
    lengths = np.array([link["length"] for link in doc["model"]["links"]])
    frames = []
    for j in np.linspace(0, len(theta) - 1, 11).astype(int):
        d = lengths[:, None] * np.column_stack([np.sin(theta[j]), np.cos(theta[j])])
        frames.append(np.vstack([np.zeros(2), np.cumsum(d, axis=0)]))
    sticks(ax, np.array(frames), np.asarray(doc["samples"]["toe"]), doc["slope"])
    ax.set_xlabel("x from the stance foot [m]")
    ax.set_title(f"one step, clearance {doc['clearance']}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")


def atlas_figures(doc: dict, out: Path, name: str) -> tuple[Path, Path]:
    """The atlas (atlas.json's ``doc``): ``out/atlas_maps.png``, maps over (speed, step
    length) of J per distance and of the cost of transport, with iso-speed lines and the
    optimal step length at each speed, the unreachable and not-converged cells marked;
    ``out/atlas_power_law.png``, the optimal step length against speed on log axes with
    the fitted power laws."""
    plt = _pyplot()
    periods, steps = np.array(doc["periods"]), np.array(doc["step_lengths"])
    t_grid, s_grid = np.meshgrid(periods, steps, indexing="ij")
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4.6), constrained_layout=True)
    for ax, key, label in zip(
        axes,
        ("J_per_distance", "cost_of_transport"),
        ("J per distance [N² m s]", "cost of transport [-]"),
        strict=True,
    ):
        values = np.full(t_grid.shape, np.nan)
        for cell in doc["cells"]:
            i, j = list(periods).index(cell["period"]), list(steps).index(cell["step_length"])
            if cell.get("success"):
                values[i, j] = cell[key]
        positive = np.where(values > 0, values, np.nan)
        mesh = ax.pcolormesh(
            s_grid / t_grid, s_grid, np.log10(positive), shading="nearest", cmap="viridis"
        )
        fig.colorbar(mesh, ax=ax, label=f"log10 {label}")
        for v in np.linspace((steps / periods.max()).min(), (steps / periods.min()).max(), 7):
            ax.axvline(v, color="w", lw=0.5, ls=":", alpha=0.8)
        fit = doc["optimal_step_length"][key]
        if fit["speeds"]:
            ax.plot(fit["speeds"], fit["steps"], "r.-", lw=1.2, label="least at each speed")
        for cell in doc["cells"]:
            v, s = cell["speed"], cell["step_length"]
            if not cell.get("reachable", True):
                ax.plot(v, s, "x", color="0.5", ms=5)
            elif not cell.get("success"):
                ax.plot(v, s, "x", color="r", ms=6)
        ax.plot([], [], "x", color="0.5", label="out of reach")
        ax.plot([], [], "x", color="r", label="not converged")
        ax.set(xlabel="speed v = step / T [m/s]", ylabel="step length [m]", title=label)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{name}: gait atlas (dotted: iso-speed lines)", fontsize=10)
    maps = _save(fig, plt, out / "atlas_maps.png")
    fig, ax = plt.subplots(figsize=(5.6, 4.4), constrained_layout=True)
    for n, (key, label) in enumerate(
        (("J_per_distance", "least J per distance"), ("cost_of_transport", "least CoT"))
    ):
        fit = doc["optimal_step_length"][key]
        if not fit["speeds"]:
            continue
        v, s = np.array(fit["speeds"]), np.array(fit["steps"])
        ax.plot(v, s, "o", color=f"C{n}", ms=4, label=label)
        if "b" in fit:
            line = fit["a"] * v ** fit["b"]
            ax.plot(
                v,
                line,
                "-",
                color=f"C{n}",
                label=f"step = {fit['a']:.3g} v^{fit['b']:.2f} "
                f"[{fit['b_low']:.2f}, {fit['b_high']:.2f}]",
            )
        bent = fit.get("curved")
        if bent and "a" in bent:
            lv = np.log(np.geomspace(v.min(), v.max(), 50))
            ax.plot(
                np.exp(lv),
                bent["a"] * np.exp(bent["b"] * lv + bent["c"] * lv**2),
                "--",
                color=f"C{n}",
                lw=1,
                label=f"curved: local exponent {bent['b_local_low']:.2f} to "
                f"{bent['b_local_high']:.2f}",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set(xlabel="speed [m/s]", ylabel="optimal step length [m]", title=f"{name}")
    ax.grid(alpha=0.3, which="both")
    if ax.lines:
        ax.legend(fontsize=8)
    else:
        ax.text(
            0.5,
            0.5,
            "no speed with its least cost inside the grid",
            ha="center",
            transform=ax.transAxes,
        )
    law = _save(fig, plt, out / "atlas_power_law.png")
    return maps, law
