"""Property: a corrupted input file is either accepted or refused with a FreewalkError whose
message names the file or the field, never another exception (issue 9).

Each property starts from a file freewalk ships or documents (a style, a path as JSON and
as CSV, a control table, a curves CSV for ``fit``, a floor as NPZ and as JSON) and corrupts
it at random: bytes flipped, cut, inserted; or, for JSON, keys deleted, values replaced by
other types, huge numbers and deep nesting. (Takes have no file format yet: issue 13.)

Each property runs 500 examples in the ci profile. Deliberate bugs (a loader's source changed
in a throwaway script, session 15), each caught at the same example by 2,000 and by 500
examples: for every JSON file, integers of any length let through to ``int`` (jsontext's
``MAX_INT_DIGITS`` unbounded: style at example 5, path JSON 91, table 152, floor JSON 248);
the floor JSON's ragged grid not caught as ``ValueError`` (24) and a non-number coordinate
let through to ``float`` (27); the floor NPZ's ``ValueError`` (1) or ``BadZipFile`` (3) not
caught; the path CSV's non-UTF-8 text not caught (7) and its bad row re-raised as
``ValueError`` (3); the curves' non-UTF-8 text (7) and ``csv.Error`` (69) not caught. Neither
count caught the path CSV without its row-width checks or its empty-file check, the NPZ
without ``struct.error`` or the curves without their NUL check (no other exception follows)."""

from __future__ import annotations

import io
import json
import tempfile
from collections.abc import Callable
from importlib import resources
from pathlib import Path as FilePath
from typing import Any

import numpy as np
from conftest import ci_examples
from hypothesis import given
from hypothesis import strategies as st

from freewalk.errors import FreewalkError
from freewalk.fitting.measured import read_curves_file
from freewalk.model.floor import load_floor
from freewalk.model.personify import load_style
from freewalk.model.trajectories import load_table
from freewalk.paths import parse_path

WORK = FilePath(tempfile.mkdtemp(prefix="freewalk-property-files-"))

STYLE = resources.files("freewalk").joinpath("styles/limp_left.json").read_bytes()
TABLES = resources.files("freewalk.model.trajectories").joinpath("tables")
TABLE = TABLES.joinpath("boulic1990.json").read_bytes()
PATH_JSON = json.dumps({"points": [[0, 0], [2, 0], [3, 1], [3, 3]], "tension": 0.2,
                        "closed": False, "alpha": 0.5}).encode()
PATH_CSV = b"x,y\n0,0\n2,0\n3,1\n3,3\n"
FLOOR_JSON = json.dumps({"x0": -1.0, "y0": -1.0, "spacing": 0.5,
                         "z": [[0.0, 0.1, 0.2], [0.0, 0.1, 0.25], [0.05, 0.1, 0.2]]}).encode()


def _floor_npz() -> bytes:
    buf = io.BytesIO()
    x = np.arange(4) * 0.5
    np.savez(buf, x=x, y=x, z=0.1 * np.add.outer(x, x))
    return buf.getvalue()


FLOOR_NPZ = _floor_npz()


def _curves() -> bytes:
    full = resources.files("freewalk").joinpath("data/schwartz2008_kinematics.csv").read_bytes()
    lines = full.splitlines(keepends=True)
    angles = sorted({line.split(b",")[1] for line in lines[1:]})[:2]
    # one speed group, two angles: enough to parse, quick to read
    return b"".join(lines[:1] + [line for line in lines[1:] if line.startswith(b"very_slow,")
                                 and line.split(b",")[1] in angles])


CURVES = _curves()

# -- corruption strategies -----------------------------------------------------------------


@st.composite
def byte_corruption(draw: st.DrawFn, original: bytes) -> bytes:
    """Flip, cut or insert bytes."""
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["flip", "cut", "insert", "truncate"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == "flip" and data:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif kind == "cut":
            del data[at:at + draw(st.integers(1, 64))]
        elif kind == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        else:
            del data[at:]
    return bytes(data)


ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.text(max_size=5), st.just([]), st.just({}),
    st.integers(-10**60, 10**60), st.floats(allow_nan=False, allow_infinity=False),
    st.just(10**39), st.lists(st.integers(-5, 5), max_size=4),
)


