"""Named rigid boundaries of a scene (beyond the paper, D25): line segments, polylines and
rectangles filled with boundary particles, each with a name, and each optionally a gate that
is removed at a given t_b.

A scene file lists them as TOML tables ``[[boundary]]`` (docs/scenes.md)::

    [[boundary]]
    name = "barrier"
    shape = "rectangle"            # or "segment", "polyline"
    points = [[0.25, 0.0], [0.26, 0.06]]
    remove_tb = 0.0                # > 0: a gate, removed at this t_b

The functions here are pure: parsing and checking a table, and the particle positions of a
boundary.  :mod:`psph.scene` places the particles after the shorthand walls', with
contiguous ids per boundary (:func:`psph.scene.named_id_ranges`).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numba as nb
import numpy as np

from .keys import ConfigError

SHAPES = ("segment", "polyline", "rectangle")
SIDES = ("right", "left")
#: The keys of a ``[[boundary]]`` table: (default, meaning); None marks a required key.
BOUNDARY_KEYS = {
    "name": (None, "name of the boundary: its force is /diagnostics/force/<name> "
                   "(letters, digits, _ and -; not left, right or floor)"),
    "shape": (None, "segment (2 points), polyline (2 or more points) or rectangle (2 opposite "
                    "corners)"),
    "points": (None, "the points [[x, y], ...], m"),
    "side": ("right", "segment and polyline: the side of the direction of travel, from the "
                      "first point to the last, that the layers of boundary particles fill "
                      "(a floor drawn from left to right: right, below it)"),
    "layers": (0, "segment and polyline: layers of boundary particles (0: scene.wall_layers)"),
    "remove_tb": (0.0, "a gate: the boundary is removed when t_b reaches this (0: never)"),
}
RESERVED = ("left", "right", "floor")


@dataclass(frozen=True)
class Boundary:
    """One named rigid boundary (a ``[[boundary]]`` table, checked)."""

    name: str
    shape: str
    points: tuple
    side: str = "right"
    layers: int = 0
    remove_tb: float = 0.0

    def as_dict(self) -> dict:
        """The table, as a scene file would give it (written back into run files)."""
        return {"name": self.name, "shape": self.shape,
                "points": [list(p) for p in self.points], "side": self.side,
                "layers": self.layers, "remove_tb": self.remove_tb}


def _check_table(where: str, tag: str, table, keys: dict) -> None:
    """A ``[[tag]]`` table: a table, its keys known, the required ones there."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} = {table!r}: expected a [[{tag}]] table")
    for key in table:
        if key not in keys:
            raise ConfigError(f"{where}: unknown key {key!r} (known: {', '.join(keys)})")
    for key, (default, _) in keys.items():
        if default is None and key not in table:
            raise ConfigError(f"{where}: the key {key!r} is required")


def _points(where: str, raw) -> tuple:
    """The ``points`` of a table as a tuple of finite (x, y) floats."""
    if not isinstance(raw, list) or not all(
            isinstance(p, list) and len(p) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
            for p in raw):
        raise ConfigError(f"{where}: points = {raw!r}: expected a list of [x, y] pairs")
    pts = tuple((float(p[0]), float(p[1])) for p in raw)
    if not all(math.isfinite(c) for p in pts for c in p):
        raise ConfigError(f"{where}: points = {raw!r}: must be finite")
    return pts


