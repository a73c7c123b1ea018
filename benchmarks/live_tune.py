"""Tuning material for the live tracker and a tracker-only scorer: what its constants are chosen on.

- ``tune``: the beat development set's tune part (``benchmarks/devset.py``; never its check part);
- ``extra``: tuning-only pieces with seeds the development set never uses (9000+; the set uses 100–131,
  500–505, 600–605, 700–705): 20 sudden changes, 8 glides, 6 rubato and 6 steady pieces of
  :func:`ictus.music.styles.synthesise_style`, cycling through its styles and meters, each with two of the set's
  alterations (``devset.alter``) — the development set's tune part has 2 sudden-change pieces, its check part 8;
- ``extra2``: 24 more tuning-only pieces (seeds 9500+, :func:`extra2_specs`), three versions each as above.

``python -m benchmarks.live_tune [--method score|pll|pointer] [--set tune,extra,extra2]`` prints mean F, CMLt, passes
(F ≥ .85 and CMLt ≥ .75), locks within 4 beats, locks never reached and octave errors per group (the tracker
alone: no gesture, no goal points). Audio is cached under ``benchmarks/_scratch/live_tune/`` (git-ignored).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
SCRATCH = Path(__file__).resolve().parent / "_scratch" / "live_tune"


def extra_specs() -> list[dict]:
    """Specs of the tuning-only pieces (seeded)."""
    import devset

    rng = np.random.default_rng(9001)
    out, k = [], 0
    for law, n in (("sudden", 20), ("glide", 8), ("rubato", 6), ("steady", 6)):
        for _ in range(n):
            style, meter = devset.STYLES[k % 4], devset.METERS[(k // 4) % 4]
            out.append(devset.draw_spec(style, meter, law, 9000 + k, rng))
            k += 1
    return out


def extra2_specs() -> list[dict]:
    """A second set of tuning-only pieces (seeds 9500+; made for the beat pointer's level decision and lock):
    12 sudden changes, 4 glides, 4 rubato and 4 steady pieces, styles and meters cycled as in :func:`extra_specs`."""
    import devset

    rng = np.random.default_rng(9501)
    out, k = [], 0
    for law, n in (("sudden", 12), ("glide", 4), ("rubato", 4), ("steady", 4)):
        for _ in range(n):
            style, meter = devset.STYLES[k % 4], devset.METERS[(k // 4 + k) % 4]
            out.append(devset.draw_spec(style, meter, law, 9500 + k, rng))
            k += 1
    return out


def extra_pieces(specs: list[dict] | None = None) -> list[dict]:
    """Every version of the tuning-only pieces (``specs``, by default :func:`extra_specs`): name, group (tempo
    law), y, sr, ref (beat times)."""
    import soundfile as sf

    import devset

    out = []
    alts = devset.ALTERATIONS
    for j, spec in enumerate(extra_specs() if specs is None else specs):
        name = f"extra:{spec['style']}-{spec['meter']}-{spec['law']}-{spec['bpm']}"
        for how in ("original", alts[(3 * j) % len(alts)], alts[(3 * j + 7) % len(alts)]):
            key = hashlib.sha256(f"{name}/{how}/{devset.VERSION}".encode()).hexdigest()[:16]
            wav, ann = SCRATCH / f"{key}.wav", SCRATCH / f"{key}.npy"
            if not (wav.exists() and ann.exists()):
                music = devset._synth(spec)
                y, t = music.y, music.beats.times
                if how != "original":
                    y, t = devset.alter(y, devset.SR, t, how, seed=spec["seed"])
                SCRATCH.mkdir(parents=True, exist_ok=True)
                sf.write(wav, np.clip(y, -1, 1), devset.SR, subtype="FLOAT")
                np.save(ann, np.asarray(t, dtype=float))
            y, _ = sf.read(wav, dtype="float32")
            out.append(
                {"name": f"{name}/{how}", "group": spec["law"], "y": y, "sr": devset.SR, "ref": np.load(ann)}
            )
    return out


def tune_pieces() -> list[dict]:
    """The development set's tune part in the same form."""
    import devset

    out = []
    for p in devset.pieces(parts=("tune",)):
        group = "real" if p.real else "concat" if p.base.startswith("concat") else p.info.get("law", "?")
        out.append({"name": p.name, "group": group, "y": p.y, "sr": p.sr, "ref": p.times})
    return out


def track(piece: dict, method: str = "score") -> np.ndarray:
    """Beat times the live tracker declares on ``piece`` (blocks of 512 samples, as ``ictus live --replay``)."""
    from ictus.music.live_beats import LiveBeatTracker
    from ictus.music.onset_stream import OnsetStream

    stream = OnsetStream(sr=piece["sr"])
    tracker = LiveBeatTracker(fps=stream.fps, method=method)
    y = piece["y"]
    for i in range(0, y.size, 512):
        tracker.process(stream.process(y[i : i + 512]))
    return np.array([b.time for b in tracker.state.beats])


def summary(rows: list[dict]) -> dict[str, dict]:
    """Per group and overall: mean F, CMLt, passes, share of locks within 4 beats, never locked, octave errors."""
    out = {}
    for g in [*sorted({r["group"] for r in rows}), "all"]:
        sel = [r for r in rows if g in ("all", r["group"])]
        locks = [v for r in sel for v in [r["lock_start"], *r["lock_changes"]]]
        out[g] = {"n": len(sel), "f": float(np.mean([r["f_measure"] for r in sel])),
                  "cmlt": float(np.mean([r["cmlt"] for r in sel])),
                  "passes": sum(r["f_measure"] >= 0.85 and r["cmlt"] >= 0.75 for r in sel),
                  "locks_within_4": float(np.mean([v is not None and v <= 4 for v in locks])),
                  "never": sum(v is None for v in locks), "n_locks": len(locks),
                  "octave_errors": sum(bool(r["octave_error"]) for r in sel)}  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> dict:
    from ictus.conduct.live_report import live_scores

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", default="score", choices=("score", "pll", "pointer"))
    parser.add_argument("--set", default="tune,extra", help="comma-separated: tune, extra, extra2")
    args = parser.parse_args(argv)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    res = {}
    for which in args.set.split(","):
        sets = {"tune": tune_pieces, "extra": extra_pieces, "extra2": lambda: extra_pieces(extra2_specs())}
        pieces = sets[which]()
        rows = []
        for p in pieces:
            r = live_scores(p["ref"], track(p, args.method), np.zeros(0))
            rows.append({"name": p["name"], "group": p["group"], **r})
        res[which] = summary(rows)
        for g, s in res[which].items():
            print(f"{which:5s} {g:7s} n {s['n']:3d}  F {s['f']:.3f}  CMLt {s['cmlt']:.3f}  passes {s['passes']:3d}  "
                  f"locks ≤ 4 {100 * s['locks_within_4']:.0f} %  never {s['never']} of {s['n_locks']}  "
                  f"octave errors {s['octave_errors']}")  # fmt: skip
    print(f"{time.perf_counter() - wall0:.0f} s wall, {time.process_time() - cpu0:.0f} s CPU")
    return res


if __name__ == "__main__":
    main()
