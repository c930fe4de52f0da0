"""Verlet lists against brute force; rows sorted by id."""
import numpy as np

from psph.neighbours import NeighbourList


def test_lists_match_brute_force_and_are_sorted():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 10, (400, 2))
    ids = rng.permutation(400).astype(np.int64) * 7
    nl = NeighbourList(0.9)
    nl.build(x, ids)
    d = np.hypot(*(x[:, None, :] - x[None, :, :]).transpose(2, 0, 1))
    for i in range(len(x)):
        row = nl.row(i)
        want = set(np.flatnonzero((d[i] < 0.9) & (np.arange(len(x)) != i)))
        assert set(row) == want
        assert np.all(np.diff(ids[row]) > 0)
    # rebuilding with fewer particles reuses the buffers
    nl.build(x[:50], ids[:50])
    assert nl.offsets[50] == sum(len(nl.row(i)) for i in range(50))
