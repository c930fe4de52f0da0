"""The shape of the code (docs/architecture.md, "Conventions"): every numba entry point
takes at most 12 arguments (the particles, the lists and the constants come as records), and
no function of the package or its scripts is longer than 60 lines.  Measured on the source
with ``ast``."""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
MAX_ARGS = 12
MAX_LINES = 60


def functions(folder):
    """(path, function node) of every function defined under ``folder``."""
    for path in sorted((ROOT / folder).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path.relative_to(ROOT), node


def is_numba(node) -> bool:
    """Whether a decorator of ``node`` is numba's ``njit`` or ``jit`` (bare or called)."""
    for dec in node.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def n_args(node) -> int:
    a = node.args
    return len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + bool(a.vararg) + \
        bool(a.kwarg)


def test_the_measure_sees_numba_kernels_and_counts_their_arguments():
    src = ("import numba as nb\n@nb.njit(cache=True)\ndef f(a, b, *c):\n    return a\n"
           "@nb.njit\ndef g(x):\n    return x\ndef h(y):\n    return y\n")
    nodes = {n.name: n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.FunctionDef)}
    assert is_numba(nodes["f"]) and is_numba(nodes["g"]) and not is_numba(nodes["h"])
    assert n_args(nodes["f"]) == 3


def test_every_numba_entry_point_takes_at_most_12_arguments():
    kernels = [(p, n) for p, n in functions("psph") if is_numba(n)]
    assert len(kernels) > 30
    over = [f"{p}:{n.lineno} {n.name} ({n_args(n)})" for p, n in kernels if n_args(n) > MAX_ARGS]
    assert not over, "over 12 arguments: " + ", ".join(over)


@pytest.mark.parametrize("folder", ["psph", "scripts"])
def test_no_function_is_over_60_lines(folder):
    long = [f"{p}:{n.lineno} {n.name} ({n.end_lineno - n.lineno + 1})"
            for p, n in functions(folder) if n.end_lineno - n.lineno + 1 > MAX_LINES]
    assert not long, "over 60 lines: " + ", ".join(long)


@pytest.mark.parametrize("folder", ["psph", "scripts", "tests"])
def test_nothing_edits_sys_path(folder):
    # the scripts find psph installed and one another beside them; the tests find the
    # scripts through pytest's pythonpath (pyproject.toml)
    edits = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            f = node.func if isinstance(node, ast.Call) else None
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Attribute) \
                    and f.value.attr == "path" and getattr(f.value.value, "id", "") == "sys":
                edits.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not edits, "sys.path edited: " + ", ".join(edits)
