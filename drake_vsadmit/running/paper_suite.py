"""The paper's run matrix (``vsadmit paper``, ``compare``), run on the batch engine, and the runs grouped for the
report.

Each run is independent and deterministic for its configuration (every random draw comes from its seed),
so running in parallel changes nothing but the wall time.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from drake_vsadmit.config import Config, ConfigError, case_path, dump_config, load_config, replace
from drake_vsadmit.files.atomic import json_safe, write_json_atomic
from drake_vsadmit.running.batch import Executor, finished_ok, make_executor, run_batch
from drake_vsadmit.running.run_folder import STABILITY_FILE, load_metrics, run_case, write_stability

#: Fields whose Case 3 values (cases/case3.yaml, docs/modelling.md, 'Noise levels') are switched on in Case 1 as a
#: control experiment: the pixel and force noise, nothing else.
CASE1_NOISE_FIELDS = ("camera.pixel_noise_std_px", "force_sensor.noise_std_N")


def case1_noise_changes() -> dict[str, object]:
    """The Case 1-with-noise changes, read from the Case 3 file (the one home of the noise level)."""
    case3 = load_config(case_path("case3"))
    changes: dict[str, object] = {}
    for dotted in CASE1_NOISE_FIELDS:
        value: object = case3
        for part in dotted.split("."):
            value = getattr(value, part)
        changes[dotted] = value
    return changes

PAPER_CONTROLLERS = ("ltasmc", "asmc", "pvfc")
#: Controllers compared in each case by ``vsadmit compare``.
CASE_CONTROLLERS = {"1": ("ltasmc", "asmc", "pvfc"), "2": ("ltasmc", "ltasmc-noadm"), "3": ("ltasmc", "asmc", "pvfc")}


@dataclass(frozen=True)
class RunSpec:
    """One simulation: a case file, a controller, a seed and dotted-path configuration changes."""

    group: str
    case: str
    controller: str
    seed: int = 0
    changes: tuple[tuple[str, object], ...] = ()
    duration_s: float | None = None
    save_timeseries: bool = True

    @property
    def name(self) -> str:
        return f"{self.group}/{self.controller}/seed{self.seed}"

    def config(self) -> Config:
        config = load_config(case_path(self.case))
        changes: dict[str, object] = {"controller": self.controller, "seed": self.seed, **dict(self.changes)}
        if self.duration_s is not None:
            changes["simulation.duration_s"] = float(self.duration_s)
        return replace(config, **changes)


@dataclass
class RunOutcome:
    spec: RunSpec
    metrics: dict[str, object]
    out_dir: Path | None
    stability: dict[str, object] | None = None
    error: str | None = None


#: When Case 1's force command steps on [s]: the force dropout is placed there, where the force changes (a dropout
#: while the force is constant holds a reading equal to the true one and tests nothing).
FORCE_STEP_S = Config().trajectory.force_start_s
#: The faults of a real cell that ``vsadmit paper`` runs on Case 1 (docs/results.md, "Faults"): name -> changes.
#: The camera's faults and the weak joint act in the steady window (the circle, from 5 s), where the metrics of
#: the report are taken; the force dropout falls on the force step.
FAULT_SCENARIOS: dict[str, tuple[tuple[str, object], ...]] = {
    "none": (),
    "camera_drops": (("faults.camera_drop_probability", 0.2),),
    "camera_outage": (("faults.camera_outages_s", [[7.0, 0.5]]),),
    "occlusion": (("faults.occlusions", [[2, 6.0, 3.0]]),),
    "force_bias": (("faults.force_bias_N", 0.5),),
    "force_drift": (("faults.force_drift_N_per_s", 0.05),),
    "force_dropout": (("faults.force_dropouts_s", [[FORCE_STEP_S, 0.5]]),),
    "weak_joint": (("faults.joint_torque_scale", [1.0, 1.0, 0.7, 1.0, 1.0, 1.0]),),
}
#: Simulated time of the fault runs [s]: the paper's 20 s, so that the steady window [5, 20] s covers more than a
#: full turn of the circle (12.6 s a turn at 0.5 rad/s) and a fault's effect is seen all round it.
FAULT_DURATION_S = 20.0
#: Force commands of the runs that show PVFC's tangential error moving with the force (Case 1's 10 N is the
#: ``case1`` group): docs/results.md, the path-following claim.
FORCE_COMMANDS_N = (5.0, 20.0)


def force_group(force_N: float) -> str:
    return f"case1_force{force_N:g}N"


def fault_group(name: str) -> str:
    return f"faults_{name}"


def paper_runs(seeds: int = 10, duration_s: float | None = None) -> list[RunSpec]:
    """The run matrix of ``vsadmit paper``: Section 5's three cases plus the readings that change results."""
    specs: list[RunSpec] = []
    for c in PAPER_CONTROLLERS:
        specs.append(RunSpec("case1", "case1", c, duration_s=duration_s))
    specs += [
        RunSpec("case1_asmc_static", "case1", "asmc", changes=(("asmc.law", "static"),), duration_s=duration_s),
        RunSpec("case1_rho1", "case1", "ltasmc", changes=(("admittance.rho", 1.0),), duration_s=duration_s),
        RunSpec("case1_literal", "case1_literal", "ltasmc", duration_s=duration_s),
        RunSpec("case1_first_order", "case1", "ltasmc", changes=(("admittance.feature_mapping", "first_order"),),
                duration_s=duration_s),
    ]  # fmt: skip
    for c in ("ltasmc", "ltasmc-noadm"):
        specs.append(RunSpec("case2", "case2", c, duration_s=duration_s))
    noise = tuple(case1_noise_changes().items())
    for seed in range(seeds):
        for c in PAPER_CONTROLLERS:
            specs.append(RunSpec("case3", "case3", c, seed=seed, duration_s=duration_s, save_timeseries=seed == 0))
            specs.append(
                RunSpec("case1_noise", "case1", c, seed=seed, changes=noise,
                        duration_s=duration_s, save_timeseries=seed == 0)
            )  # fmt: skip
    for force_N in FORCE_COMMANDS_N:
        for c in PAPER_CONTROLLERS:
            specs.append(RunSpec(force_group(force_N), "case1", c, changes=(("trajectory.force_N", force_N),),
                                 duration_s=duration_s))  # fmt: skip
    fault_duration = FAULT_DURATION_S if duration_s is None else min(FAULT_DURATION_S, duration_s)
    for name, changes in FAULT_SCENARIOS.items():
        for c in PAPER_CONTROLLERS:
            specs.append(RunSpec(fault_group(name), "case1", c, changes=changes, duration_s=fault_duration))
    return specs


