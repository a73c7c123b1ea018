"""Benchmark of the key-point method against the baselines: simulated sets with a known truth, and LASA.

>>> from ictus.compare import run_benchmark, to_json  # doctest: +SKIP
"""

from ictus.compare.run import (
    METHODS,
    BenchmarkResult,
    aggregate,
    fit_all,
    run_benchmark,
    score_trajectory,
    to_json,
)

__all__ = [
    "METHODS",
    "BenchmarkResult",
    "aggregate",
    "fit_all",
    "run_benchmark",
    "score_trajectory",
    "to_json",
]
