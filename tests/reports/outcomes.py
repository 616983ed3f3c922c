"""Synthetic outcomes of `vsadmit paper` for the report's tests: a run spec and its metrics, no simulation."""

from __future__ import annotations

from drake_vsadmit.running.paper_suite import RunOutcome, RunSpec


def outcome(group: str, controller: str, seed: int = 0, **metrics: float) -> RunOutcome:
    """The outcome of one run of ``group`` (its case named as the group) with the given metrics."""
    return RunOutcome(RunSpec(group, group, controller, seed=seed), metrics, None)
