"""Bad input, fuzzed (hypothesis, fixed seed): ``--set`` values and scene files of every kind
(wrong types, out-of-range values, unknown keys, empty and binary files, huge or degenerate
geometry) each give one line on stderr and exit status 2, never a traceback, before any work
and without touching an existing output file.  The same examples run on 1 rank (serial
suite) and on every rank of an MPI run (pytest-mpi): only rank 0 prints.

Every example names an existing output file, so an input that happens to be valid still
stops before a run, on "output exists" (one line, status 2): whatever the input, the run
stops with one line and the file is untouched.  The distinct error lines seen are printed at
the end (``-s``).
"""
import os
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from psph.cli import main
from psph.config import SCHEMA

EXAMPLES = 300
KNOWN = [f"{sec}.{k}" for sec, keys in SCHEMA.items() for k in keys]
#: normalised error lines seen, over all the examples of this process
SEEN: set[str] = set()


def toml_value():
    """A TOML value of any kind, as text, including extreme and non-finite numbers."""
    return st.one_of(
        st.integers(min_value=-10 ** 30, max_value=10 ** 30).map(str),
        st.floats(allow_nan=True, allow_infinity=True).map(
            lambda f: {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(f), repr(f))),
        st.sampled_from(["0", "-1", "1e-300", "1e300", "-0.0", "1e-9", "1e9", "true",
                         "false", "[]", "{}", '""', '["floor"]', '["roof"]', "[1, 2]"]),
        st.booleans().map(lambda b: "true" if b else "false"),
        st.text(max_size=12).map(lambda s: '"' + s.replace("\\", "").replace('"', "") + '"'),
        st.lists(st.sampled_from(['"left"', '"floor"', '"right"', "1", '"x"']),
                 max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]"),
        st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12),
    )


def key_name():
    """A known key, a misspelt one, an unknown section, or no section at all."""
    return st.one_of(
        st.sampled_from(KNOWN),
        st.sampled_from(KNOWN).map(lambda k: k + "x"),
        st.from_regex(r"[a-z]{1,6}\.[a-z_]{1,8}", fullmatch=True),
        st.from_regex(r"[a-z_]{1,8}", fullmatch=True),
    )


def geometry():
    """Huge or degenerate geometry, set together: particle size and column sides from
    1e-7 to 1e7 m (a column of 10^9 particles and more, or one particle wide)."""
    size = st.integers(min_value=-7, max_value=7).map(lambda e: repr(10.0 ** e))
    return st.fixed_dictionaries({}, optional={
        "sph.d": size, "scene.length": size, "scene.height": size,
        "scene.floor_length": size, "scene.wall_layers": st.integers(-2, 9).map(str),
    }).map(lambda kv: [f"{k}={v}" for k, v in kv.items()])


def overrides():
    one = st.one_of(
        st.tuples(key_name(), toml_value()).map(lambda kv: [f"{kv[0]}={kv[1]}"]),
        st.tuples(st.sampled_from(KNOWN), toml_value()).map(lambda kv: [f"{kv[0]}={kv[1]}"]),
        geometry(),
        st.text(max_size=20).map(lambda t: [t]),      # not even section.key=value
    )
    return st.lists(one, min_size=1, max_size=2).map(lambda ls: sum(ls, []))


def scene_text():
    """A scene file's bytes: empty, binary, broken TOML, or TOML with bad tables."""
    table = st.dictionaries(st.sampled_from(list(SCHEMA) + ["bogus", "Scene"]),
                            st.dictionaries(st.from_regex(r"[a-z_]{1,12}", fullmatch=True)
                                            | st.sampled_from([k.split(".")[1] for k in KNOWN]),
                                            toml_value(), max_size=3),
                            max_size=3)

    def render(doc):
        out = []
        for sec, keys in doc.items():
            out.append(f"[{sec}]")
            out.extend(f"{k} = {v}" for k, v in keys.items())
        return "\n".join(out).encode("utf-8", "surrogatepass")

    return st.one_of(
        st.just(b""), st.just(b"# only a comment\n"), st.binary(max_size=64),
        st.just(b"\x00\xff\xfe\x00binary"), table.map(render),
        st.text(max_size=40).map(lambda s: s.encode("utf-8", "surrogatepass")),
    )


