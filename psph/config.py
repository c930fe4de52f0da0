"""Scene configuration: a schema of sections and keys, TOML loading, overrides, validation.

Every key has a default, a type, a unit and a check. A scene file or ``--set`` override that
names an unknown key, or gives a value of the wrong type or out of range, raises
:class:`ConfigError` with one line naming the source, key and value, before any work.
"""
from __future__ import annotations

import math
import os
import tomllib

from . import derived, domain, geometry, guards, physics
from typing import Any


from .keys import ConfigError, Key, nonneg, open01, positive

__all__ = ["ConfigError", "Key", "Config", "SCHEMA", "load", "unused_keys", "describe_schema"]


def _walls(v):
    bad = [w for w in v if w not in ("left", "right", "floor")]
    if bad:
        return f"unknown wall {bad[0]!r} (choose from left, right, floor)"
    return None


#: Keys of the core: geometry, discretisation, time, output, parallel, and the choices of
#: physics components (material.model, sph.density, scene.channel_width); the components
#: declare their own keys (:func:`psph.physics.declared_keys`).
CORE_SCHEMA: dict[str, dict[str, Key]] = {
    "scene": {
        "length": Key(0.1, float, "m", "initial column length L0 (along x)", positive),
        "height": Key(0.05, float, "m", "initial column height H0 (along y)", positive),
        "walls": Key(["left", "floor"], list, "-",
                     "fixed walls of boundary particles: 'left' at x = 0, 'right' at x = L0 "
                     "(a gate that is never removed), 'floor' at y = 0", _walls),
        "column": Key(True, bool, "-",
                      "the classic column [0, L0] x [0, H0] of granular particles; false: the "
                      "granular material is the scene's [[body]] tables alone, and L0, H0 stay "
                      "the scales of the run (t_b = sqrt(H0/g))"),
        "floor_length": Key(0.0, float, "m",
                            "length of the floor from x = 0 (without a left wall the floor "
                            "reaches as far to the left of the column as to its right); 0 "
                            "chooses L0*max(2 + 3*a^(2/3), 1 + 3*a), a = H0/L0",
                            nonneg),
        "lattice": Key("hex", str, "-", "initial particle lattice", None,
                       ("square", "hex")),
        "wall_layers": Key(2, int, "-", "layers of boundary particles in each wall",
                           lambda v: None if 1 <= v <= 6 else "must lie in 1..6"),
        "g": Key(9.81, float, "m/s^2", "gravitational acceleration", positive),
        "slope_deg": Key(0.0, float, "deg",
                         "inclination theta of the floor: gravity is turned by it in the "
                         "scene's frame, g = g (sin theta, -cos theta), so that the floor (y = 0) "
                         "slopes down towards +x (0: level)",
                         lambda v: None if -80 < v < 80 else "must lie in (-80, 80) degrees"),
        "outflow": Key(False, bool, "-",
                       "an open domain: grains that fall off the floor's ends (more than "
                       "h - skin/2 below its boundary particles) are removed at the next "
                       "neighbour-list rebuild and counted in /diagnostics/outflow; false: the "
                       "guard 'material left the domain' stops the run instead"),
        "periodic_x": Key(False, bool, "-",
                          "a periodic direction along the floor: the layer of length L0 and "
                          "its floor repeat with period L0 (rounded to a whole number of d), "
                          "the last strip's right neighbour is the first; walls must be "
                          "[\"floor\"]"),
        "velocity_x": Key(0.0, float, "m/s", "initial velocity of the column along x "
                          "(a column thrown at a wall; 0: released at rest)"),
        "velocity_y": Key(0.0, float, "m/s", "initial velocity of the column along y"),
        "channel_width": Key(0.0, float, "m",
                             "width W of a quasi-2-D channel: its two side walls, parallel to "
                             "the x-y plane, rub the flow with Coulomb friction (D20); 0 is "
                             "plane strain, no side walls", nonneg),
    },
    "material": {
        "model": Key("mu_i", str, "-",
                     "stress model: the elasto-viscoplastic mu(I) rheology of Jop et al. "
                     "(2006), the recommended default (docs/validation.md §6); the paper's "
                     "stationary hypoplastic deviator (4)/(17); or the elastic-perfectly-plastic "
                     "Drucker-Prager model of Bui et al. (2008)",
                     None, tuple(physics.STRESS_MODELS)),
        "rho_s": Key(2650.0, float, "kg/m^3", "grain (solid) density", positive),
        "porosity": Key(0.35, float, "-", "porosity; rho0 = (1 - porosity) rho_s", open01),
    },
    "sph": {
        "d": Key(0.78e-3, float, "m", "particle diameter = initial spacing", positive),
        "scheme": Key("full_stress", str, "-",
                      "discretisation: 'full_stress', the field's full-stress SPH (Wendland "
                      "C2 at h = 2.6 d, mass rho0 per unit area, no density floor, no "
                      "per-grain laws; docs/model.md D32), the recommended one, or 'paper', "
                      "the paper's (its combined kernel at h = 1.1 d, the lattice-calibrated "
                      "mass, D3): the scheme sets the defaults of the keys in "
                      "SCHEME_PRESETS that a scene leaves out", None,
                      ("full_stress", "paper")),
        "h_over_d": Key(1.1, float, "-", "smoothing length h = a_s d (support radius)",
                        lambda v: None if 1.0 < v <= 3.0 else "must lie in (1, 3]"),
        "cs": Key(600.0, float, "m/s", "sound speed Cs; B = rho0 Cs^2", positive),
        "cfl": Key(0.2, float, "-", "Courant number C_u", open01),
        "density": Key("continuity", str, "-",
                       "density from the continuity equation (1), or by summation (15) as "
                       "in the paper", None, tuple(physics.DENSITIES)),
        "gradient_correction": Key("auto", str, "-",
                                   "where gradients are multiplied by the inverse moment matrix: "
                                   "nowhere, in the strain rate only, or also in the momentum "
                                   "equation (symmetrised); auto is 'strain' for the elastic "
                                   "models (mu_i, drucker_prager), which need accurate strain "
                                   "rates, and 'none' for the paper's hypoplastic model",
                                   None, ("auto", "none", "strain", "all")),
        "alpha_visc": Key(0.01, float, "-", "Monaghan artificial viscosity a_mu", nonneg),
        "eps_visc": Key(0.001, float, "-", "artificial viscosity e_r", positive),
        "wall_viscosity": Key(True, bool, "-",
                              "Monaghan's viscosity also between a grain and a boundary "
                              "particle (at the boundary particle's velocity: at rest, or "
                              "mirrored with no-slip walls, D26); false: between grains only, "
                              "so that a wall's friction is the stress it carries (D35)"),
        "nonaffine_visc": Key(0.0, float, "-",
                              "viscosity zeta of the non-affine relative velocity of granular "
                              "pairs (D29; nu = zeta Cs h; 0: off): damps the motion the "
                              "velocity gradient does not see, not a uniform flow",
                              lambda v: None if 0 <= v <= 0.5 else "must lie in [0, 0.5]"),
        "verlet_reset": Key(50, int, "-", "a first-order Verlet step every this many steps",
                            lambda v: None if v >= 2 else "must be >= 2"),
        "skin_over_d": Key(0.3, float, "-", "neighbour-list skin, in units of d",
                           lambda v: None if 0 < v <= 2 else "must lie in (0, 2]"),
    },
    "time": {
        "tb_end": Key(4.0, float, "-", "end time in t_b = t / sqrt(H0/g)", positive),
        "diag_every": Key(100, int, "steps", "diagnostics every this many steps",
                          lambda v: None if v >= 1 else "must be >= 1"),
        "progress_s": Key(15.0, float, "s", "seconds between progress lines", positive),
        "max_steps": Key(0, int, "steps", "stop after this many steps (0: no limit)",
                         lambda v: None if v >= 0 else "must be >= 0"),
    },
    "output": {
        "path": Key("psph_run.h5", str, "-",
                    "HDF5 output file (when not given, an existing one is never replaced: "
                    "psph_run-1.h5, ... is used)"),
        "snapshot_every_tb": Key(0.5, float, "-", "snapshot interval in t_b", positive),
        "fields": Key(["all"], list, "-",
                      "derived fields written to each snapshot beside the state, for ParaView "
                      "and analysis (docs/output.md): velocity, stress, speed, sqrt_j2, mu, "
                      "strain_rate, inertial_number, yield; [\"all\"]: every one the stress "
                      "model defines; []: none (the snapshots stay restartable either way)",
                      lambda v: derived.check(v, None)),
    },
    "guards": guards.KEYS,
    "parallel": {
        "rebalance_threshold": Key(1.1, float, "-",
                                   "rebalance strips when max/mean owned count exceeds this",
                                   lambda v: None if v > 1 else "must be > 1"),
        "memory_gb": Key(0.0, float, "GB",
                         "memory the job may use, all ranks together; a scene that would "
                         "need more is refused before any allocation (0: this machine's)",
                         nonneg),
    },
}


