"""Render the README section "How ictus compares" as markdown from a benchmark JSON document.

``ictus benchmark --markdown out.md`` writes it (``--from-json b.json`` re-renders a saved run).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ictus.errors import FormatError
from ictus.io.jsonfile import read_json

#: display name, unit, scale from SI, decimals, direction (-1 lower is better, 0 closest to 1, None reported but
#: not judged). The raw jerk is not judged: the truth's own gesture has jerk, and below it a lower value is only a
#: flatter trajectory (the uniform spline and the DMP flatten the extrema to get it), so "lower is better" would
#: rank a flattened estimate best. Jerk is judged by the distance to the truth's (the two "vs truth" columns);
#: the raw values stay in the tables beside them, not bold, with the truth's own below.
DISPLAY: dict[str, tuple[str, str, float, int, int | None]] = {
    "shape_rmse": ("shape RMSE", "mm", 1e3, 2, -1),
    "tw_rmse": ("time-warped RMSE", "mm", 1e3, 2, -1),
    "area": ("area between curves", "cm²", 1e4, 2, -1),
    "extrema_amplitude_ratio": ("extrema amplitude ratio", "1 = exact", 1.0, 3, 0),
    "extrema_amplitude_error": ("extrema amplitude error", "%", 100.0, 1, -1),
    "extrema_timing_ms": ("extrema timing error", "ms", 1.0, 1, -1),
    "goal_point_error": ("goal-point error", "mm", 1e3, 2, -1),
    "jerk_ms": ("mean squared jerk", "10³ m²/s⁶", 1e-3, 1, None),
    "jerk_peak": ("peak jerk", "m/s³", 1.0, 0, None),
    "jerk_rel_error": ("mean squared jerk vs truth", "% off", 100.0, 1, -1),
    "jerk_peak_rel_error": ("peak jerk vs truth", "% off", 100.0, 1, -1),
    "fit_seconds": ("fit time", "s", 1.0, 3, -1),
}

#: handwriting is slow: jerk in plain SI units
SLOW_DISPLAY: dict[str, tuple[str, str, float, int, int | None]] = {
    "jerk_ms": ("mean squared jerk", "m²/s⁶", 1.0, 3, None),
    "jerk_peak": ("peak jerk", "m/s³", 1.0, 2, None),
}


def _table_cells(
    doc: dict[str, Any], group: str, groups: Sequence[Any] | None
) -> dict[tuple[str, str], tuple[float, float]]:
    rows = doc.get("results")
    if not isinstance(rows, list) or not rows:
        raise FormatError("benchmark JSON has no 'results' list; write it with ictus benchmark --json")
    by: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for r in rows:
        if groups is not None and r.get(group) not in groups:
            continue
        if r.get("mean") is None:
            continue
        by.setdefault((r["method"], r["metric"]), []).append((float(r["mean"]), float(r["std"] or 0.0)))
    return {
        key: (float(np.mean([m for m, _ in v])), float(np.mean([s for _, s in v]))) for key, v in by.items()
    }


def _best(values: dict[str, float], direction: int | None) -> set[str]:
    if not values or direction is None:  # reported, not judged: nothing is bold
        return set()
    score = {m: (abs(v - 1.0) if direction == 0 else v) for m, v in values.items()}
    low = min(score.values())
    return {m for m, s in score.items() if np.isclose(s, low, rtol=1e-9, atol=0)}


def markdown_table(
    doc: dict[str, Any],
    *,
    group: str = "model",
    groups: Sequence[Any] | None = None,
    spread: bool = True,
    display: dict[str, tuple[str, str, float, int, int | None]] | None = None,
) -> str:
    """One row per method, one column per metric: the mean over ``groups`` of the per-group means.

    With ``spread``, each cell also shows ``±`` the mean over groups of the per-group standard deviations (the
    typical spread over seeds or folds). The best value of each column is bold (closest to 1 for the ratio; none
    in the raw jerk columns, which are reported but not judged, see :data:`DISPLAY`).
    Units are converted for reading (mm, cm², ms; ``display`` overrides entries of :data:`DISPLAY`); the JSON
    stays in SI units.
    """
    show = {**DISPLAY, **(display or {})}
    cells = _table_cells(doc, group, groups)
    methods = list(dict.fromkeys(m for m, _ in cells))
    metrics = [m for m in show if any((meth, m) in cells for meth in methods)]
    header = "| method | " + " | ".join(f"{show[m][0]} [{show[m][1]}]" for m in metrics) + " |"
    lines = [header, "|---|" + "---:|" * len(metrics)]
    best = {
        m: _best({meth: cells[(meth, m)][0] for meth in methods if (meth, m) in cells}, show[m][4])
        for m in metrics
    }
    for meth in methods:
        out = []
        for m in metrics:
            if (meth, m) not in cells:
                out.append("–")
                continue
            mean, std = cells[(meth, m)]
            _, _, scale, dec, _ = show[m]
            text = f"{mean * scale:.{dec}f}" + (f" ± {std * scale:.{dec}f}" if spread else "")
            out.append(f"**{text}**" if meth in best[m] else text)
        lines.append(f"| {meth} | " + " | ".join(out) + " |")
    return "\n".join(lines)


def per_group_table(doc: dict[str, Any], metric: str, *, group: str = "model", truth: bool = False) -> str:
    """One row per method, one column per group (model or shape), for one metric (mean over seeds/folds).

    With ``truth``, a last row ``truth`` gives the true templates' own value (the JSON's ``reference`` rows).
    """
    rows = [r for r in doc.get("results", []) if r.get("metric") == metric and r.get("mean") is not None]
    groups = list(dict.fromkeys(r[group] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    value = {(r["method"], r[group]): float(r["mean"]) for r in rows}
    name, unit, scale, dec, direction = DISPLAY[metric]
    lines = [
        f"| {name} [{unit}] | " + " | ".join(f"{group} {g}" for g in groups) + " |",
        "|---|" + "---:|" * len(groups),
    ]
    best = {g: _best({m: value[(m, g)] for m in methods if (m, g) in value}, direction) for g in groups}
    for m in methods:
        cells = []
        for g in groups:
            if (m, g) not in value:
                cells.append("–")
                continue
            text = f"{value[(m, g)] * scale:.{dec}f}"
            cells.append(f"**{text}**" if m in best[g] else text)
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    if truth:
        ref = {r[group]: r["mean"] for r in doc.get("reference") or [] if r.get("metric") == metric}
        cells = ["–" if ref.get(g) is None else f"{float(ref[g]) * scale:.{dec}f}" for g in groups]
        lines.append("| *truth* | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def win_table(doc: dict[str, Any], method: str | None = None, *, group: str = "model") -> str:
    """Where ``method`` (default: the JSON's ``config.default_method``) is best or within one std of the best.

    One row per judged metric (fit time and the raw jerk, whose lowest value is a flattened trajectory, are left
    out: jerk is judged by its distance to the truth's, see :data:`DISPLAY`), one column per group. A cell is
    ``best``, ``≤1 sd`` (its mean is within its own standard deviation over seeds/folds of the best mean;
    closest-to-1 for the ratio), or the gap to the best as ``+x.y`` in the table's display unit with the best
    method's name.
    """
    method = method or doc.get("config", {}).get("default_method", "keypoint")
    rows = [r for r in doc.get("results", []) if r.get("mean") is not None]
    groups = list(dict.fromkeys(r[group] for r in rows))
    by = {(r["method"], r["metric"], r[group]): (float(r["mean"]), float(r["std"] or 0.0)) for r in rows}
    metrics = [
        m for m in DISPLAY if m != "fit_seconds" and DISPLAY[m][4] is not None and any(k[1] == m for k in by)
    ]
    lines = [
        f"| {method} vs best | " + " | ".join(f"{group} {g}" for g in groups) + " |",
        "|---|" + "---:|" * len(groups),
    ]
    for metric in metrics:
        name, unit, scale, dec, direction = DISPLAY[metric]
        cells = []
        for g in groups:
            vals = {m: v for (m, mt, gg), v in by.items() if mt == metric and gg == g}
            if method not in vals:
                cells.append("–")
                continue
            score = {m: (abs(v[0] - 1.0) if direction == 0 else v[0]) for m, v in vals.items()}
            best = min(score, key=score.get)
            mine, sd = score[method], vals[method][1]
            if np.isclose(mine, score[best], rtol=1e-9, atol=0):
                cells.append("best")
            elif mine - score[best] <= sd:
                cells.append("≤1 sd")
            else:
                cells.append(f"+{(mine - score[best]) * scale:.{dec}f} ({best})")
        lines.append(f"| {name} [{unit}] | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def render_summary(doc: dict[str, Any]) -> str:
    """The "How ictus compares" markdown: config line, the overall table and the per-model extrema table."""
    config = doc.get("config", {})
    machine = doc.get("machine", {})
    if config.get("kind") == "lasa_leave_one_out":
        shapes = [s for s in config.get("shapes", []) if s != "all"]
        head = (
            f"LASA handwriting, leave-one-out over {len(shapes)} shapes (learn from the other demonstrations, "
            "open splines, score the held-out one). Each cell: mean over shapes of the per-shape mean over folds, "
            "± the mean per-shape standard deviation over folds. Bold: best in the column."
        )
        body = markdown_table(doc, group="shape", groups=shapes, display=SLOW_DISPLAY)
        return f"{head}\n\n{body}\n"
    head = (
        f"Simulated takes with known templates: models {config.get('models')}, subjects {config.get('subjects')}, "
        f"{config.get('seeds')} seed(s) each, {config.get('n_bars')} bars; {machine.get('cpu_count')} CPUs "
        f"(`{machine.get('platform', '?')}`). Each cell: mean over models of the per-model mean, ± the mean "
        "per-model standard deviation over seeds. Bold: best in the column."
    )
    overall = markdown_table(doc, group="model")
    ref = doc.get("reference") or []
    if ref:
        parts = []
        for metric in ("jerk_ms", "jerk_peak"):
            values = [float(r["mean"]) for r in ref if r["metric"] == metric and r.get("mean") is not None]
            if values:
                name, unit, scale, dec, _ = DISPLAY[metric]
                parts.append(f"{name} {np.mean(values) * scale:.{dec}f} [{unit}]")
        overall += "\n\nThe true templates themselves (mean over models): " + ", ".join(parts) + "."
    realism = config.get("realism") or {}
    if realism:
        head += f" Simulator overrides: {realism}."
    ratio = per_group_table(doc, "extrema_amplitude_ratio", group="model")
    error = per_group_table(doc, "extrema_amplitude_error", group="model")
    shape = per_group_table(doc, "shape_rmse", group="model")
    wins = win_table(doc, group="model")
    raw = [per_group_table(doc, m, group="model", truth=bool(ref)) for m in ("jerk_ms", "jerk_peak")]
    default = config.get("default_method", "keypoint")
    return (
        f"{head}\n\n{overall}\n\n"
        f"Where the default (`{default}`) is best or within one standard deviation (over seeds) of the best, per "
        f"model; otherwise its gap to the best method:\n\n{wins}\n\n"
        f"Extrema amplitude ratio per model (1 = extrema kept exactly; below 1 = flattened):\n\n{ratio}\n\n"
        f"Extrema amplitude error per model (mean |ratio - 1|; over- and undershoots do not cancel):\n\n{error}\n\n"
        f"Shape RMSE per model:\n\n{shape}\n\n"
        "Raw jerk per model, beside the true template's own (reported, not judged: below the truth's jerk a "
        'lower value is a flatter trajectory, so jerk is judged by the two "vs truth" columns):\n\n'
        f"{raw[0]}\n\n{raw[1]}\n"
    )


def load_json(path: str | Path) -> dict[str, Any]:
    """Read a benchmark JSON document written by ``ictus benchmark --json``, checking its structure.

    Raises
    ------
    FormatError
        Not an object with a ``results`` list of rows (``method``, ``metric`` strings, numeric or null
        ``mean``/``std``), ``config``/``machine`` objects and a ``reference`` list.
    """
    doc = read_json(path)
    if not isinstance(doc, dict):
        raise FormatError(
            f"{path}: not a benchmark document (a JSON object written by ictus benchmark --json)"
        )
    for key, kind, default in (("config", dict, {}), ("machine", dict, {}), ("reference", list, [])):
        value = doc.get(key, default)
        if value is None:
            value = default
        if not isinstance(value, kind):
            raise FormatError(f"{path}: '{key}' must be a JSON {'object' if kind is dict else 'list'}")
        doc[key] = value
    results = doc.get("results")
    if not isinstance(results, list) or not results:
        raise FormatError(f"{path}: no 'results' list; write it with ictus benchmark --json")
    group = "shape" if doc["config"].get("kind") == "lasa_leave_one_out" else "model"
    for where, rows in (("results", results), ("reference", doc["reference"])):
        for i, row in enumerate(rows):
            ok = (
                isinstance(row, dict)
                and isinstance(row.get("metric"), str)
                and isinstance(row.get("method", "truth"), str)
                and isinstance(row.get(group), str | int)
                and not isinstance(row.get(group), bool)
                and all(_number_or_none(row.get(k)) for k in ("mean", "std"))
            )
            if not ok:
                raise FormatError(
                    f"{path}: {where}[{i}] must be an object with '{group}', 'method', 'metric' and numeric "
                    "'mean' and 'std'"
                )
    return doc


def _number_or_none(value: Any) -> bool:
    return value is None or (
        isinstance(value, int | float) and not isinstance(value, bool) and bool(np.isfinite(value))
    )
