"""Particle storage generated from the field registry."""
import numpy as np
import pytest

from psph.config import load
from psph.fields import CORE, FIELDS
from psph.particles import Particles
from psph.physics import Physics


PAPER = 'sph.scheme="paper"'


@pytest.mark.parametrize("overrides, extra, absent", [
    ([], {"s", "rhop", "drho", "drhod", "dsd"}, {"ed"}),
    ([PAPER], {"s", "rhop", "drho"}, {"ed", "drhod", "dsd"}),
    ([PAPER, "material.model=\"drucker_prager\""], {"s", "rhop", "drho"}, {"ed"}),
    ([PAPER, "material.model=\"drucker_prager\"", "material.psi_deg=10"],
     {"s", "rhop", "drho", "ed"}, set()),
    (["material.model=\"drucker_prager\"", "material.psi_deg=10"],
     {"s", "rhop", "drho", "ed", "drhod", "dsd"}, set()),
    ([PAPER, "sph.density=\"summation\""], {"s"}, {"ed", "rhop", "drho"}),
])
def test_a_run_holds_the_fields_its_components_need(overrides, extra, absent):
    cfg = load(None, ["sph.d=2.5e-3", *overrides])
    p = Particles(Physics(cfg).fields(), 10)
    assert set(p.fields) == set(CORE) | extra
    for name in absent:
        assert getattr(p, name) is None and not p.has(name)
    # the packed layouts hold exactly the held fields that migrate / travel each step
    assert {n for n, _, _ in p.state_layout} == {n for n in p.fields if FIELDS[n].migrate}
    assert {n for n, _, _ in p.ghost_layout} == \
        {n for n in p.fields if FIELDS[n].halo == "step"}
    assert p.ghost_width == sum(FIELDS[n].width for n, _, _ in p.ghost_layout)


def test_pack_and_unpack_round_trip_and_growth():
    p = Particles(("s", "ed"), 4)
    rng = np.random.default_rng(0)
    n = 40                                    # more than the capacity: the arrays grow
    vals = {name: rng.normal(size=(n, FIELDS[name].ncomp) if FIELDS[name].ncomp else n)
            for name, _, _ in p.state_layout}
    p.set_owned(np.arange(n), np.zeros(n, np.int8), vals)
    assert p.capacity >= n
    np.testing.assert_array_equal(p.minv[:n], np.tile([1.0, 1.0, 0.0], (n, 1)))
    packed = p.pack_state(np.arange(n)[::-1])
    q = Particles(("s", "ed"), 4)
    q.set_owned_packed(np.arange(n)[::-1], np.zeros(n, np.int8), packed)
    for name in vals:
        np.testing.assert_array_equal(getattr(q, name)[:n], vals[name][::-1])


def test_fields_not_given_start_from_their_rule():
    p = Particles(("rhop",), 4)
    x = np.array([[1.0, 2.0], [3.0, 4.0]])
    p.set_owned(np.arange(2), np.zeros(2, np.int8), {"x": x, "rho": np.array([5.0, 6.0])})
    np.testing.assert_array_equal(p.xref[:2], x)          # xref starts at x
    np.testing.assert_array_equal(p.rhop[:2], [5.0, 6.0])  # the older level at the current
    np.testing.assert_array_equal(p.v[:2], 0.0)