#: The largest Courant number the full-stress scheme accepts (D32: the default scene at rest
#: at 0.4 and 0.5 alike, still moving at 0.55).
FULL_STRESS_CFL_MAX = 0.5

#: sph.scheme -> the defaults it sets, "section.key" -> value, for every key that no scene
#: file, data or override gives (docs/config.md; D32).  The full-stress scheme's per-grain
#: laws are off: its kernel keeps a grain's neighbours, which those laws stood in for.
SCHEME_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "full_stress": {"sph.kernel": "wendland_c2", "sph.h_over_d": 2.6, "scene.wall_layers": 3,
                    "sph.density_floor": False, "sph.pressure_dissipation": True,
                    "sph.deviator_dissipation": 0.01, "sph.cfl": 0.4,
                    "scene.wall_stress": "extrapolated",
                    "contact.friction": 0.0,
                    "contact.damping": 0.0, "sph.nonaffine_visc": 0.0,
                    "sph.wall_viscosity": False},
}


def _schema() -> dict[str, dict[str, Key]]:
    """The core keys with every component's declared keys added to their sections."""
    out = {sec: dict(keys) for sec, keys in CORE_SCHEMA.items()}
    for name, key in physics.declared_keys().items():
        sec, k = name.split(".", 1)
        out.setdefault(sec, {})
        if k in out[sec]:
            raise RuntimeError(f"{name} is declared by the core and by a component")
        out[sec][k] = key
    return out


