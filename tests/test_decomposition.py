"""Pure functions of the strip decomposition (serial)."""
import numpy as np

from psph.decomposition import balanced_edges, halo_masks, strip_owner


def test_strip_owner_edges_belong_to_the_right():
    edges = np.array([0.0, 1.0, 2.0])
    x = np.array([-5.0, 0.0, 0.5, 1.0, 1.999, 2.0, 99.0])
    np.testing.assert_array_equal(strip_owner(x, edges), [0, 1, 1, 2, 2, 3, 3])


def test_balanced_edges_equalise_work_and_respect_min_width():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(0, 1, 9000), rng.uniform(1, 10, 1000)])
    w = np.ones_like(x)
    e = balanced_edges(x, w, 4, 0.01)
    counts = np.bincount(strip_owner(x, e), minlength=4)
    assert counts.max() - counts.min() <= 2
    e = balanced_edges(x, w, 4, 2.0)   # wide halo: interior strips at least 2 wide
    assert np.all(np.diff(e) >= 2.0 - 1e-12)
    assert len(balanced_edges(x, w, 1, 1.0)) == 0
    # all particles in one point: edges still valid (empty ranks allowed)
    e = balanced_edges(np.zeros(10), np.ones(10), 3, 0.5)
    assert np.all(np.diff(e) >= 0.5)


def test_halo_masks():
    x = np.array([0.0, 0.4, 0.5, 1.5, 1.6, 2.0])
    ml, mr = halo_masks(x, 0.0, 2.0, 0.5)
    np.testing.assert_array_equal(ml, [1, 1, 0, 0, 0, 0])
    np.testing.assert_array_equal(mr, [0, 0, 0, 1, 1, 1])
