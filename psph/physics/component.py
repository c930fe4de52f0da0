"""What a physics component declares: its name, its configuration keys and their checks, the
keys it reads, the per-particle fields it needs, its parameters as one numba-friendly record,
its wave speed for the time step, and its declared passes of the step (psph.pipeline;
docs/architecture.md)."""
from __future__ import annotations

from typing import NamedTuple

from ..keys import ConfigError, Key
from ..pipeline import Pass
from . import eos


class Component:
    """Base of every physics component (stress model, density treatment, kernel, boundary).

    Class attributes
    ----------------
    name : str
        How messages and docs name it.
    KEYS : dict
        ``"section.key" -> Key`` that this component declares (added to the schema).  Keys
        shared by several components are declared once, in one module, and listed in each
        user's ``uses``.
    uses : tuple of str
        Every ``"section.key"`` it reads; a key given explicitly that no chosen component
        uses is reported before the run (:func:`psph.config.unused_keys`).
    switch : tuple of str
        The keys whose value decides whether the component is built (its :meth:`accepts`):
        read even when it is not, so that turning it off explicitly is no unused key.
    fields : tuple of str
        Per-particle fields it needs beyond :data:`psph.fields.CORE`.
    wall_reaction : callable or None
        For a body force that the walls exert (the contact law, D27/D30):
        ``wall_reaction(sim, push, push_c, wall, out, c)`` adds its reaction on one wall to
        ``out[c:c+2]``, for the walls' force diagnostics
        (:meth:`psph.diagnostics.Diagnostics.measure`); ``push`` and ``push_c`` are the
        owned particles' accelerations by every boundary particle and by that wall's alone
        (each plus g), ``wall`` its number (:func:`psph.diagnostics.wall_of`; -1 a named
        boundary).  None for the others.

    Parameters
    ----------
    cfg : Config
        Resolved configuration; ``self.prm`` is built from it by :meth:`params`.
    """

    name = ""
    KEYS: dict[str, Key] = {}
    uses: tuple[str, ...] = ()
    switch: tuple[str, ...] = ()
    fields: tuple[str, ...] = ()
    wall_reaction = None

    def __init__(self, cfg):
        self.cfg = cfg
        self.prm = self.params(cfg)

    @classmethod
    def accepts(cls, cfg) -> bool:
        """Whether this component is the one ``cfg`` chooses among its registry line's."""
        return True

    @classmethod
    def check(cls, cfg, source: str) -> None:
        """Checks across keys; raise :class:`ConfigError` (one line) if they fail."""

    def params(self, cfg) -> NamedTuple | None:
        """The component's constants as one record for its numba passes."""
        return None

    def needs(self) -> tuple[str, ...]:
        """Per-particle fields this configured component needs."""
        return self.fields

    def wave_speed(self) -> float:
        """Fastest signal speed it adds to the CFL condition, m/s (0: none)."""
        return 0.0

    def passes(self, *args) -> list[Pass]:
        """Its declared passes of the step (:mod:`psph.pipeline`), in order; none here.  A
        body force is given the names that the passes before it write."""
        return []


def fail(source: str, key: str, value, why: str) -> None:
    """Raise the one-line :class:`ConfigError` of a failed cross-key check."""
    raise ConfigError(f"{source}: {key} = {value!r}: {why}")


class StressModel(Component):
    """A stress model: the pressure (5) of every particle and the deviator s of the granular
    ones, each step: :meth:`volumes_and_pressures`, then :meth:`deviator`.  ``holds_shear``
    says whether it can hold a static shear stress (and so an anisotropic initial state,
    ``material.k0``)."""

    fields = ("s",)
    holds_shear = False
    #: what its deviator pass reads and writes beyond grad, p, s and dt (docs: the pipeline)
    reads = ()
    writes = ()

    def __init__(self, cfg):
        self.rho0 = cfg.rho0
        self.b = cfg.rho0 * cfg.sph.cs ** 2
        super().__init__(cfg)

    def volumes_and_pressures(self, parts, lo: int = 0, hi: int | None = None) -> None:
        """S = m/rho and P (5) of the particles held from ``lo`` to ``hi`` (all by
        default)."""
        eos.volumes_and_pressures(lo, parts.n if hi is None else hi, parts.m, parts.rho,
                                  self.rho0, self.b, parts.vol, parts.p)

    def deviator(self, st) -> None:
        """New deviator of every granular particle held, from the previous one in ``s`` and
        the velocity gradient of this step in ``grad`` (a local update, no sweep over the
        lists), with the step's state ``st`` (:class:`psph.pipeline.StepState`);
        :meth:`volumes_and_pressures` has been called this step."""
        raise NotImplementedError

    def passes(self, *args) -> list[Pass]:
        """The deviator's local update, one pass."""
        return [Pass(f"{self.name} deviator", "local", ("grad", "p", "s", "dt") + self.reads,
                     ("s",) + self.writes, self.deviator, self.update, "stress")]

    #: what the deviator pass computes, with the equation (docs/model.md)
    update = "s of the stress model"

    def wave_speed(self) -> float:
        """The sound speed Cs of (5)."""
        return self.cfg.sph.cs