#: Every key: section -> key -> :class:`Key` (the core's and the components').
SCHEMA = _schema()

#: Keys read whatever components are chosen: everything in the core schema.
CORE_KEYS = frozenset(f"{sec}.{k}" for sec, keys in CORE_SCHEMA.items() for k in keys)


class Config:
    """Resolved configuration: ``cfg.section.key`` access plus derived quantities.

    Parameters
    ----------
    values : dict
        ``{section: {key: value}}`` with every key of :data:`SCHEMA` present.
    """

    def __init__(self, values: dict[str, dict[str, Any]], explicit=frozenset(), boundaries=(),
                 bodies=()):
        self._values = values
        #: "section.key" names given by a file, data or override (not left at the default)
        self.explicit = frozenset(explicit)
        #: warning lines for keys given under an old name (set by :func:`load`)
        self.moved: tuple[str, ...] = ()
        #: the named rigid boundaries (``[[boundary]]`` tables, :mod:`psph.geometry`), in order
        self.boundaries = tuple(boundaries)
        #: the granular bodies (``[[body]]`` tables, :mod:`psph.geometry`), in order
        self.bodies = tuple(bodies)
        for sec, keys in values.items():
            setattr(self, sec, _Section(keys))

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """Return a deep copy of the resolved values."""
        return {s: dict(k) for s, k in self._values.items()}

    def to_toml(self) -> str:
        """Return the resolved configuration as TOML text (loadable by :func:`load`)."""
        lines = []
        for sec, keys in self._values.items():
            lines.append(f"[{sec}]")
            for k, v in keys.items():
                lines.append(f"{k} = {_toml_value(v)}")
            lines.append("")
        for tag, items in (("body", self.bodies), ("boundary", self.boundaries)):
            for b in items:
                lines.append(f"[[{tag}]]")
                for k, v in b.as_dict().items():
                    lines.append(f"{k} = {_toml_value(v)}")
                lines.append("")
        return "\n".join(lines)

    # Derived quantities used throughout (SI units).
    @property
    def rho0(self) -> float:
        """Neutral density rho0 = (1 - porosity) rho_s, kg/m^3."""
        return (1.0 - self.material.porosity) * self.material.rho_s

    @property
    def h(self) -> float:
        """Smoothing length (kernel support radius) h = a_s d, m."""
        return self.sph.h_over_d * self.sph.d

    @property
    def t_scale(self) -> float:
        """Time unit of t_b: sqrt(H0 / g), s."""
        return math.sqrt(self.scene.height / self.scene.g)

    @property
    def gravity(self) -> tuple[float, float]:
        """Gravity (g_x, g_y) in the scene's frame, m/s^2: g (sin theta, -cos theta)."""
        th = math.radians(self.scene.slope_deg)
        return self.scene.g * math.sin(th), -self.scene.g * math.cos(th)

    @property
    def halo_width(self) -> float:
        """Width of the ghost layer, m: 3h + skin (the density of the neighbours'
        neighbours, plus the motion the lists tolerate)."""
        return 3.0 * self.h + self.sph.skin_over_d * self.sph.d

    @property
    def period(self) -> float:
        """Period of a periodic x (``scene.periodic_x``), m (:func:`psph.domain.period`)."""
        return domain.period(self.scene.length, self.sph.d)

    @property
    def floor_length(self) -> float:
        """Floor length, m (:func:`psph.domain.floor_length`: the automatic choice when the
        key is 0)."""
        return domain.floor_length(self.scene, self.sph.d)


