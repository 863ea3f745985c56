"""Bad input, fuzzed: mutated built-in scenes through ``load_scene`` + ``derive`` and through
``sphvof check`` either give a valid scene or one SceneError (exit 2, one line on stderr) that
names a key; never another exception, never more than a few seconds.

The mutations are what a user's hand does to a scene file: wrong types, values out of range,
NaN and inf, 1e300, missing and unknown keys, degenerate and self-intersecting polygons, walls
far outside the domain, a deleted container, dx from 1e-6 m to larger than the domain, and
files that are not UTF-8 or not TOML. Each base scene starts at a coarse dx so that a valid
mutant is built in milliseconds (the fine built-in resolutions are the validation tests' job).
The examples are derandomised: CI runs the same 1 000 cases every time.
"""
from __future__ import annotations

import contextlib
import copy
import io
import math
import re
import time
from collections import Counter

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scenes import SceneError, scene_from_dict
from scenes.loader import apply_overrides, apply_preset, read_raw
from sph.numerics import derive
from sphvof import cli

# one case may take this long: validation and the budget estimate come before anything is built
CASE_SECONDS = 5.0
EXAMPLES = 1000

BASES = {
    "dam_break": (None, ["numerics.dx=0.01"]),
    "dam_break/paper": ("paper", ["numerics.dx=0.01"]),
    "hydrostatic_tank": (None, ["numerics.dx=0.02"]),
    "sluice_gate": (None, ["numerics.dx=1.0", "numerics.vof_cell=1.0"]),
    "sluice_gate/constant_head": ("constant_head", ["numerics.dx=1.0", "numerics.vof_cell=1.0"]),
}


def _base(key: str) -> tuple[dict, str]:
    preset, overrides = BASES[key]
    raw, _ = read_raw(key.split("/")[0])
    data, chosen = apply_preset(raw, preset)
    return apply_overrides(data, overrides), chosen


BASE_DATA = {k: _base(k) for k in BASES}
KEY_IN_MESSAGE = re.compile(r"^[A-Za-z_-][\w.\[\]-]*(\s\S+)?:")


