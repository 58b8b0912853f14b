"""Every bad input of issue 9 (items 5, 6 and 10) raises a typed error naming the parameter.

Each case is one call from the issue; the test asserts the exception's class (a subclass of
FreewalkError, so a ValueError) and that its message names the parameter or the file."""

from __future__ import annotations

import io
import math
import zipfile
from collections.abc import Callable
from pathlib import Path as FilePath

import numpy as np
import pytest

from freewalk.errors import (
    FloorError,
    FreewalkError,
    ParameterError,
    PathError,
    ShapeError,
    StyleError,
    TableError,
)
from freewalk.model.floor import GridFloor, load_floor, ramp_and_bumps
from freewalk.model.personify import load_style
from freewalk.model.trajectories import load_table
from freewalk.paths import Path, parse_path
from freewalk.walking.crowd import Crowd, Walker

DEEP = "[" * 5000 + "]" * 5000
BINARY = bytes(range(128, 256)) * 4


def walker() -> Walker:
    return Walker(constraint=0)


def set_response(value: object) -> Callable[[], object]:
    def call() -> None:
        walker().response = value  # type: ignore[assignment]
    return call


def file_case(tmp: FilePath, name: str, content: bytes, loader: Callable[[str], object]
              ) -> Callable[[], object]:
    def call() -> object:
        target = tmp / name
        target.write_bytes(content)
        return loader(str(target))
    return call


def npz_bytes(**arrays: object) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


GOOD_NPZ = npz_bytes(x=np.arange(3.0), y=np.arange(3.0), z=np.zeros((3, 3)))


