"""Beat-tracking benchmark: accuracy on the annotated audio, the synthesised music and the 90↔140 BPM glide,
octave errors, downbeat accuracy, and speed (× real time) with peak memory on a 3-minute piece.

Run ``python -m benchmarks.bench_beats`` from the checkout; results go to ``benchmarks/results/bench_beats.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def _scores(ref, est, *, min_beat_time=5.0):
    from ictus.music.evaluate import evaluate_beats, is_octave_error, octave_ratio

    s = evaluate_beats(ref, est, min_beat_time=min_beat_time)
    keep = ("f_measure", "cemgil", "cmlt", "amlt", "p_score", "information_gain")
    out = {k: round(s[k], 4) for k in keep}
    out["tempo_ratio"] = round(octave_ratio(ref, est), 3)
    out["octave_error"] = bool(is_octave_error(ref, est))
    return out


def _librosa_default(y, sr):
    import librosa

    _, times = librosa.beat.beat_track(y=y, sr=sr, units="time")
    return times


def _cases():
    from ictus.io.shared import shared_data_path
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats
    from ictus.music.synth import synthesise_demo, synthesise_glide

    gtzan = load_audio(shared_data_path("beats_gtzan_country", "country.00000.wav"))
    yield (
        "GTZAN country.00000 (4/4)",
        gtzan.y,
        gtzan.sr,
        read_beats(shared_data_path("beats_gtzan_country", "gtzan_country_00000.beats")),
        5.0,
    )
    sample = load_audio(shared_data_path("beats_madmom_sample", "sample.wav"))
    ref = read_beats(shared_data_path("beats_madmom_sample", "sample.beats"))
    yield "madmom sample (2.8 s, all beats scored)", sample.y, sample.sr, ref, 0.0
    demo = synthesise_demo(duration=30.0)
    yield "ictus demo music 30 s (4/4, 84–124 BPM)", demo.y, demo.sr, demo.beats, 5.0
    demo3 = synthesise_demo(duration=40.0, meter=3, random_state=3)
    yield "ictus demo music 40 s (3/4)", demo3.y, demo3.sr, demo3.beats, 5.0
    glide = synthesise_glide(duration=60.0)
    yield "glide 90↔140 BPM, 60 s clicks+tones", glide.y, glide.sr, glide.beats, 5.0


def accuracy() -> list[dict]:
    from ictus.music.beats import track_beats
    from ictus.music.downbeat import downbeat_accuracy

    rows = []
    for name, y, sr, ref, min_t in _cases():
        beats = track_beats(y=y, sr=sr, meter=ref.meter)
        after = ref.times >= min_t
        err = np.array([np.min(np.abs(beats.times - t)) for t in ref.times[after]])
        row = {
            "case": name,
            "ictus": _scores(ref.times, beats.times, min_beat_time=min_t),
            "librosa_default": _scores(ref.times, _librosa_default(y, sr), min_beat_time=min_t),
            "median_bpm": round(beats.metadata["median_bpm"], 1),
            "octave_decision": beats.metadata["octave"],
            "confidence": round(beats.confidence, 3),
            "downbeat_accuracy": round(downbeat_accuracy(beats, ref), 3),
            "median_abs_error_ms": round(1000 * float(np.median(err)), 2),
        }
        if ref.metadata.get("has_beat_in_bar", True):
            # downbeats once the tracker has locked on (after the trimmed intro)
            ref_late = ref.times[(ref.beat_in_bar == 1) & after]
            est_down = beats.downbeats
            hits = [np.min(np.abs(est_down - t)) <= 0.07 for t in ref_late] if est_down.size else []
            row["downbeat_accuracy_after_trim"] = round(float(np.mean(hits)), 3) if hits else None
        rows.append(row)
    return rows


def unannotated() -> list[dict]:
    """Tempo level chosen on the real clips without annotations (for the octave discussion)."""
    from ictus.io.shared import shared_data_path
    from ictus.music.audio import load_audio
    from ictus.music.beats import track_beats

    rows = []
    for name in ("vibeace", "choice", "nutcracker"):
        audio = load_audio(shared_data_path("music_librosa", f"{name}.ogg"))
        beats = track_beats(y=audio.y, sr=audio.sr)
        import librosa

        tempo, _ = librosa.beat.beat_track(y=audio.y, sr=audio.sr)
        rows.append(
            {
                "clip": f"{name}.ogg ({audio.duration:.0f} s)",
                "ictus_median_bpm": round(beats.metadata["median_bpm"], 1),
                "ictus_range_bpm": [
                    round(float(beats.tempo_bpm.min()), 1),
                    round(float(beats.tempo_bpm.max()), 1),
                ],
                "octave_decision": beats.metadata["octave"],
                "confidence": round(beats.confidence, 3),
                "librosa_default_bpm": round(float(np.atleast_1d(tempo)[0]), 1),
            }
        )
    return rows


def tempo_changes() -> list[dict]:
    """Subito tempo changes (40 s demo music, change at 20 s) and short demo pieces (all beats scored)."""
    from ictus.music.beats import track_beats
    from ictus.music.evaluate import evaluate_beats
    from ictus.music.synth import synthesise_demo

    cases = [(f"subito {a}→{b} BPM, 40 s", {"duration": 40.0, "random_state": 2,
              "tempo": [(0.0, a), (0.5, a), (0.5005, b), (1.0, b)]})
             for a, b in ((80, 120), (130, 90), (100, 70), (120, 75), (60, 100), (75, 120), (140, 80))]  # fmt: skip
    for d in (8.0, 10.0, 12.0, 15.0):
        cases.append((f"demo {d:g} s, default tempo (span 30 s)", {"duration": d}))
        cases.append((f"demo {d:g} s, whole profile squeezed in", {"duration": d, "tempo_span": d}))
    rows = []
    for label, kwargs in cases:
        music = synthesise_demo(**kwargs)
        beats = track_beats(y=music.y, sr=music.sr)
        s = evaluate_beats(music.beats.times, beats.times, min_beat_time=0.0)
        rows.append({"case": label, "beats": f"{beats.n_beats}/{music.beats.n_beats}",
                     "f_measure": round(s["f_measure"], 3), "cmlt": round(s["cmlt"], 3),
                     "octave_decision": beats.metadata["octave"]})  # fmt: skip
    return rows


COLD = """
import sys, time
t0 = time.perf_counter()
import numpy as np
from ictus.music.audio import load_audio
from ictus.music.beats import track_beats
ys = [load_audio(p) for p in sys.argv[1:]]
t1 = time.perf_counter()
track_beats(y=np.concatenate([a.y for a in ys]), sr=ys[0].sr)
print(t1 - t0, time.perf_counter() - t1)
"""


def cold_process(paths) -> tuple[float, float]:
    """(import + decode, first track_beats call) in a fresh interpreter, in seconds."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", COLD, *map(str, paths)], capture_output=True, text=True, check=True
    )
    a, b = out.stdout.split()
    return float(a), float(b)


