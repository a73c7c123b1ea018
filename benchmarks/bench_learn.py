"""Speed of the key-point learner: per-stage and total fit time, scaling with the number of cycles, alternatives.

Every timing is a fresh fit on fresh arrays (nothing cached). Run from the repository root:
``.venv/bin/python -m benchmarks.bench_learn`` → ``benchmarks/results/learn.json`` (numbers quoted in
``docs/method.md``).
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "learn.json"
STAGES = ("dpgmm", "hmm", "viterbi", "reference", "dtw", "spline", "total")


def _gestures(n_cycles: int, model: int = 1, seed: int = 0):
    """``n_cycles`` preprocessed cycles of one model (several takes glued together beyond 160 cycles)."""
    from ictus.data import Gestures
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    parts = []
    take = 0
    while sum(p.n_cycles for p in parts) < n_cycles:
        bars = min(162, n_cycles - sum(p.n_cycles for p in parts) + 2)
        parts.append(
            preprocess(
                simulate(model=model, subject=1, n_bars=max(bars, 5), random_state=seed + take).recording
            )
        )
        take += 1
    data = np.concatenate([p.data for p in parts])[:n_cycles]
    g = parts[0]
    return Gestures(
        data=data, t=g.t, channels=g.channels, bars=np.arange(n_cycles), bar_duration=g.bar_duration
    )


def _fit_times(gestures, repeats: int, seed0: int = 0) -> dict[str, dict[str, float]]:
    from ictus.learn.generaliser import KeypointGeneraliser

    runs = {s: [] for s in STAGES}
    cpu = {s: [] for s in STAGES}
    extra = {"n_states": [], "hmm_iter": [], "dpgmm_iter": [], "hmm_cpu_s_per_iter": []}
    for r in range(repeats):
        est = KeypointGeneraliser(random_state=seed0 + r).fit(gestures)
        for s in STAGES:
            runs[s].append(est.stage_seconds_[s])
            cpu[s].append(est.stage_cpu_seconds_[s])
        extra["n_states"].append(est.n_states_)
        extra["hmm_iter"].append(est.hmm_.n_iter)
        extra["dpgmm_iter"].append(est.dpgmm_.n_iter)
        # E-steps run = iterations + 1 (the last one scores the final parameters)
        extra["hmm_cpu_s_per_iter"].append(est.stage_cpu_seconds_["hmm"] / (est.hmm_.n_iter + 1))
    out = {
        s: {
            "median_s": float(np.median(v)),
            "min_s": float(np.min(v)),
            "max_s": float(np.max(v)),
            "cpu_median_s": float(np.median(cpu[s])),
        }
        for s, v in runs.items()
    }
    out["fit"] = {k: float(np.median(v)) for k, v in extra.items()}
    return out


def _timeit(fn, repeats: int) -> float:
    best = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best.append(time.perf_counter() - t0)
    return float(np.median(best))


def _dtw_alternatives(gestures) -> dict[str, float]:
    """One 200×4 against 200×4 alignment, milliseconds (median)."""
    from dtaidistance import dtw_ndim

    from ictus.learn.dtw import dtw_brute_force, dtw_path

    x = np.array(gestures.data[0])
    y = np.array(gestures.data[1])
    out = {
        "ictus_dtw_path_euclidean_ms": 1e3 * _timeit(lambda: dtw_path(x, y), 200),
        "dtaidistance_c_warping_path_sqeuclidean_ms": 1e3
        * _timeit(lambda: dtw_ndim.warping_path(x, y, use_c=True), 200),
        "dtaidistance_python_warping_path_ms": 1e3
        * _timeit(lambda: dtw_ndim.warping_path(x, y, use_c=False, inner_dist="euclidean"), 2),
        "ictus_brute_force_python_ms": 1e3 * _timeit(lambda: dtw_brute_force(x, y), 1),
    }
    try:  # dtw-python is not an ictus dependency; measured only if present
        import dtw as dtw_python

        out["dtw_python_ms"] = 1e3 * _timeit(lambda: dtw_python.dtw(x, y, dist_method="euclidean"), 20)
    except ImportError:
        out["dtw_python_ms"] = None
    return out


def _hmm_alternatives(gestures) -> dict[str, float]:
    """Ten Baum–Welch iterations from the same start: the numpy forward–backward vs hmmlearn 0.3."""
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.learn.hmm import baum_welch

    est = KeypointGeneraliser(random_state=0).fit(gestures)
    x = np.array(gestures.data)
    init = est.hmm_init_
    return {
        "n_states": est.n_states_,
        "numpy_10_iter_s": _timeit(lambda: baum_welch(x, init, n_iter=10, tol=-np.inf), 3),
        "hmmlearn_10_iter_s": _timeit(
            lambda: baum_welch(x, init, n_iter=10, tol=-np.inf, backend="hmmlearn"), 3
        ),
    }


def _blas_threads(gestures) -> dict[str, float]:
    """The DPGMM with OpenBLAS's default threads vs one thread (what ictus uses)."""
    from sklearn.mixture import BayesianGaussianMixture
    from threadpoolctl import threadpool_limits

    z = np.array(gestures.data).reshape(-1, gestures.n_dims)[::4]
    z = (z - z.mean(0)) / z.std(0)

    def fit():
        BayesianGaussianMixture(
            n_components=10,
            weight_concentration_prior_type="dirichlet_process",
            init_params="k-means++",
            max_iter=50,
            tol=0.0,
            random_state=0,
        ).fit(z)

    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        default = _timeit(fit, 3)
        with threadpool_limits(limits=1, user_api="blas"):
            one = _timeit(fit, 3)
    return {"dpgmm_50_iter_default_threads_s": default, "dpgmm_50_iter_one_thread_s": one}