def parse(source: str, k: int, table) -> Boundary:
    """Check one ``[[boundary]]`` table (the ``k``-th) and return it as a :class:`Boundary`.

    Raises
    ------
    ConfigError
        One line naming the table, the key and the value.
    """
    where = f"{source}: boundary[{k}]"
    _check_table(where, "boundary", table, BOUNDARY_KEYS)
    name = table["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_\-]+", name):
        raise ConfigError(f"{where}.name = {name!r}: use letters, digits, _ and - only")
    where = f"{source}: boundary {name!r}"
    if name in RESERVED:
        raise ConfigError(f"{where}: the names left, right and floor are the shorthand walls'")
    shape = table["shape"]
    if shape not in SHAPES:
        raise ConfigError(f"{where}: shape = {shape!r}: choose one of {', '.join(SHAPES)}")
    pts = _points(where, table["points"])
    need = {"segment": "exactly 2", "rectangle": "exactly 2 (opposite corners)"}
    if shape in need and len(pts) != 2 or shape == "polyline" and len(pts) < 2:
        raise ConfigError(f"{where}: points = {table['points']!r}: a {shape} takes "
                          f"{need.get(shape, '2 or more')} points")
    if shape != "rectangle" and any(
            math.hypot(b[0] - a[0], b[1] - a[1]) == 0.0 for a, b in zip(pts, pts[1:])):
        raise ConfigError(f"{where}: points = {table['points']!r}: two consecutive points "
                          f"coincide")
    if shape == "polyline" and polyline_crosses(pts):
        raise ConfigError(f"{where}: points = {table['points']!r}: the polyline crosses itself")
    side = table.get("side", "right")
    if side not in SIDES:
        raise ConfigError(f"{where}: side = {side!r}: choose right or left")
    layers = table.get("layers", 0)
    if isinstance(layers, bool) or not isinstance(layers, int) or not 0 <= layers <= 6:
        raise ConfigError(f"{where}: layers = {layers!r}: an integer in 0..6 (0: "
                          f"scene.wall_layers)")
    rtb = table.get("remove_tb", 0.0)
    if isinstance(rtb, bool) or not isinstance(rtb, (int, float)) or not rtb >= 0 \
            or not math.isfinite(rtb):
        raise ConfigError(f"{where}: remove_tb = {rtb!r}: a t_b >= 0 (0: never removed)")
    return Boundary(name, shape, pts, side, layers, float(rtb))


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segments_intersect(p1, p2, q1, q2) -> bool:
    """Whether the closed segments p1-p2 and q1-q2 share a point."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    if ((d1 > 0) != (d2 > 0)) and d1 != 0 and d2 != 0 and \
            ((d3 > 0) != (d4 > 0)) and d3 != 0 and d4 != 0:
        return True

    def on(a, b, c):  # c on segment a-b, given collinear
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and \
            min(a[1], b[1]) <= c[1] <= max(a[1], b[1])
    return (d1 == 0 and on(q1, q2, p1)) or (d2 == 0 and on(q1, q2, p2)) or \
        (d3 == 0 and on(p1, p2, q1)) or (d4 == 0 and on(p1, p2, q2))


def polyline_crosses(pts) -> bool:
    """Whether a polyline crosses or touches itself anywhere but at the joints of
    consecutive segments (a closed polyline, last point = first, may close there)."""
    segs = list(zip(pts, pts[1:]))
    closed = len(pts) > 3 and pts[0] == pts[-1]
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            if j == i + 1:
                # consecutive: they share a joint; they may not fold back onto each other
                a, b = segs[i]
                c = segs[j][1]
                if _cross(a, b, c) == 0 and (c[0] - b[0]) * (a[0] - b[0]) + \
                        (c[1] - b[1]) * (a[1] - b[1]) > 0:
                    return True
                continue
            if closed and i == 0 and j == len(segs) - 1:
                continue
            if segments_intersect(*segs[i], *segs[j]):
                return True
    return False


def layers_of(b: Boundary, wall_layers: int) -> int:
    """Layers of boundary particles of a segment or polyline."""
    return b.layers or wall_layers


def points(b: Boundary, d: float, wall_layers: int) -> np.ndarray:
    """Positions of a boundary's particles, shape (n, 2).

    A segment A-B of length l holds m = max(1, round(l/d)) particles per layer, at
    A + (k + 1/2)(l/m) t + (j + 1/2) d n (t the unit tangent, n the unit normal on
    ``side``), j < layers.  A polyline is its segments, with the gap on the outer side of
    each bend filled by an arc of particles at the same depths; points closer than d/2 to
    one placed before are dropped.  A rectangle is filled with the cell centres of a grid of
    spacing about d.
    """
    if b.shape == "rectangle":
        (x0, y0), (x1, y1) = b.points
        x0, x1 = sorted((x0, x1))
        y0, y1 = sorted((y0, y1))
        nx, ny = max(1, round((x1 - x0) / d)), max(1, round((y1 - y0) / d))
        i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
        return np.column_stack([x0 + (i.ravel() + 0.5) * (x1 - x0) / nx,
                                y0 + (j.ravel() + 0.5) * (y1 - y0) / ny])
    nl = layers_of(b, wall_layers)
    sgn = 1.0 if b.side == "right" else -1.0
    out = []
    normals = []
    for a, c in zip(b.points, b.points[1:]):
        a, c = np.asarray(a), np.asarray(c)
        length = float(np.hypot(*(c - a)))
        t = (c - a) / length
        n = sgn * np.array([t[1], -t[0]])
        normals.append(n)
        m = max(1, round(length / d))
        k, j = np.meshgrid(np.arange(m), np.arange(nl), indexing="xy")
        out.append(a + ((k.ravel() + 0.5) * length / m)[:, None] * t
                   + ((j.ravel() + 0.5) * d)[:, None] * n)
    for q, (n0, n1) in enumerate(zip(normals, normals[1:])):
        joint = np.asarray(b.points[q + 1])
        turn = math.atan2(n0[0] * n1[1] - n0[1] * n1[0], float(n0 @ n1))
        for j in range(nl):
            r = (j + 0.5) * d
            steps = int(abs(turn) * r / d)
            for s in range(1, steps + 1):
                ang = math.atan2(n0[1], n0[0]) + turn * s / (steps + 1)
                out.append((joint + r * np.array([math.cos(ang), math.sin(ang)]))[None, :])
    return dedupe(np.concatenate(out), np.zeros((0, 2)), d)


def dedupe(pts: np.ndarray, placed: np.ndarray, d: float, radius: float | None = None
           ) -> np.ndarray:
    """``pts`` less those closer than ``radius`` (d/2 unless given) to a point of ``placed``
    or to an earlier one of ``pts`` (in order).  A grid of cells of the radius holds the
    points (:func:`_keep_mask`): a close one is in the 3 x 3 cells around."""
    r = 0.5 * d if radius is None else radius
    pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
    placed = np.ascontiguousarray(placed, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0:
        return pts
    both = np.concatenate([pts, placed])
    lo = both.min(axis=0) - r
    dims = np.floor((both.max(axis=0) - lo) / r).astype(np.int64) + 2
    return pts[_keep_mask(pts, placed, r, lo[0], lo[1], int(dims[0]), int(dims[1]))]


@nb.njit(cache=True)
def _keep_mask(pts, placed, r, x0, y0, nx, ny):
    """Whether each point of ``pts`` is kept by :func:`dedupe`: cell-linked lists over an
    nx x ny grid of cells of side r from (x0, y0), hashed into at most 2^22 heads."""
    nh = min(nx * ny, 1 << 22)
    head = np.full(nh, -1, np.int64)
    nxt = np.full(len(placed) + len(pts), -1, np.int64)
    xs = np.empty((len(placed) + len(pts), 2))
    n = 0
    for i in range(len(placed)):
        cx = int((placed[i, 0] - x0) / r)
        cy = int((placed[i, 1] - y0) / r)
        c = (cx * ny + cy) % nh
        xs[n] = placed[i]
        nxt[n] = head[c]
        head[c] = n
        n += 1
    keep = np.zeros(len(pts), np.bool_)
    r2 = r * r
    for i in range(len(pts)):
        px, py = pts[i, 0], pts[i, 1]
        cx = int((px - x0) / r)
        cy = int((py - y0) / r)
        close = False
        for ox in range(-1, 2):
            for oy in range(-1, 2):
                c = ((cx + ox) * ny + cy + oy) % nh
                k = head[c]
                while k >= 0 and not close:
                    if (xs[k, 0] - px) ** 2 + (xs[k, 1] - py) ** 2 < r2:
                        close = True
                    k = nxt[k]
        if not close:
            keep[i] = True
            c = (cx * ny + cy) % nh
            xs[n] = pts[i]
            nxt[n] = head[c]
            head[c] = n
            n += 1
    return keep


def thickness(b: Boundary, d: float, wall_layers: int) -> float:
    """A boundary's thickness, m: layers d for a segment or polyline, the smaller side of a
    rectangle."""
    if b.shape == "rectangle":
        (x0, y0), (x1, y1) = b.points
        return min(abs(x1 - x0), abs(y1 - y0))
    return layers_of(b, wall_layers) * d


def overlaps_box(pts: np.ndarray, box) -> bool:
    """Whether a point lies strictly inside the box (x0, y0, x1, y1) (1e-9 m inside)."""
    x0, y0, x1, y1 = box
    e = 1e-9
    return bool(((pts[:, 0] > x0 + e) & (pts[:, 0] < x1 - e)
                 & (pts[:, 1] > y0 + e) & (pts[:, 1] < y1 - e)).any())


def lowest(bs, d: float, wall_layers: int) -> float:
    """The lowest y reached by the boundaries' particles' own extent (their centres less
    d/2), m; +inf without boundaries."""
    low = math.inf
    for b in bs:
        pts = points(b, d, wall_layers)
        if len(pts):
            low = min(low, float(pts[:, 1].min()) - 0.5 * d)
    return low


#: The keys of a ``[[body]]`` table (a granular body): (default, meaning); None: required.
BODY_KEYS = {
    "name": ("", "name of the body (for messages)"),
    "shape": (None, "rectangle (2 opposite corners) or polygon (closed: the last point "
                    "repeats the first)"),
    "points": (None, "the points [[x, y], ...], m"),
    "material": ({}, "the body's own friction, an inline table of material.mu_s, mu_2, i0 "
                     "and grain_d (material.model = mu_i); the keys not given, and every other "
                     "material key, are the scene's [material]"),
}
BODY_SHAPES = ("rectangle", "polygon")
#: The [material] keys a body's own material table may set (the mu(I) friction).
BODY_MATERIAL_KEYS = ("mu_s", "mu_2", "i0", "grain_d")


@dataclass(frozen=True)
class Body:
    """One granular body (a ``[[body]]`` table, checked): the scene's lattice clipped to a
    rectangle or a closed polygon, of the scene's material."""

    name: str
    shape: str
    points: tuple
    material: tuple = ()

    def as_dict(self) -> dict:
        """The table, as a scene file would give it."""
        out = {"name": self.name, "shape": self.shape,
               "points": [list(p) for p in self.points]}
        if self.material:
            out["material"] = dict(self.material)
        return out

    @property
    def polygon(self) -> tuple:
        """The outline as a closed polygon (the last point repeats the first)."""
        if self.shape == "rectangle":
            (x0, y0), (x1, y1) = self.points
            return ((x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0))
        return self.points


