"""The beat-tracking development set: annotated real clips and ictus's styled synthesiser, with altered versions
whose annotations are transformed exactly, split once into a *tune* part and a *check* part.

Pieces (all seeded; nothing random without a seed):
- **real**: GTZAN ``country.00000`` (4/4, 30 s) and the madmom sample (2.8 s), from ``../shared/data``;
- **synthesised**: :func:`ictus.music.styles.synthesise_style` — 4 styles (percussive, strings, piano, sparse) ×
  4 meters (2/4, 3/4, 4/4, 6/8) × 2 tempo laws each, drawn from steady / gliding / sudden change / rubato, at
  50–180 BPM (6/8: 45–110 dotted quarters), 24 s each;
- **altered versions** of each: time-stretch ×0.8, ×0.9, ×1.1, ×1.25 (phase vocoder; beat times ÷ rate),
  pitch ±3 semitones, pink noise at 10 dB SNR, low-pass 2 kHz, high-pass 500 Hz (zero-phase: times kept),
  level −20 dB and +20 dB (clipped); each synthesised piece gets 4 of them (cycling through the list),
  GTZAN all of them, the madmom sample three;
- **concatenations** with meter and tempo changes (4/4 → 3/4, 3/4 → 2/4, 6/8 → 4/4, 2/4 → 6/8, …): the second
  piece's beats are shifted by the first's length.

Split: every version of a piece goes with its piece. Within each stratum (the real clips, the
concatenations, each style × meter) the piece names are sorted by their SHA-256 and alternately assigned
tune, check, tune, … (``split_of``), once; the tracker's constants are tuned on *tune* only.
Audio is cached as 16-bit WAV under ``benchmarks/_scratch/devset/`` (git-ignored), keyed by a hash of the
generation parameters, so a second run reads instead of regenerating.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

SCRATCH = Path(__file__).resolve().parent / "_scratch" / "devset"
SR = 22050
VERSION = 3  # bump when the generation changes (invalidates the cache)

ALTERATIONS = (
    "stretch0.8",
    "stretch0.9",
    "stretch1.1",
    "stretch1.25",
    "pitch+3",
    "pitch-3",
    "noise10dB",
    "lowpass2k",
    "highpass500",
    "level-20dB",
    "level+20dB",
)
TEMPO_LAWS = ("steady", "glide", "sudden", "rubato")
METERS = ("2/4", "3/4", "4/4", "6/8")
STYLES = ("percussive", "strings", "piano", "sparse")


@dataclass(frozen=True, eq=False)
class Piece:
    """One version of one piece of the development set.

    Parameters
    ----------
    name : str
        ``<base>/<version>``.
    base : str
        The piece it is a version of (the unit of the split).
    part : str
        ``tune`` or ``check``.
    y : array of float32, shape (n_samples,)
    sr : int
    times : array, shape (n_beats,)
        Annotated beat times (s).
    beat_in_bar : array of int, shape (n_beats,)
    sections : list of (start_s, time signature)
        Meter in force from each time on (one entry unless a concatenation).
    real : bool
        From a real recording.
    """

    name: str
    base: str
    part: str
    y: np.ndarray
    sr: int
    times: np.ndarray
    beat_in_bar: np.ndarray
    sections: list[tuple[float, str]]
    real: bool
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.y.size / self.sr


def _group(base: str) -> str:
    """Stratum of a piece: ``real``, ``concat``, or its style and meter (``synth:piano-34``)."""
    kind, _, rest = base.partition(":")
    return kind if kind != "synth" else "synth:" + "-".join(rest.split("-")[:2])


def split_of(bases: list[str]) -> dict[str, str]:
    """Tune/check assignment, stratified: within each stratum (:func:`_group`: real clips, concatenations,
    each style × meter) the pieces are sorted by the SHA-256 of their name and assigned tune, check, tune, …"""
    out = {}
    for group in sorted({_group(b) for b in bases}):
        order = sorted(
            (b for b in bases if _group(b) == group), key=lambda b: hashlib.sha256(b.encode()).hexdigest()
        )
        out.update({b: ("tune" if i % 2 == 0 else "check") for i, b in enumerate(order)})
    return out


def _synth_specs() -> list[dict[str, Any]]:
    rng = np.random.default_rng(20261215)
    specs = []
    k = 0
    for style in STYLES:
        for meter in METERS:
            laws = rng.choice(len(TEMPO_LAWS), size=2, replace=False)
            for law_i in laws:
                specs.append(draw_spec(style, meter, TEMPO_LAWS[int(law_i)], 100 + k, rng))
                k += 1
    return specs


def draw_spec(style: str, meter: str, law: str, seed: int, rng: np.random.Generator) -> dict[str, Any]:
    """One synthesised piece's spec: a log-uniform tempo in the meter's range (6/8: 45–110 dotted quarters,
    otherwise 50–180 BPM) and, for a glide or a sudden change, the tempo it ends at (drawn from ``rng``)."""
    lo, hi = (45.0, 110.0) if meter == "6/8" else (50.0, 180.0)
    bpm = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    spec: dict[str, Any] = {"style": style, "meter": meter, "law": law, "bpm": round(bpm, 1), "seed": seed}
    if law == "glide":
        spec["bpm_end"] = round(float(np.clip(bpm * rng.choice([0.7, 1.35]), lo, hi)), 1)
    if law == "sudden":
        spec["bpm_end"] = round(float(np.clip(bpm * rng.choice([0.7, 0.8, 1.25, 1.4]), lo, hi)), 1)
    return spec


def _tempo(spec: dict[str, Any], duration: float) -> tuple[Any, float]:
    law, bpm = spec["law"], spec["bpm"]
    if law == "glide":
        return [(0.25 * duration, bpm), (0.75 * duration, spec["bpm_end"])], 0.0
    if law == "sudden":
        return [(0.5 * duration, bpm), (0.5 * duration + 0.01, spec["bpm_end"])], 0.0
    if law == "rubato":
        return bpm, 0.06
    return bpm, 0.0


def _synth(spec: dict[str, Any], duration: float = 24.0):
    from ictus.music.styles import synthesise_style

    tempo, rubato = _tempo(spec, duration)
    return synthesise_style(
        style=spec["style"], meter=spec["meter"], tempo=tempo, duration=duration, rubato=rubato,
        random_state=spec["seed"],
    )  # fmt: skip


def _pink(n: int, rng: np.random.Generator) -> np.ndarray:
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.arange(spec.size)
    spec[1:] /= np.sqrt(f[1:])
    spec[0] = 0
    x = np.fft.irfft(spec, n)
    return x / max(float(np.std(x)), 1e-12)


def alter(
    y: np.ndarray, sr: int, times: np.ndarray, how: str, *, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """One altered version of ``y`` and its beat times, transformed exactly (see the module docstring)."""
    import scipy.signal

    y = np.asarray(y, dtype=np.float32)
    if how.startswith("stretch"):
        import librosa

        rate = float(how[len("stretch") :])
        # rate > 1 speeds up: librosa's time_stretch maps time t to t / rate (centred frames)
        return librosa.effects.time_stretch(y, rate=rate).astype(np.float32), times / rate
    if how.startswith("pitch"):
        import librosa

        return librosa.effects.pitch_shift(y, sr=sr, n_steps=float(how[len("pitch") :])).astype(
            np.float32
        ), times
    if how == "noise10dB":
        rng = np.random.default_rng(seed)
        noise = _pink(y.size, rng) * float(np.sqrt(np.mean(y.astype(np.float64) ** 2))) / np.sqrt(10.0)
        out = y + noise
        return (out / max(1.0, float(np.max(np.abs(out))))).astype(np.float32), times
    if how in ("lowpass2k", "highpass500"):
        sos = scipy.signal.butter(
            4,
            2000.0 if how == "lowpass2k" else 500.0,
            "low" if how == "lowpass2k" else "high",
            fs=sr,
            output="sos",
        )
        return scipy.signal.sosfiltfilt(sos, y).astype(np.float32), times
    if how == "level-20dB":
        return (0.1 * y).astype(np.float32), times
    if how == "level+20dB":
        return np.clip(10.0 * y, -1.0, 1.0).astype(np.float32), times
    raise ValueError(f"unknown alteration {how!r}")


def _key(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps({**payload, "v": VERSION}, sort_keys=True).encode()).hexdigest()[:16]


def _cached(name: str, payload: dict[str, Any], make) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(y, times, beat_in_bar) from the cache, or made by ``make()`` and cached."""
    import soundfile as sf

    key = _key({"name": name, **payload})
    wav, ann = SCRATCH / f"{key}.wav", SCRATCH / f"{key}.json"
    if wav.exists() and ann.exists():
        y, _ = sf.read(wav, dtype="float32")
        doc = json.loads(ann.read_text())
        return y, np.asarray(doc["times"]), np.asarray(doc["beat_in_bar"], dtype=np.int64)
    y, times, bib = make()
    SCRATCH.mkdir(parents=True, exist_ok=True)
    sf.write(wav, np.clip(y, -1, 1), SR, subtype="PCM_16")
    ann.write_text(
        json.dumps({"name": name, "times": list(map(float, times)), "beat_in_bar": list(map(int, bib))})
    )
    y, _ = sf.read(wav, dtype="float32")  # what the tracker sees is the 16-bit file, every run
    return y, np.asarray(times, dtype=float), np.asarray(bib, dtype=np.int64)