def speed(repeats: int = 3) -> dict:
    """Real-time factor and peak memory of :func:`track_beats` on a 3-minute real piece (nutcracker + vibeace)."""
    from ictus.io.shared import shared_data_path
    from ictus.music.audio import load_audio
    from ictus.music.beats import track_beats

    paths = [shared_data_path("music_librosa", name) for name in ("nutcracker.ogg", "vibeace.ogg")]
    cold_load_s, cold_track_s = cold_process(paths)
    t0 = time.perf_counter()
    a, b = (load_audio(p) for p in paths)
    load_s = time.perf_counter() - t0
    y = np.concatenate([a.y, b.y])
    duration = y.size / a.sr
    t0 = time.perf_counter()
    track_beats(y=y[: 10 * a.sr], sr=a.sr)  # first call: loads librosa's numba caches
    first_call_s = time.perf_counter() - t0
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        track_beats(y=y, sr=a.sr)
        times.append(time.perf_counter() - t0)
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
    track_beats(y=y, sr=a.sr)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    best = min(times)
    return {
        "audio_s": round(duration, 1),
        "track_s_best": round(best, 3),
        "track_s_median": round(float(np.median(times)), 3),
        "real_time_factor_best": round(duration / best, 0),
        "real_time_factor_median": round(duration / float(np.median(times)), 0),
        "decode_two_ogg_files_s": round(load_s, 3),
        "first_call_warmup_s": round(first_call_s, 2),
        "cold_process_import_and_decode_s": round(cold_load_s, 3),
        "cold_process_track_s": round(cold_track_s, 3),
        "real_time_factor_cold": round(duration / cold_track_s, 0),
        "peak_traced_alloc_mb": round(peak / 2**20, 1),
        "audio_array_mb": round(y.nbytes / 2**20, 1),
        "max_rss_mb": round(rss_after / 1024, 1),
        "max_rss_growth_mb": round((rss_after - rss_before) / 1024, 1),
    }


