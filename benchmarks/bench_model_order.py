"""Does cross-validated model order work? For every model: the state count chosen by held-out cycles vs the truth.

For each simulated model (subject 1, seed 0): fit the default learner with every candidate ``n_states`` and the
DPGMM's own count, score each against the simulator's true template (shape RMSE, which the selection never sees), and
compare with the candidate :func:`ictus.learn.order.select_n_states` picks from the cycles alone.
``.venv/bin/python -m benchmarks.bench_model_order`` → ``benchmarks/results/model_order.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "model_order.json"


def main() -> dict:
    from ictus import metrics
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.learn.order import DEFAULT_CANDIDATES, select_n_states
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    rows = []
    for model in (1, 2, 3, 4, 5, 6, 7):
        sim = simulate(model=model, subject=1, n_bars=40, random_state=0)
        g = preprocess(sim.recording)
        truth = np.asarray(sim.truth.template)[:, :2]
        phase = np.asarray(sim.truth.t) / sim.truth.bar_duration
        truth_err = {}
        dpgmm_states = None
        for n in DEFAULT_CANDIDATES:
            est = KeypointGeneraliser(n_states=n, random_state=0).fit(g)
            if n is None:
                dpgmm_states = est.n_states_
            pos = est.gesture_.position(phase * est.gesture_.period)
            truth_err[str(n)] = 1e3 * metrics.shape_rmse(pos, truth)
        sel = select_n_states(g)
        best = min(truth_err, key=truth_err.get)
        rows.append(
            {
                "model": model,
                "chosen": str(sel.n_states),
                "cv_scores_mm": dict(
                    zip(map(str, sel.candidates), (-1e3 * sel.scores).round(3).tolist(), strict=True)
                ),
                "truth_shape_rmse_mm": {k: round(v, 3) for k, v in truth_err.items()},
                "best_by_truth": best,
                "dpgmm_states": dpgmm_states,
                "chosen_truth_mm": round(truth_err[str(sel.n_states)], 3),
                "best_truth_mm": round(truth_err[best], 3),
                "dpgmm_truth_mm": round(truth_err["None"], 3),
            }
        )
    doc = {"benchmark": "bench_model_order", "metric": sel.metric, "cv": 3, "rows": rows}
    RESULTS.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    return doc


if __name__ == "__main__":
    for r in main()["rows"]:
        print(
            r["model"],
            "chosen",
            r["chosen"],
            r["chosen_truth_mm"],
            "best",
            r["best_by_truth"],
            r["best_truth_mm"],
            "dpgmm",
            r["dpgmm_states"],
            r["dpgmm_truth_mm"],
        )
