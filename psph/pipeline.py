"""The step as a declared pipeline (docs/architecture.md, "One step").

Each numba pass of a step is wrapped in a :class:`Pass` that names its stage and the fields
and buffers it reads and writes.  A :class:`Scheme` is the ordered list of a run's passes,
assembled from the configuration's components (:func:`psph.schemes.build`); it is checked
when it is built: a pass that reads a name before any pass writes it (or before the step
holds it, :data:`INPUTS`) is refused with :class:`SchemeError`.  A step is then a loop over
the list (:meth:`Scheme.run`), each pass receiving the explicit :class:`StepState`.

Some names are views of a storage that a later pass changes in place (:data:`VIEWS`): the
momentum equation's pair terms ("push") are the acceleration before any body force adds to
it, and the walls at rest ("v_rest") are the boundary rows of the velocity before a no-slip
wall sets them.  A pass that writes the storage and not the view ends the view: a later read
of it is refused too.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

#: the stages of a step, in the order they usually come: per-particle updates, sweeps over
#: the neighbour lists, the momentum equation, the corrections to its acceleration (body
#: forces and contact laws), the time integration
STAGES = ("local", "pair", "force", "correction", "integrate")

#: what a step starts from: the state carried between steps (the particles' fields, the lists
#: and the ghosts as the last rebuild or refresh left them) and the step's constants
INPUTS = {
    "x": "positions (owned and ghosts)",
    "v": "velocities of the granular particles",
    "vp": "Verlet's older velocity level",
    "xref": "positions at the last list build",
    "m": "masses",
    "kind": "granular (0) or boundary (1)",
    "rho": "density (advanced by the continuity equation, or last step's summation)",
    "rhop": "Verlet's older density level",
    "s": "the deviator of the last step",
    "ed": "the plastic volumetric strain of dilatancy",
    "mat": "each particle's material",
    "lists": "the neighbour lists (CSR rows sorted by id, the pair-once order)",
    "v_wall": "the boundary particles' velocity in the shear terms",
    "v_rest": "the boundary particles at rest (a view of v_wall)",
    "dt": "the step's time step",
}

#: view -> the storage it is a view of: valid until a pass writes the storage alone
VIEWS = {"push": "acc", "v_rest": "v_wall"}


class SchemeError(ValueError):
    """A scheme whose passes do not fit together (a read before its write)."""


@dataclass
class StepState:
    """What a pass receives: the particles, the lists, the halo, the step's buffers and
    constants, and what the passes report back.

    Attributes
    ----------
    parts : psph.particles.Particles
        The particles held (owned, then ghosts).
    nlist : psph.neighbours.NeighbourList
        Their lists.
    halo : psph.decomposition.Distributor
        The decomposition, for the ghosts' refresh that the pair pass overlaps.
    timers : psph.integrator.Timers
        Wall-clock time per phase.
    dt : float
        The step.
    first_order : bool
        Whether this step is a first-order Verlet step.
    ghosts_stale : bool
        Whether the ghosts still hold the last step's state.
    sums, accd : ndarray
        The pair-once sweep's partial sums (n, 4) and the damping applied to both Verlet
        levels (n, 2), grown with the particles.
    report : dict
        Values the passes return: the integrator's ``vmax``, ``dmax`` and ``hits``.
    """

    parts: object
    nlist: object
    halo: object
    timers: object
    dt: float = 0.0
    first_order: bool = True
    ghosts_stale: bool = False
    sums: object = None
    accd: object = None
    report: dict = field(default_factory=dict)

    def grow(self) -> None:
        """Size the step's buffers to the particles' capacity."""
        cap = self.parts.capacity
        if self.sums is None or self.sums.shape[0] < self.parts.n:
            self.sums = np.zeros((cap, 4))
            self.accd = np.zeros((cap, 2))


@dataclass(frozen=True)
class Pass:
    """One declared pass of a step.

    Attributes
    ----------
    name : str
        How the pipeline and its messages name it.
    stage : str
        One of :data:`STAGES`.
    reads, writes : tuple of str
        The fields and buffers it reads and writes (:data:`INPUTS`, or what earlier passes
        write).
    run : callable
        ``run(state)`` with the :class:`StepState`.
    doc : str
        What it computes, with the equation's number (docs/model.md).
    phase : str
        The timer phase its time is charged to (:data:`psph.integrator.PHASES`).
    """

    name: str
    stage: str
    reads: tuple
    writes: tuple
    run: Callable
    doc: str = ""
    phase: str = "acceleration"

    def __post_init__(self):
        if self.stage not in STAGES:
            raise SchemeError(f"pass '{self.name}': stage '{self.stage}' is none of {STAGES}")


def check(name: str, passes, inputs=INPUTS) -> None:
    """Raise :class:`SchemeError` where a pass of ``passes`` reads a name that neither
    ``inputs`` holds nor an earlier pass writes, or a view (:data:`VIEWS`) that an earlier
    pass has ended by writing its storage."""
    valid = set(inputs)
    writer = {k: "the step's start" for k in inputs}
    for ps in passes:
        for r in ps.reads:
            if r not in valid:
                why = (f"which '{writer[r]}' ended by writing '{VIEWS[r]}'" if r in writer
                       else "before any pass writes it")
                raise SchemeError(f"scheme '{name}': pass '{ps.name}' reads '{r}' {why}")
        for w in ps.writes:
            valid.add(w)
            writer[w] = ps.name
        for view, storage in VIEWS.items():
            if storage in ps.writes and view not in ps.writes and view in valid:
                valid.discard(view)
                writer[view] = ps.name


class Scheme:
    """An ordered, checked list of passes: one step of one discretisation.

    Parameters
    ----------
    name : str
        The scheme's name (``sph.scheme``).
    passes : list of Pass
        In step order; checked with :func:`check`.
    """

    def __init__(self, name: str, passes):
        self.name = name
        self.passes = tuple(passes)
        check(name, self.passes)

    def run(self, state: StepState) -> None:
        """Run the passes in order, each one's time charged to its phase."""
        lap = state.timers.lap
        for ps in self.passes:
            ps.run(state)
            lap(ps.phase)

    def table(self) -> str:
        """The pipeline as a markdown table: pass, stage, reads, writes, what it computes."""
        rows = ["| # | pass | stage | reads | writes | computes |", "|---|---|---|---|---|---|"]
        for k, ps in enumerate(self.passes, 1):
            doc = ps.doc.replace("|", "\\|")
            rows.append(f"| {k} | {ps.name} | {ps.stage} | {', '.join(ps.reads)} | "
                        f"{', '.join(ps.writes)} | {doc} |")
        return "\n".join(rows)