def _real_bases() -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray, str]]:
    from ictus.io.shared import shared_data_path
    from ictus.music.audio import load_audio
    from ictus.music.beatfile import read_beats

    out = []
    for base, folder, wav, beats in (
        ("real:gtzan-country", "beats_gtzan_country", "country.00000.wav", "gtzan_country_00000.beats"),
        ("real:madmom-sample", "beats_madmom_sample", "sample.wav", "sample.beats"),
    ):
        audio = load_audio(shared_data_path(folder, wav), sr=SR)
        ref = read_beats(shared_data_path(folder, beats))
        out.append((base, audio.y, ref.times, ref.beat_in_bar, f"{ref.meter}/4"))
    return out


CONCATENATIONS = (
    ("4/4", "3/4"),
    ("3/4", "2/4"),
    ("6/8", "4/4"),
    ("2/4", "6/8"),
    ("3/4", "4/4"),
    ("4/4", "6/8"),
)


def pieces(*, parts: tuple[str, ...] = ("tune", "check")) -> Iterator[Piece]:
    """Every version of every piece of the development set, in a fixed order."""
    specs = _synth_specs()
    synth_names = [f"synth:{s['style']}-{s['meter'].replace('/', '')}-{s['law']}-{s['bpm']:g}" for s in specs]
    concat_names = [
        f"concat:{a.replace('/', '')}-{b.replace('/', '')}-{i}" for i, (a, b) in enumerate(CONCATENATIONS)
    ]
    real = _real_bases()
    split = split_of([r[0] for r in real] + synth_names + concat_names)
    k_alt = 0
    for base, y0, t0, b0, meter in real:
        if split[base] not in parts:
            continue
        alts = ALTERATIONS if "gtzan" in base else ("stretch0.9", "noise10dB", "pitch+3")
        yield Piece(f"{base}/original", base, split[base], y0, SR, t0, b0, [(0.0, meter)], True)
        for how in alts:
            y, t, b = _cached(
                f"{base}/{how}",
                {"alt": how},
                lambda y0=y0, t0=t0, b0=b0, how=how: (*alter(y0, SR, t0, how), b0),
            )
            yield Piece(
                f"{base}/{how}", base, split[base], y, SR, t, b, [(0.0, meter)], True, {"alteration": how}
            )
    for spec, base in zip(specs, synth_names, strict=True):
        k_alt += 4  # which alterations a piece gets does not depend on which parts are asked for
        if split[base] not in parts:
            continue

        def make(spec=spec):
            music = _synth(spec)
            return music.y, music.beats.times, music.beats.beat_in_bar

        y0, t0, b0 = _cached(f"{base}/original", spec, make)
        info = dict(spec)
        yield Piece(
            f"{base}/original", base, split[base], y0, SR, t0, b0, [(0.0, spec["meter"])], False, info
        )
        for j in range(4):
            how = ALTERATIONS[(k_alt - 4 + j) % len(ALTERATIONS)]
            y, t, b = _cached(
                f"{base}/{how}",
                {**spec, "alt": how},
                lambda y0=y0, t0=t0, b0=b0, how=how, spec=spec: (
                    *alter(y0, SR, t0, how, seed=spec["seed"]),
                    b0,
                ),
            )
            yield Piece(
                f"{base}/{how}",
                base,
                split[base],
                y,
                SR,
                t,
                b,
                [(0.0, spec["meter"])],
                False,
                {**info, "alteration": how},
            )
    for i, ((ma, mb), base) in enumerate(zip(CONCATENATIONS, concat_names, strict=True)):
        if split[base] not in parts:
            continue
        rng = np.random.default_rng(500 + i)
        styles = rng.choice(STYLES, size=2)
        spec_a = {
            "style": str(styles[0]),
            "meter": ma,
            "law": "steady",
            "bpm": round(float(rng.uniform(70, 130)), 1),
            "seed": 600 + i,
        }
        bpm_b = spec_a["bpm"] * float(rng.choice([0.75, 1.3]))
        spec_b = {
            "style": str(styles[1]),
            "meter": mb,
            "law": "steady",
            "bpm": round(bpm_b if mb != "6/8" else bpm_b * 0.6, 1),
            "seed": 700 + i,
        }
        holder: dict[str, float] = {}

        def make(spec_a=spec_a, spec_b=spec_b, holder=holder):
            a, b = _synth(spec_a, 16.0), _synth(spec_b, 16.0)
            # cut A just before the beat after its last annotated one, so B's first beat is the next downbeat
            cut = a.y.size
            y = np.concatenate([a.y[:cut], b.y])
            times = np.concatenate([a.beats.times, b.beats.times + cut / SR])
            bib = np.concatenate([a.beats.beat_in_bar, b.beats.beat_in_bar])
            return y, times, bib

        y, t, b = _cached(f"{base}/original", {"a": spec_a, "b": spec_b}, make)
        yield Piece(
            f"{base}/original",
            base,
            split[base],
            y,
            SR,
            t,
            b,
            [(0.0, ma), (16.0, mb)],
            False,
            {"a": spec_a, "b": spec_b},
        )


def manifest() -> dict[str, Any]:
    """Names, parts and meters of the set (no audio), for the results file."""
    rows = [
        {"name": p.name, "part": p.part, "sections": p.sections, "seconds": round(p.duration, 1)}
        for p in pieces()
    ]
    return {
        "n_versions": len(rows),
        "by_part": {k: sum(r["part"] == k for r in rows) for k in ("tune", "check")},
        "versions": rows,
    }
