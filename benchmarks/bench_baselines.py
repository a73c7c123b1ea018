"""Baseline implementation choices, measured: GMR on scikit-learn vs the ``gmr`` package, ictus's DBA vs tslearn's,
the circular time input of GMR vs a linear one, and DBA's iteration budget.

Run: ``.venv/bin/python benchmarks/bench_baselines.py [--gmr-path DIR] [--tslearn-python PY]``
→ ``benchmarks/results/bench_baselines.json``. Neither ``gmr`` nor ``tslearn`` is an ictus dependency: install
them somewhere throwaway (``pip install --target /tmp/gmr_pkg --no-deps gmr``; ``python3 -m venv /tmp/tsl &&
/tmp/tsl/bin/pip install tslearn``) and point the options there; without them those rows are skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "bench_baselines.json"

TSLEARN_SCRIPT = """
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from tslearn.barycenters import dtw_barycenter_averaging
t_import = time.perf_counter() - t0
X = np.load(sys.argv[1])
runs = []
for _ in range(3):
    t0 = time.perf_counter()
    b = dtw_barycenter_averaging(X, max_iter=10, tol=0.0)
    runs.append(time.perf_counter() - t0)
np.save(sys.argv[2], b)
print(json.dumps({"import_s": t_import, "runs_s": runs}))
"""


def _median_time(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _inertia(series: np.ndarray, average: np.ndarray) -> float:
    from ictus.learn.dtw import dtw_path

    total = 0.0
    for s in series:
        p, _ = dtw_path(s, np.array(average))
        total += float(np.sum((s[p[:, 0]] - average[p[:, 1]]) ** 2))
    return total


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--gmr-path", help="folder holding the gmr package (pip install --target)")
    parser.add_argument("--tslearn-python", help="python of a throwaway venv with tslearn")
    parser.add_argument("--model", type=int, default=1)
    args = parser.parse_args()
    warnings.simplefilter("ignore")

    from ictus import metrics
    from ictus.baselines import (
        DBAGeneraliser,
        GMRGeneraliser,
        MeanGeneraliser,
        UniformSplineGeneraliser,
        dba,
        gmr_condition,
        time_features,
    )
    from ictus.learn.dpgmm import fit_dpgmm
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    sim = simulate(model=args.model, subject=1, n_bars=40, random_state=0)
    g = preprocess(sim.recording)
    truth = np.asarray(sim.truth.template)[:, :2]
    x = np.array(g.data)
    k = fit_dpgmm(x.reshape(-1, x.shape[2]), random_state=0).n_components
    out: dict = {
        "machine": {
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
        },
        "data": {"model": args.model, "shape": list(x.shape), "dpgmm_components": k},
        "note": "shared 2-core machine under load from other jobs: timings are noisy",
        "threads": {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")},
    }

    # 1. fit time of each baseline (median of 5)
    out["fit_seconds"] = {
        "uniform_spline": _median_time(lambda: UniformSplineGeneraliser(n_knots=8).fit(g)),
        "gmr": _median_time(lambda: GMRGeneraliser(n_components=k).fit(g)),
        "dba": _median_time(lambda: DBAGeneraliser(n_knots=8).fit(g)),
        "mean": _median_time(lambda: MeanGeneraliser().fit(g)),
    }

    # 2. GMR: scikit-learn GaussianMixture + ictus conditioning vs the gmr package
    est = GMRGeneraliser(n_components=k).fit(g)
    feats = time_features(g.t / g.bar_duration, periodic=True)
    joint = np.concatenate([np.broadcast_to(feats, (x.shape[0], *feats.shape)), x], axis=-1).reshape(-1, 6)
    gmr_rows = {
        "sklearn_fit_and_condition_s": _median_time(lambda: GMRGeneraliser(n_components=k).fit(g), repeat=3),
        "sklearn_shape_rmse_m": metrics.shape_rmse(est.mean_[:, :2], truth),
        "condition_s": _median_time(
            lambda: gmr_condition(
                est.mixture_.weights_, est.mixture_.means_, est.mixture_.covariances_, feats, n_inputs=2
            )
        ),
    }
    if args.gmr_path:
        sys.path.insert(0, args.gmr_path)
        from gmr import GMM

        ref = GMM(
            n_components=k,
            priors=est.mixture_.weights_,
            means=est.mixture_.means_,
            covariances=est.mixture_.covariances_,
        ).predict(np.array([0, 1]), feats)
        gmr_rows["max_abs_diff_same_mixture"] = float(np.abs(ref - est.mean_).max())
        for init in ("random", "kmeans++"):

            def fit_gmr(init=init):
                m = GMM(n_components=k, random_state=0)
                m.from_samples(joint, init_params=init)
                return m.predict(np.array([0, 1]), feats)

            gmr_rows[f"gmr_{init}_fit_and_predict_s"] = _median_time(fit_gmr, repeat=3)
            gmr_rows[f"gmr_{init}_shape_rmse_m"] = metrics.shape_rmse(fit_gmr()[:, :2], truth)
    out["gmr"] = gmr_rows

    # 3. GMR time input: circular (cos, sin) vs linear phase vs wrapped copies (a quarter bar each side, linear
    #    input); shape RMSE over the bar and near the bar line (first and last 10 %), 5 models x 2 seeds
    from sklearn.mixture import GaussianMixture

    rows = []
    for model in (1, 2, 3, 4, 5):
        for seed in (0, 1):
            s_ = simulate(model=model, subject=1, n_bars=40, random_state=seed)
            g_ = preprocess(s_.recording)
            x_ = np.array(g_.data)
            tp = np.asarray(s_.truth.template)[:, :2]
            n = x_.shape[1]
            k_ = fit_dpgmm(x_.reshape(-1, x_.shape[2]), random_state=0).n_components
            circ = GMRGeneraliser(n_components=k_).fit(g_).mean_
            lin = GMRGeneraliser(n_components=k_, periodic=False).fit(g_).mean_
            ph = np.arange(n) / n
            q = n // 4
            phs = np.r_[ph[-q:] - 1, ph, ph[:q] + 1]
            xs = np.concatenate([x_[:, -q:], x_, x_[:, :q]], axis=1)
            joint_w = np.concatenate(
                [np.broadcast_to(phs[None, :, None], (x_.shape[0], phs.size, 1)), xs], axis=-1
            ).reshape(-1, 1 + x_.shape[2])
            gm = GaussianMixture(k_, covariance_type="full", random_state=0).fit(joint_w)
            wrap = gmr_condition(gm.weights_, gm.means_, gm.covariances_, ph[:, None], n_inputs=1)
            edge = np.r_[0 : n // 10, n - n // 10 : n]
            row = {"model": model, "seed": seed, "truth_seam_step_m": float(np.linalg.norm(tp[0] - tp[-1]))}
            for name, mean in (("circular", circ), ("linear", lin), ("wrapped", wrap)):
                row[f"{name}_rmse_m"] = metrics.shape_rmse(mean[:, :2], tp)
                row[f"{name}_rmse_at_bar_line_m"] = metrics.shape_rmse(mean[edge, :2], tp[edge])
                row[f"{name}_seam_jump_m"] = float(np.linalg.norm(mean[0, :2] - mean[-1, :2]))
            rows.append(row)
    out["gmr_time_input"] = {
        "runs": rows,
        "mean": {
            key: float(np.mean([r[key] for r in rows])) for key in rows[0] if key not in ("model", "seed")
        },
    }

    # 4. DBA: iteration budget, and ictus vs tslearn on the same cycles
    budget = {}
    for n_iter in (1, 5, 10, 20, 30):
        r = dba(x, max_iter=n_iter)
        budget[str(n_iter)] = {
            "inertia": _inertia(x, r.average),
            "seconds": _median_time(lambda n=n_iter: dba(x, max_iter=n), repeat=1),
        }
    out["dba_budget"] = budget
    dba_rows = {
        "ictus_10_iter_s": _median_time(lambda: dba(x, max_iter=10), repeat=3),
        "ictus_inertia": budget["10"]["inertia"],
    }
    if args.tslearn_python:
        with tempfile.TemporaryDirectory() as tmp:
            np.save(Path(tmp) / "x.npy", x)
            t0 = time.perf_counter()
            proc = subprocess.run(
                [
                    args.tslearn_python,
                    "-c",
                    TSLEARN_SCRIPT,
                    str(Path(tmp) / "x.npy"),
                    str(Path(tmp) / "b.npy"),
                ],
                capture_output=True,
                text=True,
                check=True,
            )
            wall = time.perf_counter() - t0
            info = json.loads(proc.stdout.strip().splitlines()[-1])
            b = np.load(Path(tmp) / "b.npy")
        dba_rows.update(
            {
                "tslearn_process_wall_s": wall,
                "tslearn_import_s": info["import_s"],
                "tslearn_first_call_s": info["runs_s"][0],
                "tslearn_warm_call_s": float(np.median(info["runs_s"][1:])),
                "tslearn_inertia": _inertia(x, b),
            }
        )
    out["dba"] = dba_rows

    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1) + "\n")
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
