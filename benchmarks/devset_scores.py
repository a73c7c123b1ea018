"""Scores of one tracker output on one development-set piece: beat metrics, octave errors (whole piece and in
8-s windows), signed offsets, meter per section and downbeat F (see ``benchmarks/devset.py``)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: Window (s) and step of the local octave check: a window whose tracked beats are about 2×, 3×, ½ or ⅓ of the
#: annotated ones is an octave error even when the whole piece's median tempo is right.
LOCAL_WINDOW_S, LOCAL_STEP_S = 8.0, 2.0


def local_octave_windows(ref: np.ndarray, est: np.ndarray, *, start: float) -> int:
    """Number of 8-s windows (from ``start``) whose beat counts are at a wrong metrical level (ratio ≥ 1.7 or ≤ 0.6)."""
    bad = 0
    t = start
    end = ref[-1] if ref.size else start
    while t + LOCAL_WINDOW_S <= end + 1e-9:
        n_ref = np.sum((ref >= t) & (ref < t + LOCAL_WINDOW_S))
        n_est = np.sum((est >= t) & (est < t + LOCAL_WINDOW_S))
        if n_ref >= 4 and (n_est >= 1.7 * n_ref or n_est <= 0.6 * n_ref):
            bad += 1
        t += LOCAL_STEP_S
    return int(bad)


def signed_offsets(ref: np.ndarray, est: np.ndarray, *, start: float, window: float = 0.07) -> np.ndarray:
    """``est - ref`` (s) for every annotated beat after ``start`` with a tracked beat within ``window``."""
    ref = ref[ref >= start]
    if ref.size == 0 or est.size == 0:
        return np.zeros(0)
    j = np.clip(np.searchsorted(est, ref), 1, est.size - 1) if est.size > 1 else np.zeros(ref.size, dtype=int)
    cand = np.stack([est[np.maximum(j - 1, 0)], est[j]])
    near = cand[np.argmin(np.abs(cand - ref), axis=0), np.arange(ref.size)]
    d = near - ref
    return d[np.abs(d) <= window]


def meter_at(sections: list[tuple[float, str]], t: float) -> str:
    label = sections[0][1]
    for t0, lab in sections:
        if t >= t0:
            label = lab
    return label


def score(
    piece, times: np.ndarray, beat_in_bar: np.ndarray | None, sections: list[tuple[float, str]] | None
) -> dict[str, Any]:
    from ictus.music.evaluate import evaluate_beats, is_octave_error

    start = 5.0 if piece.times[-1] >= 10.0 else 0.0
    s = evaluate_beats(piece.times, times, min_beat_time=start)
    ref_t = piece.times[piece.times >= start]
    est_t = times[times >= start]
    offsets = signed_offsets(piece.times, times, start=start)
    row: dict[str, Any] = {
        "f": round(s["f_measure"], 4),
        "cemgil": round(s["cemgil"], 4),
        "cmlt": round(s["cmlt"], 4),
        "amlt": round(s["amlt"], 4),
        "octave_error": bool(is_octave_error(ref_t, est_t)) if est_t.size > 1 and ref_t.size > 1 else True,
        "local_octave_windows": local_octave_windows(piece.times, times, start=start),
        "median_offset_ms": round(1000 * float(np.median(offsets)), 2) if offsets.size else None,
        "offsets_ms": [round(1000 * float(x), 2) for x in offsets],
    }
    if beat_in_bar is not None:
        ref_down = piece.times[piece.beat_in_bar == 1]
        est_down = times[np.asarray(beat_in_bar) == 1]
        row["downbeat_f"] = (
            round(evaluate_beats(ref_down, est_down, min_beat_time=start)["f_measure"], 4)
            if est_down.size
            else 0.0
        )
    if sections is not None:
        bounds = [t0 for t0, _ in piece.sections] + [piece.duration]
        right = []
        for (t0, truth), t1 in zip(piece.sections, bounds[1:], strict=True):
            # judged in the middle of the section's second half (after the estimate has had time to settle)
            right.append(meter_at(sections, t0 + 0.6 * (t1 - t0)) == truth)
        row["meter_right"] = bool(all(right))
        row["meter"] = "+".join(lab for _, lab in sections)
    return row


def offset_kind(name: str) -> str:
    """``<style or real/concat>/<vocoded|other>`` of a development-set version name: phase-vocoder versions
    (time-stretch, pitch-shift) apart from the others, since their attacks are smeared over the vocoder's window."""
    kind, _, rest = name.partition(":")
    base, _, version = rest.partition("/")
    group = base.split("-")[0] if kind == "synth" else kind
    return f"{group}/{'vocoded' if version.startswith(('stretch', 'pitch')) else 'other'}"


def offset_breakdown(rows: list[dict], tracker: str) -> dict[str, float]:
    """Median signed offset (ms) of ``tracker``'s beats per :func:`offset_kind`, over all matched beats of the
    versions of that kind (a whole part's median can be near zero while styles are early and late)."""
    groups: dict[str, list[float]] = {}
    for r in rows:
        groups.setdefault(offset_kind(r["name"]), []).extend(r[tracker]["offsets_ms"])
    return {k: round(float(np.median(v)), 1) for k, v in sorted(groups.items()) if v}


def calibration(confidence, right, *, n_bins: int = 5) -> dict[str, Any]:
    """How honest a confidence is: Brier score, expected calibration error (ECE) and the reliability table.

    ``brier = mean((c − r)²)``; ``ece = Σ_b (n_b / n) · |mean(r)_b − mean(c)_b|`` over ``n_bins`` equal-width bins
    of the confidence ``c`` in [0, 1], where ``r`` is 1 for a right answer. A calibrated confidence has ECE 0:
    answers given at confidence 0.6 are right 60 % of the time.
    """
    c = np.asarray(confidence, dtype=float)
    r = np.asarray(right, dtype=float)
    if c.size == 0:
        return {"n": 0, "brier": None, "ece": None, "bins": []}
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    which = np.clip(np.digitize(c, edges[1:-1]), 0, n_bins - 1)
    bins, ece = [], 0.0
    for b in range(n_bins):
        k = which == b
        if k.any():
            ece += k.sum() * abs(r[k].mean() - c[k].mean())
            bins.append({"from": round(float(edges[b]), 2), "n": int(k.sum()), "right": round(float(r[k].mean()), 3),
                         "confidence": round(float(c[k].mean()), 3)})  # fmt: skip
    return {"n": int(c.size), "brier": round(float(np.mean((c - r) ** 2)), 4), "ece": round(ece / c.size, 4),
            "bins": bins}  # fmt: skip
