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


def _section(text, heading):
    """The lines of a markdown section, from its heading to the next heading of its level."""
    lines = text.splitlines()
    start = lines.index(heading)
    level = heading.split(" ")[0]
    end = next((k for k in range(start + 1, len(lines))
                if lines[k].startswith(level + " ")), len(lines))
    return lines[start + 1:end]


def test_the_readme_quick_start_is_short_and_plain():
    import re
    with open(os.path.join(ROOT, "README.md")) as fh:
        text = fh.read()
    quick = _section(text, "## Quick start")
    assert len(quick) < 15
    body = "\n".join(quick)
    assert not re.search(r"\bD\d+\b", body), "decision codes in the quick start"
    assert "bash scripts/setup.sh && mpirun -n 2 .venv/bin/python -m psph" in body
    assert "bash scripts/test.sh" in body
    assert "plane strain" in text.split("## Quick start")[0]
    assert "## Viewing in ParaView" in text


def test_the_validation_page_is_a_reference_with_its_summary_first():
    with open(os.path.join(ROOT, "docs", "validation.md")) as fh:
        text = fh.read()
    lines = text.splitlines()
    assert len(lines) < 500
    headings = [ln for ln in lines if ln.startswith("## ")]
    assert headings[0] == "## Summary"
    summary = _section(text, "## Summary")
    rows = [ln for ln in summary if ln.startswith("| ") and not ln.startswith("| §")]
    assert len(rows) >= 12 and all(ln.count("|") >= 7 for ln in rows)
    # every row names its command
    assert all("`" in ln.split("|")[-2] for ln in rows[1:])


def test_the_numba_cache_follows_every_source_file(tmp_path, monkeypatch):
    """An edit anywhere in the package, psph/physics/ included, names a new cache folder."""
    import shutil
    import psph
    copy = tmp_path / "psph"
    shutil.copytree(os.path.dirname(psph.__file__), copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    spec_file = copy / "__init__.py"

    loads = []

    def cache_dir():
        import importlib.util
        import sys
        name = f"psph_copy{len(loads)}"        # a fresh package each time
        loads.append(name)
        spec = importlib.util.spec_from_file_location(name, spec_file,
                                                      submodule_search_locations=[str(copy)])
        mod = importlib.util.module_from_spec(spec)
        monkeypatch.setenv("NUMBA_CACHE_DIR", "unused")   # the import must not change it
        monkeypatch.setitem(sys.modules, name, mod)
        spec.loader.exec_module(mod)
        return mod._numba_cache_dir()

    before = cache_dir()
    target = copy / "physics" / "mu_i.py"
    target.write_text(target.read_text() + "\n# an edit\n")
    after = cache_dir()
    assert before != after and os.path.basename(after).startswith("numba-")
    (copy / "driver.py").write_text((copy / "driver.py").read_text() + "\n# another\n")
    assert cache_dir() not in (before, after)
