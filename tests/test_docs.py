"""The generated reference pages match the registries they are generated from."""
import os

from psph import docs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_generated_pages_are_current():
    for name, text in (("config.md", docs.config_page()), ("output.md", docs.output_page())):
        with open(os.path.join(ROOT, "docs", name)) as fh:
            assert fh.read() == text, f"docs/{name} is stale: run python -m psph.docs"


def test_model_page_names_functions_that_exist():
    import importlib
    import re
    with open(os.path.join(ROOT, "docs", "model.md")) as fh:
        text = fh.read()
    names = set(re.findall(r"`(kernels|operators|integrator|diagnostics|physics\.\w+)\.(\w+)`", text))
    names |= {("scene", f) for f in ("build", "initial_density", "lattice_kernel_sum")}
    assert len(names) > 15
    for mod, fn in names:
        assert hasattr(importlib.import_module(f"psph.{mod}"), fn), f"{mod}.{fn}"
    for eq in ["(1)", "(2)", "(3)", "(4)", "(5)", "(6)", "(7)", "(8)", "(12)", "(13)", "(14)",
               "(15)", "(16)", "(17)", "(18)", "(19)"]:
        assert eq in text
