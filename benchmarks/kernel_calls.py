"""Per-call cost of every kernel on both implementations (compiled, numpy references), for the paper's sizes.

``python benchmarks/kernel_calls.py`` prints one row per kernel: the median over 7 repeats of the mean time of one
call [µs], compiled and reference, and their ratio.  Arguments are drawn once (4 points, 8 features, 6 joints);
what is timed is the call alone, as a block makes it (outputs into arrays allocated once).
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np

from drake_vsadmit.model import kernels
from drake_vsadmit.model.reference_kernels import example_arguments

REPEATS = 7


def per_call_us(f, args: tuple, number: int) -> float:
    times = timeit.repeat(lambda: f(*args), number=number, repeat=REPEATS)
    return statistics.median(times) / number * 1e6


def main() -> None:
    compiled, reference = kernels.implementation("compiled"), kernels.implementation("reference")
    arguments = example_arguments(np.random.default_rng(0))
    differ = kernels.disagreements(compiled, reference, arguments)  # what is timed gives the same bits on both
    assert not differ, f"the implementations differ: {differ}"
    print("| kernel | compiled [µs] | numpy references [µs] | ratio |")
    print("|---|---|---|---|")
    for name in kernels.KERNEL_NAMES:
        args = arguments[name]
        c = per_call_us(getattr(compiled, name), args, 5000)
        r = per_call_us(getattr(reference, name), args, 500)
        print(f"| {name} | {c:.2f} | {r:.1f} | {r / c:.0f} |")


if __name__ == "__main__":
    main()