def parse_body(source: str, k: int, table) -> Body:
    """Check one ``[[body]]`` table (the ``k``-th) and return it as a :class:`Body`.

    Raises
    ------
    ConfigError
        One line naming the table, the key and the value.
    """
    where = f"{source}: body[{k}]"
    _check_table(where, "body", table, BODY_KEYS)
    name = table.get("name", "") or f"body[{k}]"
    if not isinstance(name, str):
        raise ConfigError(f"{where}.name = {name!r}: expected a string")
    where = f"{source}: body {name!r}"
    shape = table["shape"]
    if shape not in BODY_SHAPES:
        raise ConfigError(f"{where}: shape = {shape!r}: choose rectangle or polygon")
    pts = _points(where, table["points"])
    if shape == "rectangle":
        if len(pts) != 2:
            raise ConfigError(f"{where}: points = {table['points']!r}: a rectangle takes "
                              f"exactly 2 points (opposite corners)")
        (x0, y0), (x1, y1) = pts
        if x0 == x1 or y0 == y1:
            raise ConfigError(f"{where}: points = {table['points']!r}: the rectangle is empty")
    else:
        if len(pts) < 2 or pts[0] != pts[-1]:
            raise ConfigError(f"{where}: points = {table['points']!r}: the polygon is not "
                              f"closed (its last point must repeat the first)")
        if len(pts) < 4:
            raise ConfigError(f"{where}: points = {table['points']!r}: a polygon takes 3 or "
                              f"more corners and the first again to close it")
        if polyline_crosses(pts):
            raise ConfigError(f"{where}: points = {table['points']!r}: the polygon crosses "
                              f"itself")
        if abs(polygon_area(pts)) == 0.0:
            raise ConfigError(f"{where}: points = {table['points']!r}: the polygon is empty")
    mat = table.get("material", {})
    if not isinstance(mat, dict):
        raise ConfigError(f"{where}: material = {mat!r}: expected an inline table, e.g. "
                          f"{{mu_s = 0.5}}")
    for key, value in mat.items():
        if key not in BODY_MATERIAL_KEYS:
            raise ConfigError(f"{where}: material.{key}: a body's own material sets "
                              f"{', '.join(BODY_MATERIAL_KEYS)} only")
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ConfigError(f"{where}: material.{key} = {value!r}: must be a number > 0")
    return Body(name, shape, pts, tuple(sorted((k, float(v)) for k, v in mat.items())))


