"""The wall faces behind the boundary particles (D19)."""
import numpy as np
import pytest

from psph.domain import faces_of


def test_wall_faces_follow_the_scene(small_cfg):
    # a free column's floor reaches as far to the left of the column as to its right
    cfg = small_cfg("scene.walls=[\"floor\"]")
    lo, hi, left, right, top = faces_of(cfg)
    assert hi == pytest.approx(cfg.floor_length)
    assert lo == pytest.approx(cfg.scene.length - cfg.floor_length, abs=cfg.sph.d)
    assert left == -np.inf and right == np.inf
    cfg = small_cfg()
    lo, hi, left, right, top = faces_of(cfg)
    assert lo == pytest.approx(-cfg.scene.wall_layers * cfg.sph.d) and left == 0.0
    assert right == np.inf and top >= 1.2 * cfg.scene.height
