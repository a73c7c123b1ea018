"""Real recordings as they come: the period from the motion, the consistency sweep, the vertical decisions.

Measures, on the shared real data and on simulated takes of known tempo:
- ``--bpm auto`` on the MoCap Toolbox dance and walk (estimate, evidence, confidence, consistency),
- the consistency score at the estimate against every ``--bpm`` 90..140 (step 5) at the same meter,
- the estimate on simulated takes (models, meters, tempi) against the truth,
- the vertical decision on every real file and on C3D copies of the dance with edited ``POINT:Y_SCREEN``.
Run: ``nice -n 10 .venv/bin/python -m benchmarks.bench_period`` → ``benchmarks/results/bench_period.json``.
"""

from __future__ import annotations

import json
import platform
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "bench_period.json"


def _take(path, **kw):
    from ictus.errors import QualityWarning
    from ictus.preprocess.take import preprocess_take

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", QualityWarning)
        return preprocess_take(path, outliers="skip", **kw)


def dance_and_walk(mat: Path) -> dict:
    out = {}
    for name, kw in (
        ("dance2", {}),
        ("dance2 --meter 4", {"meter": 4}),
        ("walk2", {"drop_first": 0, "drop_last": 0}),
    ):
        take = name.split()[0]
        t0 = time.perf_counter()
        auto = _take(mat, take=take, hand="Finger_R", bpm="auto", **kw)
        seconds = time.perf_counter() - t0
        est = auto.period
        entry = {
            "bpm": est.bpm,
            "beat_period": est.beat_period,
            "bar_period": est.bar_period,
            "beats_per_bar": est.beats_per_bar,
            "first_downbeat": est.first_downbeat,
            "confidence": est.confidence,
            "consistency_estimate": auto.gestures.metadata["preprocess"]["consistency"]["positions"],
            "evidence": est.metadata()["evidence"],
            "seconds": seconds,
        }
        if take == "dance2":
            sweep = {}
            for bpm in range(90, 141, 5):
                r = _take(mat, take=take, hand="Finger_R", bpm=bpm, meter=est.beats_per_bar)
                sweep[str(bpm)] = r.gestures.metadata["preprocess"]["consistency"]["positions"]
            entry["sweep_same_meter"] = sweep
            entry["estimate_beats_sweep"] = all(entry["consistency_estimate"] > v for v in sweep.values())
        out[name] = entry
    return out


def simulated() -> list[dict]:
    from ictus.preprocess.frame import project_hand
    from ictus.preprocess.period import estimate_period
    from ictus.simulate import simulate

    rows = []
    for model, bpm in ((1, 120), (2, 100), (3, 90), (4, 130), (5, 110), (6, 100), (7, 120), (1, 72)):
        for seed in (0, 1):
            rec = simulate(
                model=model, subject=1 + seed, n_bars=16, tempo_bpm=bpm, random_state=seed
            ).recording
            sig = project_hand(
                rec.hand, rec.chest, sample_rate=rec.sample_rate, metadata=rec.metadata, three_d=True
            )
            est = estimate_period(sig.signal, sample_rate=rec.sample_rate, channels=(0, 1, 3, 4))
            rows.append(
                {
                    "model": model,
                    "seed": seed,
                    "true_bpm": bpm,
                    "true_meter": rec.meter,
                    "bpm": est.bpm,
                    "beats_per_bar": est.beats_per_bar,
                    "bar_period_error": est.bar_period / (60.0 * rec.meter / bpm) - 1.0,
                    "confidence": est.confidence,
                    "consistency": est.consistency,
                }
            )
    return rows


def verticals(data: Path) -> dict:
    import ezc3d

    from ictus.io.body import body_vertical
    from ictus.io.c3d import read_c3d, write_c3d
    from ictus.io.readers import read_take

    files = {
        "mocap_toolbox dance2": (data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat", {"take": "dance2"}),
        "mocap_toolbox walk2": (data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat", {"take": "walk2"}),
        "bvh mocapbank": (data / "mocap_bvh" / "test_mocapbank.bvh", {}),
        "bvh freebvh": (data / "mocap_bvh" / "test_freebvh.bvh", {}),
        "qualisys tsv": (data / "mocap_qualisys_tsv" / "Measurement1.tsv", {}),
        "optotrak c3d": (data / "mocap_c3d" / "Optotrak.c3d", {}),
    }
    out = {}
    for name, (path, kw) in files.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            v = body_vertical(read_take(path, **kw))
        out[name] = {"used": v.used, "declared": v.declared, "checked": v.checked, "note": v.note}
    dance = read_take(files["mocap_toolbox dance2"][0], take="dance2")
    with tempfile.TemporaryDirectory() as tmp:
        for y_screen in ("+Z", "-Z", "+X"):
            path = write_c3d(dance, Path(tmp) / "dance.c3d")
            c3d = ezc3d.c3d(str(path))
            c3d.add_parameter("POINT", "X_SCREEN", ["+X" if y_screen != "+X" else "+Y"])
            c3d.add_parameter("POINT", "Y_SCREEN", [y_screen])
            c3d.write(str(path))
            v = body_vertical(read_c3d(path))
            out[f"dance as C3D, Y_SCREEN {y_screen}"] = {
                "used": v.used,
                "declared": v.declared,
                "note": v.note,
            }
    return out


def main() -> None:
    from ictus.io.shared import shared_data_dir

    data = shared_data_dir()
    doc = {
        "machine": f"{platform.machine()}, {platform.python_version()}; 2-core development machine shared with other jobs",
        "dance_and_walk": dance_and_walk(data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat"),
        "simulated": simulated(),
        "verticals": verticals(data),
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    print(json.dumps({k: v for k, v in doc.items() if k != "simulated"}, indent=1)[:6000])


if __name__ == "__main__":
    main()