_ARCHIVE = """
import json, resource, sys, time
sys.path.insert(0, {root!r})
from benchmarks.bench_learn import _gestures
from ictus.learn.generaliser import KeypointGeneraliser
g = _gestures({n})
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0, c0 = time.perf_counter(), time.process_time()
est = KeypointGeneraliser(random_state=0).fit(g)
print(json.dumps({{
    "n_cycles": g.n_cycles, "data_mb": g.data.nbytes / 1e6, "fit_s": time.perf_counter() - t0,
    "fit_cpu_s": time.process_time() - c0, "stages_s": est.stage_seconds_,
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3,
    "rss_before_fit_mb": before / 1e3, "hmm_iter": est.hmm_.n_iter, "n_states": est.n_states_,
}}))
"""


def archive_scale(n_cycles: int = 10_000) -> dict:
    """One fit of ``n_cycles`` cycles (a 10,000-bar take) in a fresh process: time and peak resident memory."""
    import subprocess
    import sys

    code = _ARCHIVE.format(root=str(ROOT), n=n_cycles)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fresh_process_first_fit() -> dict:
    """``import ictus.learn.generaliser`` and one 38-cycle fit in a fresh interpreter, as a CLI user pays it.

    ``kernels_s`` is numba's import plus loading the compiled kernels from their on-disk cache (one call of each on
    a tiny input), measured apart; ``first_fit_s`` is the fit after that (scikit-learn's and SciPy's lazy
    imports and first calls included). Run four times: the first run in this benchmark may also have to compile the
    kernels if their cache is missing (``first_run``); CPU times (``*_cpu_s``) next to the wall times.
    """
    import subprocess
    import sys

    code = (
        f"import time; t0 = time.perf_counter(); import sys; sys.path.insert(0, {str(ROOT)!r})\n"
        "c = [time.process_time()]\n"
        "import numpy as np\n"
        "from benchmarks.bench_learn import _gestures; g = _gestures(38); t1 = time.perf_counter()\n"
        "c.append(time.process_time())\n"
        "from ictus.learn.generaliser import KeypointGeneraliser; t2 = time.perf_counter()\n"
        "c.append(time.process_time())\n"
        "from ictus.learn import _kernels as K\n"
        "K.backtrack(K.dtw_cost(np.zeros((2, 1)), np.zeros((2, 1)), 0.0), 0.0)\n"
        "K.dtw_warp(np.zeros((1, 2, 1)), np.zeros((2, 1)), 0.0)\n"
        "K.forward_backward_scaled(np.zeros((1, 2, 2)), np.ones(2) / 2, np.zeros(1, np.int64), "
        "np.zeros(1, np.int64), np.ones(1), 1e-250)\n"
        "K.viterbi_sparse(np.zeros((1, 2, 2)), np.zeros(2), np.zeros(1, np.int64), np.zeros(1, np.int64), "
        "np.zeros(1))\n"
        "t3 = time.perf_counter(); c.append(time.process_time())\n"
        "KeypointGeneraliser(random_state=0).fit(g); t4 = time.perf_counter(); c.append(time.process_time())\n"
        "print(t2 - t1, t3 - t2, t4 - t3, c[2] - c[1], c[3] - c[2], c[4] - c[3])"
    )
    keys = ("import_s", "kernels_s", "first_fit_s", "import_cpu_s", "kernels_cpu_s", "first_fit_cpu_s")
    runs = []
    for _ in range(4):
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
        )
        runs.append(dict(zip(keys, (float(v) for v in out.stdout.split()), strict=True)))
    # the first run may have had to compile the kernels (cache missing); the other three load them: their medians
    warm = {k: float(np.median([r[k] for r in runs[1:]])) for k in keys}
    return {**warm, "first_run": runs[0]}