class _Section:
    def __init__(self, keys):
        self.__dict__.update(keys)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} as TOML")


def _coerce(source: str, sec: str, key: str, spec: Key, value: Any) -> Any:
    where = f"{source}: {sec}.{key} = {value!r}"
    if spec.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: must be finite")
    elif spec.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer")
    elif spec.kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false")
    elif spec.kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string")
    elif spec.kind is list:
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise ConfigError(f"{where}: expected a list of strings")
    if spec.choices is not None and value not in spec.choices:
        raise ConfigError(f"{where}: choose one of {', '.join(map(str, spec.choices))}")
    if spec.check is not None:
        msg = spec.check(value)
        if msg:
            raise ConfigError(f"{where}: {msg}")
    return value


def did_you_mean(word: str, known, section: str | None = None) -> str:
    """``"; did you mean X?"`` naming the closest of ``known`` to a misspelt ``word`` (a key
    of another section too, where ``section`` is given and it fits better), or ``""``."""
    import difflib
    # two letters swapped (sc for cs) first, then the closest by difflib's ratio
    near = [k for k in known if sorted(k) == sorted(word)] \
        or difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    if near:
        return f"; did you mean {section + '.' if section else ''}{near[0]}?"
    if section is not None:
        others = {k: s for s, keys in SCHEMA.items() if s != section for k in keys}
        near = difflib.get_close_matches(word, list(others), n=1, cutoff=0.8)
        if near:
            return f"; did you mean {others[near[0]]}.{near[0]}?"
    return ""


def missing_equals(text: str) -> str:
    """The one-line complaint about an override ``text`` without an ``=`` (``--set sph.d
    3e-3``)."""
    key = text.strip()
    hint = (f" (write --set {key}=VALUE, not --set {key} VALUE)"
            if key.isprintable() and " " not in key else "")
    return f"--set {text!r}: expected section.key=value with an '='{hint}"


def _parse_override(text: str):
    if "=" not in text:
        raise ConfigError(missing_equals(text))
    if "." not in text.split("=", 1)[0]:
        raise ConfigError(f"--set {text!r}: expected section.key=value")
    name, raw = text.split("=", 1)
    sec, key = name.strip().split(".", 1)
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word is a string
    return sec, key, value


