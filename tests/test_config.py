"""Scene configuration: defaults, overrides, validation, round trip."""
import os

import pytest

from psph.config import SCHEMA, ConfigError, describe_schema, load, unused_keys

RUN_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "run")


def test_defaults_resolve_and_derived_values():
    cfg = load()
    assert cfg.sph.scheme == "full_stress"
    assert cfg.rho0 == pytest.approx(0.65 * 2650.0)
    assert cfg.h == pytest.approx(2.6 * 0.78e-3)
    assert load(None, ['sph.scheme="paper"']).h == pytest.approx(1.1 * 0.78e-3)
    assert cfg.t_scale == pytest.approx((0.05 / 9.81) ** 0.5)


def test_required_keys_exist():
    names = {f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys}
    for key in ["scene.length", "scene.height", "scene.walls", "material.model",
                "material.rho_s", "material.porosity", "material.phi_deg", "material.cohesion",
                "material.c0", "sph.d", "sph.h_over_d", "sph.cs", "sph.cfl", "sph.kernel",
                "time.tb_end", "output.path", "output.snapshot_every_tb"]:
        assert key in names


@pytest.mark.parametrize("override, words", [
    ("material.phi_deg=95", "material.phi_deg"),
    ("material.phi_deg=0", "(0, 90)"),
    ("material.porosity=1.2", "material.porosity"),
    ("scene.length=-1", "must be > 0"),
    ("sph.d=0.02", "sph.d"),
    ("sph.kernel=cubic", "choose one of"),
    ("sph.bogus=1", "unknown key sph.bogus"),
    ("nosuch.key=1", "unknown section"),
    ("sph.cs=fast", "expected a number"),
    ("scene.walls=[\"left\"]", "floor"),
    ("contact.friction=-0.1", "must be >= 0"),
])
def test_invalid_values_name_key_and_value(override, words):
    with pytest.raises(ConfigError) as exc:
        load(None, [override])
    msg = str(exc.value)
    assert words in msg and "\n" not in msg
    assert "--set" in msg or "defaults" in msg


def test_file_errors_name_the_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[material]\nporosity = 0.0\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: material\.porosity = 0\.0"):
        load(str(f))
    with pytest.raises(ConfigError, match="no such scene file"):
        load(str(tmp_path / "missing.toml"))