def main(repeats: int = 5) -> dict:
    from ictus.learn.generaliser import KeypointGeneraliser

    g38 = _gestures(38)
    t0 = time.perf_counter()
    KeypointGeneraliser(random_state=99).fit(g38)  # first fit in this process: imports + library warm-up
    first = time.perf_counter() - t0
    results = {
        "benchmark": "bench_learn",
        "machine": {
            "cpus": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0],
            "python": platform.python_version(),
            "platform": platform.platform(),
            "note": "shared 2-core machine with other jobs running: timings are noisy",
        },
        "first_fit_in_process_s": first,
        "fit_38_cycles": _fit_times(g38, repeats),
        "scaling": {},
    }
    for n in (10, 40, 160, 640):
        g = _gestures(n)
        results["scaling"][str(n)] = _fit_times(g, max(2, repeats // 2))
    results["dtw_one_pair"] = _dtw_alternatives(g38)
    results["baum_welch"] = _hmm_alternatives(g38)
    results["blas_threads"] = _blas_threads(g38)
    results["fresh_process"] = fresh_process_first_fit()
    results["archive_10000"] = archive_scale(10_000)
    results["machine"]["load_average_1min_end"] = os.getloadavg()[0]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return results


def _summary(r: dict) -> str:
    lines = [f"first fit in process: {r['first_fit_in_process_s']:.3f} s"]
    f = r["fit_38_cycles"]
    lines.append(
        "38 cycles, median of fresh fits (wall): "
        + ", ".join(f"{s} {f[s]['median_s'] * 1e3:.1f} ms" for s in STAGES)
    )
    lines.append(
        "38 cycles, median of fresh fits (CPU): "
        + ", ".join(f"{s} {f[s]['cpu_median_s'] * 1e3:.1f} ms" for s in STAGES)
    )
    for n, v in r["scaling"].items():
        lines.append(
            f"{n:>4} cycles: total {v['total']['median_s']:.3f} s wall, {v['total']['cpu_median_s']:.3f} s CPU ("
            + ", ".join(f"{s} {v[s]['cpu_median_s']:.3f}" for s in STAGES[:-1])
            + f" s CPU), {v['fit']['n_states']:.0f} states, {v['fit']['hmm_iter']:.0f} HMM iterations at "
            + f"{v['fit']['hmm_cpu_s_per_iter'] * 1e3:.1f} ms CPU each"
        )
    lines.append(
        "DTW one pair: " + ", ".join(f"{k} {v:.2f}" for k, v in r["dtw_one_pair"].items() if v is not None)
    )
    lines.append("Baum–Welch: " + json.dumps(r["baum_welch"]))
    lines.append("BLAS threads: " + json.dumps(r["blas_threads"]))
    lines.append("fresh process: " + json.dumps(r["fresh_process"]))
    a = r["archive_10000"]
    lines.append(
        f"{a['n_cycles']} cycles ({a['data_mb']:.0f} MB): fit {a['fit_s']:.1f} s wall, {a['fit_cpu_s']:.1f} s CPU, "
        f"peak RSS {a['peak_rss_mb']:.0f} MB ({a['rss_before_fit_mb']:.0f} MB before the fit)"
    )
    return "\n".join(lines)


if __name__ == "__main__":
    print(_summary(main()))
