"""Beat-tracking benchmark: the development set (``benchmarks/devset.py``: tune and check parts, every version)
with ictus and librosa's ``beat_track`` side by side — F, CMLt, octave errors, signed offset, meter, downbeats —
plus tempo-change cases, unannotated clips, and speed (× real time, cold ``ictus beats``) on a 3-minute piece.

Run ``python -m benchmarks.bench_beats`` from the checkout (needs the test extra: librosa); results go to
``benchmarks/results/bench_beats.{json,md}``; ``--readme`` rewrites README's beat table from them.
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


def _librosa_default(y, sr):
    import librosa

    _, times = librosa.beat.beat_track(y=y, sr=sr, units="time")
    return times


PEERS = ("librosa_default",)


def _peer_beats(name: str, y, sr) -> np.ndarray:
    if name == "librosa_default":
        return _librosa_default(y, sr)
    raise ValueError(name)


def devset_pieces(parts: tuple[str, ...]):
    """The development set's versions of ``parts`` (``tune``, ``check``), then, if ``extra`` is asked for, the
    extra tuning-only material (``benchmarks/devset_extra.py``)."""
    from benchmarks import devset, devset_extra

    yield from devset.pieces(
        parts=tuple(p for p in parts if p not in (devset_extra.PART, devset_extra.PART2))
    )
    for part in (devset_extra.PART, devset_extra.PART2):
        if part in parts:
            yield from devset_extra.pieces(part)


def devset_results(parts: tuple[str, ...] = ("tune", "check")) -> dict:
    """Every version of the development set: ictus (meter estimated) and the peers, scored per version."""
    import warnings

    from benchmarks import devset_scores
    from ictus.errors import QualityWarning
    from ictus.music.beats import track_beats

    rows = []
    for piece in devset_pieces(parts):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", QualityWarning)
            t0 = time.perf_counter()
            beats = track_beats(y=piece.y, sr=piece.sr)
            elapsed = time.perf_counter() - t0
        row = {
            "name": piece.name,
            "part": piece.part,
            "real": piece.real,
            "seconds": round(piece.duration, 2),
            "truth_meter": "+".join(lab for _, lab in piece.sections),
            "truth_bpm": round(float(60.0 / np.median(np.diff(piece.times))), 1),
            "ictus": devset_scores.score(
                piece, beats.times, beats.beat_in_bar, beats.metadata["meter_sections"]
            ),
            "median_bpm": round(beats.metadata["median_bpm"], 1),
            "octave_decision": beats.metadata["octave"],
            "confidence": round(beats.confidence, 3),
            "meter_confidence": round(beats.metadata["meter_confidence"], 3),
            "low_confidence_warning": bool(caught),
            "snapped_fraction": round(beats.metadata["snapped_fraction"], 3),
            "track_s": round(elapsed, 4),
        }
        for peer in PEERS:
            est = _peer_beats(peer, piece.y, piece.sr)
            row[peer] = devset_scores.score(piece, np.asarray(est, dtype=float), None, None)
        rows.append(row)
    return {
        "versions": rows,
        "summary": {part: _summary([r for r in rows if r["part"] == part]) for part in parts},
    }


#: Lengths (s) of the clips cut from every single-meter version (from 5 s on) for the meter-confidence
#: calibration; None is the whole version.
CALIBRATION_LENGTHS = (3.0, 4.0, 6.0, 8.0, None)


def meter_calibration(parts: tuple[str, ...] = ("tune", "check")) -> dict:
    """Is the meter confidence honest? Every single-meter version of the development set, whole and cut to
    :data:`CALIBRATION_LENGTHS`, tracked with the meter estimated; per part: Brier score, ECE and reliability
    table of ``meter_confidence`` against the meter being right, and accuracy / mean confidence per length."""
    import warnings

    from benchmarks import devset_scores
    from ictus.errors import IctusError
    from ictus.music.beats import track_beats

    out: dict = {}
    for part in parts:
        clips = []
        for piece in devset_pieces((part,)):
            if len(piece.sections) > 1:
                continue
            for length in CALIBRATION_LENGTHS:
                lo = int(5.0 * piece.sr) if length else 0
                hi = lo + int(length * piece.sr) if length else piece.y.size
                if hi > piece.y.size:
                    continue
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        beats = track_beats(y=piece.y[lo:hi], sr=piece.sr)
                except IctusError:
                    clips.append({"length": length, "right": False, "confidence": 0.0})
                    continue
                clips.append({"length": length, "right": beats.metadata["time_signature"] == piece.sections[0][1],
                              "confidence": float(beats.metadata["meter_confidence"])})  # fmt: skip
        entry = devset_scores.calibration([c["confidence"] for c in clips], [c["right"] for c in clips])
        entry["by_length"] = {
            ("whole" if length is None else f"{length:g} s"): {
                "n": len(sel),
                "right": round(float(np.mean([c["right"] for c in sel])), 3),
                "mean_confidence": round(float(np.mean([c["confidence"] for c in sel])), 3),
            }
            for length in CALIBRATION_LENGTHS
            if (sel := [c for c in clips if c["length"] == length])
        }
        out[part] = entry
    return out


def _summary(rows: list[dict]) -> dict:
    from benchmarks.devset_scores import offset_breakdown

    out: dict = {"n_versions": len(rows)}
    for tracker in ("ictus", *PEERS):
        scores = [r[tracker] for r in rows]
        offsets = np.concatenate([np.asarray(s["offsets_ms"]) for s in scores]) if scores else np.zeros(0)
        entry = {
            "mean_f": round(float(np.mean([s["f"] for s in scores])), 4),
            "mean_cmlt": round(float(np.mean([s["cmlt"] for s in scores])), 4),
            "mean_amlt": round(float(np.mean([s["amlt"] for s in scores])), 4),
            "octave_errors": int(sum(s["octave_error"] for s in scores)),
            "versions_with_local_octave_errors": int(sum(s["local_octave_windows"] > 0 for s in scores)),
            "median_offset_ms": round(float(np.median(offsets)), 2) if offsets.size else None,
            "median_offset_ms_by_kind": offset_breakdown(rows, tracker),
        }
        if tracker == "ictus":
            entry["meter_right"] = round(float(np.mean([s["meter_right"] for s in scores])), 4)
            entry["mean_downbeat_f"] = round(float(np.mean([s["downbeat_f"] for s in scores])), 4)
            real = [r for r in rows if r["real"]]
            entry["real_meter_right"] = f"{sum(r['ictus']['meter_right'] for r in real)}/{len(real)}"
            entry["low_confidence_warnings_at_f_above_0.9"] = int(
                sum(r["low_confidence_warning"] and r["ictus"]["f"] >= 0.9 for r in rows)
            )
        out[tracker] = entry
    return out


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


def cold_cli(path: Path) -> tuple[float, float]:
    """Wall and CPU time (s, user + system) of one ``ictus beats FILE`` in a fresh process (imports, decoding,
    tracking, printing)."""
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("ictus")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([str(exe), "beats", str(path), "--limit", "1"], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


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
    times, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        track_beats(y=y, sr=a.sr)
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
    track_beats(y=y, sr=a.sr)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    best = min(times)
    import soundfile as sf

    wav = Path(__file__).resolve().parent / "_scratch" / "three_minutes.wav"
    wav.parent.mkdir(parents=True, exist_ok=True)
    sf.write(wav, y, a.sr, subtype="PCM_16")
    cli = [cold_cli(wav) for _ in range(repeats)]
    cli_walls = [w for w, _ in cli]
    return {
        "repeats": repeats,
        "load_while_timed": [round(x, 2) for x in __import__("os").getloadavg()],
        "cold_cli_wall_s": round(min(cli_walls), 3),
        "cold_cli_wall_s_all": [round(x, 3) for x in cli_walls],
        "cold_cli_cpu_s": round(min(c for _, c in cli), 3),
        "cold_cli_cpu_s_all": [round(c, 3) for _, c in cli],
        "track_cpu_s_best": round(min(cpus), 3),
        "real_time_factor_cpu": round(duration / min(cpus), 0),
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


README_START = "<!-- beat table: rendered by python -m benchmarks.bench_beats --readme -->"
README_END = "<!-- end of beat table -->"


def readme_table(result: dict) -> str:
    """The README's beat table: the development set's tune and check parts, ictus against librosa."""
    summary = result["devset"]["summary"]
    lines = [
        "| development set part (versions) | tracker | mean F | mean CMLt | octave errors (whole / local) | "
        "median offset | meter right | downbeat F |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for part in ("tune", "check"):
        sm = summary[part]
        for key, label in (("ictus", "ictus"), ("librosa_default", "librosa 0.11 `beat_track` defaults")):
            e = sm[key]
            meter = f"{e['meter_right']:.3f} (real clips {e['real_meter_right']})" if key == "ictus" else "–"
            down = f"{e['mean_downbeat_f']:.3f}" if key == "ictus" else "–"
            lines.append(
                f"| {part} ({sm['n_versions']}) | {label} | {e['mean_f']:.3f} | {e['mean_cmlt']:.3f} | "
                f"{e['octave_errors']} / {e['versions_with_local_octave_errors']} | {e['median_offset_ms']:+.1f} ms | "
                f"{meter} | {down} |"
            )
    sp = result["speed"]
    lines += [
        "",
        f"Speed on a {sp['audio_s']:.0f} s real piece: {sp['real_time_factor_best']:.0f}× real time warm (best of "
        f"{sp['repeats']}; {sp['real_time_factor_cpu']:.0f}× in CPU time), a cold `ictus beats` "
        f"{sp['cold_cli_wall_s']:.2f} s wall ({sp['cold_cli_cpu_s']:.2f} s CPU); {result['machine']}, "
        f"load average {sp['load_while_timed'][0]:.1f} while timed.",
    ]
    return "\n".join(lines)


def write_readme(result: dict, readme: Path) -> None:
    """Replace the block between :data:`README_START` and :data:`README_END` in ``readme`` with the table."""
    text = readme.read_text(encoding="utf-8")
    a, b = text.index(README_START) + len(README_START), text.index(README_END)
    readme.write_text(text[:a] + "\n" + readme_table(result) + "\n" + text[b:], encoding="utf-8")


def offset_table(summary: dict) -> list[str]:
    """Markdown rows: the median signed offset per kind of version (``median_offset_ms_by_kind``), per part and
    tracker."""
    kinds = sorted({k for sm in summary.values() for k in sm["ictus"]["median_offset_ms_by_kind"]})
    lines = ["| part | tracker | " + " | ".join(kinds) + " |", "|---|---|" + "---|" * len(kinds)]
    for part, sm in summary.items():
        for tracker in ("ictus", *PEERS):
            by = sm[tracker]["median_offset_ms_by_kind"]
            cells = " | ".join(f"{by[k]:+.1f}" if k in by else "–" for k in kinds)
            lines.append(f"| {part} | {tracker} | {cells} |")
    return lines


def calibration_table(cal: dict) -> list[str]:
    """Markdown rows: the meter confidence's calibration per part (:func:`meter_calibration`)."""
    lengths = list(next(iter(cal.values()))["by_length"])
    lines = [
        "Meter confidence against the meter being right, single-meter versions whole and cut from 5 s (right /",
        "mean confidence per length; ECE = expected calibration error over 5 bins, Brier = mean squared error):",
        "",
        "| part | clips | " + " | ".join(lengths) + " | ECE | Brier |",
        "|---|---|" + "---|" * len(lengths) + "---|---|",
    ]
    for part, e in cal.items():
        cells = " | ".join(
            f"{e['by_length'][k]['right']:.2f} / {e['by_length'][k]['mean_confidence']:.2f}" if k in e["by_length"]
            else "–"
            for k in lengths
        )  # fmt: skip
        lines.append(f"| {part} | {e['n']} | {cells} | {e['ece']:.3f} | {e['brier']:.3f} |")
    return lines


