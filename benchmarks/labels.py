"""Point labels that never overlap each other or another point: greedy placement.

:func:`place_labels` writes each label beside its point at the first of a ring of
candidate offsets (right, above, left, below, then the diagonals, at growing distances)
where its box, in display coordinates, meets no label already placed, no point and stays
inside the axes; a label with no free place is left out (the legend still names the
point) and reported. Boxes are measured with the figure's own renderer, so what is tested
(:func:`overlaps`) is what is drawn.
"""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.text import Text
from matplotlib.transforms import Bbox

#: Candidate directions (unit offsets), tried in this order at each distance.
_DIRECTIONS = ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1))
#: Distances from the point tried, in points (1/72 in).
_DISTANCES_PT = (5.0, 12.0, 22.0, 34.0)
#: Half the side of the box a point's marker occupies, pixels.
_POINT_HALF_PX = 5.0


def place_labels(ax: Axes, points: list[tuple[float, float, str, str]],
                 fontsize: float = 8) -> tuple[list[Text], list[str]]:  # fmt: skip
    """Label ``points`` (``(x, y, text, colour)`` in data coordinates) without collisions.

    Returns the labels placed and the texts left out for want of room.
    """
    fig = ax.figure
    fig.canvas.draw()  # the layout settles, so that the transforms are final
    renderer = fig.canvas.get_renderer()
    to_px = ax.transData.transform
    frame = ax.get_window_extent(renderer)
    px_per_pt = fig.dpi / 72.0
    centres = [to_px((x, y)) for x, y, _, _ in points]
    obstacles = [Bbox.from_bounds(cx - _POINT_HALF_PX, cy - _POINT_HALF_PX,
                                  2 * _POINT_HALF_PX, 2 * _POINT_HALF_PX)
                 for cx, cy in centres]  # fmt: skip
    placed: list[Text] = []
    left_out: list[str] = []
    for (_, _, text, colour), (cx, cy) in zip(points, centres, strict=True):
        probe = ax.text(0, 0, text, fontsize=fontsize)
        w, h = (lambda b: (b.width, b.height))(probe.get_window_extent(renderer))
        probe.remove()
        spot = None
        for dist in _DISTANCES_PT:
            for dx, dy in _DIRECTIONS:
                ox, oy = dx * dist * px_per_pt, dy * dist * px_per_pt
                x0 = cx + ox - (w if dx < 0 else (w / 2 if dx == 0 else 0))
                y0 = cy + oy - (h if dy < 0 else (h / 2 if dy == 0 else 0))
                box = Bbox.from_bounds(x0, y0, w, h)
                inside = (frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0
                          and box.y1 <= frame.y1)  # fmt: skip
                if inside and not any(box.overlaps(o) for o in obstacles):
                    spot = box
                    break
            if spot is not None:
                break
        if spot is None:
            left_out.append(text)
            continue
        xd, yd = ax.transData.inverted().transform((spot.x0, spot.y0))
        label = ax.text(xd, yd, text, fontsize=fontsize, color=colour, ha="left", va="bottom")
        placed.append(label)
        obstacles.append(spot)
    return placed, left_out


def overlaps(texts: list[Text]) -> list[tuple[str, str]]:
    """The pairs of ``texts`` whose drawn boxes overlap (for a test of a figure)."""
    if not texts:
        return []
    renderer = texts[0].figure.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in texts]
    return [(a, b) for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1 :]
            if ba.overlaps(bb)]  # fmt: skip
