"""A small raster canvas for pictures of plants: Pillow shapes in output pixel coordinates.

:class:`Canvas` draws lines, rods, dashes, polygons, rectangles, circles, arrows and text on an
RGB image rendered at twice its size and reduced (smooth edges without anti-aliasing);
:class:`View` maps world metres (x to the right, y up) to output pixels. The colours are the
palette every plant's picture shares.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

Colour = tuple[int, int, int]
Point = tuple[float, float]

_SUPERSAMPLE = 2  # shapes are drawn at twice the size and reduced: smooth edges without AA
_MAX_PX = 1e5  # coordinates are clipped to this many pixels (states far outside the view)

BACKGROUND: Colour = (255, 255, 255)
TEXT: Colour = (25, 25, 25)
MUTED: Colour = (120, 120, 120)
TRACK: Colour = (95, 95, 95)
CART: Colour = (66, 96, 160)
POLE: Colour = (204, 140, 64)
POLE2: Colour = (168, 84, 52)
JOINT: Colour = (40, 40, 40)
WHEEL: Colour = (55, 55, 55)
GOAL: Colour = (150, 215, 150)
GOAL_LINE: Colour = (40, 150, 60)
LIMIT: Colour = (205, 55, 55)
LIMIT_FAINT: Colour = (235, 160, 160)
INPUT: Colour = (215, 40, 40)
GROUND: Colour = (214, 196, 156)
GROUND_LINE: Colour = (120, 98, 60)
ROTOR: Colour = (150, 170, 205)


@lru_cache(maxsize=8)
def _font(size_px: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    return ImageFont.load_default(size=size_px)


class Canvas:
    """An image drawn in output pixel coordinates (floats), rendered at twice the size."""

    def __init__(self, size: tuple[int, int]) -> None:
        self.width, self.height = size
        self.font_px = max(10, round(self.height / 27))
        self.line_px = self.font_px + 3
        self.text_band = 6 + 2 * self.line_px + 4  # room for the time and input lines
        self.image = Image.new(
            "RGB", (self.width * _SUPERSAMPLE, self.height * _SUPERSAMPLE), BACKGROUND
        )
        self._draw = ImageDraw.Draw(self.image)
        self._texts: list[tuple[float, float, str, Colour, str]] = []

    @staticmethod
    def _xy(points: Sequence[Point]) -> list[tuple[float, float]]:
        return [
            (
                float(np.clip(x, -_MAX_PX, _MAX_PX)) * _SUPERSAMPLE,
                float(np.clip(y, -_MAX_PX, _MAX_PX)) * _SUPERSAMPLE,
            )
            for x, y in points
        ]

    @staticmethod
    def _w(width: float) -> int:
        return max(1, round(width * _SUPERSAMPLE))

    def line(self, points: Sequence[Point], fill: Colour, width: float = 1.0) -> None:
        self._draw.line(self._xy(points), fill=fill, width=self._w(width), joint="curve")

    def rod(self, p0: Point, p1: Point, fill: Colour, width: float) -> None:
        """A thick line with round ends."""
        self.line([p0, p1], fill, width)
        for p in (p0, p1):
            self.circle(p, width / 2.0, fill)

    def dashed(
        self, p0: Point, p1: Point, fill: Colour, width: float = 1.0, dash: float = 6.0
    ) -> None:
        length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
        if not np.isfinite(length) or length == 0:
            return
        length = min(length, 4 * _MAX_PX)
        n = max(1, int(length // (2 * dash)))
        for k in range(n + 1):
            a, b = 2 * k * dash / length, min(1.0, (2 * k + 1) * dash / length)
            if a >= 1.0:
                break
            self.line([_lerp(p0, p1, a), _lerp(p0, p1, b)], fill, width)

    def polygon(
        self, points: Sequence[Point], fill: Colour | None, outline: Colour | None = None
    ) -> None:
        self._draw.polygon(self._xy(points), fill=fill, outline=outline, width=self._w(1.0))

    def rectangle(
        self,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        fill: Colour | None,
        outline: Colour | None = None,
        width: float = 1.0,
    ) -> None:
        (a, b), (c, d) = self._xy([(x0, y0), (x1, y1)])
        box = (min(a, c), min(b, d), max(a, c), max(b, d))
        self._draw.rectangle(box, fill=fill, outline=outline, width=self._w(width))

    def circle(
        self, centre: Point, radius: float, fill: Colour | None, outline: Colour | None = None
    ) -> None:
        self.ellipse(centre, radius, radius, fill, outline)

    def ellipse(
        self,
        centre: Point,
        rx: float,
        ry: float,
        fill: Colour | None,
        outline: Colour | None = None,
    ) -> None:
        ((x, y),) = self._xy([centre])
        rx, ry = max(rx, 0.5) * _SUPERSAMPLE, max(ry, 0.5) * _SUPERSAMPLE
        self._draw.ellipse(
            (x - rx, y - ry, x + rx, y + ry), fill=fill, outline=outline, width=self._w(1.0)
        )

    def arrow(
        self, points: Sequence[Point], fill: Colour, width: float = 3.0, head: float = 9.0
    ) -> None:
        """A polyline with an arrowhead at its last point."""
        (x0, y0), (x1, y1) = points[-2], points[-1]
        length = math.hypot(x1 - x0, y1 - y0)
        if length == 0:
            return
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        base = (x1 - head * ux, y1 - head * uy)
        self.line([*points[:-1], base], fill, width)
        half = 0.55 * head
        left = (base[0] - half * uy, base[1] + half * ux)
        right = (base[0] + half * uy, base[1] - half * ux)
        self.polygon([(x1, y1), left, right], fill)

    def text(self, x: float, y: float, s: str, fill: Colour = TEXT, anchor: str = "la") -> None:
        """Text at output pixel (x, y), drawn after the reduction (crisp)."""
        self._texts.append((x, y, s, fill, anchor))

    def finish(self) -> np.ndarray:
        image = self.image.reduce(_SUPERSAMPLE)
        draw = ImageDraw.Draw(image)
        font = _font(self.font_px)
        for x, y, s, fill, anchor in self._texts:
            draw.text((x, y), s, fill=fill, font=font, anchor=anchor)
        return np.asarray(image, dtype=np.uint8).copy()


def _lerp(p0: Point, p1: Point, a: float) -> Point:
    return (p0[0] + a * (p1[0] - p0[0]), p0[1] + a * (p1[1] - p0[1]))


class View:
    """World metres to output pixels: ``x`` to the right, ``y`` up, one scale for both."""

    def __init__(self, scale_px_m: float, origin_px: Point) -> None:
        self.scale = scale_px_m
        self.ox, self.oy = origin_px

    def __call__(self, x: float, y: float) -> Point:
        return (self.ox + self.scale * x, self.oy - self.scale * y)
