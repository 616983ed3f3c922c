"""The studies the paper leaves open (``make studies`` -> docs/studies.md): sweeps of ``studies/*.yaml`` and
what their data shows.

Each study is one or more sweep specs (:mod:`drake_vsadmit.running.sweep`, run and resumed into
``OUT/<spec name>/``, all on one pool of workers) and an analysis (:mod:`drake_vsadmit.reports.study_analyses`,
:mod:`drake_vsadmit.reports.friction_study`) that turns their ``summary.csv`` into a table, a figure and a
paragraph whose every number is computed from the runs.  The questions:

1. camera rate x latency: where each controller stops converging or exceeds 0.5 N of force error, and the
   steady tangential error against the kinematic lag the delay alone predicts;
2. surface stiffness 1e3, 1e4, 1e5 N/m with the admittance tuned for 1e4;
3. Coulomb friction during the circle: where the paper's law loses the force against the friction loop's
   prediction, and the remedies of ``control.friction_compensation`` (:mod:`drake_vsadmit.reports.friction_study`);
4. torque limits with and without the auxiliary dynamic model;
5. pixel and force noise x0, x1, x4, x16;
and real pixels against the analytic camera (the rendered camera, 30 Hz and 1 kHz), and how the sweep scales
with workers.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from drake_vsadmit.config import load_config
from drake_vsadmit.files.atomic import write_atomic, write_json_atomic, write_text_atomic
from drake_vsadmit.reports import friction_study
from drake_vsadmit.reports.study_analyses import (
    STUDIES_DIR,
    Rows,
    analyze_camera,
    analyze_noise,
    analyze_pixels,
    analyze_stiffness,
    analyze_torque,
    as_number,
    figure_ref,
)
from drake_vsadmit.running.batch import make_executor
from drake_vsadmit.running.sweep import load_summary, run_sweep
from drake_vsadmit.running.sweep_spec import parse_spec


@dataclass(frozen=True)
class Study:
    """A study: its name (``--only``), section title, sweep specs (``studies/<spec>.yaml``) and analysis."""

    name: str
    title: str
    specs: tuple[str, ...]
    analyze: Callable[[dict[str, Rows], Path], str]


def _copy(source: Path, target: Path) -> Path:
    data = source.read_bytes()
    return write_atomic(target, lambda f: f.write(data))


# ----------------------------------------------------------------------------------------------------------
# Running them, and the document

STUDIES: tuple[Study, ...] = (
    Study("camera", "1. Camera rate × latency", ("camera_rate_latency_case1", "camera_rate_latency_case3"),
          analyze_camera),
    Study("stiffness", "2. Surface stiffness against the model's", ("stiffness",), analyze_stiffness),
    Study("friction", "3. Friction while polishing", (friction_study.FINE, friction_study.CASE1),
          friction_study.analyze_friction),
    Study("friction_case3", "3b. Friction with Case 3's noise and saturation", (friction_study.CASE3,),
          friction_study.analyze_friction_case3),
    Study("torque_limit", "4. Torque limits, with and without the ADM", ("torque_limit", "torque_limit_adm_gains"),
          analyze_torque),
    Study("noise", "5. Noise ×0, ×1, ×4, ×16", ("noise",), analyze_noise),
    Study("pixels", "Real pixels: the rendered camera against the analytic one",
          ("camera_pixels_case1", "camera_pixels_case3"), analyze_pixels),
)


@dataclass
class StudyRun:
    study: Study
    runs: int
    failed: int
    wall_time_s: float


def run_studies(out_dir: Path, names: list[str] | None = None, workers: int | None = None) -> list[StudyRun]:
    """Run (or resume) the sweeps of the named studies (default: all) into ``out_dir/<spec>/``, all on one
    executor whose workers start once (each study's time then leaves out their start-up but for the first)."""
    done = []
    executor = make_executor(workers=workers)
    with executor:
        for study in STUDIES:
            if names and study.name not in names:
                continue
            start = time.perf_counter()
            runs = failed = 0
            for spec_name in study.specs:
                result = run_sweep(STUDIES_DIR / f"{spec_name}.yaml", out_dir / spec_name, executor=executor)
                runs += result.ran + result.skipped
                failed += len(result.failed_rows)
            done.append(StudyRun(study, runs, failed, time.perf_counter() - start))
    return done


#: The camera video of the pixels study: Case 1 with the rendered camera at 30 Hz (``vsadmit run --camera-video``).
VIDEO_RUN = {"camera.mode": "rendered", "camera.sample_period_s": 1.0 / 30.0, "simulation.duration_s": 4.0}
VIDEO_DIR = "camera_video"


def record_camera_video(out_dir: Path) -> Path:
    """One rendered run with its camera video (the frames, detected and desired features), for the report."""
    from drake_vsadmit.config import case_path, replace  # noqa: PLC0415
    from drake_vsadmit.running.run_folder import CAMERA_VIDEO_FILE, run_case  # noqa: PLC0415

    folder = out_dir / VIDEO_DIR
    run_case(replace(load_config(case_path(1)), **VIDEO_RUN), folder, plot=False, overwrite=True, camera_video=True)
    return folder / CAMERA_VIDEO_FILE


def measure_scaling(out_dir: Path, runs: int = 12, duration_s: float = 1.0) -> list[tuple[str, float]]:
    """Runs per minute of one small sweep (Case 1, ``runs`` runs of ``duration_s``) with 1 and 2 local workers
    and through a 2-worker Dask LocalCluster, each from scratch (worker start-up included)."""
    rhos = ", ".join(str(100 + 25 * i) for i in range(runs))
    text = f"case: 1\ncontrollers: [ltasmc]\nduration_s: {duration_s}\ngrid:\n  admittance.rho: [{rhos}]\n"
    parse_spec(text)  # refused here, not in the middle of the measurement, if it were wrong
    out_dir.mkdir(parents=True, exist_ok=True)
    out = []
    for label, kwargs in (("1 worker", {"workers": 1}), ("2 workers", {"workers": 2}),
                          ("Dask LocalCluster, 2 workers", {"dask_local": 2})):
        folder = Path(tempfile.mkdtemp(dir=out_dir, prefix="scaling-"))
        spec_file = folder.parent / f"{folder.name}.yaml"
        spec_file.write_text(text)
        start = time.perf_counter()
        run_sweep(spec_file, folder / "sweep", executor=make_executor(**kwargs), progress=False)
        out.append((label, 60.0 * runs / (time.perf_counter() - start)))
        shutil.rmtree(folder, ignore_errors=True)
        spec_file.unlink()
    write_json_atomic(out_dir / SCALING_FILE, [{"executor": k, "runs_per_minute": v} for k, v in out])
    return out


#: Where measure_scaling keeps its figures, so that a later `vsadmit studies --no-scaling` still reports them.
SCALING_FILE = "scaling.json"


def load_scaling(out_dir: Path) -> list[tuple[str, float]]:
    import json  # noqa: PLC0415

    path = out_dir / SCALING_FILE
    if not path.is_file():
        return []
    return [(row["executor"], float(row["runs_per_minute"])) for row in json.loads(path.read_text())]


def studies_header(out_dir: Path, runs: list[StudyRun], command: str, total_wall_s: float,
                   scaling_measured: bool) -> str:
    """The page's first paragraph: which command wrote it, and which of its sections that command ran.

    A section whose sweeps the command did not run (``--only``, ``--doc-only``) is read from the sweeps already
    in ``out_dir``, run by an earlier command; the header says so instead of crediting this one."""
    ran = [r.study.title for r in runs]
    earlier = [
        study.title
        for study in STUDIES
        if study.title not in ran and all((out_dir / s / "summary.csv").is_file() for s in study.specs)
    ]

    def names(titles: list[str]) -> str:
        return ", ".join(f"\"{t}\"" for t in titles)

    text = (
        f"Generated by `{command}` (do not edit by hand) from the sweeps in `{out_dir}/`, in "
        f"{total_wall_s:.0f} s on {os.cpu_count()} cores. "
    )
    text += f"That command ran (or resumed) the sweeps of {names(ran)}. " if ran else "That command ran no sweep. "
    if earlier:
        text += (
            f"The sections {names(earlier)} come from the sweeps an earlier `vsadmit studies` left in "
            f"`{out_dir}/` (`make studies` runs every study in one command). "
        )
    text += (
        "The scaling figures were measured by this command. "
        if scaling_measured
        else "The scaling figures, if any, come from an earlier command. "
    )
    return text + (
        "Every number below is computed from the runs of `studies/*.yaml` (one `vsadmit sweep` each); metric "
        "definitions in [modelling.md](modelling.md#metrics-metricspy-vsadmit-runs-metricsjson). Values are means "
        "[95 % CI] over seeds where a study has several.\n"
    )


def write_studies_doc(out_dir: Path, doc: Path, runs: list[StudyRun], scaling: list[tuple[str, float]],
                      command: str, total_wall_s: float) -> Path:
    """docs/studies.md from the sweeps in ``out_dir`` (generated; figures beside it in studies_figures/)."""
    header = studies_header(out_dir, runs, command, total_wall_s, scaling_measured=bool(scaling))
    scaling = scaling or load_scaling(out_dir)
    fig_dir = doc.parent / "studies_figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    timing = {r.study.name: r for r in runs}
    parts = [
        "# Studies: what the paper leaves open\n",
        header,
    ]
    cost_at = len(parts)
    compute_s = 0.0
    video = out_dir / VIDEO_DIR / "camera.gif"
    for study in STUDIES:
        data = {}
        for spec_name in study.specs:
            folder = out_dir / spec_name
            if (folder / "summary.csv").is_file():
                data[spec_name] = load_summary(folder)[1]
        parts.append(f"## {study.title}\n")
        specs = ", ".join(f"[`studies/{s}.yaml`](../studies/{s}.yaml)" for s in study.specs)
        if len(data) < len(study.specs):
            parts.append(f"Not run ({specs}): `make studies` runs it.\n")
            continue
        n = sum(len(rows) for rows in data.values())
        failed = sum(r["status"] != "ok" for rows in data.values() for r in rows)
        times = [as_number(r["wall_time_s"]) for rows in data.values() for r in rows]
        busy = sum(x for x in times if math.isfinite(x))
        compute_s += busy
        t = timing.get(study.name)
        wall = f"; {t.wall_time_s:.0f} s of wall time in this run of the command" if t else ""
        parts.append(f"Spec: {specs}; {n} runs ({failed} failed), {busy:.0f} s of simulation in all{wall}.\n")
        parts.append(study.analyze(data, fig_dir))
        if study.name == "pixels" and video.is_file():
            target = _copy(video, fig_dir / "camera_case1.gif")
            parts.append(
                "The rendered camera in Case 1 at 30 Hz, the first 4 s (`vsadmit run --case 1 --set "
                "camera.mode=rendered --set camera.sample_period_s=0.0333 --duration 4 --camera-video`): detected "
                "features as rings, the desired ones as squares.\n\n"
                + figure_ref(target, fig_dir.parent, "rendered camera, Case 1")
            )
    if compute_s:
        cores = os.cpu_count() or 1
        parts.insert(cost_at, (
            f"**Cost.** The runs below took {compute_s:.0f} s of compute in all (the sum of their wall times, as "
            f"measured when they ran): `make studies` from scratch is about {compute_s / cores / 60:.0f} min on "
            f"{cores} cores, plus the scaling measurement. It resumes: a run already finished by the same code with "
            "the same configuration is not run again.\n"
        ))
    if scaling:
        parts.append("## Scaling: runs per minute\n")
        parts.append("One small sweep (12 runs of 1 s, Case 1) from scratch, worker start-up included:\n")
        rows = "".join(f"| {k} | {v:.0f} |\n" for k, v in scaling)
        parts.append("| executor | runs per minute |\n|---|---|\n" + rows)
    return write_text_atomic(doc, "\n".join(parts) + "\n")


__all__ = ["STUDIES", "measure_scaling", "run_studies", "studies_header", "write_studies_doc"]