def test_override_beats_file_and_round_trip(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[sph]\ncs = 50.0\nd = 2e-3\n")
    cfg = load(str(f), ["sph.cs=40", "scene.walls=[\"left\", \"right\", \"floor\"]"])
    assert cfg.sph.cs == 40.0 and cfg.sph.d == 2e-3
    assert cfg.scene.walls == ["left", "right", "floor"]
    g = tmp_path / "resolved.toml"
    g.write_text(cfg.to_toml())
    assert load(str(g)).as_dict() == cfg.as_dict()


def test_schema_table_lists_every_key():
    table = describe_schema()
    assert table.count("\n") + 1 == 2 + sum(len(k) for k in SCHEMA.values())


@pytest.mark.parametrize("overrides, words", [
    (["material.model=\"drucker_prager\"", "material.psi_deg=30"], "must not exceed"),
    (["material.model=\"drucker_prager\"", "material.k0=1.5"], "(0, 1]"),
])
def test_dilatancy_and_k0_checks(overrides, words):
    with pytest.raises(ConfigError) as exc:
        load(None, overrides)
    assert words in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("overrides, unused, reader", [
    # keys of another model than the chosen one: one warning line each, naming the readers
    (["material.model=\"drucker_prager\"", "material.c0=0.2"], ["material.c0"],
     "hypoplastic (stationary)"),
    (["material.psi_deg=5"], ["material.psi_deg"], "drucker_prager"),
    (["material.model=\"hypoplastic\"", "material.k0=0.5"], ["material.k0"],
     "hypoplastic (maxwell)"),
    (["material.model=\"hypoplastic\"", "material.deviator=\"maxwell\"",
      "material.visc_cap=1.0"], ["material.visc_cap"], "hypoplastic (stationary)"),
    (["material.mu_s=0.5"], [], ""),
    (["material.model=\"drucker_prager\"", "material.deviator=\"paper\"",
      "material.visc_cap=1.0"], ["material.deviator", "material.visc_cap"], "hypoplastic"),
    (["sph.scheme=\"paper\"", "sph.density=\"summation\"", "sph.density_floor=false"],
     ["sph.density_floor"], "continuity density"),
    (["scene.side_wall_friction_deg=20"], ["scene.side_wall_friction_deg"],
     "side-wall friction"),
])
def test_keys_the_chosen_components_do_not_use_are_reported(overrides, unused, reader):
    cfg = load(None, overrides)
    lines = unused_keys(cfg)
    assert len(lines) == len(unused)
    for line, key in zip(lines, unused):
        assert line.startswith("psph: warning: " + key) and "\n" not in line
        assert reader in line


def test_keys_the_chosen_components_use_are_not_reported():
    cfg = load(None, ["material.model=\"drucker_prager\"", "material.psi_deg=5",
                      "material.k0=0.7", "material.phi_deg=30", "sph.d=2e-3",
                      "scene.channel_width=0.1", "scene.side_wall_friction_deg=20"])
    assert unused_keys(cfg) == []
    # keys from a defaults layer (the built-in scene) are not the user's: never reported
    cfg = load(None, [], data={"material": {"deviator": "maxwell", "visc_cap": 2.0}})
    assert unused_keys(cfg) == []
    # a component turned off by its own switch key: the key was read, to decide
    cfg = load(None, ["contact.friction=0.0", "contact.damping=0.0",
                      "scene.channel_width=0.0"])
    assert unused_keys(cfg) == []


def test_every_key_is_read_by_the_core_or_a_component():
    from psph import physics
    from psph.config import CORE_KEYS
    readers = set(CORE_KEYS).union(*(c.uses for c in physics.all_components()))
    assert readers == {f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys}


@pytest.mark.parametrize("name", sorted(os.listdir(RUN_DIR)))
def test_scene_files_load(name):
    # every shipped scene is valid and names its own output file
    cfg = load(os.path.join(RUN_DIR, name))
    assert cfg.output.path == name.replace(".toml", ".h5")


def test_walls_thinner_than_the_kernel_are_refused():
    # h - d/2 past the face must be covered: 1 layer for h = 1.1 d and 1.3 d, 3 for 2.6 d
    paper = 'sph.scheme="paper"'
    load(None, [paper, "scene.wall_layers=1"])
    load(None, [paper, "scene.wall_layers=1", "sph.h_over_d=1.3"])
    with pytest.raises(ConfigError, match="scene.wall_layers = 2: .* at least 3"):
        load(None, [paper, "sph.h_over_d=2.6"])
    load(None, [paper, "sph.h_over_d=2.6", "scene.wall_layers=3"])
    # the full-stress scheme's 2.6 d and 3 layers by default; 2 are refused
    load(None)
    with pytest.raises(ConfigError, match="scene.wall_layers = 2: .* at least 3"):
        load(None, ["scene.wall_layers=2"])


def test_the_recommended_model_is_the_default_and_auto_picks_its_correction():
    cfg = load(None)
    assert cfg.material.model == "mu_i" and cfg.sph.gradient_correction == "strain"
    assert load(None, ['material.model="drucker_prager"']).sph.gradient_correction == "strain"
    # the paper's model as printed has no correction, and an explicit choice stands
    assert load(None, ['material.model="hypoplastic"']).sph.gradient_correction == "none"
    assert load(None, ['sph.gradient_correction="none"']).sph.gradient_correction == "none"
    paper = load(os.path.join(RUN_DIR, "paper_column.toml"))
    assert paper.material.model == "hypoplastic" and paper.sph.gradient_correction == "none"
    assert paper.material.deviator == "implicit"


def test_the_full_stress_scheme_sets_its_defaults_and_a_given_key_wins(tmp_path):
    """sph.scheme chooses the defaults of its discretisation (SCHEME_PRESETS); a key that the
    scene or an override gives is kept; the resolved configuration reloads to the same
    values (a restart's stored configuration is not re-preset)."""
    paper = load(None, ["sph.scheme=\"paper\""])
    assert (paper.sph.kernel, paper.sph.h_over_d, paper.scene.wall_layers) == \
        ("normalised", 1.1, 2)
    assert load().as_dict() == load(None, ["sph.scheme=\"full_stress\""]).as_dict()
    full = load(None, ["sph.scheme=\"full_stress\""])
    assert (full.sph.kernel, full.sph.h_over_d, full.scene.wall_layers) == \
        ("wendland_c2", 2.6, 3)
    assert not full.sph.density_floor
    assert full.contact.friction == 0.0 and full.contact.damping == 0.0
    assert full.sph.nonaffine_visc == 0.0
    # D35: Monaghan's viscosity between grains only in the full-stress scheme, across the
    # walls too in the paper's
    assert not full.sph.wall_viscosity and paper.sph.wall_viscosity
    mine = load(None, ["sph.scheme=\"full_stress\"", "sph.h_over_d=2.0",
                       "contact.friction=0.3", "sph.wall_viscosity=true"])
    assert mine.sph.h_over_d == 2.0 and mine.contact.friction == 0.3
    assert mine.sph.wall_viscosity
    assert mine.sph.kernel == "wendland_c2"
    again = load(None, data=mine.as_dict())
    assert again.as_dict() == mine.as_dict()


def test_the_full_stress_scheme_refuses_a_courant_number_past_its_stability():
    load(None, ["sph.cfl=0.5"])
    load(None, ['sph.scheme="paper"', "sph.cfl=0.9"])
    with pytest.raises(ConfigError, match="sph.cfl = 0.55: .*at most 0.5") as exc:
        load(None, ["sph.cfl=0.55"])
    assert "\n" not in str(exc.value)


def test_the_full_stress_scheme_refuses_summation_density():
    with pytest.raises(ConfigError, match="sph.density = 'summation'.*continuity"):
        load(None, ["sph.scheme=\"full_stress\"", "sph.density=\"summation\""])


def test_the_default_scene_of_the_full_stress_scheme_has_no_per_grain_law():
    from psph.cli import DEFAULT_SCENE, default_scene
    assert default_scene(["sph.scheme=paper"]) is DEFAULT_SCENE
    assert default_scene([]) == default_scene(["sph.scheme=full_stress"])
    for sets in ([], ["sph.scheme=full_stress"]):
        cfg = load(None, sets, data=default_scene(sets))
        assert cfg.sph.nonaffine_visc == 0.0 and cfg.sph.d == DEFAULT_SCENE["sph"]["d"]
        assert cfg.contact.friction == 0.0 and cfg.contact.damping == 0.0


def test_every_scheme_preset_is_a_valid_value_of_its_key():
    from psph.config import SCHEME_PRESETS, _coerce
    assert set(SCHEME_PRESETS) == set(SCHEMA["sph"]["scheme"].choices)
    for scheme, keys in SCHEME_PRESETS.items():
        for name, value in keys.items():
            sec, key = name.split(".", 1)
            assert _coerce("preset", sec, key, SCHEMA[sec][key], value) == value, name


def test_the_wendland_kernel_refuses_summation_density():
    with pytest.raises(ConfigError, match="sph.density = 'summation'.*continuity"):
        load(None, ["sph.kernel=\"wendland_c2\"", "sph.h_over_d=2.6", "scene.wall_layers=3",
              "sph.density=\"summation\""])


def test_the_wendland_kernel_refuses_a_short_support_from_a_scene_file():
    """A scene written for the paper's scheme (run/bui2008.toml: h = 1.3 d) run with the
    full-stress scheme keeps its own h (presets fill only keys no layer gives), which would
    leave Wendland's kernel six neighbours: refused, naming the key and the file."""
    path = os.path.join(RUN_DIR, "bui2008.toml")
    with pytest.raises(ConfigError, match=r"bui2008.toml.*sph.h_over_d = 1.3.*at least 2 d"):
        load(path, ['sph.scheme="full_stress"'])
    cfg = load(path, ['sph.scheme="full_stress"', "sph.h_over_d=2.6"])
    assert cfg.sph.kernel == "wendland_c2" and cfg.h == pytest.approx(2.6 * cfg.sph.d)


def test_the_deviators_dissipation_across_walls_without_a_wall_deviator_is_refused():
    # D33 across the walls reads the walls' deviator: walls that carry none are refused
    with pytest.raises(ConfigError, match=r"sph\.deviator_dissipation_walls = True: needs walls"):
        load(None, ["sph.deviator_dissipation_walls=true", 'scene.wall_stress="pressure"'])
    assert load(None, ["sph.deviator_dissipation_walls=true"]).sph.deviator_dissipation_walls
