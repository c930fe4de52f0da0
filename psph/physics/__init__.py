"""The physics layer: every stress model, density treatment, kernel and boundary treatment is
one component module (:mod:`psph.physics.component`), and the registries below are the only
place that lists them.  :class:`Physics` builds the components a configuration chooses.

Adding a stress model is one new module here and one line in :data:`STRESS_MODELS`
(docs/architecture.md).
"""
from __future__ import annotations

from ..keys import Key
from . import contact, density, drucker_prager, hypoplastic, kernel, maxwell, mu_i, side_walls
from . import wall_faces, wall_stress, wall_velocity
from .component import Component, StressModel

#: material.model -> the stress-model components of that name; the first whose ``accepts``
#: holds for the configuration is built.
STRESS_MODELS: dict[str, tuple[type[StressModel], ...]] = {
    "hypoplastic": (hypoplastic.Stationary, maxwell.Maxwell),
    "drucker_prager": (drucker_prager.DruckerPrager,),
    "mu_i": (mu_i.MuI,),
}

#: sph.density -> density treatment.
DENSITIES = {"continuity": density.Continuity, "summation": density.Summation}

#: scene.wall_stress -> stress of the boundary particles.
WALL_STRESSES = {"mirror": wall_stress.Mirror, "pressure": wall_stress.PressureOnly,
                 "extrapolated": wall_stress.Extrapolated}
#: scene.wall_velocity -> the boundary particles' velocity in the shear terms.
WALL_VELOCITIES = {"rest": wall_velocity.Rest, "no_slip": wall_velocity.NoSlip}

#: Body forces, each built when its ``accepts`` holds, their passes after the momentum
#: equation's in this order (each declares what it reads: the scheme refuses an order in
#: which one reads the pair terms' push after another has added to the acceleration).
BODY_FORCES: tuple[type[Component], ...] = (contact.Contact, side_walls.SideWalls)

#: "section.key" -> its new name, for keys that have moved (accepted with a warning)
RENAMED: dict[str, str] = dict(contact.RENAMED)

#: "section.key" -> why it is gone, for keys that have been removed (refused)
REMOVED: dict[str, str] = {
    "scene.wall_damping": "the inelastic wall contact (D21) was removed: contact.damping (D30) "
                          "damps a grain's landing on a wall along the walls' push",
}

#: Components every run has.
ALWAYS: tuple[type[Component], ...] = (kernel.CombinedKernel, wall_faces.WallFaces)


def all_components() -> list[type[Component]]:
    """Every registered component class."""
    out = [c for group in STRESS_MODELS.values() for c in group]
    out += list(DENSITIES.values()) + list(WALL_STRESSES.values())
    out += list(WALL_VELOCITIES.values())
    return out + list(BODY_FORCES) + list(ALWAYS)


def declared_keys() -> dict[str, Key]:
    """``"section.key" -> Key`` declared by the components (each key once)."""
    keys: dict[str, Key] = {}
    for comp in all_components():
        for name, key in comp.KEYS.items():
            if keys.setdefault(name, key) is not key:
                raise RuntimeError(f"{name} is declared twice ({comp.__name__})")
    return keys


def model_class(cfg) -> type[StressModel]:
    """The stress-model component that ``cfg`` chooses."""
    return next(c for c in STRESS_MODELS[cfg.material.model] if c.accepts(cfg))


def selection(cfg) -> dict:
    """The component classes ``cfg`` chooses, by role: kernel, density, model, wall_stress,
    wall_velocity, body_forces (a list), faces."""
    return {"kernel": kernel.CombinedKernel, "density": DENSITIES[cfg.sph.density],
            "model": model_class(cfg), "wall_stress": WALL_STRESSES[cfg.scene.wall_stress],
            "wall_velocity": WALL_VELOCITIES[cfg.scene.wall_velocity],
            "body_forces": [c for c in BODY_FORCES if c.accepts(cfg)],
            "faces": wall_faces.WallFaces}


def chosen(cfg) -> list[type[Component]]:
    """The component classes that configuration ``cfg`` chooses, in step order."""
    sel = selection(cfg)
    return [sel["kernel"], sel["density"], sel["model"], sel["wall_stress"],
            sel["wall_velocity"], *sel["body_forces"], sel["faces"]]


class Physics:
    """The components of one run, built from its configuration.

    Attributes
    ----------
    kernel, density, model, wall_stress, faces : Component
        The kernel, the density treatment, the stress model, the boundary particles' stress
        and the wall faces.
    body_forces : list of Component
        Extra accelerations (the contact law, side-wall friction), in step order.
    """

    def __init__(self, cfg):
        sel = selection(cfg)
        self.kernel = sel["kernel"](cfg)
        self.density = sel["density"](cfg)
        self.model = sel["model"](cfg)
        self.wall_stress = sel["wall_stress"](cfg)
        self.wall_velocity = sel["wall_velocity"](cfg)
        self.body_forces = [c(cfg) for c in sel["body_forces"]]
        self.faces = sel["faces"](cfg)

    @property
    def components(self) -> list[Component]:
        """Every component of the run, in step order."""
        return [self.kernel, self.density, self.model, self.wall_stress, self.wall_velocity,
                *self.body_forces, self.faces]

    def fields(self) -> tuple[str, ...]:
        """Per-particle fields the components need beyond the core ones."""
        return tuple(f for c in self.components for f in c.needs())

    def wave_speed(self) -> float:
        """Fastest signal speed of the run (the CFL condition's c)."""
        return max(c.wave_speed() for c in self.components)