def run_folder_of(spec: RunSpec, out_root: Path | None) -> Path | None:
    """The folder of a run under ``out_root`` (``group/controller[/seedN]``), or None: a run that does not save
    its time series has none."""
    if out_root is None or not spec.save_timeseries:
        return None
    out_dir = Path(out_root) / spec.group / spec.controller
    return out_dir / f"seed{spec.seed}" if spec.seed else out_dir


def _makes_stability(spec: RunSpec) -> bool:
    return spec.controller == "ltasmc" and spec.seed == 0


def execute(spec: RunSpec, out_root: Path | None, plot: bool = True, stability: bool = True) -> RunOutcome:
    """Run one spec (in this process); write its folder under out_root if it saves its time series."""
    config = spec.config()
    out_dir = run_folder_of(spec, out_root)
    try:
        # A batch owns its run folders: a rerun of the batch replaces those it runs again.
        record = run_case(config, out_dir, plot=plot and out_dir is not None, tag=spec.name, overwrite=True)
    except Exception as e:  # reported, not hidden: the report says which run failed and why
        return RunOutcome(spec, {}, out_dir, error=f"{type(e).__name__}: {e}")
    if not record.ok:  # its folder holds what it computed up to the failure
        return RunOutcome(spec, record.metrics, out_dir, error=record.failure_message)
    report = None
    if stability and _makes_stability(spec):
        from drake_vsadmit.analysis.stability import stability_report  # noqa: PLC0415

        report = json_safe(stability_report(record.timeseries, config).to_dict())
        if out_dir is not None:
            write_stability(out_dir, report)
    return RunOutcome(spec, record.metrics, out_dir, stability=report)


def finished_outcome(spec: RunSpec, out_root: Path | None) -> RunOutcome | None:
    """The outcome of a run that an earlier batch into ``out_root`` finished, read from its folder (the resume
    rule, :func:`~drake_vsadmit.running.batch.finished_ok`, with its stability.json where it makes one); None:
    the run is to be run.  Runs without a folder always run."""
    folder = run_folder_of(spec, out_root)
    required = (STABILITY_FILE,) if _makes_stability(spec) else ()
    if folder is None or not finished_ok(folder, dump_config(spec.config()), required):
        return None
    try:
        stability = json.loads((folder / STABILITY_FILE).read_text()) if required else None
    except (OSError, ValueError):  # a corrupt stability.json: run it again
        return None
    return RunOutcome(spec, load_metrics(folder), folder, stability=stability)


