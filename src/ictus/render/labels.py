"""Point labels that do not overlap: each label goes to the free side of its point (paper Figs. 9–10)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Candidate offsets of a label from its point, in typographic points (right, up, left, down, diagonals).
_OFFSETS = np.array(
    [
        (5, 3),
        (5, -10),
        (-5, 3),
        (-5, -10),
        (0, 7),
        (0, -15),
        (8, -4),
        (-8, -4),
        (12, 10),
        (-12, 10),
        (12, -18),
        (-12, -18),
    ],
    dtype=float,
)


def place_labels(
    ax,
    anchors: np.ndarray,
    texts: Sequence[str],
    *,
    obstacles: np.ndarray | None = None,
    taken: list[np.ndarray] | None = None,
    **text_kw,
) -> list[np.ndarray]:
    """Annotate ``anchors`` (n, 2) in data units with ``texts``, each on the side farthest from everything else.

    ``obstacles`` (m, 2) are other points to keep clear of (the drawn path); ``taken`` collects the label centres
    placed so far (pass the same list to several calls, e.g. key points then beats). Returns ``taken``.
    """
    anchors = np.asarray(anchors, dtype=float).reshape(-1, 2)
    taken = [] if taken is None else taken
    pts = (
        anchors
        if obstacles is None
        else np.vstack([anchors, np.asarray(obstacles, dtype=float).reshape(-1, 2)])
    )
    low, span = pts.min(axis=0), np.maximum(np.ptp(pts, axis=0), 1e-9)
    fig = ax.figure
    box = ax.get_position()
    size_pt = np.array([box.width * fig.get_figwidth(), box.height * fig.get_figheight()]) * 72.0
    scale = 1.0 / np.maximum(
        size_pt, 1.0
    )  # data span per typographic point, roughly (the limits pad a little)
    norm_pts = (pts - low) / span
    size = float(text_kw.setdefault("fontsize", 7))
    for anchor, text in zip(anchors, texts, strict=True):
        home = (anchor - low) / span
        extent = np.array([0.6 * size * len(text), size]) * scale  # the label's box, width and height
        best, best_score, best_box = _OFFSETS[0], -np.inf, None
        for off in _OFFSETS:
            x0 = (
                home[0]
                + off[0] * scale[0]
                - (extent[0] if off[0] < 0 else extent[0] / 2 if off[0] == 0 else 0)
            )
            y0 = home[1] + off[1] * scale[1]
            cand = np.array([x0, y0, x0 + extent[0], y0 + extent[1]])
            overlap = sum(_overlap(cand, other) for other in taken)
            inside = (
                (norm_pts[:, 0] > cand[0])
                & (norm_pts[:, 0] < cand[2])
                & (norm_pts[:, 1] > cand[1])
                & (norm_pts[:, 1] < cand[3])
            )
            score = -1e4 * overlap - float(inside.sum())
            if score > best_score:
                best, best_score, best_box = off, score, cand
        taken.append(best_box)
        ha = "left" if best[0] > 0 else "right" if best[0] < 0 else "center"
        ax.annotate(
            text, anchor, textcoords="offset points", xytext=tuple(best), ha=ha, va="bottom", **text_kw
        )
    return taken


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Area shared by two boxes (x0, y0, x1, y1)."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0.0) * max(h, 0.0)
