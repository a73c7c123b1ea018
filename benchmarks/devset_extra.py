"""Extra tuning-only material for the beat tracker: more synthesised pieces of the kinds the development set's
check part fails on, so that the octave, section and meter rules can be tuned on more than a handful of them.

It is *not* part of the split of ``benchmarks/devset.py`` (whose tune and check parts stay exactly as they were):
every piece here is new — its own names (``extra:…``), seeds from 3000 on (the development set's are 100–131 and
500–705) — and it is only ever tuned on, never reported as held-out. Kinds (``FAMILIES``), each with the
alterations that broke the check part:

- **glide**: fast glides up to (or down from) 145–180 BPM, every style, 2/4, 3/4, 4/4;
- **sudden**: sudden tempo changes (×0.7–1.4) on strings and drums;
- **duple**: 2/4 and 4/4 on piano and sparse, high-passed, pitch-shifted, noisy, low-passed;
- **drums34**: 3/4 drums at 60–85 BPM, high-passed, clipped (+20 dB), noisy;
- **compound**: 6/8 in every style;
- **concat**: meter and tempo changes (second piece at ×0.75 or ×1.3).

Each piece gets its original and 4 altered versions (``devset.alter``, cycling through its kind's list); a
concatenation its original and 2. Audio is cached like the development set's (``devset._cached``).

A second batch (part ``"extra2"``, names ``extra2:…``, seeds from 4000; ``FAMILIES2``) was made later for the
kinds the first batch still failed on, with more pieces of each: sudden changes in every style (×0.7–1.4, among
them the ×1.4 the path can follow at 2/3 of the new tempo), 2/4 and 4/4 in every style (2/4 against 4/4 at the
right tempo), 3/4 glides to 145–180 BPM, high-passed 3/4 drums, and 6/8 in every style (to see what a rule for
the others breaks there). The first batch is unchanged.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from benchmarks import devset

PART = "extra"
SEED = 3000
#: The second batch of tuning-only material.
PART2 = "extra2"
SEED2 = 4000

#: (kind, styles, meters, number of pieces, alterations cycled through)
FAMILIES: tuple[tuple[str, tuple[str, ...], tuple[str, ...], int, tuple[str, ...]], ...] = (
    ("glide", devset.STYLES, ("2/4", "3/4", "4/4"), 12,
     ("stretch0.9", "stretch1.1", "pitch+3", "noise10dB", "lowpass2k", "level+20dB", "stretch0.8", "highpass500")),
    ("sudden", ("strings", "percussive"), ("2/4", "3/4", "4/4"), 12,
     ("stretch0.8", "stretch1.25", "pitch-3", "highpass500", "noise10dB", "level+20dB", "pitch+3")),
    ("duple", ("piano", "sparse"), ("2/4", "4/4"), 8,
     ("highpass500", "pitch+3", "pitch-3", "noise10dB", "lowpass2k", "stretch0.9", "stretch1.25")),
    ("drums34", ("percussive",), ("3/4",), 4,
     ("highpass500", "level+20dB", "noise10dB", "stretch1.1", "pitch-3", "stretch0.8")),
    ("compound", devset.STYLES, ("6/8",), 6,
     ("pitch+3", "stretch0.8", "highpass500", "noise10dB", "lowpass2k", "stretch1.25", "pitch-3")),
)  # fmt: skip

#: The second batch (part :data:`PART2`): (kind, styles, meters, number of pieces, alterations cycled through).
FAMILIES2: tuple[tuple[str, tuple[str, ...], tuple[str, ...], int, tuple[str, ...]], ...] = (
    ("sudden", devset.STYLES, ("2/4", "3/4", "4/4"), 16,
     ("stretch0.8", "stretch1.25", "pitch-3", "highpass500", "noise10dB", "level+20dB", "pitch+3", "lowpass2k")),
    ("duple", devset.STYLES, ("2/4", "4/4"), 12,
     ("highpass500", "pitch+3", "pitch-3", "noise10dB", "lowpass2k", "stretch0.9", "stretch1.25", "level+20dB")),
    ("glide", devset.STYLES, ("3/4",), 6,
     ("stretch0.9", "stretch1.1", "pitch+3", "noise10dB", "lowpass2k", "level+20dB", "highpass500")),
    ("drums34", ("percussive",), ("3/4",), 4,
     ("highpass500", "level+20dB", "noise10dB", "stretch1.1", "pitch-3", "stretch0.8", "pitch+3")),
    ("compound", devset.STYLES, ("6/8",), 6,
     ("pitch+3", "stretch0.8", "highpass500", "noise10dB", "lowpass2k", "stretch1.25", "pitch-3")),
)  # fmt: skip

CONCATENATIONS = (
    ("2/4", "6/8"),
    ("4/4", "3/4"),
    ("3/4", "2/4"),
    ("6/8", "4/4"),
    ("4/4", "2/4"),
    ("2/4", "3/4"),
)


def _spec(kind: str, style: str, meter: str, seed: int, rng: np.random.Generator) -> dict[str, Any]:
    """One piece's tempo law for its kind (BPM ranges as in the development set: 50–180, 6/8 45–110)."""
    if kind == "glide":
        fast = float(rng.uniform(145.0, 180.0))
        slow = fast / float(rng.uniform(1.35, 1.6))
        up = bool(rng.random() < 0.6)
        return {"style": style, "meter": meter, "law": "glide", "seed": seed,
                "bpm": round(slow if up else fast, 1), "bpm_end": round(fast if up else slow, 1)}  # fmt: skip
    if kind == "sudden":
        bpm = float(np.exp(rng.uniform(np.log(55.0), np.log(120.0))))
        end = float(np.clip(bpm * rng.choice([0.7, 0.8, 1.25, 1.4]), 50.0, 180.0))
        return {"style": style, "meter": meter, "law": "sudden", "seed": seed, "bpm": round(bpm, 1),
                "bpm_end": round(end, 1)}  # fmt: skip
    if kind == "drums34":
        law = "steady" if rng.random() < 0.5 else "rubato"
        return {
            "style": style,
            "meter": meter,
            "law": law,
            "seed": seed,
            "bpm": round(float(rng.uniform(60, 85)), 1),
        }
    lo, hi = (45.0, 110.0) if meter == "6/8" else (50.0, 180.0)
    law = str(
        rng.choice(["steady", "rubato", "steady", "sudden"] if kind == "compound" else ["steady", "rubato"])
    )
    spec = {"style": style, "meter": meter, "law": law, "seed": seed,
            "bpm": round(float(np.exp(rng.uniform(np.log(lo), np.log(hi)))), 1)}  # fmt: skip
    if law == "sudden":
        spec["bpm_end"] = round(float(np.clip(spec["bpm"] * rng.choice([0.75, 1.3]), lo, hi)), 1)
    return spec