def _markdown(result: dict) -> str:
    lines = [
        "# Beat-tracking benchmark (`python -m benchmarks.bench_beats`)",
        "",
        f"Machine: {result['machine']}; {result['note']} Load average {result['load']}.",
        "",
        readme_table(result),
        "",
        "Median signed offset (ms) by kind of version (vocoded = time-stretched or pitch-shifted; over all matched",
        "beats of the part's versions of that kind):",
        "",
        *offset_table(result["devset"]["summary"]),
    ]
    if "meter_calibration" in result:
        lines += ["", *calibration_table(result["meter_calibration"])]
    lines += [
        "",
        "Every version (F / CMLt; octave: whole-piece error or number of 8-s windows at a wrong level; offset:",
        "median signed ms; BPM: ictus's median (its octave decision) and the annotation's; meter: estimated, ✓ if",
        "right in every section; downbeat F):",
        "",
        "| version | part | ictus F / CMLt | octave | offset | BPM (decision) / truth | meter | downbeat F | librosa F / CMLt |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["devset"]["versions"]:
        s, lb = r["ictus"], r["librosa_default"]
        octave = (
            "×"
            if s["octave_error"]
            else (str(s["local_octave_windows"]) if s["local_octave_windows"] else "–")
        )
        lines.append(
            f"| {r['name']} | {r['part']} | {s['f']:.3f} / {s['cmlt']:.3f} | {octave} | {s['median_offset_ms']} | "
            f"{r['median_bpm']} ({r['octave_decision']}) / {r.get('truth_bpm', '–')} | {s['meter']} {'✓' if s['meter_right'] else '✗ ' + r['truth_meter']} | "
            f"{s['downbeat_f']:.3f} | {lb['f']:.3f} / {lb['cmlt']:.3f} |"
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
        f"({sp['real_time_factor_median']:.0f}×), best CPU time {sp['track_cpu_s_best']} s "
        f"({sp['real_time_factor_cpu']:.0f}×); decoding the two OGG files {sp['decode_two_ogg_files_s']} s; "
        f"in a fresh process (imports and decoding {sp['cold_process_import_and_decode_s']} s) the first call "
        f"takes {sp['cold_process_track_s']} s (**{sp['real_time_factor_cold']:.0f}×**; the tracker does not import "
        "librosa); "
        f"peak traced allocation {sp['peak_traced_alloc_mb']} MB (audio array {sp['audio_array_mb']} MB); "
        f"max RSS {sp['max_rss_mb']} MB. A cold `ictus beats` on the same audio as a 16-bit WAV (fresh process: "
        f"imports, decoding, tracking, printing): wall {', '.join(f'{x:.2f}' for x in sp['cold_cli_wall_s_all'])} s, "
        f"CPU {', '.join(f'{x:.2f}' for x in sp['cold_cli_cpu_s_all'])} s; load average "
        f"{sp['load_while_timed']} while timed.",
        "",
    ]
    return "\n".join(lines)


def _write(result: dict) -> None:
    """The results as ``bench_beats.json`` and ``bench_beats.md`` (atomically)."""
    from ictus.io.atomic import atomic_open

    RESULTS.mkdir(parents=True, exist_ok=True)
    with atomic_open(RESULTS / "bench_beats.json") as fh:
        json.dump(result, fh, indent=2)
    with atomic_open(RESULTS / "bench_beats.md") as fh:
        fh.write(_markdown(result))


#: The extra tuning material's recorded runs (``--part extra``, ``--part extra2``): tuned on, never held out.
EXTRA_RESULTS = RESULTS / "bench_beats_extra.json"
EXTRA2_RESULTS = RESULTS / "bench_beats_extra2.json"


def _write_extra(dev: dict, *, wall_s: float, cpu_s: float, path: Path = EXTRA_RESULTS) -> None:
    """The extra material's scores as ``bench_beats_extra.json`` (or ``path``; atomically), with the machine and
    its load."""
    import librosa

    from ictus.io.atomic import atomic_open

    doc = {
        "machine": f"{platform.machine()}, {__import__('os').cpu_count()} cores, Python {platform.python_version()}, "
        f"librosa {librosa.__version__}",
        "load": [round(x, 2) for x in __import__("os").getloadavg()],
        "wall_s": round(wall_s, 1),
        "cpu_s": round(cpu_s, 1),
        **dev,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    with atomic_open(path) as fh:
        json.dump(doc, fh, indent=2)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--figure", action="store_true", help="also draw docs/figures/beats_tempo.png")
    parser.add_argument("--readme", action="store_true", help="rewrite README's beat table from the results")
    parser.add_argument("--from-json", action="store_true", help="with --readme: use the recorded results")
    parser.add_argument(
        "--part", choices=("tune", "check", "extra", "extra2", "tune+extra", "tune+extra+extra2", "both"),
        default="both",
        help="development-set part to run (extra, extra2: the tuning-only material of benchmarks/devset_extra.py, "
        "whose runs are recorded in results/bench_beats_extra.json and bench_beats_extra2.json); the others only "
        "print their summary (the results file keeps tune and check)",
    )  # fmt: skip
    parser.add_argument(
        "--speed-only", action="store_true",
        help="only the speed measurements: printed, and (unless --no-write) put into the recorded results",
    )  # fmt: skip
    args = parser.parse_args(argv)
    import librosa

    if args.readme and args.from_json:
        result = json.loads((RESULTS / "bench_beats.json").read_text(encoding="utf-8"))
        write_readme(result, Path(__file__).resolve().parent.parent / "README.md")
        return result
    if args.speed_only:
        sp = speed(args.repeats)
        print(json.dumps(sp, indent=2))
        if args.no_write:
            return sp
        # re-timed at a quieter moment: the recorded development-set scores stay, the timings are replaced
        result = json.loads((RESULTS / "bench_beats.json").read_text(encoding="utf-8"))
        result["speed"] = sp
        _write(result)
        if args.readme:
            write_readme(result, Path(__file__).resolve().parent.parent / "README.md")
        return sp
    if args.part != "both":
        t0, c0 = time.perf_counter(), time.process_time()
        dev = devset_results(tuple(args.part.split("+")))
        dev["meter_calibration"] = meter_calibration(tuple(args.part.split("+")))
        print(
            json.dumps({"summary": dev["summary"], "meter_calibration": dev["meter_calibration"]}, indent=2)
        )
        if args.part in ("extra", "extra2") and not args.no_write:
            path = EXTRA_RESULTS if args.part == "extra" else EXTRA2_RESULTS
            _write_extra(dev, wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0, path=path)
        return dev
    result = {
        "machine": f"{platform.machine()}, {__import__('os').cpu_count()} cores, Python {platform.python_version()}, "
        f"librosa {librosa.__version__}",
        "note": "shared with other engineers' jobs while measured, so timings are noisy (load average in 'load').",
        "load": [round(x, 2) for x in __import__("os").getloadavg()],
        "devset": devset_results(),
        "unannotated": unannotated(),
        "tempo_changes": tempo_changes(),
        "meter_calibration": meter_calibration(),
        "speed": speed(args.repeats),
    }
    print(_markdown(result))
    if not args.no_write:
        _write(result)
    if args.readme:
        write_readme(result, Path(__file__).resolve().parent.parent / "README.md")
    if args.figure:
        figure(Path(__file__).resolve().parent.parent / "docs" / "figures" / "beats_tempo.png")
    return result


if __name__ == "__main__":
    main()
