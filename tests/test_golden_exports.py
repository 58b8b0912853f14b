"""What a user receives does not change with a reorganisation of the code (issue 11).

The reference files in tests/data/golden were written by the code before the pipeline
refactor (see the README there). Each walk is written again with today's code; text exports
must match word for word, each number to the last digit written (one unit of it, or 4 ULP,
whichever is larger: the same walk on another CPU can round a last digit the other way, or
print a -0.000000 where this one prints 0.000000), binary exports byte for byte and arrays to
1e-9 m.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import freewalk
from freewalk.cli import main
from freewalk.model.personify import load_style

GOLDEN = Path(__file__).parent / "data" / "golden"
EXAMPLES = Path(__file__).parent.parent / "examples"

WALK = ["--vr", "0:1.2,2:1.8", "--path", "circle:4", "--style", "tired", "--seed", "3",
        "--duration", "2", "--fps", "30"]
CASES = {
    "walk.csv": WALK, "walk.bvh": WALK, "walk.npz": WALK, "walk.glb": WALK,
    "phases.npz": ["--speed", "1.3", "--supports", "phases", "--constraint", "2",
                   "--duration", "1.5", "--fps", "40", "--style", "proud", "--seed", "1"],
    "floor.npz": ["--vr", "1.5", "--constraint", "5", "--floor", str(EXAMPLES / "ramp.json"),
                  "--duration", "1.5", "--fps", "30"],
    "take.npz": ["--take", str(EXAMPLES / "take.json"), "--fps", "30"],
    "cycle.bvh": ["--vr", "1.3", "--cycle", "1", "--in-place", "--forward", "+z",
                  "--fps", "30"],
}


def _same_npz(new: Path, old: Path) -> None:
    with np.load(new) as a, np.load(old) as b:
        assert sorted(a.files) == sorted(b.files)
        for key in b.files:
            if b[key].dtype.kind in "fc":
                np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
            else:
                np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def _number(word: str) -> float | None:
    try:
        return float(word)
    except ValueError:
        return None


def _last_digit(word: str) -> float:
    """One unit of the last digit a number's text writes (1 for an integer)."""
    mantissa = word.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(word.lower().split("e")[1]) if "e" in word.lower() else 0
    return float(10.0 ** (exponent - decimals))


def _same_text(new: Path, old: Path) -> None:
    """The same lines and words; numbers equal to one unit of their last digit (or 4 ULP)."""
    got, want = new.read_text().splitlines(), old.read_text().splitlines()
    assert len(got) == len(want)
    for k, (line, ref) in enumerate(zip(got, want, strict=True)):
        words, refs = line.replace(",", " , ").split(), ref.replace(",", " , ").split()
        assert len(words) == len(refs), (k, line, ref)
        for w, r in zip(words, refs, strict=True):
            if w == r:
                continue
            a, b = _number(w), _number(r)
            assert a is not None and b is not None, (k, w, r)
            # (1.001 units: the decimal texts' own binary rounding)
            unit = 1.001 * _last_digit(r)
            assert abs(a - b) <= max(unit, 4 * float(np.spacing(abs(b)))), (k, w, r)


def test_the_text_comparison_tells_a_changed_number(tmp_path: Path) -> None:
    # (the comparison itself: a last digit rounded the other way passes, two units fail, as
    # does a changed word or a missing number)
    ref = tmp_path / "ref.bvh"
    ref.write_text("Frame Time: 0.03372914554249319\n0.975784 -0.000000 1.5e-03\n")
    cases = {"Frame Time: 0.03372914554249318\n0.975785 0.000000 1.6e-03\n": True,
             "Frame Time: 0.03372914554249319\n0.975786 -0.000000 1.5e-03\n": False,
             "Frame Time: 0.03372914554249319\n0.975784 -0.000000 1.7e-03\n": False,
             "Frame time: 0.03372914554249319\n0.975784 -0.000000 1.5e-03\n": False,
             "Frame Time: 0.03372914554249319\n0.975784 -0.000000\n": False}
    for text, same in cases.items():
        new = tmp_path / "new.bvh"
        new.write_text(text)
        try:
            _same_text(new, ref)
        except AssertionError:
            assert not same, text
        else:
            assert same, text


@pytest.mark.parametrize("name", sorted(CASES))
def test_export_unchanged(name: str, tmp_path: Path) -> None:
    out = tmp_path / name
    assert main(["walk", *CASES[name], "-o", str(out)]) == 0
    if name.endswith(".npz"):
        _same_npz(out, GOLDEN / name)
    elif name.endswith((".csv", ".bvh")):
        _same_text(out, GOLDEN / name)
    else:
        assert out.read_bytes() == (GOLDEN / name).read_bytes()


def test_stepped_walkers_unchanged() -> None:
    # (styles without their walk-motor settings: the VR given drives, as in a clip)
    brisk = replace(load_style("brisk"), motor={})
    limp = replace(load_style("limp_left"), motor={})
    crowd = freewalk.Crowd(3, height=[1.6, 1.75, 1.9], vr=[1.0, 1.4, 2.0], style=brisk, seed=5)
    walker = freewalk.Walker(height=1.7, vr=1.2, style=limp, seed=2)
    crowd_frames, walker_frames = [], []
    for k in range(40):
        if k == 15:
            crowd.set_vr([1.5, 1.1, 1.8])
            walker.set_speed(1.6)
        crowd_frames.append(crowd.step(1 / 30).positions)
        walker_frames.append(walker.step(1 / 30).positions)
    with np.load(GOLDEN / "stepped.npz") as old:
        np.testing.assert_allclose(np.array(crowd_frames), old["crowd"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.array(walker_frames), old["walker"], rtol=0, atol=1e-9)