def load(path: str | None = None, overrides: list[str] | tuple = (),
         data: dict | None = None, data_source: str = "data") -> Config:
    """Load and validate a configuration.

    Parameters
    ----------
    path : str or None
        TOML scene file; None uses the defaults only.
    overrides : list of str
        ``section.key=value`` strings applied after the file (TOML value syntax; a bare
        word is taken as a string).
    data : dict, optional
        Already-parsed ``{section: {key: value}}`` applied after the file, before overrides.
    data_source : str
        How messages name ``data``: ``"data"`` (the default) for stored or built-in
        settings, which are not the user's (never reported unused, renamed keys read
        silently: a run file's own configuration); another name (``"psph.run"``) for a
        user's dict, treated as a scene file's keys.

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        One line naming the file (or ``--set``), the key and the value.
    """
    values = {s: {k: spec.default for k, spec in keys.items()} for s, keys in SCHEMA.items()}
    layers = _layers(path, overrides, data, data_source)
    explicit, given = set(), set()
    #: one warning line per renamed or removed key given (psph.physics.RENAMED, REMOVED)
    moved: list[str] = []
    tables = {"boundary": (), "body": ()}
    for source, layer in layers:
        for sec, keys in layer.items():
            if sec in tables:
                tables[sec] = _tables(source, sec, keys)
                continue
            _apply(source, sec, keys, values, explicit, moved, given)
    for name, value in SCHEME_PRESETS[values["sph"]["scheme"]].items():
        if name not in given:
            ksec, key = name.split(".", 1)
            values[ksec][key] = value
    if values["sph"]["gradient_correction"] == "auto":
        # resolved here, so that the run file records the choice made
        values["sph"]["gradient_correction"] = \
            "none" if values["material"]["model"] == "hypoplastic" else "strain"
    bounds = [geometry.parse(src, k, t) for src, k, t in tables["boundary"]]
    bodies = [geometry.parse_body(src, k, t) for src, k, t in tables["body"]]
    cfg = Config(values, explicit, bounds, bodies)
    cfg.moved = tuple(moved)
    _check_consistency(cfg, path or ("--set" if overrides else "defaults"))
    return cfg


def _layers(path, overrides, data, data_source="data") -> list:
    """(source, {section: {key: value}}) of the scene file, the data and each override, in
    the order they apply."""
    layers = []
    if path is not None:
        try:
            with open(path, "rb") as fh:
                layers.append((path, tomllib.load(fh)))
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such scene file") from None
        except IsADirectoryError:
            raise ConfigError(f"{path}: is a directory, not a scene file") from None
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read the scene file ({exc.strerror})") from None
        except UnicodeDecodeError:
            raise ConfigError(f"{path}: not a text file (a scene file is UTF-8 TOML)") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: not valid TOML ({exc})") from None
        if not layers[-1][1]:
            raise ConfigError(f"{path}: the scene file holds no keys")
    if data is not None:
        layers.append((data_source, data))
    for text in overrides:
        sec, key, value = _parse_override(text)
        layers.append(("--set", {sec: {key: value}}))
    return layers


def _tables(source: str, sec: str, keys) -> list:
    """The ``[[boundary]]`` or ``[[body]]`` tables of one layer, as (source, index, table)
    (psph.geometry): a later layer's list replaces an earlier one's."""
    if source == "--set":
        raise ConfigError(f"--set: {sec} tables are [[{sec}]] tables of the scene "
                          f"file, not overrides")
    if not isinstance(keys, list):
        raise ConfigError(f"{source}: {sec} = {keys!r}: expected [[{sec}]] tables")
    return [(source, k, t) for k, t in enumerate(keys)]


