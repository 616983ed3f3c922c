"""Wall time and real-time factor of the 20 s Case 1 run (a benchmark, not a test).

Usage: python benchmarks/bench_case1.py [--duration S] [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics

from drake_vsadmit.config import case_path, load_config
from drake_vsadmit.simulate import run_simulation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    config = load_config(case_path(1))
    walls = []
    for _ in range(args.repeat):
        result = run_simulation(config, duration_s=args.duration)
        walls.append(result.wall_time_s)
        print(
            f"simulated {result.sim_time_s:.1f} s in {result.wall_time_s:.2f} s wall: "
            f"RTF {result.realtime_factor:.2f}, "
            f"{result.steps} steps, {result.stats['num_derivative_evaluations']:.0f} derivative evaluations"
        )
    if args.repeat > 1:
        print(f"median wall {statistics.median(walls):.2f} s, RTF {args.duration / statistics.median(walls):.2f}")


if __name__ == "__main__":
    main()
