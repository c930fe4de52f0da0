"""Derived output fields: quantities a granular researcher looks at, computed from the state
when a snapshot is written, never read back on a restart (the state fields of
:data:`psph.fields.FIELDS` are).

Each is declared once in :data:`DERIVED` with its shape, unit, meaning and the stress models
that define it; the snapshot writer (:mod:`psph.io`), the XDMF file for ParaView and
docs/output.md are generated from it, and ``output.fields`` chooses which are written.

The stress is plane strain: the in-plane deviator s = (s_xx, s_yy, s_xy) and s_zz = 0, so the
Cauchy stress is sigma = -P I + s with sigma_zz = -P (docs/model.md, D8), and
sqrt(J2) = sqrt((s_xx^2 + s_yy^2)/2 + s_xy^2), the invariant the yield surface (7) and the
mu(I) cap read.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Derived:
    """One derived field.

    Attributes
    ----------
    name : str
        Snapshot dataset name.
    ncomp : int
        0 for a scalar, else the number of columns.
    unit, doc : str
        Unit and one-line description (docs/output.md).
    xdmf : str
        How ParaView reads it: ``Scalar``, ``Vector`` or ``Tensor``.
    models : tuple of str or None
        The stress models that define it (``material.model``); None: every model.
    compute : callable
        ``compute(state, consts)`` -> array of (N,) or (N, ncomp); ``state`` holds the
        owned rows of ``v``, ``p``, ``s``, the current velocity gradient ``grad`` (for
        :data:`READ_GRADIENT`) and ``mat`` where the run has it.
    """

    name: str
    ncomp: int
    unit: str
    doc: str
    xdmf: str
    models: tuple | None
    compute: Callable


def sqrt_j2(s: np.ndarray) -> np.ndarray:
    """sqrt(J2) of in-plane deviators s (N, 3): sqrt((s_xx^2 + s_yy^2)/2 + s_xy^2)."""
    return np.sqrt(0.5 * (s[:, 0] ** 2 + s[:, 1] ** 2) + s[:, 2] ** 2)


def shear_rate(grad: np.ndarray) -> np.ndarray:
    """|gamma_dot| = sqrt(2 e:e) of the in-plane deviatoric strain rate e of velocity
    gradients (N, 4) (du/dx, du/dy, dv/dx, dv/dy): du/dy in simple shear (the mu(I) model's
    :func:`psph.physics.mu_i.shear_rate`)."""
    i1 = grad[:, 0] + grad[:, 3]
    exx = grad[:, 0] - 0.5 * i1
    eyy = grad[:, 3] - 0.5 * i1
    exy = 0.5 * (grad[:, 1] + grad[:, 2])
    return np.sqrt(2.0 * (exx * exx + eyy * eyy + 2.0 * exy * exy))


def _velocity(st, c):
    out = np.zeros((len(st["v"]), 3))
    out[:, :2] = st["v"]
    return out


def _stress(st, c):
    p, s = st["p"], st["s"]
    out = np.zeros((len(p), 9))
    out[:, 0] = s[:, 0] - p          # xx
    out[:, 1] = out[:, 3] = s[:, 2]  # xy, yx
    out[:, 4] = s[:, 1] - p          # yy
    out[:, 8] = -p                   # zz (plane strain, s_zz = 0)
    return out


def _mu(st, c):
    p = st["p"]
    return np.where(p > 0.0, sqrt_j2(st["s"]) / np.where(p > 0.0, p, 1.0), 0.0)


def _table(st, c, key):
    """A mu(I) constant per particle: the scene's, or its body's (``mat``)."""
    table = np.asarray(c[key], float)
    if "mat" in st and len(table) > 1:
        return table[st["mat"].astype(np.int64)]
    return np.full(len(st["p"]), table[0])


def _inertial(st, c):
    p = np.maximum(st["p"], 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        i_num = shear_rate(st["grad"]) * _table(st, c, "grain_d") / np.sqrt(p / c["rho_s"])
    return np.where(p > 0.0, i_num, np.inf)


def _yield(st, c):
    p, j = st["p"], sqrt_j2(st["s"])
    if c["model"] == "mu_i":
        mu_s, mu_2, i0 = (_table(st, c, k) for k in ("mu_s", "mu_2", "i0"))
        i_num = np.nan_to_num(_inertial(st, c), posinf=1e30)
        limit = (mu_s + (mu_2 - mu_s) * i_num / (i0 + i_num)) * np.maximum(p, 0.0)
    else:
        limit = c["n_i1"] * c["alpha"] * p + c["kc"]
    # the models cap sqrt(J2) at the limit: a state within 0.1 % of it is on the surface
    return (j >= 0.999 * limit).astype(np.float64)


#: Every derived field, in the order written.
DERIVED: dict[str, Derived] = {f.name: f for f in [
    Derived("velocity", 3, "m/s", "velocity as a 3-vector (u, v, 0), for ParaView's glyphs",
            "Vector", None, _velocity),
    Derived("stress", 9, "Pa", "Cauchy stress sigma = -P I + s, plane strain (sigma_zz = -P), "
            "row-major 3 x 3 (xx, xy, xz, yx, yy, yz, zx, zy, zz); compression negative",
            "Tensor", None, _stress),
    Derived("speed", 0, "m/s", "the magnitude of the velocity, sqrt(u^2 + v^2)", "Scalar", None,
            lambda st, c: np.hypot(st["v"][:, 0], st["v"][:, 1])),
    Derived("sqrt_j2", 0, "Pa", "sqrt(J2) = sqrt((s_xx^2 + s_yy^2)/2 + s_xy^2), the shear "
            "stress the yield surface reads", "Scalar", None, lambda st, c: sqrt_j2(st["s"])),
    Derived("mu", 0, "-", "stress ratio sqrt(J2)/P (0 where P <= 0)", "Scalar", None, _mu),
    Derived("strain_rate", 0, "1/s", "shear rate gamma_dot = sqrt(2 e:e) of the in-plane "
            "deviatoric strain rate e (du/dy in simple shear)", "Scalar", None,
            lambda st, c: shear_rate(st["grad"])),
    Derived("inertial_number", 0, "-", "I = gamma_dot d_g / sqrt(P / rho_s) of mu(I) "
            "(inf where P <= 0)", "Scalar", ("mu_i",), _inertial),
    Derived("yield", 0, "-", "1 on the model's yield surface (sqrt(J2) within 0.1 % of "
            "mu(I) P for mu_i, of n alpha_phi P + k_c of (7) for the others), else 0",
            "Scalar", None, _yield),
]}


def chosen(cfg) -> tuple[str, ...]:
    """The derived fields a run writes: ``output.fields`` (``["all"]``: every one the chosen
    stress model defines), in :data:`DERIVED` order."""
    want = cfg.output.fields
    model = cfg.material.model
    names = [n for n, f in DERIVED.items() if f.models is None or model in f.models]
    if "all" in want:
        return tuple(names)
    return tuple(n for n in names if n in want)


def check(names, model: str | None) -> str | None:
    """The one-line complaint about an ``output.fields`` list, or None; ``model`` None
    checks the names alone."""
    for n in names:
        if n == "all":
            continue
        if n not in DERIVED:
            return f"unknown field {n!r} (choose from all, {', '.join(DERIVED)})"
        f = DERIVED[n]
        if model is not None and f.models is not None and model not in f.models:
            return f"{n!r} is defined by material.model = {', '.join(f.models)} only"
    return None


def constants(cfg) -> dict:
    """The constants the derived fields read, from the configuration."""
    from .physics import yield_surface
    m = cfg.material
    alpha, kc = yield_surface.dp_constants(m.phi_deg, m.cohesion)
    c = {"model": m.model, "rho_s": m.rho_s, "alpha": alpha, "kc": kc,
         "n_i1": yield_surface.n_invariant(cfg)}
    if m.model == "mu_i":
        # the model's own tables by material index (a [[body]] may have its own friction)
        from .physics.mu_i import MuI
        prm = MuI(cfg).params(cfg)
        c.update(mu_s=prm.mu_s, mu_2=prm.mu_2, i0=prm.i0, grain_d=prm.grain_d)
    return c


#: The derived fields that read the velocity gradient.
READ_GRADIENT = ("strain_rate", "inertial_number", "yield")


def compute(names, sim, consts: dict) -> dict[str, np.ndarray]:
    """The derived fields ``names`` of the owned particles of ``sim``, the strain rate from
    the velocity gradient of the current state
    (:meth:`psph.integrator.Simulation.velocity_gradient`)."""
    parts = sim.parts
    n = parts.n_owned
    st = {k: getattr(parts, k)[:n] for k in ("v", "p")}
    if any(k in READ_GRADIENT for k in names):
        st["grad"] = sim.velocity_gradient()[:n]
    st["s"] = parts.s[:n] if parts.has("s") else np.zeros((n, 3))
    if parts.has("mat"):
        st["mat"] = parts.mat[:n]
    return {k: DERIVED[k].compute(st, consts) for k in names}