def _apply(source: str, sec: str, keys, values: dict, explicit: set, moved: list,
           given: set) -> None:
    """Apply one section of a layer to ``values``, each key checked and coerced; note the
    keys a user gave in ``explicit``, every key a layer gave in ``given`` and the renamed
    ones in ``moved``."""
    if sec not in SCHEMA:
        raise ConfigError(f"{source}: unknown section [{sec}]"
                          f"{did_you_mean(sec, [*SCHEMA, 'boundary', 'body'])} "
                          f"(known: {', '.join(SCHEMA)})")
    if not isinstance(keys, dict):
        raise ConfigError(f"{source}: {sec} = {keys!r}: expected a [{sec}] table")
    for key, value in keys.items():
        name = _current_name(source, sec, key, value, moved)
        if name is None:
            continue
        ksec, key = name.split(".", 1)
        if key not in SCHEMA[ksec]:
            raise ConfigError(f"{source}: unknown key {sec}.{key} = {value!r}"
                              f"{did_you_mean(key, SCHEMA[sec], sec)} "
                              f"(known: {', '.join(SCHEMA[sec])})")
        values[ksec][key] = _coerce(source, ksec, key, SCHEMA[ksec][key], value)
        given.add(name)
        if source != "data":
            explicit.add(name)


def _current_name(source: str, sec: str, key: str, value, moved: list) -> str | None:
    """The name ``section.key`` under which ``sec.key`` is read now: its new name where it
    has moved (a warning line added to ``moved``, except from stored data: a run file's own
    configuration); None for a removed key left at off (warned), which a non-zero value
    makes a :class:`ConfigError`."""
    name = f"{sec}.{key}"
    if name in physics.RENAMED:
        new = physics.RENAMED[name]
        if source != "data":
            moved.append(f"psph: warning: {source}: {name} is now {new} (read as {new} = "
                         f"{value!r}); rename it")
        return new
    if name in physics.REMOVED:
        if value:
            raise ConfigError(f"{source}: {name} = {value!r}: {physics.REMOVED[name]}")
        if source != "data":
            moved.append(f"psph: warning: {source}: {name} is no longer a key (ignored): "
                         f"{physics.REMOVED[name]}")
        return None
    return name


def _check_consistency(cfg: Config, source: str) -> None:
    """Checks across keys: resolution against the column, floor against the column."""
    d, sc = cfg.sph.d, cfg.scene
    msg = derived.check(cfg.output.fields, cfg.material.model)
    if msg:
        raise ConfigError(f"{source}: output.fields = {cfg.output.fields!r}: {msg}")
    if d > min(sc.length, sc.height) / 8:
        raise ConfigError(f"{source}: sph.d = {d!r}: must be at most 1/8 of the column's "
                          f"smaller side ({min(sc.length, sc.height)!r} m) to resolve it")
    if cfg.sph.scheme == "full_stress" and cfg.sph.cfl > FULL_STRESS_CFL_MAX:
        raise ConfigError(f"{source}: sph.cfl = {cfg.sph.cfl!r}: the full-stress scheme's "
                          f"stress dissipation (D33) is a forward-Euler step, stable to "
                          f"{FULL_STRESS_CFL_MAX} (a column at 0.55 never comes to rest): use "
                          f"at most {FULL_STRESS_CFL_MAX}")
    if cfg.sph.scheme == "full_stress" and cfg.sph.density != "continuity":
        raise ConfigError(f"{source}: sph.density = {cfg.sph.density!r}: the full-stress "
                          f"scheme (sph.scheme) integrates the continuity equation; use "
                          f"\"continuity\"")
    if sc.periodic_x and sorted(sc.walls) != ["floor"]:
        raise ConfigError(f"{source}: scene.walls = {sc.walls!r}: a periodic x "
                          f"(scene.periodic_x) has no side walls: use [\"floor\"]")
    if sc.periodic_x and sc.floor_length and abs(sc.floor_length - cfg.period) > 1e-9:
        raise ConfigError(f"{source}: scene.floor_length = {sc.floor_length!r}: a periodic "
                          f"floor is the period, scene.length = {sc.length!r}: leave it 0")
    if sc.floor_length and sc.floor_length < sc.length:
        raise ConfigError(f"{source}: scene.floor_length = {sc.floor_length!r}: "
                          f"must be at least scene.length = {sc.length!r}")
    # a grain at a wall's face (its centre d/2 inside) must find boundary particles across
    # its whole support, h - d/2 beyond the face
    need = math.ceil(cfg.h / d - 0.5 - 1e-9)
    if sc.wall_layers < need:
        raise ConfigError(f"{source}: scene.wall_layers = {sc.wall_layers!r}: the walls are "
                          f"thinner than the kernel's reach past their face (h - d/2 = "
                          f"{cfg.h / d - 0.5:.3g} d): use at least {need}")
    for comp in physics.chosen(cfg):
        comp.check(cfg, source)
    _check_memory(cfg, source)
    # the geometry's particles are laid only once the memory check has passed
    _check_boundaries(cfg, source)
    if not sc.column and not cfg.bodies:
        raise ConfigError(f"{source}: scene.column = false: the scene has no granular "
                          f"material; give it [[body]] tables")
    if "floor" not in sc.walls and not cfg.boundaries:
        raise ConfigError(f"{source}: scene.walls = {sc.walls!r}: a floor is required (or "
                          f"named [[boundary]] tables to hold the sand)")
    if sc.periodic_x and (cfg.bodies or not sc.column):
        raise ConfigError(f"{source}: scene.periodic_x: a periodic layer is the column; it "
                          f"takes no [[body]] tables")
    from .scene import check_geometry
    msg = check_geometry(cfg)
    if msg:
        raise ConfigError(f"{source}: {msg}")
    _check_body_materials(cfg, source)