def _paths(node, prefix=()):
    """Every (path, value) in a nested dict/list, tables and leaves alike."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((prefix + (k,), v))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((prefix + (i,), v))
            out.extend(_paths(v, prefix + (i,)))
    return out


def _parent(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    return node


finite = st.floats(allow_nan=False, allow_infinity=False)
junk = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300, -1e300, 1e-300, -1.0, 1e6, 1e-6]),
    finite, st.integers(-10**6, 10**6), st.booleans(), st.text(max_size=8),
    st.lists(finite, max_size=4), st.lists(st.lists(finite, min_size=2, max_size=2), max_size=5),
    st.just({}), st.just({"junk": 1}), st.just([{"to": [0.0, 0.0]}])).map(copy.deepcopy)
polygons = st.sampled_from([
    [[0.0, 0.0], [0.1, 0.1], [0.1, 0.0], [0.0, 0.1]],                 # bow tie
    [[0.0, 0.0], [0.1, 0.1], [0.1, 0.0], [0.0, 0.05]],                # crossing, non-zero area
    [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]],                             # collinear
    [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]],                             # one point
    [[0.0, 0.0], [0.1, 0.0]],                                         # two points
    [[0.01, 0.01], [0.05, 0.01], [0.05, 0.05], [0.01, 0.05]],         # small and valid
    [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],             # outside the domain
]).map(copy.deepcopy)


@st.composite
def mutation(draw, data):
    """One edit of the scene table, in place; returns its description."""
    kind = draw(st.sampled_from(["set", "set", "set", "scale", "delete", "unknown", "dx", "polygon",
                                 "far_wall", "no_walls", "gravity"]))
    paths = _paths(data)
    if kind in ("set", "scale", "delete", "unknown"):
        path, value = draw(st.sampled_from(paths))
        parent = _parent(data, path)
        if kind == "set":
            parent[path[-1]] = draw(junk)
        elif kind == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[path[-1]] = value * 10.0 ** draw(st.integers(-8, 8)) * draw(st.sampled_from([1, -1]))
        elif kind == "delete":
            parent.pop(path[-1]) if isinstance(parent, dict) else parent.pop(path[-1])
        elif kind == "unknown":
            tables = [p for p, v in paths if isinstance(v, dict)] + [()]
            table = draw(st.sampled_from(tables))
            node = data
            for p in table:
                node = node[p]
            node[draw(st.sampled_from(["junk", "dX", "Numerics", "walls2"]))] = draw(junk)
        return f"{kind} {'.'.join(map(str, path))}"
    if kind == "dx":
        dx = 10.0 ** draw(st.floats(-6.0, 3.0))
        if isinstance(data.get("numerics"), dict):
            data["numerics"]["dx"] = dx
        return f"dx {dx:.3g}"
    geo = data.get("geometry") if isinstance(data.get("geometry"), dict) else {}
    water = [w for w in geo.get("water", []) if isinstance(w, dict)] if isinstance(geo.get("water"), list) else []
    walls = [w for w in geo.get("walls", []) if isinstance(w, dict)] if isinstance(geo.get("walls"), list) else []
    if kind == "polygon" and water:
        draw(st.sampled_from(water))["polygon"] = draw(polygons)
    elif kind == "far_wall" and walls:
        wall = draw(st.sampled_from(walls))
        wall["start"] = [draw(st.sampled_from([1e4, -1e4, 1e300])), 0.0]
    elif kind == "no_walls" and geo:
        geo["walls"] = []
    elif kind == "gravity" and isinstance(data.get("fluid", {}), dict):
        data.setdefault("fluid", {})["g"] = draw(st.sampled_from([[0.0, 0.0], [0.0, 1e300], [9.81, 0.0],
                                                                   [0.0, -9.81e3], [0.0, 9.81]]))
    return kind


@st.composite
def mutated_scene(draw):
    key = draw(st.sampled_from(sorted(BASES)))
    data, preset = BASE_DATA[key]
    data = copy.deepcopy(data)
    edits = [draw(mutation(data)) for _ in range(draw(st.integers(1, 3)))]
    return key, preset, data, edits


COUNTS: Counter = Counter()


def _one_line_error(text: str) -> bool:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    return len(lines) == 1 and lines[0].startswith("sphvof: error: ") and "Traceback" not in text


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(mutated_scene())
def test_mutated_scenes_are_valid_or_one_clear_error(tmp_path_factory, case):
    key, preset, data, edits = case
    COUNTS["inputs"] += 1
    t0 = time.perf_counter()
    outcome = None
    try:
        derive(scene_from_dict(data, preset))
        outcome = "valid"
    except SceneError as err:
        msg = str(err)
        assert KEY_IN_MESSAGE.match(msg), f"{key} {edits}: the message names no key: {msg}"
        assert "\n" not in msg, f"{key} {edits}: not one line: {msg}"
        outcome = "rejected"
    except Exception as err:  # noqa: BLE001 - the property: nothing but SceneError
        COUNTS["other"] += 1
        raise AssertionError(f"{key} {edits}: {type(err).__name__}: {err}") from err
    COUNTS[outcome] += 1
    # the same scene as a file, through the command line (in process: 1 000 interpreters would
    # take longer than the suite allows)
    try:
        text = tomli_w.dumps(data)     # the preset is applied already: the file has none
    except (TypeError, ValueError):
        text = None            # nan in a list and such are not all writable; the table path ran
    if text is not None:
        path = tmp_path_factory.mktemp("fuzz") / "scene.toml"
        path.write_text(text)
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = cli.main(["check", str(path)])
        assert rc in (0, 2), f"{key} {edits}: exit {rc}: {err.getvalue()}"
        assert (rc == 0) == (outcome == "valid"), f"{key} {edits}: check says {rc}, the loader {outcome}"
        if rc == 2:
            assert _one_line_error(err.getvalue()), f"{key} {edits}: {err.getvalue()!r}"
        COUNTS["through check"] += 1
    elapsed = time.perf_counter() - t0
    assert elapsed < CASE_SECONDS, f"{key} {edits}: {elapsed:.1f} s"


def test_fuzz_explored_both_outcomes():
    """The fuzz above is worth something only if it produced valid scenes and rejections alike
    (runs after it in file order)."""
    if COUNTS["inputs"] < EXAMPLES:
        pytest.skip("the fuzz test did not run in this session")
    print(f"\nfuzz: {dict(COUNTS)}")
    assert COUNTS["other"] == 0
    assert COUNTS["valid"] >= 0.05 * COUNTS["inputs"], COUNTS
    assert COUNTS["rejected"] >= 0.3 * COUNTS["inputs"], COUNTS
    assert COUNTS["through check"] >= 0.5 * COUNTS["inputs"], COUNTS


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(st.sampled_from(["dam_break", "sluice_gate", "hydrostatic_tank"]),
       st.sampled_from(["truncate", "flip", "latin1", "bom", "nul", "crlf"]), st.integers(0, 10**6))
def test_damaged_files_are_valid_or_one_clear_error(tmp_path_factory, name, damage, where):
    """Bytes of a scene file damaged: not UTF-8, not TOML, cut short."""
    from importlib import resources
    raw = resources.files("scenes.builtin").joinpath(name + ".toml").read_bytes()
    raw = raw.replace(b"dx = 0.002", b"dx = 0.01").replace(b"dx = 0.005", b"dx = 0.02")
    k = where % len(raw)
    if damage == "truncate":
        raw = raw[:k]
    elif damage == "flip":
        raw = raw[:k] + bytes([raw[k] ^ 0x80]) + raw[k + 1:]
    elif damage == "latin1":
        raw = raw.decode().replace("Koshizuka", "Koshizuka é").encode("latin-1", "replace") + b"\n# \xe9\n"
    elif damage == "bom":
        raw = b"\xef\xbb\xbf" + raw
    elif damage == "nul":
        raw = raw[:k] + b"\x00" + raw[k:]
    else:
        raw = raw.replace(b"\n", b"\r\n")
    path = tmp_path_factory.mktemp("damaged") / f"{name}.toml"
    path.write_bytes(raw)
    err = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        rc = cli.main(["check", str(path)])
    assert rc in (0, 2), f"{damage} at {k}: exit {rc}: {err.getvalue()}"
    if rc == 2:
        assert _one_line_error(err.getvalue()), f"{damage} at {k}: {err.getvalue()!r}"
    assert time.perf_counter() - t0 < CASE_SECONDS
