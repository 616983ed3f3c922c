"""Generate the notebooks in ``notebooks/`` from this script, so that they are reviewed as code.

Usage (from the repository root, with the project's virtual environment)::

    .venv/bin/python tools/make_notebooks.py           # (re)write notebooks/*.ipynb, without outputs
    .venv/bin/python tools/make_notebooks.py --check   # exit 1 if a committed notebook differs from this script

The notebooks are written clean: no outputs, no execution counts, and cell ids derived from the notebook
and the cell's position, so that regenerating an unchanged script changes no file.  Edit the cells here,
never in Jupyter (or copy a change made in Jupyter back here); ``tests/test_notebooks.py`` checks that
the committed files equal what this script writes, and executes each notebook with a short duration.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS_DIR = ROOT / "notebooks"

KERNELSPEC = {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"}


def md(text: str):
    return new_markdown_cell(textwrap.dedent(text).strip("\n"))


def code(*parts: str):
    """A code cell from one or more blocks of source, each dedented, separated by two blank lines."""
    return new_code_cell("\n\n\n".join(textwrap.dedent(part).strip("\n") for part in parts))


#: Helper shared by the notebooks: figures are rendered to PNG explicitly, so they show the same way in
#: Jupyter, nbclient and VS Code whatever matplotlib backend is active.
SHOW_HELPER = '''
def show(fig):
    """Display a matplotlib figure as a PNG image and close it."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buffer.getvalue(), format="png"))