def _check_body_materials(cfg: Config, source: str) -> None:
    """A body's own material: with mu(I) only, mu_2 above its mu_s."""
    for b in cfg.bodies:
        if not b.material:
            continue
        where = f"{source}: body {b.name!r}: material"
        if cfg.material.model != "mu_i":
            raise ConfigError(f"{where}: a body's own material sets the mu(I) friction; "
                              f"material.model = {cfg.material.model!r} (use \"mu_i\")")
        own = {"mu_s": cfg.material.mu_s, "mu_2": cfg.material.mu_2, **dict(b.material)}
        if own["mu_2"] <= own["mu_s"]:
            raise ConfigError(f"{where}.mu_2 = {own['mu_2']!r}: must exceed its mu_s = "
                              f"{own['mu_s']!r} (mu(I) rises with I)")


def _check_memory(cfg: Config, source: str) -> None:
    """The particles the scene would lay fit the job's memory (before any is laid)."""
    n = particle_count(cfg)
    need = n * BYTES_PER_PARTICLE
    have = cfg.parallel.memory_gb * 1e9 or host_memory()
    if need > have:
        raise ConfigError(f"{source}: sph.d = {cfg.sph.d!r}: about {n:.3g} particles would "
                          f"need about {need / 1e9:.3g} GB of memory, more than the "
                          f"{have / 1e9:.3g} GB "
                          f"{'of parallel.memory_gb' if cfg.parallel.memory_gb else 'of this machine'}"
                          f" (a coarser sph.d, or parallel.memory_gb for a cluster job)")


def _check_boundaries(cfg: Config, source: str) -> None:
    """The named boundaries against the scene: unique names, thick enough for the kernel,
    clear of the column, none with a periodic x."""
    d, sc = cfg.sph.d, cfg.scene
    names = [b.name for b in cfg.boundaries]
    for b in cfg.boundaries:
        where = f"{source}: boundary {b.name!r}"
        if names.count(b.name) > 1:
            raise ConfigError(f"{where}: two boundaries have this name")
        if sc.periodic_x:
            raise ConfigError(f"{where}: a periodic x (scene.periodic_x) takes no named "
                              f"boundaries")
        # as for the walls: a grain at the face must find boundary particles across its
        # support, h - d/2 beyond the face
        reach = cfg.h - 0.5 * d
        if geometry.thickness(b, d, sc.wall_layers) < reach - 1e-12 or \
                b.shape == "rectangle" and geometry.thickness(b, d, sc.wall_layers) < d:
            raise ConfigError(f"{where}: {geometry.thickness(b, d, sc.wall_layers):.4g} m "
                              f"thick, too thin for the kernel (its reach past a face, h - d/2 "
                              f"= {reach:.4g} m, and at least d = {d:.4g} m)")
        if geometry.overlaps_box(geometry.points(b, d, sc.wall_layers),
                                 (0.0, 0.0, sc.length, sc.height)):
            raise ConfigError(f"{where}: overlaps the column [0, {sc.length!r}] x "
                              f"[0, {sc.height!r}] m")