def figure(path: Path) -> Path:
    """Tempo curves: ictus vs truth vs librosa on the glide and on GTZAN country (docs/figures/beats_tempo.png)."""
    import librosa
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ictus.io.atomic import atomic_path
    from ictus.io.shared import shared_data_path
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats
    from ictus.music.beats import track_beats
    from ictus.music.synth import synthesise_glide

    glide = synthesise_glide(duration=60.0)
    gtzan = load_audio(shared_data_path("beats_gtzan_country", "country.00000.wav"))
    ref = read_beats(shared_data_path("beats_gtzan_country", "gtzan_country_00000.beats"))
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), constrained_layout=True)
    for ax, (title, y, sr, truth) in zip(
        axes,
        [
            ("90↔140 BPM glide (clicks + tones)", glide.y, glide.sr, glide.beats),
            ("GTZAN country.00000 (annotated 85 BPM)", gtzan.y, gtzan.sr, ref),
        ],
        strict=True,
    ):
        beats = track_beats(y=y, sr=sr)
        onset = librosa.onset.onset_strength(y=y, sr=sr)
        dyn = librosa.feature.tempo(onset_envelope=onset, sr=sr, aggregate=None)
        fixed, _ = librosa.beat.beat_track(y=y, sr=sr)
        t_dyn = librosa.times_like(dyn, sr=sr)
        ibi_t = 0.5 * (truth.times[1:] + truth.times[:-1])
        ax.plot(ibi_t, 60.0 / np.diff(truth.times), "k.", ms=4, label="truth (60 / inter-beat interval)")
        ax.plot(beats.tempo_times, beats.tempo_bpm, "C0", lw=2, label="ictus tempo path")
        est_t = 0.5 * (beats.times[1:] + beats.times[:-1])
        ax.plot(est_t, 60.0 / np.diff(beats.times), "C0x", ms=4, label="ictus beats (60 / IBI)")
        ax.plot(t_dyn, dyn, "C3", lw=1, alpha=0.7, label="librosa feature.tempo(aggregate=None)")
        ax.axhline(float(np.atleast_1d(fixed)[0]), color="C2", ls="--", label="librosa beat_track (fixed)")
        ax.set_title(title)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tempo (BPM)")
        ax.set_ylim(40, 220)
        ax.legend(fontsize=7, loc="upper right", ncol=2)
    fig.suptitle("Tempo following and octave choice of ictus's beat tracker")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def _markdown(result: dict) -> str:
    lines = [
        "# Beat-tracking benchmark (`python -m benchmarks.bench_beats`)",
        "",
        f"Machine: {result['machine']}; {result['note']}",
        "",
        "| case | tracker | F | Cemgil | CMLt | AMLt | tempo ratio | octave error |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in result["accuracy"]:
        for key, label in (("ictus", "ictus"), ("librosa_default", "librosa 0.11 defaults")):
            s = row[key]
            lines.append(
                f"| {row['case']} | {label} | {s['f_measure']:.3f} | {s['cemgil']:.3f} | {s['cmlt']:.3f} | "
                f"{s['amlt']:.3f} | {s['tempo_ratio']:.2f} | {'yes' if s['octave_error'] else 'no'} |"
            )
    lines += [
        "",
        "| case | median BPM | octave decision | confidence | downbeat acc. | after 5 s | median |err| ms |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in result["accuracy"]:
        lines.append(
            f"| {row['case']} | {row['median_bpm']} | {row['octave_decision']} | {row['confidence']} | "
            f"{row['downbeat_accuracy']} | {row.get('downbeat_accuracy_after_trim')} | {row['median_abs_error_ms']} |"
        )
    lines += [
        "",
        "Unannotated clips (tempo level chosen):",
        "",
        "| clip | ictus BPM | range | decision | confidence | librosa default BPM |",
        "|---|---|---|---|---|---|",
    ]
    for row in result["unannotated"]:
        lines.append(
            f"| {row['clip']} | {row['ictus_median_bpm']} | {row['ictus_range_bpm'][0]}–{row['ictus_range_bpm'][1]} | "
            f"{row['octave_decision']} | {row['confidence']} | {row['librosa_default_bpm']} |"
        )
    lines += [
        "",
        "Tempo changes (synthesised; all beats scored; tracked/true beats):",
        "",
        "| case | beats | F | CMLt | octave decision |",
        "|---|---|---|---|---|",
    ]
    for row in result["tempo_changes"]:
        lines.append(
            f"| {row['case']} | {row['beats']} | {row['f_measure']:.3f} | {row['cmlt']:.3f} | {row['octave_decision']} |"
        )
    sp = result["speed"]
    lines += [
        "",
        f"Speed on a {sp['audio_s']} s real piece (nutcracker + vibeace): best {sp['track_s_best']} s "
        f"(**{sp['real_time_factor_best']:.0f}× real time**), median {sp['track_s_median']} s "
        f"({sp['real_time_factor_median']:.0f}×); decoding the two OGG files {sp['decode_two_ogg_files_s']} s; "
        f"in a fresh process (imports and decoding {sp['cold_process_import_and_decode_s']} s) the first call "
        f"takes {sp['cold_process_track_s']} s (**{sp['real_time_factor_cold']:.0f}×**; the tracker does not import "
        "librosa); "
        f"peak traced allocation {sp['peak_traced_alloc_mb']} MB (audio array {sp['audio_array_mb']} MB); "
        f"max RSS {sp['max_rss_mb']} MB.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--figure", action="store_true", help="also draw docs/figures/beats_tempo.png")
    args = parser.parse_args(argv)
    import librosa

    result = {
        "machine": f"{platform.machine()}, {__import__('os').cpu_count()} cores, Python {platform.python_version()}, "
        f"librosa {librosa.__version__}",
        "note": "shared with other engineers' jobs while measured, so timings are noisy (load average in 'load').",
        "load": [round(x, 2) for x in __import__("os").getloadavg()],
        "accuracy": accuracy(),
        "unannotated": unannotated(),
        "tempo_changes": tempo_changes(),
        "speed": speed(args.repeats),
    }
    text = _markdown(result)
    print(text)
    if not args.no_write:
        from ictus.io.atomic import atomic_open

        RESULTS.mkdir(parents=True, exist_ok=True)
        with atomic_open(RESULTS / "bench_beats.json") as fh:
            json.dump(result, fh, indent=2)
        with atomic_open(RESULTS / "bench_beats.md") as fh:
            fh.write(text)
    if args.figure:
        figure(Path(__file__).resolve().parent.parent / "docs" / "figures" / "beats_tempo.png")
    return result


if __name__ == "__main__":
    main()
