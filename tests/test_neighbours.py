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


def test_rows_put_the_strips_interior_first():
    # the first 300 particles owned, the rest ghosts: the interior rows read no ghost, the
    # others (owned next to a ghost, and every ghost row) follow, each row once
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 10, (400, 2))
    x[300:, 0] += 10.0 - 0.5     # the ghosts, overlapping the owned strip's edge by 0.5
    nl = NeighbourList(0.9)
    nl.build(x, np.arange(400, dtype=np.int64), n_owned=300)
    rows = nl.rows[:400]
    assert sorted(rows) == list(range(400))
    inner, outer = rows[: nl.n_inner], rows[nl.n_inner:]
    assert all(i < 300 and np.all(nl.row(i) < 300) for i in inner)
    assert all(i >= 300 or np.any(nl.row(i) >= 300) for i in outer)
    assert 0 < nl.n_inner < 300            # both kinds of owned row exist here
    assert np.all(np.diff(inner) > 0)      # each group keeps memory order
    # without ghosts every row is interior, in order
    nl.build(x[:300], np.arange(300, dtype=np.int64))
    assert nl.n_inner == 300 and np.array_equal(nl.rows[:300], np.arange(300))


def test_boundary_rows_hold_their_granular_neighbours_alone_when_given_the_kinds():
    # the kinds given: a granular row keeps every neighbour, a boundary row only the granular
    # ones (still sorted by id); the granular rows are the rows without the kinds
    rng = np.random.default_rng(5)
    x = rng.uniform(0, 10, (400, 2))
    ids = rng.permutation(400).astype(np.int64)
    kind = (x[:, 1] < 3.0).astype(np.int8)
    full, grains = NeighbourList(0.9), NeighbourList(0.9)
    full.build(x, ids)
    grains.build(x, ids, kind=kind)
    for i in range(len(x)):
        row = grains.row(i)
        if kind[i] == 0:
            assert np.array_equal(row, full.row(i))
        else:
            assert np.array_equal(row, full.row(i)[kind[full.row(i)] == 0])
        assert np.all(np.diff(ids[row]) > 0)
    assert grains.offsets[400] < full.offsets[400]
