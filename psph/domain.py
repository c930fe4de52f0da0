"""The domain's geometry that follows from the configuration alone: where the floor's and the
side walls' boundary particles stand (pure functions of the scene keys).

The scene (:mod:`psph.scene`), which lays the particles, and the wall faces
(:mod:`psph.physics.wall_faces`), which keep the grains inside them, both read it here, so
neither imports the other.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .config import Config


def floor_columns(cfg: Config) -> tuple[int, int]:
    """The floor's boundary particles sit at x = (i + 1/2) d for i0 <= i < i1.

    The floor runs from x = 0 to the floor length (under a left wall it starts under the
    wall, -wall_layers d; it runs on under a right wall).  Without a left wall it reaches as
    far to the left of the column as to its right, so that a free column spreads both ways
    on a floor symmetric about the column's middle.
    """
    sc, d, nl = cfg.scene, cfg.sph.d, cfg.scene.wall_layers
    walls = set(sc.walls)
    fl = cfg.floor_length
    if "right" in walls:
        fl = max(fl, sc.length)
    nfx = round(fl / d)
    i0 = -nl if "left" in walls else -(nfx - max(1, round(sc.length / d)))
    return i0, nfx + (nl if "right" in walls else 0)


def side_wall_rows(height: float, d: float) -> int:
    """Rows of boundary particles in a side wall: the walls stand 1.2 H0 high."""
    return round(1.2 * height / d) + 1
