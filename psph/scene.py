"""Scene construction: the granular column on a lattice and walls of boundary particles.

Geometry (docs/model.md, "Scene"): the column occupies [0, L0] x [0, H0]; the floor's top
is y = 0 and runs from x = 0 to the floor length (without a left wall, as far to the left of
the column as to its right: :func:`psph.domain.floor_columns`); a left wall's face is x = 0, a right wall's
(a gate that stays) x = L0.  Boundary particles sit on the same lattice spacing d outside the
walls, ``wall_layers`` deep.  The particle mass is calibrated so that summation density on
the interior of the initial lattice equals rho0 exactly (departure D2 in docs/model.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import geometry
from .domain import floor_columns, side_wall_rows
from .kernels import GradientKernel, kernel_constants, w_of
from .physics import model_class
from .physics.kernel import kernel_form

if TYPE_CHECKING:
    from .config import Config

GRANULAR, BOUNDARY = 0, 1


@dataclass
class Scene:
    """A built scene: global particle arrays and the constants they imply.

    Attributes
    ----------
    ids, kind : ndarray
        Global ids (0..N-1, granular first) and kinds.
    values : dict
        Initial fields by name (``x``, ``m``, ``rho``, ``s``, and ``v`` for a column given
        an initial velocity; the others start from the registry's rules, :meth:`psph.particles.Particles.set_owned`).
    mass : float
        Particle mass per unit thickness, kg/m.
    """

    ids: np.ndarray
    kind: np.ndarray
    values: dict
    mass: float

    @property
    def n_granular(self) -> int:
        """Number of granular particles."""
        return int(np.count_nonzero(self.kind == GRANULAR))


def lattice_points(nx: int, ny: int, d: float, lattice: str,
                   periodic: bool = False) -> np.ndarray:
    """Points of an ``nx`` by ``ny`` lattice of spacing ``d`` filling [0, nx d] x [0, ..].

    Square: cell centres ((i + 1/2) d, (j + 1/2) d).  Hexagonal: rows d sqrt(3)/2 apart,
    odd rows shifted by d/2; they hold nx - 1 particles, or nx in a ``periodic`` x of period
    nx d (the last one wrapped to x = 0).
    """
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    if lattice == "square":
        px, py = (i + 0.5) * d, (j + 0.5) * d
    else:
        dy = d * math.sqrt(3.0) / 2.0
        px = (i + 0.5 + 0.5 * (j % 2)) * d
        py = (j + 0.5) * dy
        if periodic:
            px = np.mod(px, nx * d)
            return np.column_stack([px.ravel(), py.ravel()]).astype(np.float64)
        keep = ~((j % 2 == 1) & (i == nx - 1))  # odd rows hold nx - 1 particles
        return np.column_stack([px[keep], py[keep]]).astype(np.float64)
    return np.column_stack([px.ravel(), py.ravel()]).astype(np.float64)


def lattice_kernel_sum(h: float, d: float, cf: float, lattice: str,
                       form: int = GradientKernel.INTERPOLATION) -> float:
    """Sum of the interpolation kernel of ``form`` (W_f of (13), or Wendland's) over an
    infinite lattice around one site, self included (1/m^2)."""
    k = int(math.ceil(h / d)) + 2
    pts = lattice_points(2 * k + 1, 2 * k + 1, d, lattice)
    mid = pts[np.argmin(np.hypot(*(pts - pts.mean(axis=0)).T))]
    r = np.hypot(*(pts - mid).T)
    return float(sum(w_of(float(ri), h, cf, form) for ri in r))


def cell_area(d: float, lattice: str) -> float:
    """Area of one lattice site: d^2 (square), d^2 sqrt(3)/2 (hexagonal), m^2."""
    return d * d * (1.0 if lattice == "square" else math.sqrt(3.0) / 2.0)


def particle_mass(cfg: Config) -> float:
    """Mass per unit thickness of every particle, kg/m: rho0 over the lattice sum of the
    interpolation kernel for the paper's scheme (summation density is rho0 on the lattice,
    D3); rho0 times the lattice site's area for the full-stress scheme, whose mass per unit
    area is rho0 whatever d (D32)."""
    d, lattice = cfg.sph.d, cfg.scene.lattice
    if cfg.sph.scheme == "full_stress":
        return cfg.rho0 * cell_area(d, lattice)
    cf, _ = kernel_constants(cfg.h, cfg.sph.kernel)
    return cfg.rho0 / lattice_kernel_sum(cfg.h, d, cf, lattice, kernel_form(cfg))


def initial_k0(cfg: Config) -> float:
    """k0 of the initial stress: ``material.k0`` for a stress model that holds a static
    shear stress, else 1 (an isotropic start; a stationary deviator holds no static shear)."""
    return cfg.material.k0 if holds_shear(cfg) else 1.0


def holds_shear(cfg: Config) -> bool:
    """Whether the chosen stress model can hold a static shear stress."""
    return model_class(cfg).holds_shear


def overburden(cfg: Config, pos: np.ndarray) -> np.ndarray:
    """Geostatic stress normal to the floor q = -sigma_yy = rho0 g cos(theta) (H0 - y), Pa.

    Inside the column's footprint (walls included; all of a periodic floor), 0 elsewhere and
    above the column.
    """
    sc = cfg.scene
    d = cfg.sph.d
    if not sc.column:
        return np.zeros(len(pos))
    inside = (pos[:, 0] > -sc.wall_layers * d - 1e-12) & \
             (pos[:, 0] < sc.length + sc.wall_layers * d + 1e-12)
    # on a slope the column's weight loads the floor with its normal component g cos(theta)
    return np.where(inside, cfg.rho0 * -cfg.gravity[1] * np.clip(column_top(cfg) - pos[:, 1],
                                                                 0.0, None), 0.0)


def column_top(cfg: Config) -> float:
    """Top of the column's material, m: H0 for the paper's scheme; for the full-stress scheme
    the top of its lattice's rows, ny times the row spacing (within half a row of H0), so that
    the initial stress is the weight of the particles above (D32)."""
    sc = cfg.scene
    if cfg.sph.scheme != "full_stress":
        return sc.height
    row = cell_area(cfg.sph.d, sc.lattice) / cfg.sph.d
    return max(1, round(sc.height / row)) * row


def initial_density(cfg: Config, pos: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """Initial density giving the column's geostatic pressure through (5).

    sigma_yy = -q, sigma_xx = -k0 q (q of :func:`overburden`, k0 of :func:`initial_k0`), so
    the in-plane pressure is P0 = q (1 + k0)/2 and rho = rho0 (1 + P0/B).  Used by the
    continuity equation; summation density ignores it.  ``q`` replaces the overburden of
    :func:`overburden` where given (a body's, :func:`body_overburden`).
    """
    b = cfg.rho0 * cfg.sph.cs ** 2
    p0 = 0.5 * (1.0 + initial_k0(cfg)) * (overburden(cfg, pos) if q is None else q)
    return cfg.rho0 * (1.0 + p0 / b)


def initial_deviator(cfg: Config, pos: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """Initial deviator (xx, yy, xy) of the geostatic stress sigma_xx = k0 sigma_yy.

    s_xx = -s_yy = q (1 - k0)/2, s_xy = 0; zero for the isotropic k0 = 1.  A periodic layer
    on a slope (an infinite slope) starts in equilibrium with the shear stress that holds it,
    s_xy = rho0 g sin(theta) (H0 - y), where the model holds a static shear stress.
    """
    out = np.zeros((len(pos), 3))
    q = overburden(cfg, pos) if q is None else q
    half = 0.5 * (1.0 - initial_k0(cfg)) * q
    out[:, 0] = half
    out[:, 1] = -half
    if cfg.scene.periodic_x and holds_shear(cfg):
        # d sigma_xy/dy + rho0 g_x = 0 with sigma_xy = 0 at the top: q g_x / (g cos theta)
        out[:, 2] = q * cfg.gravity[0] / -cfg.gravity[1]
    return out


def column_points(cfg: Config) -> np.ndarray:
    """The granular column's particles on its lattice, shape (n, 2)."""
    sc, d = cfg.scene, cfg.sph.d
    nx = max(1, round(sc.length / d))
    ny = max(1, round(sc.height / (cell_area(d, sc.lattice) / d)))
    return lattice_points(nx, ny, d, sc.lattice, sc.periodic_x)


def wall_points(cfg: Config) -> np.ndarray:
    """The shorthand walls' boundary particles (floor, then left, then right), shape (n, 2)."""
    sc, d = cfg.scene, cfg.sph.d
    nl = sc.wall_layers
    walls = set(sc.walls)
    bnd = [np.zeros((0, 2))]
    if "floor" in walls:
        i0, i1 = floor_columns(cfg)
        fi, fk = np.meshgrid(np.arange(i0, i1), np.arange(nl), indexing="xy")
        bnd.append(np.column_stack([(fi.ravel() + 0.5) * d, -(fk.ravel() + 0.5) * d]))
    nwy = side_wall_rows(sc.height, d)
    wj, wk = np.meshgrid(np.arange(nwy), np.arange(nl), indexing="xy")
    if "left" in walls:
        bnd.append(np.column_stack([-(wk.ravel() + 0.5) * d, (wj.ravel() + 0.5) * d]))
    if "right" in walls:
        bnd.append(np.column_stack([sc.length + (wk.ravel() + 0.5) * d,
                                    (wj.ravel() + 0.5) * d]))
    return np.concatenate(bnd)


def named_points(cfg: Config, walls: np.ndarray) -> list[np.ndarray]:
    """Each named boundary's particles (:func:`psph.geometry.points`), in order, less those
    closer than d/2 to a shorthand wall's (``walls``) or an earlier boundary's."""
    d, nl = cfg.sph.d, cfg.scene.wall_layers
    out = []
    placed = walls
    for b in cfg.boundaries:
        pts = geometry.dedupe(geometry.points(b, d, nl), placed, d)
        out.append(pts)
        placed = np.concatenate([placed, pts])
    return out


def body_overburden(cfg: Config, body, pts: np.ndarray) -> np.ndarray:
    """Geostatic stress normal to the floor in a body, q = rho0 g cos(theta) times the depth
    below the body's outline straight above (:func:`psph.geometry.depth_below_top`), Pa."""
    return cfg.rho0 * -cfg.gravity[1] * geometry.depth_below_top(body.polygon, pts)


def body_lattice(cfg: Config):
    """The scene's lattice as :func:`psph.geometry.body_points` takes it: (width, height) ->
    the points of a lattice of spacing d covering [0, width] x [0, height]."""
    sc, d = cfg.scene, cfg.sph.d
    dy = d if sc.lattice == "square" else d * math.sqrt(3.0) / 2.0
    return lambda w, hgt: lattice_points(max(1, round(w / d)) + 1, max(1, round(hgt / dy)) + 1,
                                         d, sc.lattice)


def granular_points(cfg: Config, bnd: np.ndarray):
    """The granular particles, the column's (``scene.column``) then each body's in turn, with
    their overburden q (:func:`overburden`, :func:`body_overburden`) and their material index
    (:func:`psph.geometry.material_indices`; 0 for the column): three arrays.

    A body's points closer than 0.75 d to a boundary particle of ``bnd`` (a body laid on a
    sloping boundary, off the lattice) or than d/2 to a granular one placed before are
    dropped."""
    pts, qs, mats, _ = _granular_parts(cfg, bnd)
    return pts, qs, mats


def _granular_parts(cfg: Config, bnd: np.ndarray):
    """:func:`granular_points`, and the number of points of each part (the column, then
    each body)."""
    sc, d = cfg.scene, cfg.sph.d
    pts, qs, mats = [], [], []
    if sc.column:
        col = column_points(cfg)
        pts.append(col)
        qs.append(overburden(cfg, col))
        mats.append(np.zeros(len(col)))
    lattice = body_lattice(cfg)
    placed = np.concatenate(pts) if pts else np.zeros((0, 2))
    for body, k in zip(cfg.bodies, geometry.material_indices(cfg.bodies)):
        bp = geometry.body_points(body, lattice)
        bp = geometry.dedupe(bp, bnd, d, 0.75 * d)
        bp = geometry.dedupe(bp, placed, d)
        pts.append(bp)
        qs.append(body_overburden(cfg, body, bp))
        mats.append(np.full(len(bp), float(k)))
        placed = np.concatenate([placed, bp])
    counts = [len(q) for q in qs]
    if not pts:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0), counts
    return np.concatenate(pts), np.concatenate(qs), np.concatenate(mats), counts


def body_id_ranges(cfg: Config) -> list[tuple[str, int, int]]:
    """(name, first id, end id) of each granular body: the column (``scene.column``, named
    ``"column"``), then each ``[[body]]`` in turn; granular ids come first and in that order
    (:func:`build`)."""
    walls = wall_points(cfg) if cfg.bodies else None
    return _body_ranges(cfg, walls, named_points(cfg, walls) if cfg.bodies else ())


def _body_ranges(cfg: Config, walls, named) -> list[tuple[str, int, int]]:
    """:func:`body_id_ranges` with the shorthand walls' and the named boundaries' points
    given (a body's points near them are dropped; only needed where there are bodies)."""
    out, n = [], 0
    if cfg.scene.column:
        n = len(column_points(cfg))
        out.append(("column", 0, n))
    if cfg.bodies:
        _, _, _, counts = _granular_parts(cfg, np.concatenate([walls, *named]))
        for body, c in zip(cfg.bodies, counts[1 if cfg.scene.column else 0:]):
            out.append((body.name, n, n + c))
            n += c
    return out


def named_id_ranges(cfg: Config) -> list[tuple[str, int, int, float]]:
    """(name, first id, end id, remove_tb) of each named boundary: ids are the column's,
    then the shorthand walls', then each named boundary's in turn (:func:`build`)."""
    walls = wall_points(cfg)
    named = named_points(cfg, walls)
    n = max((hi for _, _, hi in _body_ranges(cfg, walls, named)), default=0) + len(walls)
    out = []
    for b, pts in zip(cfg.boundaries, named):
        out.append((b.name, n, n + len(pts), b.remove_tb))
        n += len(pts)
    return out


def build(cfg: Config) -> Scene:
    """Build the initial particles of a scene: the column, the shorthand walls, then the
    named boundaries (:mod:`psph.geometry`), ids in that order.

    Parameters
    ----------
    cfg : Config
        Resolved configuration.

    Returns
    -------
    Scene
    """
    sc, d = cfg.scene, cfg.sph.d
    walls = wall_points(cfg)
    bnd = np.concatenate([walls, *named_points(cfg, walls)])
    col, q_col, mat = granular_points(cfg, bnd)

    mass = particle_mass(cfg)

    pos = np.concatenate([col, bnd])
    n = pos.shape[0]
    s = np.zeros((n, 3))
    s[:len(col)] = initial_deviator(cfg, col, q_col)
    q = np.concatenate([q_col, overburden(cfg, bnd)])
    values = {"x": pos, "m": np.full(n, mass), "rho": initial_density(cfg, pos, q), "s": s}
    if any(b.material for b in cfg.bodies):
        values["mat"] = np.concatenate([mat, np.zeros(len(bnd))])
    if sc.velocity_x or sc.velocity_y:
        v = np.zeros((n, 2))
        v[:len(col)] = (sc.velocity_x, sc.velocity_y)
        values["v"] = v
    kind = np.concatenate([np.full(len(col), GRANULAR, np.int8),
                           np.full(len(bnd), BOUNDARY, np.int8)])
    return Scene(ids=np.arange(n, dtype=np.int64), kind=kind, values=values, mass=mass)


def check_geometry(cfg: Config) -> str | None:
    """The one-line error of a scene whose bodies cannot be laid, or None: a body that
    overlaps another, the column or a boundary; one outside the domain (beyond the
    boundaries' x-range, or below their lowest particle); one too small to hold a particle
    at this d."""
    if not cfg.bodies:
        return None
    d = cfg.sph.d
    sc = cfg.scene
    walls = wall_points(cfg)
    bnd = np.concatenate([walls, *named_points(cfg, walls)])
    if len(bnd) == 0:
        return None
    lo_x, hi_x, lo_y = bnd[:, 0].min() - 0.5 * d, bnd[:, 0].max() + 0.5 * d, bnd[:, 1].min()
    col_box = (0.0, 0.0, sc.length, sc.height)
    for k, body in enumerate(cfg.bodies):
        where = f"body {body.name!r}"
        poly = body.polygon
        xs, ys = [p[0] for p in poly], [p[1] for p in poly]
        if min(xs) < lo_x - 1e-9 or max(xs) > hi_x + 1e-9 or min(ys) < lo_y - 1e-9:
            return (f"{where}: lies outside the domain (x in [{lo_x:.4g}, {hi_x:.4g}] m, "
                    f"y above {lo_y:.4g} m, the extent of the walls and boundaries)")
        if geometry.inside(poly, bnd).any():
            return f"{where}: overlaps a wall or boundary (a boundary particle lies inside it)"
        lattice_pts = geometry.body_points(body, body_lattice(cfg))
        if len(lattice_pts) == 0:
            return f"{where}: too small to hold a particle at sph.d = {d!r}"
        if sc.column and geometry.overlaps_box(lattice_pts, col_box):
            return f"{where}: overlaps the column [0, {sc.length!r}] x [0, {sc.height!r}] m"
        for other in cfg.bodies[:k]:
            if geometry.inside(other.polygon, lattice_pts).any():
                return f"{where}: overlaps body {other.name!r}"
    return None