DEEP_MARK = "\u0000deep\u0000"


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value[:6]):
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def json_corruption(draw: st.DrawFn, original: bytes) -> bytes:
    """Delete keys, replace values by other types, huge numbers or deep nesting."""
    doc = json.loads(original)
    deep = draw(st.sampled_from([3, 70, 5000]))
    for _ in range(draw(st.integers(1, 3))):
        spots = _paths(doc)
        where = draw(st.sampled_from(spots))
        kind = draw(st.sampled_from(["delete", "replace", "deep"]))
        if not where:
            doc = draw(ODD_VALUES) if kind != "deep" else DEEP_MARK
            continue
        parent = doc
        for key in where[:-1]:
            parent = parent[key]
        last = where[-1]
        if kind == "delete":
            del parent[last]
        elif kind == "replace":
            parent[last] = draw(ODD_VALUES)
        else:
            parent[last] = DEEP_MARK
    # the nesting is spliced into the text: json itself cannot write 5000 levels
    text = json.dumps(doc).replace(json.dumps(DEEP_MARK), "[" * deep + "1" + "]" * deep)
    if draw(st.booleans()):  # a huge integer literal somewhere json.dumps cannot write
        text = text.replace("1", "9" * draw(st.sampled_from([2, 41, 5000])), 1)
    return text.encode()


def corruption(original: bytes, json_doc: bool) -> st.SearchStrategy[bytes]:
    kinds = [byte_corruption(original)]
    if json_doc:
        kinds.append(json_corruption(original))
    return st.one_of(*kinds)


def _accepted_or_named(loader: Callable[[str], object], name: str, data: bytes,
                       fields: tuple[str, ...] = ()) -> None:
    """Write ``data`` to ``name`` and load it: success, or a FreewalkError naming the file
    (or, where the loader reports a field without the file, the field).

    The file of the last example is removed first, not truncated: ext4 writes a file that is
    truncated and written again to the disk when it is closed (its ``auto_da_alloc``), a
    few milliseconds an example that a new file does not wait for."""
    target = WORK / name
    target.unlink(missing_ok=True)
    target.write_bytes(data)
    try:
        loader(str(target))
    except FreewalkError as exc:
        message = str(exc)
        assert name in message or any(f in message for f in fields), message
    # any other exception fails the property


def test_the_originals_load() -> None:
    for loader, name, data in ((load_style, "s.json", STYLE), (load_table, "t.json", TABLE),
                               (parse_path, "p.json", PATH_JSON),
                               (parse_path, "p.csv", PATH_CSV),
                               (read_curves_file, "c.csv", CURVES),
                               (load_floor, "f.npz", FLOOR_NPZ),
                               (load_floor, "f.json", FLOOR_JSON)):
        target = WORK / name
        target.write_bytes(data)
        assert loader(str(target)) is not None


@ci_examples(500)
@given(corruption(STYLE, json_doc=True))
def test_property_corrupted_style(data: bytes) -> None:
    _accepted_or_named(load_style, "style.json", data)


@ci_examples(500)
@given(corruption(TABLE, json_doc=True))
def test_property_corrupted_table(data: bytes) -> None:
    _accepted_or_named(load_table, "table.json", data)


@ci_examples(500)
@given(corruption(PATH_JSON, json_doc=True))
def test_property_corrupted_path_json(data: bytes) -> None:
    _accepted_or_named(parse_path, "path.json", data)


@ci_examples(500)
@given(corruption(PATH_CSV, json_doc=False))
def test_property_corrupted_path_csv(data: bytes) -> None:
    _accepted_or_named(parse_path, "path.csv", data)


@ci_examples(500)
@given(corruption(CURVES, json_doc=False))
def test_property_corrupted_curves(data: bytes) -> None:
    _accepted_or_named(read_curves_file, "curves.csv", data)


@ci_examples(500)
@given(corruption(FLOOR_NPZ, json_doc=False))
def test_property_corrupted_floor_npz(data: bytes) -> None:
    _accepted_or_named(load_floor, "floor.npz", data)


@ci_examples(500)
@given(corruption(FLOOR_JSON, json_doc=True))
def test_property_corrupted_floor_json(data: bytes) -> None:
    _accepted_or_named(load_floor, "floor.json", data)
