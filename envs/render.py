"""A quarter car on its road, drawn into an RGB array with numpy alone (fast, no backend)."""

from __future__ import annotations

import numpy as np

HEIGHT, WIDTH = 240, 320
_SKY = np.array([235, 240, 245], dtype=np.uint8)
_ROAD = np.array([70, 70, 70], dtype=np.uint8)
_BODY = np.array([60, 90, 160], dtype=np.uint8)
_WHEEL = np.array([30, 30, 30], dtype=np.uint8)


def pressure_colour(p_rel: float) -> np.ndarray:
    """Blue (pressure below static) through grey to red (above), ``p_rel`` in [-1, 1]."""
    t = float(np.clip(p_rel, -1.0, 1.0))
    lo, mid, hi = np.array([40, 80, 220]), np.array([150, 150, 150]), np.array([220, 40, 40])
    c = mid + (hi - mid) * t if t >= 0 else mid + (mid - lo) * t
    return c.astype(np.uint8)


def _rect(img: np.ndarray, y0: float, y1: float, x0: float, x1: float, colour) -> None:
    h, w = img.shape[:2]
    r0, r1 = int(np.clip(min(y0, y1), 0, h)), int(np.clip(max(y0, y1), 0, h))
    c0, c1 = int(np.clip(x0, 0, w)), int(np.clip(x1, 0, w))
    img[r0:r1, c0:c1] = colour


def draw_quarter_car(
    road_ahead_m: np.ndarray, z_body_m: float, z_wheel_m: float, pressure_rel: float
) -> np.ndarray:
    """An HxWx3 uint8 image: road profile, wheel, strut (coloured by pressure), body.

    ``road_ahead_m`` are road elevations at evenly spaced points across the
    image (the tyre at a third of the width); heights are exaggerated five
    times so that centimetres show.
    """
    img = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    img[:] = _SKY
    px_per_m = 800.0  # 5x exaggeration of a 0.2 m scene in 240 px
    ground = HEIGHT - 50

    def row(z: float) -> float:
        return ground - z * px_per_m

    road = np.asarray(road_ahead_m, dtype=float)
    cols = np.linspace(0, WIDTH - 1, road.size)
    heights = np.interp(np.arange(WIDTH), cols, road)
    for c in range(WIDTH):
        r = int(np.clip(row(heights[c]), 0, HEIGHT))
        img[r:, c] = _ROAD
    x_c = WIDTH // 3
    r_w = row(z_wheel_m) - 22
    _rect(img, r_w - 20, r_w + 20, x_c - 20, x_c + 20, _WHEEL)
    r_b = row(z_body_m) - 120
    _rect(img, r_w - 20, r_b + 15, x_c - 5, x_c + 5, pressure_colour(pressure_rel))
    _rect(img, r_b - 30, r_b + 15, x_c - 70, x_c + 70, _BODY)
    return img