def polygon_area(poly) -> float:
    """Signed area of a closed polygon (shoelace), m^2."""
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(poly, poly[1:]))


def inside(poly, pts: np.ndarray) -> np.ndarray:
    """Whether each point lies inside the closed polygon (even-odd rule), shape (n,)."""
    x, y = pts[:, 0], pts[:, 1]
    out = np.zeros(len(pts), bool)
    for (x0, y0), (x1, y1) in zip(poly, poly[1:]):
        if y0 == y1:
            continue
        crosses = (y0 > y) != (y1 > y)
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        out ^= crosses & (x < xc)
    return out


def depth_below_top(poly, pts: np.ndarray) -> np.ndarray:
    """Each point's depth below the polygon's outline straight above it, m: the nearest
    crossing of the vertical through the point, above it (the overburden of a body)."""
    x, y = pts[:, 0], pts[:, 1]
    depth = np.full(len(pts), np.inf)
    for (x0, y0), (x1, y1) in zip(poly, poly[1:]):
        if x0 == x1:
            continue
        spans = (np.minimum(x0, x1) <= x) & (x <= np.maximum(x0, x1))
        yc = y0 + (x - x0) * (y1 - y0) / (x1 - x0)
        above = spans & (yc >= y)
        depth = np.where(above, np.minimum(depth, yc - y), depth)
    return np.where(np.isfinite(depth), depth, 0.0)