def _execute_task(task: tuple[int, RunSpec, Path | None, bool]) -> RunOutcome:
    """What a worker runs (module level: the spawned workers import it by name)."""
    _, spec, out_root, plot = task
    return execute(spec, out_root, plot)


def expected_cost(spec: RunSpec) -> float:
    """A run's relative cost, to start the longest first: its simulated time, 1.4 times that when its time
    series are saved and plotted.  A rough weight: only the order in which the runs start depends on it."""
    duration = spec.duration_s if spec.duration_s is not None else spec.config().simulation.duration_s
    return float(duration) * (1.4 if spec.save_timeseries else 1.0)


def run_all(
    specs: list[RunSpec],
    out_root: Path | None,
    workers: int | None = None,
    plot: bool = True,
    progress: Callable[[str], None] = print,
    bar: bool | None = None,
    executor: Executor | None = None,
) -> list[RunOutcome]:
    """Run specs on the batch engine (:mod:`drake_vsadmit.running.batch`; default: ``workers`` spawned
    processes, all cores unless given); results come back in the order of ``specs``.

    A run whose folder under ``out_root`` an earlier batch finished is read back, not run
    (:func:`finished_outcome`).  The others start longest first (:func:`expected_cost`), so that the last runs to
    finish are short ones.  The engine's bar (on stderr; ``bar=None``: only on a terminal) shows runs done,
    failures and the time left; ``progress`` gets a line on what is to run and one per finished run, above it.
    """
    executor = executor or make_executor(workers)
    outcomes: list[RunOutcome | None] = [finished_outcome(s, out_root) for s in specs]
    tasks = [(i, s, out_root, plot) for i, s in enumerate(specs) if outcomes[i] is None]
    progress(f"{len(specs) - len(tasks)} runs already finished, {len(tasks)} to run on {executor.description}")

    def on_result(task: tuple[int, RunSpec, Path | None, bool], out: object) -> tuple[bool, str]:
        i, spec = task[0], task[1]
        if isinstance(out, BaseException):  # lost with its worker
            out = RunOutcome(spec, {}, run_folder_of(spec, out_root), error=f"{type(out).__name__}: {out}")
        outcomes[i] = out
        return out.error is not None, spec.name + (f"  FAILED: {out.error}" if out.error else "")

    run_batch(tasks, _execute_task, executor, on_result, costs=[expected_cost(t[1]) for t in tasks], bar=bar,
              log=progress)  # fmt: skip
    return outcomes  # type: ignore[return-value]


def group_metrics(outcomes: list[RunOutcome]) -> dict[tuple[str, str], list[dict[str, object]]]:
    """Metrics dictionaries grouped by (group, controller)."""
    groups: dict[tuple[str, str], list[dict[str, object]]] = {}
    for o in outcomes:
        if o.error is None:
            groups.setdefault((o.spec.group, o.spec.controller), []).append(o.metrics)
    return groups


def save_outcomes(outcomes: list[RunOutcome], path: Path) -> None:
    """All outcomes (spec, metrics, stability, error) as JSON, so a report can be rebuilt without rerunning."""
    rows = [
        {
            "spec": {**{k: getattr(o.spec, k) for k in ("group", "case", "controller", "seed", "duration_s",
                                                          "save_timeseries")}, "changes": list(o.spec.changes)},
            "metrics": o.metrics,
            "stability": o.stability,
            "out_dir": None if o.out_dir is None else str(o.out_dir),
            "error": o.error,
        }
        for o in outcomes
    ]  # fmt: skip
    write_json_atomic(path, rows, indent=1)


def load_outcomes(path: Path) -> list[RunOutcome]:
    """The inverse of :func:`save_outcomes` (missing metrics, saved as null, come back as NaN)."""
    try:
        rows = json.loads(Path(path).read_text())
        return [_outcome_of(row) for row in rows]
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
        raise ConfigError(f"invalid run record {str(path)!r}: missing or corrupt ({type(e).__name__}: {e})") from None


def _outcome_of(row: dict) -> RunOutcome:
    spec_d = dict(row["spec"])
    spec_d["changes"] = tuple(tuple(c) for c in spec_d["changes"])
    # null metrics (not reached, not covered) come back as NaN; non-numeric entries (status, warnings) as they are
    metrics = {k: (math.nan if v is None else v) for k, v in row["metrics"].items()}
    out_dir = None if row["out_dir"] is None else Path(row["out_dir"])
    return RunOutcome(RunSpec(**spec_d), metrics, out_dir, row["stability"], row["error"])