def specs(part: str = PART) -> list[tuple[str, dict[str, Any], tuple[str, ...]]]:
    """``(base name, spec, alterations)`` of every synthesised piece of ``part`` (:data:`PART` or
    :data:`PART2`), in a fixed order."""
    if part not in (PART, PART2):
        raise ValueError(f"unknown part {part!r}")
    first = part == PART
    rng = np.random.default_rng(20261218 if first else 20261220)
    out = []
    seed = SEED if first else SEED2
    for kind, styles, meters, n, alts in FAMILIES if first else FAMILIES2:
        for i in range(n):
            style, meter = styles[i % len(styles)], meters[(i // len(styles)) % len(meters)]
            spec = _spec(kind, style, meter, seed, rng)
            seed += 1
            name = f"{part}:{kind}-{style}-{meter.replace('/', '')}-{spec['law']}-{spec['bpm']:g}"
            out.append((name, spec, tuple(alts[(4 * i + j) % len(alts)] for j in range(4))))
    return out


def pieces(part: str = PART) -> Iterator[devset.Piece]:
    """Every version of every piece of ``part`` (:data:`PART`: the first batch, with its concatenations;
    :data:`PART2`: the second), in a fixed order."""
    for base, spec, alts in specs(part):

        def make(spec=spec):
            music = devset._synth(spec)
            return music.y, music.beats.times, music.beats.beat_in_bar

        y0, t0, b0 = devset._cached(f"{base}/original", spec, make)
        sections = [(0.0, spec["meter"])]
        yield devset.Piece(f"{base}/original", base, part, y0, devset.SR, t0, b0, sections, False, dict(spec))
        for how in alts:
            y, t, b = devset._cached(
                f"{base}/{how}",
                {**spec, "alt": how},
                lambda y0=y0, t0=t0, b0=b0, how=how, spec=spec: (*devset.alter(y0, devset.SR, t0, how, seed=spec["seed"]), b0),
            )  # fmt: skip
            yield devset.Piece(f"{base}/{how}", base, part, y, devset.SR, t, b, sections, False,
                               {**spec, "alteration": how})  # fmt: skip
    if part != PART:
        return
    rng = np.random.default_rng(20261219)
    for i, (ma, mb) in enumerate(CONCATENATIONS):
        styles = rng.choice(devset.STYLES, size=2)
        bpm_a = round(float(rng.uniform(70, 130)), 1)
        bpm_b = bpm_a * float(rng.choice([0.75, 1.3]))
        spec_a = {"style": str(styles[0]), "meter": ma, "law": "steady", "bpm": bpm_a, "seed": SEED + 600 + i}
        spec_b = {"style": str(styles[1]), "meter": mb, "law": "steady", "seed": SEED + 700 + i,
                  "bpm": round(bpm_b if mb != "6/8" else bpm_b * 0.6, 1)}  # fmt: skip
        base = f"extra:concat-{ma.replace('/', '')}-{mb.replace('/', '')}-{i}"
        sections = [(0.0, ma), (16.0, mb)]

        def make(spec_a=spec_a, spec_b=spec_b):
            a, b = devset._synth(spec_a, 16.0), devset._synth(spec_b, 16.0)
            y = np.concatenate([a.y, b.y])
            times = np.concatenate([a.beats.times, b.beats.times + a.y.size / devset.SR])
            return y, times, np.concatenate([a.beats.beat_in_bar, b.beats.beat_in_bar])

        y0, t0, b0 = devset._cached(f"{base}/original", {"a": spec_a, "b": spec_b}, make)
        info = {"a": spec_a, "b": spec_b}
        yield devset.Piece(f"{base}/original", base, PART, y0, devset.SR, t0, b0, sections, False, info)
        for how in (devset.ALTERATIONS[(2 * i) % 11], devset.ALTERATIONS[(2 * i + 5) % 11]):
            y, t, b = devset._cached(
                f"{base}/{how}",
                {"a": spec_a, "b": spec_b, "alt": how},
                lambda y0=y0, t0=t0, b0=b0, how=how, i=i: (*devset.alter(y0, devset.SR, t0, how, seed=SEED + i), b0),
            )  # fmt: skip
            yield devset.Piece(f"{base}/{how}", base, PART, y, devset.SR, t, b, sections, False,
                               {**info, "alteration": how})  # fmt: skip