def body_points(b: Body, lattice_pts) -> np.ndarray:
    """A body's particles: the points of ``lattice_pts(nx, ny)`` (the scene's lattice of
    spacing d filling [0, nx d] x [0, ..], :func:`psph.scene.lattice_points`), laid from the
    outline's lower left corner, that fall inside the outline."""
    poly = b.polygon
    xs, ys = [p[0] for p in poly], [p[1] for p in poly]
    x0, y0 = min(xs), min(ys)
    pts = lattice_pts(max(xs) - x0, max(ys) - y0) + (x0, y0)
    return pts[inside(poly, pts)]


def solid_quads(bs, d: float, wall_layers: int) -> tuple[np.ndarray, np.ndarray]:
    """The solid of each named boundary, less a skin of d/2 at its faces, as convex
    quadrilaterals (counter-clockwise), shape (n, 4, 2), and the remove_tb of the boundary
    each belongs to, shape (n,).  A grain whose centre lies inside one is more than d/2
    inside a wall (the guard "grain inside a wall").  A rectangle thinner than d has none;
    a segment's, or each segment of a polyline's, is the band of its layers from d/2 to
    layers d deep.  The arcs at a polyline's bends are not covered."""
    quads, tbs = [], []
    for b in bs:
        if b.shape == "rectangle":
            (x0, y0), (x1, y1) = b.points
            x0, x1 = sorted((x0, x1))
            y0, y1 = sorted((y0, y1))
            if x1 - x0 > d and y1 - y0 > d:
                e = 0.5 * d
                quads.append([(x0 + e, y0 + e), (x1 - e, y0 + e), (x1 - e, y1 - e),
                              (x0 + e, y1 - e)])
                tbs.append(b.remove_tb)
            continue
        depth = layers_of(b, wall_layers) * d
        if depth <= 0.5 * d:
            continue
        sgn = 1.0 if b.side == "right" else -1.0
        for a, c in zip(b.points, b.points[1:]):
            a, c = np.asarray(a), np.asarray(c)
            t = (c - a) / float(np.hypot(*(c - a)))
            n = sgn * np.array([t[1], -t[0]])
            q = [a + 0.5 * d * n, c + 0.5 * d * n, c + depth * n, a + depth * n]
            if _cross(q[0], q[1], q[2]) < 0:
                q = q[::-1]
            quads.append([tuple(p) for p in q])
            tbs.append(b.remove_tb)
    return np.array(quads, dtype=np.float64).reshape(-1, 4, 2), np.array(tbs, dtype=np.float64)


def standing(quads: np.ndarray, tbs: np.ndarray, tb: float) -> np.ndarray:
    """The quads of :func:`solid_quads` whose boundary stands at ``tb``: all but the gates
    that have opened (remove_tb in (0, tb])."""
    return quads[(tbs == 0.0) | (tbs > tb)]


@nb.njit(cache=True)
def in_quads(x, y, quads) -> bool:
    """Whether (x, y) lies strictly inside one of the convex, counter-clockwise ``quads``
    (:func:`solid_quads`)."""
    for q in range(quads.shape[0]):
        inside = True
        for k in range(4):
            ax, ay = quads[q, k, 0], quads[q, k, 1]
            bx, by = quads[q, (k + 1) % 4, 0], quads[q, (k + 1) % 4, 1]
            if (bx - ax) * (y - ay) - (by - ay) * (x - ax) <= 0.0:
                inside = False
                break
        if inside:
            return True
    return False


def material_indices(bodies) -> list[int]:
    """Each body's material index: 0 for the scene's [material], k for the k-th body with a
    material table of its own (the particles' ``mat`` field)."""
    out, k = [], 0
    for b in bodies:
        if b.material:
            k += 1
            out.append(k)
        else:
            out.append(0)
    return out
