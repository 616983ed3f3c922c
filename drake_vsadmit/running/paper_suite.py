"""Batches of runs: the paper's run matrix, parallel execution over processes, and the runs grouped for the report.

Each run is independent and deterministic for its configuration (every random draw comes from its seed),
so running in parallel changes nothing but the wall time.
"""

from __future__ import annotations

import concurrent.futures
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

from drake_vsadmit.config import Config, ConfigError, case_path, load_config, replace
from drake_vsadmit.files.atomic import json_safe, write_json_atomic
from drake_vsadmit.files.process import die_with_parent
from drake_vsadmit.running.run_folder import run_case, write_stability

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


#: The faults of a real cell that ``vsadmit paper`` runs on Case 1 (docs/results.md, "Faults"): name -> changes.
#: The windows lie in the steady window (the circle, from 5 s), where the metrics of the report are taken.
FAULT_SCENARIOS: dict[str, tuple[tuple[str, object], ...]] = {
    "none": (),
    "camera_drops": (("faults.camera_drop_probability", 0.2),),
    "camera_outage": (("faults.camera_outages_s", [[7.0, 0.5]]),),
    "occlusion": (("faults.occlusions", [[2, 6.0, 3.0]]),),
    "force_bias": (("faults.force_bias_N", 0.5),),
    "force_drift": (("faults.force_drift_N_per_s", 0.05),),
    "force_dropout": (("faults.force_dropouts_s", [[7.0, 0.5]]),),
    "weak_joint": (("faults.joint_torque_scale", [1.0, 1.0, 0.7, 1.0, 1.0, 1.0]),),
}
#: Simulated time of the fault runs [s] (the steady window [5, 10] s; shorter than the paper's 20 s runs).
FAULT_DURATION_S = 10.0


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
    fault_duration = FAULT_DURATION_S if duration_s is None else min(FAULT_DURATION_S, duration_s)
    for name, changes in FAULT_SCENARIOS.items():
        for c in PAPER_CONTROLLERS:
            specs.append(RunSpec(fault_group(name), "case1", c, changes=changes, duration_s=fault_duration))
    return specs


def execute(spec: RunSpec, out_root: Path | None, plot: bool = True, stability: bool = True) -> RunOutcome:
    """Run one spec (in this process); write its folder under out_root if it saves its time series."""
    config = spec.config()
    out_dir = None
    if out_root is not None and spec.save_timeseries:
        out_dir = Path(out_root) / spec.group / spec.controller
        if spec.seed:
            out_dir = out_dir / f"seed{spec.seed}"
    try:
        # A batch owns its run folders: a rerun of the batch replaces them.
        record = run_case(config, out_dir, plot=plot and out_dir is not None, tag=spec.name, overwrite=True)
    except Exception as e:  # reported, not hidden: the report says which run failed and why
        return RunOutcome(spec, {}, out_dir, error=f"{type(e).__name__}: {e}")
    if not record.ok:  # its folder holds what it computed up to the failure
        return RunOutcome(spec, record.metrics, out_dir, error=record.failure_message)
    report = None
    if stability and spec.controller == "ltasmc" and spec.seed == 0:
        from drake_vsadmit.analysis.stability import stability_report  # noqa: PLC0415

        report = json_safe(stability_report(record.timeseries, config).to_dict())
        if out_dir is not None:
            write_stability(out_dir, report)
    return RunOutcome(spec, record.metrics, out_dir, stability=report)


def _execute_star(args: tuple) -> RunOutcome:
    return execute(*args)


def _warm_up() -> None:
    """Import what every run needs, once per process: pydrake, the compiled kernels, the plots.  Done in the
    parent before the pool starts (forked workers inherit it) and again as each worker's initializer (a no-op
    when inherited)."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import drake_vsadmit.analysis.plots  # noqa: F401, PLC0415
    import drake_vsadmit.analysis.stability  # noqa: F401, PLC0415
    import drake_vsadmit.model.kernels  # noqa: F401, PLC0415
    import drake_vsadmit.running.simulate  # noqa: F401, PLC0415


def _start_worker(parent_pid: int) -> None:
    """A pool worker: it ends with the process that started it (even a SIGKILLed one), and warms up."""
    die_with_parent(parent_pid)
    _warm_up()


def expected_cost(spec: RunSpec) -> float:
    """A run's relative cost, to start the longest first: its simulated time, 1.4 times that when its time
    series are saved and plotted.  A rough weight: only the order in which the runs start depends on it."""
    duration = spec.duration_s if spec.duration_s is not None else spec.config().simulation.duration_s
    return float(duration) * (1.4 if spec.save_timeseries else 1.0)


def _progress_bar(total: int, costs: list[float], show: bool | None):
    """The tqdm bar of run_all: runs done, failures and the time left from the costs still to run."""
    from tqdm import tqdm  # noqa: PLC0415

    bar = tqdm(
        total=total,
        unit="run",
        disable=(None if show is None else not show),  # None: shown on a terminal only
        bar_format="{desc}{percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} runs [{elapsed}{postfix}]",
        dynamic_ncols=True,
    )
    bar.all_cost, bar.done_cost, bar.failed = sum(costs), 0.0, 0
    return bar


def _advance(bar, cost: float, failed: bool, started: float) -> None:
    bar.done_cost += cost
    bar.failed += bool(failed)
    elapsed = time.perf_counter() - started
    left = elapsed * (bar.all_cost - bar.done_cost) / bar.done_cost if bar.done_cost > 0 else float("nan")
    bar.set_postfix_str(f"{bar.failed} failed, ~{_minutes(left)} left", refresh=False)
    bar.update(1)


def _minutes(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    return f"{int(seconds // 60)}:{int(seconds % 60):02d}"


def run_all(
    specs: list[RunSpec],
    out_root: Path | None,
    workers: int | None = None,
    plot: bool = True,
    progress=print,
    bar: bool | None = None,
) -> list[RunOutcome]:
    """Run specs in parallel over processes; results come back in the order of ``specs``.

    The worker processes live for the whole batch (each imports pydrake and loads the compiled kernels once)
    and take the runs longest first (:func:`expected_cost`), so that the last runs to finish are short ones.
    A tqdm bar (on stderr; ``bar=None``: only on a terminal) shows runs done, failures and the time left;
    ``progress`` gets one line per finished run, written above the bar.
    """
    workers = workers or max(1, os.cpu_count() or 1)
    costs = [expected_cost(s) for s in specs]
    order = sorted(range(len(specs)), key=lambda i: -costs[i])  # stable: equal costs keep their order
    outcomes: list[RunOutcome | None] = [None] * len(specs)
    started = time.perf_counter()
    progress_bar = _progress_bar(len(specs), costs, bar)

    def finished(done: int, i: int) -> None:
        outcome = outcomes[i]
        _advance(progress_bar, costs[i], outcome.error is not None, started)
        with progress_bar.external_write_mode():
            progress(f"[{done}/{len(specs)}] {specs[i].name}" + (f"  FAILED: {outcome.error}" if outcome.error else ""))

    _warm_up()
    try:
        if workers == 1:
            for done, i in enumerate(order, start=1):
                outcomes[i] = execute(specs[i], out_root, plot)
                finished(done, i)
            return outcomes  # type: ignore[return-value]
        with concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, initializer=_start_worker, initargs=(os.getpid(),)
        ) as pool:
            futures = {pool.submit(_execute_star, (specs[i], out_root, plot)): i for i in order}
            for done, fut in enumerate(concurrent.futures.as_completed(futures), start=1):
                i = futures[fut]
                outcomes[i] = fut.result()
                finished(done, i)
    finally:
        progress_bar.close()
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
