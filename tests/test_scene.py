"""Scene construction: counts, spacing, mass calibration, geostatic initial density."""
import numpy as np
import pytest

from psph import scene


@pytest.mark.parametrize("lattice", ["hex", "square"])
def test_column_and_walls(small_cfg, lattice):
    cfg = small_cfg(f"scene.lattice=\"{lattice}\"", "scene.walls=[\"left\", \"right\", \"floor\"]")
    sc = scene.build(cfg)
    x = sc.values["x"]
    g = sc.kind == scene.GRANULAR
    d = cfg.sph.d
    assert np.all(x[g, 0] > 0) and np.all(x[g, 0] < cfg.scene.length)
    assert np.all(x[g, 1] > 0) and np.all(x[g, 1] < cfg.scene.height)
    assert np.all((x[~g, 1] < 0) | (x[~g, 0] < 0) | (x[~g, 0] > cfg.scene.length))
    dist = np.hypot(*(x[:, None] - x[None, :]).transpose(2, 0, 1)) + np.eye(len(x)) * 1e9
    assert dist.min() >= 0.999 * d / 2 * (1 if lattice == "hex" else 2)
    assert len(np.unique(sc.ids)) == len(sc.ids)
    assert sc.n_granular == g.sum()


def test_geostatic_density(small_cfg):
    cfg = small_cfg()
    sc = scene.build(cfg)
    x, rho = sc.values["x"], sc.values["rho"]
    g = sc.kind == scene.GRANULAR
    b = cfg.rho0 * cfg.sph.cs ** 2
    p = b * (rho / cfg.rho0 - 1)
    np.testing.assert_allclose(p[g], cfg.rho0 * cfg.scene.g * (cfg.scene.height - x[g, 1]),
                               rtol=1e-9)
    far = x[:, 0] > 2 * cfg.scene.length
    assert np.all(p[far] == 0)


def test_k0_initial_stress(small_cfg):
    # sigma_yy = -q, sigma_xx = -k0 q: P = q (1 + k0)/2 from the density, s_xx = -s_yy = q (1 - k0)/2
    k0 = 0.6
    cfg = small_cfg("material.model=\"drucker_prager\"", f"material.k0={k0}")
    sc = scene.build(cfg)
    g = sc.kind == scene.GRANULAR
    x, rho, s = sc.values["x"][g], sc.values["rho"][g], sc.values["s"][g]
    q = cfg.rho0 * cfg.scene.g * (cfg.scene.height - x[:, 1])
    p = cfg.rho0 * cfg.sph.cs ** 2 * (rho / cfg.rho0 - 1)
    np.testing.assert_allclose(p, 0.5 * (1 + k0) * q, rtol=1e-9)
    np.testing.assert_allclose(-p + s[:, 0], -k0 * q, rtol=1e-9, atol=1e-9)   # sigma_xx
    np.testing.assert_allclose(-p + s[:, 1], -q, rtol=1e-9, atol=1e-9)        # sigma_yy
    assert np.all(s[:, 2] == 0.0)


def test_full_stress_mass_is_rho0_per_unit_area_and_its_column_starts_at_its_own_top(small_cfg):
    """D32: the full-stress scheme's particles carry rho0 times their lattice site's area,
    whatever d or h; its geostatic start is the weight of the rows above, to the lattice's
    top (ny rows), not to H0."""
    for lattice in ("hex", "square"):
        cfg = small_cfg("sph.scheme=\"full_stress\"", f"scene.lattice=\"{lattice}\"")
        sc = scene.build(cfg)
        area = cfg.sph.d ** 2 * (1.0 if lattice == "square" else np.sqrt(3.0) / 2.0)
        assert sc.mass == pytest.approx(cfg.rho0 * area, rel=1e-12)
        g = sc.kind == scene.GRANULAR
        x, rho = sc.values["x"][g], sc.values["rho"][g]
        row = area / cfg.sph.d
        top = scene.column_top(cfg)
        assert top == pytest.approx(x[:, 1].max() + 0.5 * row, rel=1e-12)
        assert abs(top - cfg.scene.height) <= 0.5 * row
        p = cfg.rho0 * cfg.sph.cs ** 2 * (rho / cfg.rho0 - 1)
        np.testing.assert_allclose(p, cfg.rho0 * cfg.scene.g * (top - x[:, 1]), rtol=1e-9)
    paper = small_cfg()
    assert scene.column_top(paper) == paper.scene.height
    assert scene.build(paper).mass > 1.1 * paper.rho0 * paper.sph.d ** 2 * np.sqrt(3.0) / 2.0