def object_npz() -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        npy = io.BytesIO()
        np.save(npy, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        zf.writestr("x.npy", npy.getvalue())
        zf.writestr("y.npy", npy.getvalue())
        zf.writestr("z.npy", npy.getvalue())
    return buf.getvalue()


def cases(tmp: FilePath) -> list[tuple[str, Callable[[], object], type[FreewalkError], str]]:
    """(id, call, exception class, text the message must hold)."""
    style_5000 = b'{"seed": ' + b"9" * 5000 + b"}"
    return [
        # item 5: setters and constructor types
        ("set_lcr([])", lambda: walker().set_lcr([]), ShapeError, "LcR"),
        ("set_fc([])", lambda: walker().set_fc([]), ShapeError, "fc"),
        ("set_dc([])", lambda: walker().set_dc([]), ShapeError, "Dc"),
        ("set_lcr_fc(1, [])", lambda: walker().set_lcr_fc(1, []), ShapeError, "fc"),
        ("set_vr([1, 2])", lambda: walker().set_vr([1.0, 2.0]), ShapeError, "VR"),
        ("set_lcr(True)", lambda: walker().set_lcr(True), ParameterError, "LcR"),
        ("response=-1", set_response(-1), ParameterError, "response"),
        ("response=nan", set_response(math.nan), ParameterError, "response"),
        ("response='x'", set_response("x"), ParameterError, "response"),
        ("response=True", set_response(True), ParameterError, "response"),
        ("Walker(response=-1)", lambda: Walker(response=-1), ParameterError, "response"),
        ("public_path='no'", lambda: Walker(public_path="no"), ParameterError,  # type: ignore[arg-type]
         "public_path"),
        ("seed=1.5", lambda: Walker(seed=1.5), ParameterError, "seed"),  # type: ignore[arg-type]
        ("Crowd(n=2.5)", lambda: Crowd(n=2.5), ParameterError, "n="),  # type: ignore[arg-type]
        ("Crowd(n=True)", lambda: Crowd(n=True), ParameterError, "n="),
        ("height=True", lambda: Walker(height=True), ParameterError, "height"),
        ("Crowd(2, height=3 values)", lambda: Crowd(2, height=[1.7, 1.8, 1.9]), ShapeError,
         "height"),
        ("set_phases('yes')", lambda: walker().set_phases("yes"), ParameterError,  # type: ignore[arg-type]
         "phases"),
        ("step(dt='x')", lambda: walker().step("x"), ParameterError, "dt"),  # type: ignore[arg-type]
        # item 6: untyped exceptions
        ("Walker(path='line')", lambda: Walker(path="line"), PathError, "path"),  # type: ignore[arg-type]
        ("with_path(None)", lambda: walker().with_path(None), PathError, "path"),  # type: ignore[arg-type]
        ("floor='flat'", lambda: Walker(floor="flat"), FloorError, "floor"),  # type: ignore[arg-type]
        ("model=123", lambda: Walker(model=123), TableError, "model"),  # type: ignore[arg-type]
        ("style={}", lambda: Walker(style={}), StyleError, "style"),  # type: ignore[arg-type]
        ("load_style(None)", lambda: load_style(None), StyleError, "style"),  # type: ignore[arg-type]
        ("load_table(None)", lambda: load_table(None), TableError, "model"),  # type: ignore[arg-type]
        ("vr='abc'", lambda: Walker(vr="abc"), ParameterError, "VR"),
        ("alpha='x'", lambda: walker().set_personification("hip_flexion", alpha="x"),
         StyleError, "hip_flexion.alpha"),
        ("bogus trajectory", lambda: walker().set_personification("bogus", noise_amplitude=1),
         StyleError, "bogus"),
        ("GridFloor(x0=nan)", lambda: GridFloor(math.nan, 0.0, 0.5, np.zeros((2, 2))),
         FloorError, "x0"),
        ("floor NPZ not a zip", file_case(tmp, "a.npz", b"not a zip at all", load_floor),
         FloorError, "a.npz"),
        ("floor NPZ truncated", file_case(tmp, "b.npz", GOOD_NPZ[: len(GOOD_NPZ) // 2],
                                          load_floor), FloorError, "b.npz"),
        ("floor NPZ strings", file_case(tmp, "c.npz", npz_bytes(
            x=np.array(["0", "1"]), y=np.array(["0", "1"]), z=np.array([["0", "1"]] * 2)),
            load_floor), FloorError, "c.npz"),
        ("floor NPZ object array", file_case(tmp, "d.npz", object_npz(), load_floor),
         FloorError, "d.npz"),
        ("style 5000 digits", file_case(tmp, "s.json", style_5000, load_style), StyleError,
         "s.json"),
        ("style deep JSON", file_case(tmp, "deep.json", DEEP.encode(), load_style),
         StyleError, "deep.json"),
        ("table deep JSON", file_case(tmp, "tdeep.json", DEEP.encode(), load_table),
         TableError, "tdeep.json"),
        ("path deep JSON", file_case(tmp, "pdeep.json", DEEP.encode(), parse_path),
         PathError, "pdeep.json"),
        ("floor deep JSON", file_case(tmp, "fdeep.json", DEEP.encode(), load_floor),
         FloorError, "fdeep.json"),
        ("style binary", file_case(tmp, "bin_style.json", BINARY, load_style), StyleError,
         "bin_style.json"),
        ("model binary", file_case(tmp, "bin_model.json", BINARY, load_table), TableError,
         "bin_model.json"),
        ("path binary", file_case(tmp, "bin_path.json", BINARY, parse_path), PathError,
         "bin_path.json"),
        ("path CSV binary", file_case(tmp, "bin_path.csv", BINARY, parse_path), PathError,
         "bin_path.csv"),
        ("floor binary", file_case(tmp, "bin_floor.json", BINARY, load_floor), FloorError,
         "bin_floor.json"),
        # item 10: absurd floors and circles
        ("GridFloor slope 1e6", lambda: GridFloor(0.0, 0.0, 1.0, np.array([[0.0, 1e6],
                                                                           [0.0, 0.0]])),
         FloorError, "slope"),
        ("ramp slope 1e6", lambda: ramp_and_bumps(slope=1e6), FloorError, "slope"),
        ("circle 1 nm", lambda: Path.circle(1e-9), PathError, "radius"),
        ("circle:1e-9", lambda: parse_path("circle:1e-9"), PathError, "radius"),
        ("from_points all equal", lambda: Path.from_points([[1, 1]] * 4), PathError,
         "distinct"),
        ("from_points NaN", lambda: Path.from_points([[0.0, 0.0], [math.nan, 1.0]]), PathError,
         "point 1"),
        ("from_points 1e300", lambda: Path.from_points([[0.0, 0.0], [1e300, 1.0]]), PathError,
         "point 1"),
    ]


CASE_IDS = [c[0] for c in cases(FilePath("."))]


@pytest.mark.parametrize("index", range(len(CASE_IDS)), ids=CASE_IDS)
def test_bad_input_raises_a_typed_error_naming_it(index: int, tmp_path: FilePath) -> None:
    _, call, kind, names = cases(tmp_path)[index]
    with pytest.raises(kind) as info:
        call()
    assert isinstance(info.value, FreewalkError)
    assert names.lower() in str(info.value).lower(), str(info.value)


def test_numpy_scalars_stay_accepted() -> None:
    # numpy scalars where the signature says int, float, bool: accepted at run time
    w = Crowd(np.int64(2), height=np.float32(1.7), vr=np.float64(1.2),  # type: ignore[arg-type]
              seed=np.int32(3), public_path=np.bool_(True),  # type: ignore[arg-type]
              response=np.float32(0.2), constraint=0)  # type: ignore[arg-type]
    w.set_lcr(np.float32(1.0))
    w.set_fc(np.array([0.8, 0.9]))
    assert w.state.target.vr.shape == (2,)
    assert w.step(1 / 60).positions.shape == (2, 21, 3)


def test_the_good_npz_floor_loads(tmp_path: FilePath) -> None:
    # the corrupted ones above are refused because of the corruption, not the format
    f = tmp_path / "good.npz"
    f.write_bytes(GOOD_NPZ)
    floor = load_floor(f)
    assert floor.spacing == 1.0 and floor.z.shape == (3, 3)


def test_a_45_degree_grid_is_still_accepted() -> None:
    floor = GridFloor(0.0, 0.0, 0.5, np.array([[0.0, 0.5], [0.5, 1.0]]))
    assert float(floor.height(np.array([0.5, 0.5]))) == pytest.approx(1.0)
    assert Path.circle(0.5).radius == 0.5
