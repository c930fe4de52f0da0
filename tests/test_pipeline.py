"""The step as a declared pipeline (psph.pipeline, psph.schemes): a scheme whose pass reads
a buffer before its writer is refused when it is built, a view ends when its storage is
written, and the schemes the configurations assemble pass the check with the passes in the
order the physics needs."""
import pytest

from psph.config import load
from psph.integrator import step_scheme
from psph.pipeline import Pass, Scheme, SchemeError, check


def noop(st):
    pass


def test_a_pass_that_reads_a_buffer_before_its_writer_is_refused():
    density = Pass("density", "pair", ("x", "lists"), ("fw", "drho"), noop)
    momentum = Pass("momentum", "force", ("x", "fw", "p"), ("acc", "push"), noop)
    eos = Pass("pressure", "local", ("rho",), ("vol", "p"), noop)
    Scheme("fine", [density, eos, momentum])
    with pytest.raises(SchemeError, match="pass 'momentum' reads 'p' before any pass writes it"):
        Scheme("wrong", [density, momentum, eos])


def test_a_view_ends_when_another_pass_writes_its_storage():
    # the contact law reads the momentum equation's push: after a body force has added to
    # the acceleration, the push is gone
    momentum = Pass("momentum", "force", ("x",), ("acc", "push"), noop)
    friction = Pass("side walls", "correction", ("acc",), ("acc",), noop)
    contact = Pass("contact", "correction", ("push",), ("accd",), noop)
    check("fine", [momentum, contact, friction])
    with pytest.raises(SchemeError, match="'contact' reads 'push' which 'side walls' ended"):
        check("wrong", [momentum, friction, contact])
    # the walls at rest are a view of the walls' velocity that a no-slip wall changes
    wall = Pass("no-slip wall velocity", "pair", ("v",), ("v_wall",), noop)
    with pytest.raises(SchemeError, match="reads 'v_rest'"):
        check("wrong", [wall, Pass("contact", "correction", ("v_rest",), ("accd",), noop)])


def test_an_unknown_stage_is_refused():
    with pytest.raises(SchemeError, match="stage 'forces'"):
        Pass("momentum", "forces", (), (), noop)


@pytest.mark.parametrize("sets", [
    [],
    ['sph.scheme="paper"'],
    ['sph.scheme="paper"', 'material.model="hypoplastic"', "contact.friction=0.0",
     "contact.damping=0.0"],
    ['sph.scheme="paper"', 'sph.density="summation"', 'sph.gradient_correction="all"'],
    ['scene.wall_velocity="no_slip"', "sph.nonaffine_visc=0.05", "scene.channel_width=0.1",
     'material.model="drucker_prager"', "material.psi_deg=10.0"],
    ['sph.scheme="paper"', 'scene.wall_velocity="no_slip"', "sph.nonaffine_visc=0.05",
     "scene.channel_width=0.1", 'material.model="drucker_prager"', "material.psi_deg=10.0"],
])
def test_every_assembled_scheme_passes_its_check_in_the_physics_order(sets):
    scheme = step_scheme(load(None, sets))
    names = [ps.name for ps in scheme.passes]
    assert names[0] == "kernel and density" and "momentum" in names and "Verlet" in names
    stages = [ps.stage for ps in scheme.passes]
    # the integration comes last, after every pass that makes the accelerations
    assert set(stages[stages.index("integrate"):]) == {"integrate"}
    assert stages.index("integrate") > names.index("momentum")
    if "contact" in names:
        assert names.index("momentum") < names.index("contact")
        if "side-wall friction" in names:
            assert names.index("contact") < names.index("side-wall friction")
