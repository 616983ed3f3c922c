"""The paper's figures (and ours) from a run's time series; each function draws into given axes.

Usable from a notebook: ``plot_image_plane(ts, ax)`` etc., or ``write_case_figures(ts, config, out_dir)``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # noqa: E402  (headless by default; notebooks may switch back)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_vsadmit.config import Config  # noqa: E402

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
