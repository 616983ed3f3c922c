"""The paper's figures (and ours) from a run's time series; each function draws into given axes.

Usable from a notebook: ``plot_image_plane(ts, ax)`` etc., or ``write_case_figures(ts, config, out_dir)``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from drake_vsadmit.config import CONTROLLERS, Config

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:gray")


def plot_image_plane(ts: dict[str, np.ndarray], ax, config: Config | None = None) -> None:
    """Fig. 4(a): the four features in the pixel plane (solid) with the desired ones (red dashed)."""
    s, s_d = ts["s_true"], ts["s_d"]
    for i in range(s.shape[1] // 2):
        ax.plot(s[:, 2 * i], s[:, 2 * i + 1], color=COLORS[i], lw=1.2, label=f"point {i + 1}")
        ax.plot(s_d[:, 2 * i], s_d[:, 2 * i + 1], "r--", lw=0.8, label="desired" if i == 0 else None)
        ax.plot(s[0, 2 * i], s[0, 2 * i + 1], "o", color=COLORS[i])
        ax.annotate(f"P{i + 1}", (s[0, 2 * i], s[0, 2 * i + 1]), textcoords="offset points", xytext=(4, 4))
    w, h = (1024, 1024) if config is None else config.camera.image_size_px
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)  # image convention: v grows downwards
    ax.set_aspect("equal")
    ax.set_xlabel("u [px]")
    ax.set_ylabel("v [px]")
    ax.set_title("image plane")
    ax.legend(fontsize=7, loc="best")


def plot_position_errors(ts: dict[str, np.ndarray], ax) -> None:
    """Fig. 4(b): tool-tip position error p_tool - p_d per axis [m]."""
    e = ts["p_tool"] - ts["p_d"]
    for j, name in enumerate("xyz"):
        ax.plot(ts["t"], e[:, j], lw=1.0, label=f"e_{name}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("p_tool - p_d [m]")
    ax.set_title("position error")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plot_joint_torques(ts: dict[str, np.ndarray], ax, config: Config | None = None, key: str = "tau_cmd") -> None:
    """Fig. 4(c) / 7: joint torques [Nm], with the saturation bounds when they are active."""
    tau = ts[key]
    for j in range(tau.shape[1]):
        ax.plot(ts["t"], tau[:, j], lw=0.8, color=COLORS[j % len(COLORS)], label=f"joint {j + 1}")
    if config is not None and config.saturation.enabled:
        ax.axhline(max(config.saturation.tau_max_Nm), color="k", ls=":", lw=0.8)
        ax.axhline(min(config.saturation.tau_min_Nm), color="k", ls=":", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [Nm]")
    ax.set_title("commanded joint torque" if key == "tau_cmd" else "applied joint torque")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)


def plot_force(ts: dict[str, np.ndarray], ax) -> None:
    """Fig. 5: normal contact force against the command [N]."""
    ax.plot(ts["t"], ts["F_n"], lw=1.0, label="F_n (true)")
    if np.any(ts["F_meas"] != ts["F_n"]):
        ax.plot(ts["t"], ts["F_meas"], lw=0.5, alpha=0.5, label="F_meas")
    ax.plot(ts["t"], ts["F_d"], "r--", lw=1.0, label="F_d")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force [N]")
    ax.set_title("normal force")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plot_adaptive_gains(ts: dict[str, np.ndarray], ax) -> None:
    """Adaptive gains k(t) (not shown in the paper)."""
    ax.plot(ts["t"], ts["k"], lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("k")
    ax.set_title("adaptive gains")
    ax.grid(alpha=0.3)


def plot_auxiliary_state(ts: dict[str, np.ndarray], ax) -> None:
    """The ADM state ξ′₁ [px] (not shown in the paper)."""
    m = ts["xi"].shape[1] // 2
    ax.plot(ts["t"], ts["xi"][:, :m], lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ξ'₁ [px]")
    ax.set_title("auxiliary dynamic state")
    ax.grid(alpha=0.3)


def write_case_figures(ts: dict[str, np.ndarray], config: Config, out_dir: Path, tag: str = "") -> list[Path]:
    """Write the PNG figures of one run into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    title = tag or f"{config.case} / {config.controller}"
    written = []

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    plot_image_plane(ts, axes[0], config)
    plot_position_errors(ts, axes[1])
    plot_joint_torques(ts, axes[2], config)
    fig.suptitle(f"{title}: image trajectories, position errors, input torques (paper Fig. 4)")
    fig.tight_layout()
    written.append(_save(fig, out_dir / "fig4_image_errors_torques.png"))

    fig, ax = plt.subplots(figsize=(7, 4))
    plot_force(ts, ax)
    ax.set_title(f"{title}: normal force against command (paper Fig. 5)")
    fig.tight_layout()
    written.append(_save(fig, out_dir / "fig5_force.png"))

    for name, fn in (
        ("image_plane", plot_image_plane),
        ("position_errors", plot_position_errors),
        ("joint_torques", plot_joint_torques),
        ("force", plot_force),
        ("adaptive_gains", plot_adaptive_gains),
        ("auxiliary_state", plot_auxiliary_state),
    ):
        fig, ax = plt.subplots(figsize=(7, 4.5) if name != "image_plane" else (6, 6))
        if fn in (plot_image_plane, plot_joint_torques):
            fn(ts, ax, config)
        else:
            fn(ts, ax)
        ax.set_title(f"{title}: {ax.get_title()}")
        fig.tight_layout()
        written.append(_save(fig, out_dir / f"{name}.png"))
    return written


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------------------------
# The paper's figures across runs (``vsadmit paper``); each takes time series dictionaries by controller.