'''


# ----------------------------------------------------------------------------------------------------------
# 01: the system diagram, block by block


def notebook_01() -> list:
    return [
        md(
            """
            # 01 · The system diagram, block by block

            Huang et al. (2024), Fig. 2, as the Drake `Diagram` that every run of this project simulates. This
            notebook builds it with the project's one builder, `drake_vsadmit.diagram.build_diagram`, draws it,
            and walks through its blocks with the paper's equation numbers. Each block is its own `LeafSystem`
            in `drake_vsadmit/systems/`; the printed ports are read from the built diagram, not typed by hand.

            The modelling decisions behind each block (and why the paper cannot be implemented literally) are in
            [`docs/modelling.md`](../docs/modelling.md); "paper-notes N" refers to the project's notes on the
            paper. Nothing is simulated here: the notebook runs in a few seconds.
            """
        ),
        code(
            """
            import shutil
            import subprocess

            from IPython.display import SVG, display

            from drake_vsadmit.config import case_path, load_config, replace
            from drake_vsadmit.diagram import build_diagram

            config = load_config(case_path(1))
            built = build_diagram(config, log=False)  # no loggers: only the blocks of Fig. 2
            diagram = built.diagram
            print(f"diagram {diagram.get_name()!r}: {len(diagram.GetSystems())} subsystems")
            print("blocks of Fig. 2:", ", ".join(built.systems))
            """
        ),
        md(
            """
            ## The diagram

            `GetGraphvizString(max_depth=1)` gives the diagram in Graphviz's DOT language. If Graphviz's `dot`
            program is installed it is rendered as SVG; otherwise the DOT text is printed (paste it into any
            Graphviz viewer), and the connection list of the next cell says the same in plain text.
            """
        ),
        code(
            """
            dot_source = diagram.GetGraphvizString(max_depth=1)
            dot = shutil.which("dot")
            if dot is not None:
                svg = subprocess.run([dot, "-Tsvg"], input=dot_source, capture_output=True, text=True, check=True)
                display(SVG(svg.stdout))
            else:
                print("Graphviz `dot` was not found on PATH; the DOT source of the diagram:\\n")
                print(dot_source)
            """
        ),
        code(
            """
            # Who feeds whom: every connection of the diagram, from Diagram.connection_map().
            connections = []
            for (dst, in_index), (src, out_index) in diagram.connection_map().items():
                connections.append(
                    (
                        src.get_name(),
                        src.get_output_port(int(out_index)).get_name(),
                        dst.get_name(),
                        dst.get_input_port(int(in_index)).get_name(),
                    )
                )
            connections.sort()
            width = max(len(f"{s}.{p}") for s, p, _, _ in connections)
            for src_name, out_name, dst_name, in_name in connections:
                print(f"{src_name + '.' + out_name:<{width}}  ->  {dst_name}.{in_name}")
            """
        ),
        code(
            """
            feeders = {(d, i): (s, o) for s, o, d, i in connections}


            def port_size(port) -> str:
                return str(port.size()) if port.size() > 0 else "abstract"


            def show_ports(name: str) -> None:
                \"\"\"Print a block's input and output ports (name, size) and what each input is connected to.\"\"\"
                system = diagram.GetSubsystemByName(name)
                print(f"{name}  ({type(system).__name__})")
                print("  inputs:")
                for i in range(system.num_input_ports()):
                    port = system.get_input_port(i)
                    src = feeders.get((name, port.get_name()))
                    origin = f"<- {src[0]}.{src[1]}" if src else "(not connected)"
                    print(f"    {port.get_name():<26} {port_size(port):>8}   {origin}")
                print("  outputs:")
                for i in range(system.num_output_ports()):
                    port = system.get_output_port(i)
                    print(f"    {port.get_name():<26} {port_size(port):>8}")
            """
        ),
        md(
            """
            ## DesiredTrajectory: the task, eqs. (52)–(53)

            The desired tool-tip path p_d(t) and the force command F_d(t) of Section 5.2, as functions of time:

            - t ∈ [0, 2] s: the approach of **eq. (52)**, p_d = (0.3, 0.05, 0.4005 + (2 − t)³/80) m;
            - t ∈ [2, 3] s: hold at the approach target;
            - t ≥ 3 s: the circle of **eq. (53)**, radius 0.05 m at 0.5 rad/s around (0.3, 0, 0.4), and F_d = 10 N.

            At t = 3 s the circle's velocity step, a 0.5 mm step in z and the force command come at once
            (paper-notes 12). The tool orientation of q(0) is held (paper-notes 13), so the desired camera pose
            only translates and the desired features s_d, ṡ_d, s̈_d (8 = 4 points × (u, v), in px) follow
            analytically from the projection; Z_d are their depths. Configuration: `trajectory.*`.
            """
        ),
        code('show_ports("desired_trajectory")'),
        md(
            """
            ## CameraFeatureSensor: the eye-in-hand camera, eqs. (6)–(7)

            A pinhole camera on link 6 that sees the four world points A1…A4 (z = 0.3 m). From the plant's body
            poses it computes the camera pose X_WC, the points in the camera frame and their projections,
            **eq. (6)**: s = (u, v) per point with f = 1000 px and principal point (512, 512). It outputs the
            measured features `s` (with optional Gaussian pixel noise, `camera.pixel_noise_std_px`), the
            noise-free `s_true` (for logs and metrics) and the depths `Z` (from the kinematics: the paper assumes
            all transforms are known).

            **Eq. (7)**, ṡ = L_s(s, Z) V_c = J_s q̇, is not computed here: the controllers evaluate the interaction
            matrix L_s from the measured (s, Z) and the camera Jacobian with their own arm model
            (`robot.py::ArmModel`). The sensor samples every `camera.sample_period_s` (1 ms) and holds, so a
            measurement reaches the controller one sample later (paper-notes 21). A point that leaves the image
            stops the run with a message naming it.
            """
        ),
        code('show_ports("camera_feature_sensor")'),
        md(
            """
            ## ForceSensor: the wrist force sensor

            The paper has no equation for the sensor; it measures the F_e of eq. (1) that the compliant plane of
            eq. (16) exerts. Here it reads the reaction force of the weld `ft_sensor` between flange and tool,
            as a real wrist sensor does, removes the tool's own weight and inertia (a calibrated payload) and
            projects the contact force on the plane normal: `F_n` ≥ 0 is the force the tool presses on the plane
            (paper-notes 7: e_f = F_d − F_n). `F_meas` = F_n plus optional noise (`force_sensor.noise_std_N`) is
            what the reference generator and the controllers read; `F_n` is the noise-free value for logs.
            """
        ),
        code('show_ports("force_sensor")'),
        md(
            """
            ## VisionAdmittanceReference: force error → reference features, eqs. (18)–(22)

            The paper's vision-admittance model (18) lives in feature space, but its matrices D_s, K_s are rank
            deficient and (19) has its factors in the wrong order (paper-notes 4). Left-multiplying (18) by J_sf⁺
            turns it into a Cartesian admittance along the plane normal n, driven by the PI force law **(22)**:

            B_a ë_p + D_a ė_p + K_a e_p = k_p e_f + k_j ∫e_f dt,  e_f = F_d − F_meas,  p_r = p_d − e_p n.

            - **Stiffness (paper-notes 5):** K_a = K_e/ρ. The paper reuses K_e = 10⁴ N/m (ρ = 1), which gives a
              force time constant of about 13 s; the default ρ = 200 matches the paper's reported convergence
              (`admittance.rho`; notebook 04 varies it). D_a = 10 N·s/m and B_a = 0.1 kg instead of the
              environment's D_e, B_e, which the 1 kHz loop cannot follow.
            - **Discretisation (paper-notes 6):** exact zero-order hold at 1 kHz, so even the literal admittance
              is integrated stably; the feed-forward ë_p is the mean over the last period.
            - **Mapping to features:** `exact` (default) projects the reference tool pose through the camera to
              s_r, ṡ_r, s̈_r; `first_order` uses the paper's e_s = L_s R_CW (p_r − p_d) (eqs. 19–21's intent).
              With e_p = 0 both give s_r = s_d.
            - **Force sign (paper-notes 7):** e_f > 0 (pressing too little) drives the reference deeper.

            Outputs: the reference features and their derivatives (px), the reference tool position `p_r` and
            the admittance offset `e_p` (m).
            """
        ),
        code('show_ports("vision_admittance_reference")'),
        md(
            """
            ## AuxiliaryDynamics: the auxiliary dynamic model (ADM), eqs. (23)–(28)

            It compensates actuator saturation. Its input is what saturation took away: Δτ = sat(τ) − τ from the
            saturation block, mapped to the feature acceleration lost, **eq. (23)**: Δr = M̄⁺ Δτ̄ = J_s M̂⁻¹ Δτ
            (with pseudo-inverses, paper-notes 2: M̄ is 8×8 of rank 6 and has no inverse). The controller
            provides J_s M̂⁻¹ of its tick on the port `feature_accel_map`, so this block needs no robot model.
            Per feature, **eq. (24)**: ξ̇′₁ = −Ĥ₁ ξ′₁ + ξ′₂, ξ̇′₂ = −Ĥ₂ ξ′₂ + Δr, with h₁ = 13 and h₂ = 50
            (`auxiliary_dynamics.h1`, `.h2`); ξ̇′₁ is output as well (27). The states enter the controller's error
            (29) and feed-forward (32)–(33), so the controller "knows" how far saturation pushed the features off.

            Discrete at the control rate with the exact zero-order-hold transition; its outputs are the state at
            the current tick, so there is neither a one-tick lag nor an algebraic loop. With Δτ ≡ 0 (no
            saturation) ξ stays 0. The "LTASMC without ADM" controller of Case 2 replaces this block by a
            constant zero source (see the end of this notebook).
            """
        ),
        code('show_ports("auxiliary_dynamics")'),
        md(
            """
            ## LTASMC: the leakage-type adaptive sliding-mode controller, eqs. (29)–(35)

            Every 1 ms, from the arm state [q; v], the measured features and depths, the reference s_r, ṡ_r, s̈_r,
            the ADM states and the measured force:

            - error and sliding variable: e_sf = s − s_r, e_c = e_sf − ξ′₁ **(29)**, r = ė_c + Λ e_c **(30)**;
            - feature acceleration command **(32)–(33)**: v = s̈_r − Ĥ₁ ξ̇′₁ − Ĥ₂ ξ′₂ − Λ ė_c − K sgn(r) − Φ r;
            - leakage-type adaptive law **(34)**: k̇ = |r| − μ k per feature (integrated exactly over a tick);
            - torque **(35)**, in the computed-torque form of paper-notes 1 (M̄⁻¹ does not exist):
              τ = M̂ J_s⁺ (v − J̇_s q̇) + C q̇ + g + Jᵀ F_e.

            Gains λ = 5, φ = 10, μ = 200, k(0) = 0 per feature (`ltasmc.*`). M̂ is the controller's own model
            (`control.inertia_uncertainty` perturbs it, eq. 54, Case 3). Besides `tau` it outputs J_s M̂⁻¹ for the
            ADM and, for logs, r, k and e_c. The baselines replace this block: ASMC (eq. 55, the same controller
            with the conventional adaptive law) and PVFC (eqs. 56–57, a feature PD on s_d plus a force PI).
            """
        ),
        code('show_ports("controller")'),
        md(
            """
            ## TorqueSaturation: actuator limits, eq. (2)

            τ_applied = sat(τ) + τ_d, with sat of **eq. (2)** per joint (enabled in Case 2, ±8 Nm, and Case 3,
            ±12 Nm; `saturation.*`) and the unknown disturbance τ_d of eq. (1) (Case 3: 0.01 |sat(τ)| N(0, 1)
            per joint per tick, `saturation.disturbance_fraction`). It also outputs Δτ = sat(τ) − τ, which the
            ADM needs; the disturbance is unknown to the ADM. In Case 1 the limits are ±∞ and the block passes
            the command through.
            """
        ),
        code('show_ports("torque_saturation")'),
        md(
            """
            ## The plant

            A continuous `MultibodyPlant` (SD7/700-class 6R arm from `urdf/sd7_700.urdf`, a 5 mm tool ball and
            the compliant surface patch with point contact, K_e = 10⁴ N/m) with its `SceneGraph`. It takes the
            applied torque and provides the state and the body poses, velocities, accelerations and reaction
            forces that the sensors read. Only its connected ports are listed here (it has many more).
            """
        ),
        code(
            """
            plant = built.robot.plant
            used_outputs = sorted({p for s, p, _, _ in connections if s == plant.get_name()})
            used_inputs = sorted({p for _, _, d, p in connections if d == plant.get_name()})
            print(f"{plant.get_name()}: {plant.num_input_ports()} input and {plant.num_output_ports()} output ports")
            print("  connected inputs: ", ", ".join(used_inputs))
            print("  connected outputs:", ", ".join(used_outputs))
            print(
                f"  {plant.num_positions()} positions, {plant.num_velocities()} velocities, "
                f"{plant.num_actuators()} actuators, time step {plant.time_step()} (continuous)"
            )
            """
        ),
        md(
            """
            ## The other controllers

            The same builder assembles the baselines: `asmc` keeps the ADM and the reference generator, `pvfc`
            tracks the desired features s_d and F_d itself (the reference generator stays only so that s_r and
            p_r are logged for every controller), and `ltasmc-noadm` feeds ξ ≡ 0 from a constant source.
            """
        ),
        code(
            """
            for controller in ("asmc", "pvfc", "ltasmc-noadm"):
                other = build_diagram(replace(config, controller=controller), log=False)
                blocks = [f"{name} ({type(system).__name__})" for name, system in other.systems.items()]
                print(f"{controller}:\\n  " + "\\n  ".join(blocks))
            """
        ),
    ]


# ----------------------------------------------------------------------------------------------------------
# 02: Case 1


def notebook_02() -> list:
    return [
        md(
            """
            # 02 · Case 1: the ideal case with LTASMC

            Case 1 of Section 5.3 (no saturation, no noise, exact model; `cases/case1.yaml`) with the paper's
            controller, simulated with `drake_vsadmit.simulate.run_simulation`, measured with
            `drake_vsadmit.metrics.compute_metrics` and drawn with the package's own plotting functions (the
            same that `vsadmit run` uses for its PNG files).

            The duration is read from the environment variable `VSADMIT_NOTEBOOK_DURATION` (default 20 s, the
            paper's; the tests use a fraction of a second). The task: approach until 2 s, hold until 3 s, then
            the circle with a 10 N force command. Metrics whose window lies beyond the simulated time are n/a.
            """
        ),
        code(
            """
            import io
            import math
            import os

            import matplotlib.pyplot as plt
            import numpy as np
            from IPython.display import Image, Markdown, display

            from drake_vsadmit import plots
            from drake_vsadmit.config import case_path, load_config
            from drake_vsadmit.metrics import STEADY_WINDOW_S, compute_metrics
            from drake_vsadmit.report import PAPER_VALUES
            from drake_vsadmit.simulate import run_simulation

            DURATION = float(os.environ.get("VSADMIT_NOTEBOOK_DURATION", "20.0"))
            """,
            SHOW_HELPER,
        ),
        code(
            """
            config = load_config(case_path(1))
            result = run_simulation(config, duration_s=DURATION)
            ts = result.timeseries
            print(
                f"simulated {result.sim_time_s:.2f} s in {result.wall_time_s:.1f} s wall time "
                f"(real-time factor {result.realtime_factor:.2f}, {result.steps} integrator steps, "
                f"{result.integrator})"
            )
            print(f"{len(ts['t'])} samples at the control rate; logged signals: {', '.join(sorted(ts))}")
            """
        ),
        md(
            """
            ## Metrics

            Definitions in [docs/modelling.md](../docs/modelling.md#metrics-metricspy-vsadmit-runs-metricsjson):
            convergence times in the approach window [0, 3) s, steady-state errors in the window
            [5, 20] s (clipped to the run), force convergence after the command at 3 s. The paper's values
            for LTASMC in Case 1 (Section 5.4) are shown where it gives one.
            """
        ),
        code(
            """
            metrics = compute_metrics(ts, config)
            paper = PAPER_VALUES[("case1", "ltasmc")]


            def fmt(x) -> str:
                return "n/a" if x is None or not math.isfinite(x) else f"{x:.4g}"


            rows = ["| metric | this run | paper |", "|---|---|---|"]
            for key, value in metrics.items():
                rows.append(f"| `{key}` | {fmt(value)} | {fmt(paper[key]) if key in paper else ''} |")
            display(Markdown("\\n".join(rows)))
            if DURATION < STEADY_WINDOW_S[0]:
                print(
                    f"The run ({DURATION} s) ends before the steady window starts at {STEADY_WINDOW_S[0]} s: "
                    "the steady-state metrics are n/a. Set VSADMIT_NOTEBOOK_DURATION=20 for the paper's run."
                )
            """
        ),
        md(
            """
            ## Image plane (paper Fig. 4a)

            The four features from their start (dots) to the end of the run (solid), with the desired features
            (red dashed). During the approach the camera comes closer to the points (the tool tip goes down from
            z ≈ 0.63 m to the plane at z = 0.4 m), so they spread out; on the circle they trace arcs, closed
            loops once the circle has been run once (4π s after t = 3 s).
            """
        ),
        code(
            """
            fig, ax = plt.subplots(figsize=(6, 6))
            plots.plot_image_plane(ts, ax, config)
            show(fig)
            """
        ),
        md(
            """
            ## Position errors (paper Fig. 4b)

            p_tool − p_d per axis. Left: the whole run; right: from 3 s on (if the run gets there), scaled to
            the contact phase, where e_z is the commanded penetration (about 1 mm: the reference goes into the
            surface to produce the force, paper-notes 14) and e_x, e_y are the tangential tracking errors.
            """
        ),
        code(
            """
            fig, axes = plt.subplots(1, 2, figsize=(13, 4))
            plots.plot_position_errors(ts, axes[0])
            plots.plot_position_errors(ts, axes[1])
            t = ts["t"]
            late = t >= min(3.0, t[-1])
            e_late = (ts["p_tool"] - ts["p_d"])[late]
            span = max(float(np.max(np.abs(e_late))), 1e-6)
            axes[1].set_xlim(t[late][0], t[-1])
            axes[1].set_ylim(-1.1 * span, 1.1 * span)
            axes[1].set_title("position error, contact phase")
            show(fig)
            """
        ),
        md(
            """
            ## Joint torques (paper Fig. 4c) and contact force (paper Fig. 5a)

            The commanded torques peak during the first fraction of a second of the approach (the reference
            starts 17 cm from the tool). The force is 0 until the tool touches the plane and follows the 10 N
            command from 3 s on.
            """
        ),
        code(
            """
            fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
            plots.plot_joint_torques(ts, axes[0], config)
            plots.plot_force(ts, axes[1])
            show(fig)
            """
        ),
        md(
            """
            ## Adaptive gains (not in the paper)

            The leakage-type law (34), k̇ = |r| − μ k, keeps each gain near |r|/μ: it grows while the sliding
            variable is large (the approach) and leaks back afterwards. A symmetric-log scale shows both.
            """
        ),
        code(
            """
            fig, ax = plt.subplots(figsize=(8, 4))
            plots.plot_adaptive_gains(ts, ax)
            ax.set_yscale("symlog", linthresh=1e-4)
            show(fig)
            """
        ),
    ]


# ----------------------------------------------------------------------------------------------------------
# 03: the controllers compared, the paper's figures


def notebook_03() -> list:
    return [
        md(
            """
            # 03 · The controllers compared: the paper's Figs. 4–8

            The paper compares its LTASMC with two baselines, ASMC (eq. 55) and PVFC (eqs. 56–57), in Case 1
            (ideal) and Case 3 (saturation ±12 Nm, inertia error, noise, torque disturbance), and LTASMC with and
            without the auxiliary dynamic model in Case 2 (saturation ±8 Nm).

            **Where the data come from.** If the outputs of `make run` (`vsadmit paper`) exist — the folder in the
            environment variable `VSADMIT_RESULTS`, by default `../results` — this notebook loads the saved
            seed-0 time series and metrics. Otherwise it runs each of the 8 runs itself for
            `VSADMIT_NOTEBOOK_DURATION` seconds (default 6 s: the approach and the first 3 s of contact) with
            `experiments.execute`, into a temporary folder laid out like `results/`, and the same code draws the
            figures. A run shorter than 20 s covers only part of the steady-state window of the metrics
            (5–20 s): its steady metrics are computed over [5 s, end of run], and are n/a if it ends before 5 s.
            """
        ),
        code(
            """
            import io
            import json
            import os
            import tempfile
            import time
            from pathlib import Path

            import matplotlib.pyplot as plt
            from IPython.display import Image, Markdown, display

            from drake_vsadmit import experiments, plots
            from drake_vsadmit.config import load_config
            from drake_vsadmit.report import comparison_table

            DURATION = float(os.environ.get("VSADMIT_NOTEBOOK_DURATION", "6.0"))
            RESULTS = Path(os.environ.get("VSADMIT_RESULTS", "../results"))
            """,
            SHOW_HELPER,
        ),
        code(
            """
            #: (group, case, controllers) of the paper's figures: Case 1 and 3 with all three, Case 2 with and
            #: without the auxiliary dynamic model.
            RUNS = (
                ("case1", "case1", ("ltasmc", "asmc", "pvfc")),
                ("case2", "case2", ("ltasmc", "ltasmc-noadm")),
                ("case3", "case3", ("ltasmc", "asmc", "pvfc")),
            )
            needed = [
                RESULTS / group / c / name
                for group, _, cs in RUNS
                for c in cs
                for name in ("timeseries.npz", "metrics.json", "config.yaml")
            ]
            missing = [p for p in needed if not p.is_file()]
            workdir = None
            if not missing:
                source = RESULTS
                print(f"loading the saved results of `vsadmit paper` from {RESULTS.resolve()}")
            else:
                print(
                    f"no complete results in {RESULTS} ({len(missing)} of {len(needed)} files missing): "
                    f"running every controller for {DURATION} s"
                )
                workdir = tempfile.TemporaryDirectory(prefix="vsadmit_notebook03_")
                source = Path(workdir.name)
                for group, case, controllers in RUNS:
                    for controller in controllers:
                        spec = experiments.RunSpec(group, case, controller, duration_s=DURATION)
                        start = time.perf_counter()
                        outcome = experiments.execute(spec, out_root=source, plot=False, stability=False)
                        if outcome.error is not None:
                            raise RuntimeError(f"{spec.name} failed: {outcome.error}")
                        print(f"  {spec.name}: {time.perf_counter() - start:.1f} s")
            """
        ),
        code(
            """
            # Time series, metrics and configuration of every run, from the results layout
            # <source>/<group>/<controller>/{timeseries.npz, metrics.json, config.yaml}.
            ts = {}
            configs = {}
            outcomes = []
            for group, case, controllers in RUNS:
                for controller in controllers:
                    folder = source / group / controller
                    ts[group, controller] = plots.load_timeseries(folder / "timeseries.npz")
                    metrics = json.loads((folder / "metrics.json").read_text())
                    spec = experiments.RunSpec(group, case, controller)
                    outcomes.append(experiments.RunOutcome(spec, metrics, folder))
                configs[group] = load_config(source / group / controllers[0] / "config.yaml")
            case1 = {c: ts["case1", c] for c in ("ltasmc", "asmc", "pvfc")}
            case3 = {c: ts["case3", c] for c in ("ltasmc", "asmc", "pvfc")}
            for (group, controller), series in ts.items():
                print(f"{group}/{controller}: {series['t'][-1]:.2f} s, {len(series['t'])} samples")
            """
        ),
        md(
            """
            ## Case 1 (paper Fig. 4)

            Per controller: the image-plane trajectories, the position errors and the commanded torques. The
            paper's claim: all three converge in the approach (LTASMC and ASMC within 0.6 s, PVFC within 0.8 s).
            """
        ),
        code('show(plots.fig4_case1(case1, configs["case1"]))'),
        md(
            """
            ## Force (paper Fig. 5)

            The normal force against the 10 N command from t = 3 s, Case 1 (a) and Case 3, seed 0 (b). Compare
            the overshoot at contact, the settling and, in Case 3, the ripple caused by the noise.
            """
        ),
        code("show(plots.fig5_force(case1, case3))"),
        md(
            """
            ## Case 2: with and without the auxiliary dynamic model (paper Figs. 6 and 7)

            With ±8 Nm the approach saturates J2 and J3 for a fraction of a second. Fig. 6: the position errors
            per axis during the approach; Fig. 7: the applied torques with the bounds (dotted).
            """
        ),
        code(
            """
            show(plots.fig6_case2_errors(ts["case2", "ltasmc"], ts["case2", "ltasmc-noadm"]))
            show(plots.fig7_case2_torques(ts["case2", "ltasmc"], ts["case2", "ltasmc-noadm"], configs["case2"]))
            show(plots.fig_adm_state_and_torques(ts["case2", "ltasmc"], configs["case2"]))
            """
        ),
        md(
            """
            ## Case 3 (paper Fig. 8)

            Tracking errors (top) and commanded torques (bottom) per controller, seed 0, with saturation
            ±12 Nm, a 5 % inertia error in the controllers' model, pixel and force noise and a torque
            disturbance.
            """
        ),
        code('show(plots.fig8_case3(case3, configs["case3"]))'),
        md(
            """
            ## Metrics side by side

            `experiments.group_metrics` groups the runs' metrics by (group, controller) and
            `report.comparison_table` prints them next to the paper's values with the ratio ours/paper. These are
            single runs (seed 0): `docs/results.md`, written by `make run`, has the 95 % confidence intervals
            over seeds for Case 3 and the verdict on each of the paper's claims.
            """
        ),
        code(
            """
            groups = experiments.group_metrics(outcomes)


            for group, _, controllers in RUNS:
                table = comparison_table(groups, group, controllers)
                display(Markdown(f"### {group}\\n\\n" + table))
            """
        ),
        code(
            """
            if workdir is not None:
                workdir.cleanup()  # the short runs' folder; saved results are never touched
            """
        ),
    ]


# ----------------------------------------------------------------------------------------------------------
# 04: what if


def notebook_04() -> list:
    return [
        md(
            """
            # 04 · What if: admittance stiffness, leakage, camera rate, pixel noise

            Case 1 with LTASMC, one parameter changed at a time with `drake_vsadmit.config.replace` (the same
            dotted keys as `vsadmit run --set`):

            | parameter | key | values (default first) |
            |---|---|---|
            | admittance stiffness ratio ρ (K_a = K_e/ρ) | `admittance.rho` | 200, 50, 1000 |
            | leakage rate μ of the adaptive law (34), all 8 features | `ltasmc.mu` | 200, 20, 2000 |
            | camera sample period | `camera.sample_period_s` | 1 ms, 5 ms |
            | pixel noise σ | `camera.pixel_noise_std_px` | 0, 0.1 px |

            Every run lasts `VSADMIT_NOTEBOOK_DURATION` seconds (default 6 s: the approach, the contact at 3 s
            and 3 s of force control; the tests use 3.5 s). The default configuration is run once and shared by
            the four comparisons (7 runs in all).
            """
        ),
        code(
            """
            import io
            import math
            import os
            import time

            import matplotlib.pyplot as plt
            import numpy as np
            from IPython.display import Image, Markdown, display

            from drake_vsadmit import plots
            from drake_vsadmit.config import N_FEATURES, case_path, load_config, replace
            from drake_vsadmit.metrics import compute_metrics
            from drake_vsadmit.simulate import run_simulation

            DURATION = float(os.environ.get("VSADMIT_NOTEBOOK_DURATION", "6.0"))
            """,
            SHOW_HELPER,
        ),
        code(
            """
            base = load_config(case_path(1))

            #: parameter -> {label: configuration changes}; the first entry of each is the default configuration.
            VARIANTS = {
                "rho": {
                    "ρ = 200 (default)": {},
                    "ρ = 50": {"admittance.rho": 50.0},
                    "ρ = 1000": {"admittance.rho": 1000.0},
                },
                "mu": {
                    "μ = 200 (paper)": {},
                    "μ = 20": {"ltasmc.mu": [20.0] * N_FEATURES},
                    "μ = 2000": {"ltasmc.mu": [2000.0] * N_FEATURES},
                },
                "camera": {
                    "camera 1 ms (default)": {},
                    "camera 5 ms": {"camera.sample_period_s": 0.005},
                },
                "noise": {
                    "σ = 0 px (default)": {},
                    "σ = 0.1 px": {"camera.pixel_noise_std_px": 0.1},
                },
            }

            cache = {}  # frozen changes -> (config, time series): the default runs once
            RUNS = {}
            for parameter, variants in VARIANTS.items():
                for label, changes in variants.items():
                    key = tuple(sorted((k, str(v)) for k, v in changes.items()))
                    if key not in cache:
                        config = replace(base, **changes)
                        start = time.perf_counter()
                        cache[key] = (config, run_simulation(config, duration_s=DURATION).timeseries)
                        print(f"{label:<24} {time.perf_counter() - start:5.1f} s wall")
                    RUNS[parameter, label] = cache[key]
            print(f"{len(cache)} runs of {DURATION} s")
            """
        ),
        code(
            """
            PANELS = {
                "force": plots.plot_force,
                "position": plots.plot_position_errors,
                "torque": plots.plot_joint_torques,
                "gains": plots.plot_adaptive_gains,
            }


            def fit_y(ax, t_from: float) -> None:
                \"\"\"Rescale an axis' y range to the data of its curves at t >= t_from.\"\"\"
                parts = []
                for line in ax.get_lines():
                    x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
                    if len(x) == len(y):
                        parts.append(y[(x >= t_from) & np.isfinite(y)])
                values = np.concatenate(parts) if parts else np.empty(0)
                if values.size:
                    lo, hi = float(values.min()), float(values.max())
                    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1e-9)
                    ax.set_ylim(lo - pad, hi + pad)


            def panels(parameter: str, rows: tuple[str, ...], t_from: float = 0.0):
                \"\"\"One column per variant, one row per panel, drawn with the package's plotting functions.\"\"\"
                labels = list(VARIANTS[parameter])
                fig, axes = plt.subplots(
                    len(rows), len(labels), figsize=(5.2 * len(labels), 3.4 * len(rows)), squeeze=False, sharex=True
                )
                for col, label in enumerate(labels):
                    config, ts = RUNS[parameter, label]
                    for row, panel in enumerate(rows):
                        ax = axes[row, col]
                        if panel == "torque":
                            plots.plot_joint_torques(ts, ax, config)
                        else:
                            PANELS[panel](ts, ax)
                        if panel == "gains":
                            ax.set_yscale("symlog", linthresh=1e-4)
                        ax.set_title(f"{label}: {ax.get_title()}", fontsize=9)
                        ax.set_xlim(min(t_from, ts["t"][-1]), ts["t"][-1])
                        if t_from > 0 and panel != "gains":
                            fit_y(ax, min(t_from, ts["t"][-1]))
                fig.tight_layout()
                return fig


            def overlay(parameter: str, t_from: float = 2.5):
                \"\"\"The variants on common axes: force error F_n − F_d and tangential (x-y) error (log scale).\"\"\"
                fig, axes = plt.subplots(1, 2, figsize=(13, 3.8))
                for label in VARIANTS[parameter]:
                    _, ts = RUNS[parameter, label]
                    axes[0].plot(ts["t"], ts["F_n"] - ts["F_d"], lw=1.0, label=label)
                    tangential = np.linalg.norm((ts["p_tool"] - ts["p_d"])[:, :2], axis=1)
                    axes[1].semilogy(ts["t"], tangential, lw=1.0, label=label)
                axes[0].set_ylabel("F_n − F_d [N]")
                axes[1].set_ylabel("tangential error ‖(p_tool − p_d)_xy‖ [m]")
                for ax in axes:
                    ax.set_xlim(min(t_from, DURATION), DURATION)
                    ax.set_xlabel("t [s]")
                    ax.grid(alpha=0.3)
                    ax.legend(fontsize=8)
                fig.suptitle(f"{parameter}: the variants together")
                fig.tight_layout()
                return fig
            """
        ),
        md(
            """
            ## Admittance stiffness ratio ρ

            K_a = K_e/ρ sets how far the reference must move into the surface per newton of force error. With
            perfect tracking the force loop has the characteristic polynomial
            B_a s³ + D_a s² + (K_a + k_p K_e) s + k_j K_e (docs/modelling.md), and, neglecting D_a and B_a, the
            time constant (1/ρ + k_p)/k_j. The next cell computes both for the three values; the figures show
            what the simulated loop, with its sampling and latency, does.
            """
        ),
        code(
            """
            a, K_e = base.admittance, base.surface.stiffness_N_per_m
            for label, changes in VARIANTS["rho"].items():
                rho = changes.get("admittance.rho", a.rho)
                K_a = K_e / rho
                poles = np.roots([a.inertia_kg, a.damping_N_s_per_m, K_a + a.k_p * K_e, a.k_j * K_e])
                poles_text = ", ".join(
                    f"{p.real:.3g}{p.imag:+.3g}j" if abs(p.imag) > 1e-9 else f"{p.real:.3g}"
                    for p in sorted(poles, key=lambda p: -p.real)
                )
                print(
                    f"{label:<20} K_a = {K_a:8.1f} N/m   (1/ρ + k_p)/k_j = {(1 / rho + a.k_p) / a.k_j:.3f} s   "
                    f"poles [rad/s]: {poles_text}"
                )
            """
        ),
        code(
            """
            show(panels("rho", ("force", "position"), t_from=2.5))
            show(overlay("rho"))
            """
        ),
        md(
            """
            ## Leakage rate μ of the adaptive law

            The law (34), k̇ = |r| − μ k, keeps the gains near |r|/μ: a small μ lets them grow large (closer to a
            conventional adaptive law that only increases), a large μ keeps them near 0 (the controller then
            acts like a computed-torque PD with poles −λ and −φ, paper-notes 10). Look at the gains (bottom row)
            and at whether the switching term K sgn(r) shows up in the torques.
            """
        ),
        code(
            """
            show(panels("mu", ("force", "torque", "gains")))
            show(overlay("mu"))
            """
        ),
        md(
            """
            ## Camera rate

            With a 5 ms camera the controller still runs at 1 kHz, but sees features up to 5 ms old and holds
            them between samples; its velocity estimate ṡ = J_s q̇ comes from the joint state at every tick.
            """
        ),
        code(
            """
            show(panels("camera", ("position", "force", "torque"), t_from=2.5))
            show(overlay("camera"))
            """
        ),
        md(
            """
            ## Pixel noise

            Gaussian noise on the measured features (Case 3 uses about 0.025 px). It enters the controller's
            error e_sf = s − s_r directly, and through the feedback gains the torques.
            """
        ),
        code(
            """
            show(panels("noise", ("position", "force", "torque"), t_from=2.5))
            show(overlay("noise"))
            """
        ),
        md(
            """
            ## Summary table

            `compute_metrics` over a window that starts 1 s after the force command, [4 s, end of run] (the
            package's default window, 5–20 s, needs 20 s runs). n/a: the run is too short for the metric (for
            the window metrics, shorter than 4 s) or the error did not settle.
            """
        ),
        code(
            """
            WINDOW = (4.0, DURATION)
            COLUMNS = (
                ("convergence_time_s", "approach conv. [s]"),
                ("force_convergence_time_s", "force conv. after 3 s [s]"),
                ("max_force_error_N", r"max \\|F − F_d\\| [N]"),
                ("rms_tangential_error_m", "rms tangential [m]"),
                ("torque_power_above_50Hz_Nm2", "τ power > 50 Hz [Nm²]"),
                ("max_abs_torque_Nm", r"max \\|τ\\| [Nm]"),
            )


            def fmt(x) -> str:
                return "n/a" if x is None or not math.isfinite(x) else f"{x:.3g}"


            rows = ["| variant | " + " | ".join(name for _, name in COLUMNS) + " |", "|---|" + "---|" * len(COLUMNS)]
            for (parameter, label), (config, ts) in RUNS.items():
                m = compute_metrics(ts, config, steady_window=WINDOW)
                rows.append(f"| {parameter}: {label} | " + " | ".join(fmt(m[key]) for key, _ in COLUMNS) + " |")
            display(Markdown("\\n".join(rows)))
            """
        ),
        md(
            """
            ## What to look for

            - **ρ.** The force error after the contact at 3 s: how fast it settles and whether it overshoots.
              A smaller ρ is a stiffer admittance: the reference moves less per newton of force error, the
              force integral has to build up before the tool presses hard enough, and the slow pole computed
              above moves towards 0. A larger ρ is a softer admittance with a shorter time constant by the
              formula. Where the simulated force does something the computed poles do not predict (an overshoot
              although all poles are real, for example), the difference is what that analysis leaves out: the
              tracking loop of the controller (poles near −λ and −φ), the sampling and the latency of the
              sensors. The default ρ = 200 is the value `docs/modelling.md` calibrates to the paper's reported
              force convergence.
            - **μ.** Whether the gains k(t) scale as 1/μ in the bottom row, and whether that changes the force,
              the errors or the torques at all. If the curves of the three values overlap, the sliding-mode term
              K sgn(r) is small against the linear terms Λ ė_c and Φ r in this ideal case (paper-notes 10); the
              leakage matters when disturbances keep |r| large (Case 3).
            - **Camera rate.** The tangential error on the circle (position panels, overlay and the rms column
              of the table) and the high-frequency torque power: features held for 5 ms are a delay in the loop,
              and each new sample is a small step in the error that the controller sees.
            - **Pixel noise.** The torque panels and the high-frequency torque power column: noise on s passes
              through the feedback gains into the torques long before it shows in the position error.

            The numbers to compare are those of the table and the figures above, which this notebook computes
            for the chosen duration; with `VSADMIT_NOTEBOOK_DURATION=20` the window covers the paper's
            steady state.
            """
        ),
    ]


NOTEBOOKS = {
    "01_system_diagram.ipynb": notebook_01,
    "02_case1.ipynb": notebook_02,
    "03_compare_controllers.ipynb": notebook_03,
    "04_what_if.ipynb": notebook_04,
}


def build(name: str) -> nbformat.NotebookNode:
    """The notebook ``name`` as generated (no outputs; deterministic cell ids)."""
    nb = new_notebook(
        cells=NOTEBOOKS[name](),
        metadata={"kernelspec": dict(KERNELSPEC), "language_info": {"name": "python"}},
    )
    stem = name.removesuffix(".ipynb").replace("_", "-")
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"{stem}-{i:02d}"
    nbformat.validate(nb)
    return nb


def render(name: str) -> str:
    """The notebook's file content."""
    return nbformat.writes(build(name)) + "\n"


def is_up_to_date(path: Path, name: str) -> bool:
    """Whether the file holds the notebook as generated (compared as JSON, so formatting does not matter)."""
    if not path.is_file():
        return False
    return json.loads(path.read_text(encoding="utf-8")) == json.loads(render(name))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="only check that the notebooks are up to date")
    parser.add_argument("--out", type=Path, default=NOTEBOOKS_DIR, help="output folder (default: notebooks/)")
    args = parser.parse_args(argv)
    stale = []
    for name in NOTEBOOKS:
        path = args.out / name
        if args.check:
            if not is_up_to_date(path, name):
                stale.append(path)
        else:
            args.out.mkdir(parents=True, exist_ok=True)
            path.write_text(render(name), encoding="utf-8")
            print(f"wrote {path}")
    if stale:
        print("out of date (run tools/make_notebooks.py):", *stale, sep="\n  ")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