def geometry_tables():
    """Scene files of [[body]] and [[boundary]] tables over the default column: shapes and
    point lists of every kind (degenerate, open, closed, crossing, overlapping the column or
    each other, far away, huge, non-finite), unknown and badly typed keys."""
    coord = st.sampled_from(["0.0", "0.05", "0.1", "0.2", "0.3", "-0.1", "0.25", "0.5",
                             "0.201", "-0.005", "1e9", "nan", "1e-12"])
    pair = st.tuples(coord, coord).map(lambda xy: f"[{xy[0]}, {xy[1]}]")

    def closed(ps):
        return ps + [ps[0]] if ps else ps
    points = st.one_of(
        st.lists(pair, min_size=2, max_size=2),
        st.lists(pair, min_size=3, max_size=5).map(closed),
        st.lists(pair, min_size=0, max_size=6),
    ).map(lambda ps: "[" + ", ".join(ps) + "]")
    from psph.geometry import BODY_KEYS, BOUNDARY_KEYS
    names = st.sampled_from(sorted(set(BODY_KEYS) | set(BOUNDARY_KEYS)) + ["bogus"])

    def one(tag):
        shapes = ['"rectangle"', '"polygon"'] if tag == "body" else \
            ['"segment"', '"polyline"', '"rectangle"']
        name = st.sampled_from(['"a"', '"b"', '"c"', '"a"', '"floor"', '"x y"', "3"])
        required = {"shape": st.one_of(st.sampled_from(shapes), st.sampled_from(shapes),
                                       st.sampled_from(['"circle"', "1"])),
                    "points": st.one_of(points, points, points, toml_value())}
        optional = {}
        if tag == "boundary":
            required["name"] = name
        else:
            optional["name"] = name
        return st.fixed_dictionaries(
            required,
            optional={**optional,
                      "remove_tb": st.sampled_from(["0.0", "0.05", "-1.0", "nan", "true"]),
                      "layers": st.sampled_from(["0", "1", "2", "9", "-1", "2.5"]),
                      "side": st.sampled_from(['"left"', '"right"', '"up"'])}).map(
            lambda keys: (tag, keys))
    extra = st.one_of(st.just({}), st.just({}), st.just({}),
                      st.dictionaries(names, toml_value(), max_size=1))
    table = st.tuples(st.one_of(one("body"), one("boundary")), extra)
    column = st.sampled_from([[], ["[scene]", "column = false"],
                              ["[scene]", 'walls = ["left"]']])

    def render(doc):
        head, tables = doc
        out = head + ["[sph]", "d = 2.5e-3"]
        for (tag, keys), more in tables:
            out.append(f"[[{tag}]]")
            out.extend(f"{k} = {v}" for k, v in {**keys, **more}.items())
        return "\n".join(out).encode("utf-8", "surrogatepass")

    return st.tuples(column, st.lists(table, min_size=1, max_size=3)).map(render)


def normalise(line: str) -> str:
    """The error line without its values, file names and unknown names, to count kinds of
    error."""
    line = re.sub(r"^psph: error: /\S*?: ", "psph: error: FILE: ", line)
    line = re.sub(r"unknown (key|section) \S+", r"unknown \1 K", line)
    line = re.sub(r"'[^']*'|\"[^\"]*\"", "V", line)
    line = re.sub(r"\(known: [^)]*\)", "(known: ...)", line)
    line = re.sub(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|nan|inf", "N", line)
    return re.sub(r"= .*?:", "= V:", line)


def expect_one_line(argv, capsys, precious):
    before = precious.read_bytes()
    rank = os.environ.get("PMI_RANK", "0")
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, (argv, err)
    if rank in ("0", ""):
        # one error line; a valid key that the chosen physics does not read may add its
        # warning line before it (the input is then valid and stops on "output exists")
        errors = [ln for ln in err if ln.startswith("psph: error: ")]
        assert len(errors) == 1, (argv, err)
        assert all(ln.startswith("psph: warning: ") for ln in err if ln not in errors), err
        SEEN.add(normalise(errors[0]))
    else:
        assert err == []
    assert precious.read_bytes() == before


FUZZ = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@FUZZ
@given(sets=overrides())
def test_fuzzed_overrides_stop_with_one_line(sets, tmp_path, capsys):
    precious = tmp_path / "old.h5"
    if not precious.exists():
        precious.write_bytes(b"an earlier run")
    argv = [f"--set={s}" for s in sets] + [ "--output", str(precious)]
    expect_one_line(argv, capsys, precious)


@FUZZ
@given(body=scene_text(), sets=geometry())
def test_fuzzed_scene_files_stop_with_one_line(body, sets, tmp_path, capsys):
    precious = tmp_path / "old.h5"
    if not precious.exists():
        precious.write_bytes(b"an earlier run")
    scene = tmp_path / "scene.toml"
    scene.write_bytes(body)
    argv = [str(scene), *[f"--set={s}" for s in sets], "--output", str(precious)]
    expect_one_line(argv, capsys, precious)


@FUZZ
@given(body=geometry_tables())
def test_fuzzed_geometry_tables_stop_with_one_line(body, tmp_path, capsys):
    precious = tmp_path / "old.h5"
    if not precious.exists():
        precious.write_bytes(b"an earlier run")
    scene = tmp_path / "scene.toml"
    scene.write_bytes(body)
    expect_one_line([str(scene), "--output", str(precious)], capsys, precious)


@pytest.mark.mpi(min_size=2)
@FUZZ
@given(sets=overrides())
def test_fuzzed_overrides_stop_every_rank(sets, tmp_path, capsys):
    # the same examples on every rank (fixed seed): each returns 2, rank 0 alone prints
    test_fuzzed_overrides_stop_with_one_line.hypothesis.inner_test(sets, tmp_path, capsys)


@pytest.mark.mpi(min_size=2)
@FUZZ
@given(body=scene_text(), sets=geometry())
def test_fuzzed_scene_files_stop_every_rank(body, sets, tmp_path, capsys):
    test_fuzzed_scene_files_stop_with_one_line.hypothesis.inner_test(body, sets, tmp_path,
                                                                     capsys)


def test_zz_report_distinct_error_lines():
    # runs after the fuzz tests of this module (alphabetical order within the file is not
    # guaranteed, but pytest keeps definition order): a fuzz that saw one kind of error
    # only would not be exercising the checks
    if not SEEN:
        pytest.skip("the fuzz tests did not run in this process")
    print(f"\nfuzz: {len(SEEN)} distinct error lines (values stripped)")
    for line in sorted(SEEN):
        print("  ", line)
    assert len(SEEN) >= 20