PAPER_ORDER = ("ltasmc", "asmc", "pvfc")
LABELS = {name: choice.label for name, choice in CONTROLLERS.items()}


def load_timeseries(path: Path) -> dict[str, np.ndarray]:
    """A run's ``timeseries.npz`` as a dictionary."""
    with np.load(Path(path)) as data:
        return {k: data[k] for k in data.files}


def fig4_case1(runs: dict[str, dict[str, np.ndarray]], config: Config | None = None):
    """Fig. 4: per controller (rows) image-plane trajectories, position errors and input torques."""
    names = [c for c in PAPER_ORDER if c in runs]
    fig, axes = plt.subplots(len(names), 3, figsize=(15, 4.2 * len(names)), squeeze=False)
    for row, c in enumerate(names):
        plot_image_plane(runs[c], axes[row, 0], config)
        plot_position_errors(runs[c], axes[row, 1])
        plot_joint_torques(runs[c], axes[row, 2], config)
        for ax in axes[row]:
            ax.set_title(f"{LABELS[c]}: {ax.get_title()}")
    fig.suptitle("Case 1 (paper Fig. 4)")
    fig.tight_layout()
    return fig


def fig5_force(case1: dict[str, dict[str, np.ndarray]], case3: dict[str, dict[str, np.ndarray]]):
    """Fig. 5: normal force against the command, Case 1 (a) and Case 3 (b)."""
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
    for ax, runs, title in ((axes[0], case1, "(a) Case 1"), (axes[1], case3, "(b) Case 3, seed 0")):
        for c in PAPER_ORDER:
            if c in runs:
                ax.plot(runs[c]["t"], runs[c]["F_n"], lw=1.0, label=LABELS[c])
        any_run = next(iter(runs.values()), None)
        if any_run is not None:
            ax.plot(any_run["t"], any_run["F_d"], "r--", lw=1.0, label="F_d")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("F_n [N]")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Force against command (paper Fig. 5)")
    fig.tight_layout()
    return fig