def check_ranks(cfg: Config, size: int) -> str | None:
    """The one-line error of a configuration that cannot run on ``size`` ranks, or None:
    a periodic x needs each strip two halo widths wide
    (:func:`psph.decomposition.min_period`)."""
    if not cfg.scene.periodic_x:
        return None
    from .decomposition import min_period
    need = min_period(cfg.halo_width, size)
    if cfg.period < need - 1e-12:
        return (f"scene.length = {cfg.scene.length!r}: a periodic x on {size} rank(s) needs a "
                f"period of at least {need:.4g} m (two halo widths, 3h + skin = "
                f"{cfg.halo_width:.4g} m, per strip)")
    return None


#: Memory a run holds per particle, bytes: measured 580-640 B at 1.5e5-5.9e5 particles
#: (peak resident size against particle count, one rank), rounded up.
BYTES_PER_PARTICLE = 700


def particle_count(cfg: Config) -> float:
    """The number of particles the scene will hold, granular and boundary, from the keys
    alone (no allocation)."""
    sc, d = cfg.scene, cfg.sph.d
    rows = sc.height / d if sc.lattice == "square" else sc.height / (d * math.sqrt(3.0) / 2.0)
    granular = (sc.length / d) * max(1.0, rows) if sc.column else 0.0
    for body in cfg.bodies:
        granular += abs(geometry.polygon_area(body.polygon)) / (d * d * (
            1.0 if sc.lattice == "square" else math.sqrt(3.0) / 2.0))
    walls = sum(w in sc.walls for w in ("left", "right"))
    free = 2.0 if "left" not in sc.walls else 1.0
    boundary = sc.wall_layers * (free * max(cfg.floor_length, sc.length) / d + 2 * sc.wall_layers
                                 + walls * 1.2 * sc.height / d)
    for b in cfg.boundaries:
        if b.shape == "rectangle":
            (x0, y0), (x1, y1) = b.points
            boundary += max(1.0, abs(x1 - x0) / d) * max(1.0, abs(y1 - y0) / d)
        else:
            length = sum(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(b.points, b.points[1:]))
            boundary += (length / d + 1.0) * geometry.layers_of(b, sc.wall_layers)
    return float(granular + boundary)


def host_memory() -> float:
    """Physical memory of this machine, bytes."""
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def unused_keys(cfg: Config) -> list[str]:
    """One warning line per key given under a name it no longer has (renamed or removed),
    then one per key given explicitly that none of the chosen components reads.

    The run goes on (so that ``--set material.model=...`` on an existing scene still runs);
    each line names the key and the components that would read it.
    """
    lines = list(cfg.moved)
    used = set(CORE_KEYS)
    for comp in physics.chosen(cfg):
        used.update(comp.uses)
    for comp in physics.all_components():
        used.update(comp.switch)
    for name in sorted(cfg.explicit - used):
        readers = sorted({c.name for c in physics.all_components() if name in c.uses})
        sec, key = name.split(".", 1)
        value = getattr(getattr(cfg, sec), key)
        lines.append(f"psph: warning: {name} = {value!r} is not used by this run's physics "
                     f"(it is read by: {', '.join(readers)})")
    return lines


def describe_schema() -> str:
    """Return a Markdown table of every key and who reads it (drives docs/config.md)."""
    rows = ["| key | default | unit | meaning | read by |", "|---|---|---|---|---|"]
    for sec, keys in SCHEMA.items():
        for k, spec in keys.items():
            name = f"{sec}.{k}"
            choices = f" ({' / '.join(spec.choices)})" if spec.choices else ""
            readers = "core" if name in CORE_KEYS else ", ".join(
                sorted({c.name for c in physics.all_components() if name in c.uses}))
            rows.append(f"| `{name}` | `{_toml_value(spec.default)}` | {spec.unit} | "
                        f"{spec.doc}{choices} | {readers} |")
    return "\n".join(rows)
