"""The field registry: every per-particle quantity psph can hold, with its shape, unit and
meaning, and whether it moves with a particle between ranks, travels to the ghosts, is
written to snapshots and is read back on a restart.

Particle storage (:mod:`psph.particles`), migration and halo packing
(:mod:`psph.decomposition`), snapshot output and restart (:mod:`psph.io`) and
docs/output.md are all generated from :data:`FIELDS`.  A run holds only the :data:`CORE`
fields and those its physics components ask for (:meth:`psph.physics.Physics.fields`); a
field no chosen component needs is not allocated, sent or written.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Field:
    """One per-particle field.

    Attributes
    ----------
    name : str
        Attribute of :class:`psph.particles.Particles` and snapshot dataset name.
    dtype : str
        ``"float64"``, ``"int64"`` or ``"int8"``.
    ncomp : int
        0 for a scalar, else the number of columns.
    unit, doc : str
        Unit and one-line description (docs/output.md).
    migrate : bool
        Part of the state that moves with a particle to another rank.
    halo : str or None
        ``"step"``: copied to the ghosts every step; ``"build"``: sent once when the halo is
        built (it does not change between rebuilds); None: ghosts do not need it.
    snapshot : bool
        Written to every snapshot.
    restart : bool
        Read back from a snapshot on a restart (the others are derived or recomputed).
    init_from : str or None
        A field whose value a new particle (scene or restart) copies when this one is not
        given: the list reference position starts at x, the older Verlet level at the
        current one.
    fill : tuple
        Value of every component in a fresh slot.
    needed_by : str
        Who asks for the field, for docs/output.md.
    """

    name: str
    dtype: str
    ncomp: int
    unit: str
    doc: str
    migrate: bool = False
    halo: str | None = None
    snapshot: bool = False
    restart: bool = False
    init_from: str | None = None
    fill: tuple = (0,)
    needed_by: str = "always"

    @property
    def width(self) -> int:
        """Number of float columns in a packed row."""
        return max(self.ncomp, 1)


FIELDS: dict[str, Field] = {f.name: f for f in [
    Field("id", "int64", 0, "-", "global particle id", snapshot=True, restart=True),
    Field("kind", "int8", 0, "-", "0 granular, 1 boundary", snapshot=True, restart=True),
    Field("rank", "int32", 0, "-", "rank that owned the particle when written", snapshot=True),
    Field("x", "float64", 2, "m", "position (x, y)", migrate=True, halo="step",
          snapshot=True, restart=True),
    Field("v", "float64", 2, "m/s", "velocity (u, v)", migrate=True, halo="step",
          snapshot=True, restart=True),
    Field("rho", "float64", 0, "kg/m^3", "density", migrate=True, halo="step", snapshot=True,
          restart=True),
    Field("p", "float64", 0, "Pa", "pressure P of (5)", snapshot=True),
    Field("s", "float64", 3, "Pa", "stress deviator (xx, yy, xy)", migrate=True, halo="step",
          snapshot=True, restart=True, needed_by="every stress model"),
    Field("m", "float64", 0, "kg/m", "mass per unit thickness", migrate=True, halo="build",
          snapshot=True, restart=True),
    Field("vp", "float64", 2, "m/s", "Verlet's older velocity level v^{n-1} (restart)",
          migrate=True, snapshot=True, restart=True, init_from="v"),
    Field("rhop", "float64", 0, "kg/m^3", "Verlet's older density level (restart)",
          migrate=True, snapshot=True, restart=True, init_from="rho",
          needed_by="sph.density = \"continuity\""),
    Field("ed", "float64", 0, "-", "plastic volumetric strain of dilatancy",
          migrate=True, halo="step", snapshot=True, restart=True,
          needed_by="drucker_prager with material.psi_deg > 0"),
    Field("mat", "float64", 0, "-", "the particle's material: 0 the scene's [material], k the "
          "k-th [[body]] with a material table of its own (a whole number)",
          migrate=True, halo="build", snapshot=True, restart=True,
          needed_by="mu_i with a [[body]] material table"),
    Field("xref", "float64", 2, "m", "position at the last neighbour-list build",
          migrate=True, init_from="x"),
    Field("drho", "float64", 0, "kg/m^3/s", "density rate of the continuity equation (1)",
          needed_by="sph.density = \"continuity\""),
    Field("drhod", "float64", 0, "kg/m^3/s", "density rate of the Riemann solver's pressure "
          "dissipation (D33), a forward-Euler step on both Verlet levels",
          needed_by="sph.pressure_dissipation"),
    Field("dsd", "float64", 3, "Pa/s", "deviator rate of the stress dissipation (D33), "
          "a forward-Euler step", needed_by="sph.pressure_dissipation"),
    Field("vol", "float64", 0, "m^2", "S = m / rho"),
    Field("minv", "float64", 3, "-", "inverse moment matrix (xx, yy, xy) of the gradient "
          "correction; the identity without it", fill=(1.0, 1.0, 0.0)),
    Field("grad", "float64", 4, "1/s", "velocity gradient L of (12) (du/dx, du/dy, dv/dx, "
          "dv/dy), of this step, for the stress models"),
    Field("acc", "float64", 2, "m/s^2", "acceleration"),
    Field("nnb", "int64", 0, "-", "granular neighbours closer than h"),
]}

#: Fields every run holds, whatever its physics.
CORE = ("id", "kind", "x", "v", "vp", "xref", "m", "rho", "p", "vol", "minv", "grad", "acc",
        "nnb")


def ordered(names) -> tuple[str, ...]:
    """``names`` (plus :data:`CORE`) in registry order, without repeats."""
    want = set(names) | set(CORE)
    unknown = want - set(FIELDS)
    if unknown:
        raise KeyError(f"unknown particle field(s): {', '.join(sorted(unknown))}")
    return tuple(n for n in FIELDS if n in want and n != "rank")


def layout(names, select) -> tuple[tuple[str, int, int], ...]:
    """Packed float columns ``(name, first column, width)`` of the fields among ``names`` for
    which ``select(field)`` holds, in registry order."""
    out, col = [], 0
    for n in names:
        f = FIELDS[n]
        if f.dtype == "float64" and select(f):
            out.append((n, col, f.width))
            col += f.width
    return tuple(out)


#: A zero-length stand-in passed to a numba pass for a field the run does not hold, where the
#: pass provably never touches it (e.g. ``drho`` with summation density).
NO_FIELD = np.zeros(0)