def fig6_case2_errors(with_adm: dict[str, np.ndarray], without: dict[str, np.ndarray], t_end: float = 3.0):
    """Fig. 6: Case 2 position errors per axis with and without the ADM (approach phase)."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for j, axis in enumerate("xyz"):
        ax = axes[j]
        for ts, label, style in ((with_adm, "with ADM", "-"), (without, "without ADM", "--")):
            m = ts["t"] <= t_end
            ax.plot(ts["t"][m], (ts["p_tool"] - ts["p_d"])[m, j], style, lw=1.2, label=label)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"e_{axis} [m]")
        ax.set_title(f"{axis}-axis")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Case 2: tracking errors of LTASMC with and without the auxiliary dynamic model (paper Fig. 6)")
    fig.tight_layout()
    return fig


def fig7_case2_torques(
    with_adm: dict[str, np.ndarray], without: dict[str, np.ndarray], config: Config, t_end: float = 3.0
):
    """Fig. 7: Case 2 applied torques with and without the ADM, saturation bounds drawn."""
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.5), sharey=True)
    for ax, ts, title in ((axes[0], with_adm, "with ADM"), (axes[1], without, "without ADM")):
        m = ts["t"] <= t_end
        sub = {k: (v[m] if isinstance(v, np.ndarray) and len(v) == len(m) else v) for k, v in ts.items()}
        plot_joint_torques(sub, ax, config, key="tau_applied")
        ax.set_title(f"{title}: applied torque")
    fig.suptitle("Case 2: input torques (paper Fig. 7)")
    fig.tight_layout()
    return fig


def fig8_case3(runs: dict[str, dict[str, np.ndarray]], config: Config | None = None):
    """Fig. 8: Case 3 tracking errors (a-c) and input torques (d-f) per controller."""
    names = [c for c in PAPER_ORDER if c in runs]
    fig, axes = plt.subplots(2, len(names), figsize=(5 * len(names), 8), squeeze=False)
    for col, c in enumerate(names):
        plot_position_errors(runs[c], axes[0, col])
        plot_joint_torques(runs[c], axes[1, col], config)
        axes[0, col].set_title(f"{LABELS[c]}: position error")
        axes[1, col].set_title(f"{LABELS[c]}: commanded torque")
    fig.suptitle("Case 3, seed 0 (paper Fig. 8)")
    fig.tight_layout()
    return fig


def fig_gains(runs: dict[str, dict[str, np.ndarray]]):
    """Not in the paper: adaptive gains k(t) of LTASMC and ASMC."""
    names = [c for c in ("ltasmc", "asmc") if c in runs]
    fig, axes = plt.subplots(1, len(names), figsize=(7 * len(names), 4), squeeze=False)
    for ax, c in zip(axes[0], names, strict=True):
        plot_adaptive_gains(runs[c], ax)
        ax.set_yscale("symlog", linthresh=1e-4)
        ax.set_title(f"{LABELS[c]}: adaptive gains k(t)")
    fig.tight_layout()
    return fig


def fig_adm_state_and_torques(ts: dict[str, np.ndarray], config: Config, t_end: float = 3.0):
    """Not in the paper: the ADM state ξ′₁ and commanded against applied torque (Case 2, LTASMC)."""
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
    m = ts["t"] <= t_end
    k = ts["xi"].shape[1] // 2
    axes[0].plot(ts["t"][m], ts["xi"][m, :k], lw=0.9)
    axes[0].set_title("ADM state ξ'₁ [px]")
    axes[0].set_xlabel("t [s]")
    axes[0].grid(alpha=0.3)
    for j in range(ts["tau_cmd"].shape[1]):
        color = COLORS[j % len(COLORS)]
        axes[1].plot(ts["t"][m], ts["tau_cmd"][m, j], "--", color=color, lw=0.8)
        axes[1].plot(ts["t"][m], ts["tau_applied"][m, j], "-", color=color, lw=1.0, label=f"joint {j + 1}")
    if config.saturation.enabled:
        for b in (max(config.saturation.tau_max_Nm), min(config.saturation.tau_min_Nm)):
            axes[1].axhline(b, color="k", ls=":", lw=0.8)
    axes[1].set_title("commanded (dashed) and applied (solid) torque [Nm]")
    axes[1].set_xlabel("t [s]")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.suptitle("Case 2, LTASMC with ADM")
    fig.tight_layout()
    return fig


def save(fig, path: Path) -> Path:
    """Save a figure as PNG and close it."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, Path(path))
