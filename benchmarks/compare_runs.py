"""Whether two output folders of ``vsadmit paper`` (or ``vsadmit run``) hold the same runs: every metric of every
run folder but its wall time, every logged signal bitwise (``np.array_equal``), the stability bounds.  The check
that a speed change changed nothing but the time, on the whole suite::

    vsadmit paper --seeds 6 --out /tmp/before    # in the old tree
    vsadmit paper --seeds 6 --out /tmp/after     # in the new one
    python benchmarks/compare_runs.py /tmp/before /tmp/after

Exit status 0 when they are the same, 1 when anything differs (each difference printed).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from drake_vsadmit.running.run_folder import METRICS_FILE, STABILITY_FILE, TIMESERIES_FILE

#: Metrics of a run that measure the machine, not the run.
TIMING_KEYS = frozenset({"wall_time_s", "realtime_factor"})


def _same(a: object, b: object) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def compare(a: Path, b: Path) -> list[str]:
    """The differences between the run folders under a and b (empty: the same runs)."""
    runs_a = {p.parent.relative_to(a) for p in a.rglob(METRICS_FILE)}
    runs_b = {p.parent.relative_to(b) for p in b.rglob(METRICS_FILE)}
    problems = [f"only in {a}: {r}" for r in sorted(runs_a - runs_b)]
    problems += [f"only in {b}: {r}" for r in sorted(runs_b - runs_a)]
    signals = 0
    for run in sorted(runs_a & runs_b):
        ma, mb = (json.loads((root / run / METRICS_FILE).read_text()) for root in (a, b))
        for key in sorted((set(ma) | set(mb)) - TIMING_KEYS):
            if not _same(ma.get(key), mb.get(key)):
                problems.append(f"{run}: metric {key}: {ma.get(key)!r} != {mb.get(key)!r}")
        ta, tb = a / run / TIMESERIES_FILE, b / run / TIMESERIES_FILE
        if ta.exists() or tb.exists():
            if not (ta.exists() and tb.exists()):
                problems.append(f"{run}: {TIMESERIES_FILE} in one folder only")
            else:
                with np.load(ta) as A, np.load(tb) as B:
                    if set(A.files) != set(B.files):
                        problems.append(f"{run}: signals {sorted(set(A.files) ^ set(B.files))} in one folder only")
                    for key in sorted(set(A.files) & set(B.files)):
                        signals += 1
                        if not np.array_equal(A[key], B[key], equal_nan=True):
                            problems.append(f"{run}: signal {key} differs")
        sa, sb = a / run / STABILITY_FILE, b / run / STABILITY_FILE
        if (sa.exists() or sb.exists()) and (not (sa.exists() and sb.exists()) or sa.read_text() != sb.read_text()):
            problems.append(f"{run}: {STABILITY_FILE} differs")
    print(f"{len(runs_a & runs_b)} run folders, {signals} signals compared")
    return problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    args = parser.parse_args()
    for folder in (args.a, args.b):
        if not folder.is_dir():
            parser.error(f"{folder} is not a folder")
    problems = compare(args.a, args.b)
    for line in problems:
        print(line)
    print("the same runs" if not problems else f"{len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
