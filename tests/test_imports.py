"""The package's modules import one another without a circle, at module level or deferred
inside functions (imports under ``if TYPE_CHECKING:`` are never run and do not count)."""
import ast
import os

import psph

PKG = os.path.dirname(os.path.abspath(psph.__file__))


def modules() -> dict:
    """Dotted module name -> file, for every module of the package."""
    out = {}
    for folder, _, files in os.walk(PKG):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(folder, f)
                rel = os.path.relpath(path, os.path.dirname(PKG))[:-3].replace(os.sep, ".")
                out[rel[: -len(".__init__")] if rel.endswith(".__init__") else rel] = path
    return out


def run_imports(tree):
    """The import statements of a module that can run: everywhere but in the bodies of
    ``if TYPE_CHECKING:`` blocks."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) \
                and node.test.id == "TYPE_CHECKING":
            skip.update(id(n) for b in node.body for n in ast.walk(b))
    return [n for n in ast.walk(tree)
            if isinstance(n, (ast.Import, ast.ImportFrom)) and id(n) not in skip]


def graph() -> dict:
    """Module -> the package's modules it imports."""
    mods = modules()
    out = {}
    for name, path in mods.items():
        package = name if path.endswith("__init__.py") else name.rsplit(".", 1)[0]
        deps = set()
        with open(path) as fh:
            tree = ast.parse(fh.read())
        for node in run_imports(tree):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in mods)
                continue
            base = node.module or ""
            if node.level:
                up = package
                for _ in range(node.level - 1):
                    up = up.rsplit(".", 1)[0]
                base = up + ("." + node.module if node.module else "")
            if base not in mods:
                continue
            subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in mods]
            deps.update(subs)
            if len(subs) < len(node.names):     # names defined in the module itself
                deps.add(base)
        out[name] = deps - {name}
    return out


def find_cycle(g: dict):
    """One import circle of ``g`` as a list of modules, or None."""
    state = {}

    def visit(m, path):
        state[m] = 1
        for n in sorted(g[m]):
            if state.get(n) == 1:
                return path[path.index(n):] + [n]
            if n not in state:
                found = visit(n, path + [n])
                if found:
                    return found
        state[m] = 2
        return None

    for m in sorted(g):
        if m not in state:
            found = visit(m, [m])
            if found:
                return found
    return None


def test_no_module_imports_itself_through_others():
    g = graph()
    assert len(g) > 30 and "psph.physics.wall_faces" in g
    assert "psph.domain" in g["psph.physics.wall_faces"]      # the walker sees deferred ones
    assert "psph.scene" in g["psph.config"]                    # (check_geometry, in a function)
    cycle = find_cycle(g)
    assert cycle is None, " -> ".join(cycle)


def test_the_walker_finds_a_circle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
    tree = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import x\n"
                     "def f():\n    import y\n")
    names = [a.name for n in run_imports(tree) if isinstance(n, ast.Import) for a in n.names]
    assert names == ["y"]
