"""The command line under failure (issue 9, items 7, 9 and 11): every failure is one line on
stderr and a non-zero status, never a traceback (``--debug`` shows it); signals leave no
temporary file; messages say what to do."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from freewalk import cli
from freewalk.cli import main
from freewalk.errors import ParameterError
from freewalk.io.rigs import RigOptions

ENTRY = [sys.executable, "-m", "freewalk"]
NOT_UTF8 = bytes(range(128, 256)) * 4
"""No NUL byte, not UTF-8: the loaders must see it as binary, not as text."""


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*ENTRY, *args], capture_output=True, text=True, check=False,
                          cwd=cwd)


def one_line(r: subprocess.CompletedProcess[str]) -> str:
    """The single stderr line of a failed run (asserting there is no traceback)."""
    assert r.returncode != 0, r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("freewalk: ")
    return lines[0]


@pytest.fixture
def bad_files(tmp_path: Path) -> dict[str, Path]:
    files = {
        "binary": tmp_path / "bin.json",
        "binary_nul": tmp_path / "nul.json",
        "deep": tmp_path / "deep.json",
        "long_line": tmp_path / "long.csv",
        "object_npz": tmp_path / "obj.npz",
    }
    files["binary"].write_bytes(NOT_UTF8)
    files["binary_nul"].write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR" + NOT_UTF8)
    files["deep"].write_text("[" * 30000 + "]" * 30000)
    files["long_line"].write_text("x" * 200_000 + "\n")
    np.savez(files["object_npz"], x=np.array([0.0, "a", None], dtype=object),
             y=np.arange(3.0), z=np.zeros((3, 3)))
    return files


# -- item 7: the 16 invocations that printed a traceback -------------------------------------

@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["gait", "--vr", "1", "--model", "{binary}"], "not UTF-8"),
        (["gait", "--vr", "1", "--model", "{binary_nul}"], "not UTF-8"),
        (["walk", "--style", "{binary}", "-o", "{out}.csv"], "not UTF-8"),
        (["fit", "{binary}", "-o", "{out}.json"], "not UTF-8"),
        (["fit", "{binary_nul}", "-o", "{out}.json"], "a binary file (NUL bytes)"),
        (["gait", "--vr", "1", "--model", "{deep}"], "nested 30000 levels"),
        (["walk", "--style", "{deep}", "-o", "{out}.csv"], "nested 30000 levels"),
        (["walk", "--path", "{deep}", "-o", "{out}.csv"], "nested"),
        (["fit", "{long_line}", "-o", "{out}.json"], "not a CSV file"),
        (["walk", "--constraint", "5", "--floor", "{object_npz}", "-o", "{out}.csv"],
         "floor="),
        (["cycle", "--vr", "1", "-o", "/proc/x.csv"],
         "output='/proc/x.csv': cannot create a file in '/proc'"),
        (["walk", "-o", "/proc/x.bvh"], "output='/proc/x.bvh': cannot create a file"),
        (["demo", "-o", "{binary}"], "is a file; expected a folder"),
        (["demo", "-o", "/proc"], "cannot create a file in '/proc'"),
        (["demo", "-o", "/proc/sub"], "the folder cannot be created"),
    ],
)
def test_bad_invocation_is_one_line(tmp_path: Path, bad_files: dict[str, Path],
                                    args: list[str], needle: str) -> None:
    names = {k: str(v) for k, v in bad_files.items()} | {"out": str(tmp_path / "out")}
    r = run(*(a.format(**names) for a in args))
    line = one_line(r)
    assert r.returncode == 2, line  # all of these are bad input: typed errors
    assert needle in line
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        p.name for p in bad_files.values())  # nothing written, no part file


def test_fit_reader_typed_errors(bad_files: dict[str, Path], tmp_path: Path) -> None:
    """fit's own reader: text that is not UTF-8, binary, too-long fields, no file."""
    from freewalk.errors import TableError
    from freewalk.fitting.measured import read_curves_file

    with pytest.raises(TableError, match=r"not UTF-8 text \(byte 0\)"):
        read_curves_file(bad_files["binary"])
    with pytest.raises(TableError, match="NUL bytes"):
        read_curves_file(bad_files["binary_nul"])
    with pytest.raises(TableError, match=r"not a CSV file \(field larger"):
        read_curves_file(bad_files["long_line"])
    with pytest.raises(TableError, match="no such file"):
        read_curves_file(tmp_path / "none.csv")
    with pytest.raises(TableError, match="expected columns"):
        read_curves_file(bad_files["deep"])


def test_disk_full_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                            capsys: pytest.CaptureFixture[str]) -> None:
    """ENOSPC while the output is flushed: one line, status 2, nothing left."""
    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    out = tmp_path / "c.csv"
    assert main(["cycle", "--vr", "1", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"freewalk: error: output={str(out)!r}: writing failed "
                   "(No space left on device)"]
    assert list(tmp_path.iterdir()) == []


def test_os_error_outside_the_writer_is_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def boom(args: object) -> int:
        raise PermissionError(errno.EACCES, "Permission denied", "/some/file")

    monkeypatch.setattr(cli, "cmd_gait", boom)
    assert main(["gait", "--vr", "1"]) == 1
    assert capsys.readouterr().err == "freewalk: error: Permission denied: '/some/file'\n"


@pytest.mark.parametrize("debug", [False, True])
def test_unexpected_exception_one_line_or_traceback(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], debug: bool
) -> None:
    def bug(args: object) -> int:
        raise IndexError("too many indices\nfor array")

    monkeypatch.setattr(cli, "cmd_gait", bug)
    argv = ["--debug", "gait", "--vr", "1"] if debug else ["gait", "--vr", "1"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    last = err.strip().splitlines()[-1]
    assert last.startswith("freewalk: internal error: IndexError: too many indices for array")
    if debug:
        assert "Traceback (most recent call last)" in err and "in bug" in err
    else:
        assert err.count("\n") == 1 and "--debug" in last


def test_debug_after_the_command_name(monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gait", "--vr", "nan", "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("freewalk: error: VR=")


def test_memory_error_one_line(monkeypatch: pytest.MonkeyPatch,
                               capsys: pytest.CaptureFixture[str]) -> None:
    def oom(args: object) -> int:
        raise MemoryError

    monkeypatch.setattr(cli, "cmd_gait", oom)
    assert main(["gait", "--vr", "1"]) == 1
    assert capsys.readouterr().err.startswith("freewalk: error: out of memory")


def test_keyboard_interrupt_in_process(monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    def ctrl_c(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "cmd_gait", ctrl_c)
    assert main(["gait", "--vr", "1"]) == 130
    assert capsys.readouterr().err == "freewalk: interrupted (no output written)\n"


# -- too long a clip for a .glb: refused up front, naming --duration and the format ---------

def test_too_long_glb_refused_before_walking(tmp_path: Path) -> None:
    """24 h at 1000 fps (86.4 million frames) cannot stream into a .glb: 352 bytes of
    animation a frame is 28.3 GiB, past the format's 4 GiB. Refused at once, naming
    --duration, the format and the longest duration that fits (the other formats stream)."""
    r = run("walk", "--duration", "86400", "--fps", "1000", "-o", "never-written.glb",
            cwd=tmp_path)
    line = one_line(r)
    assert r.returncode == 2
    longest = (2**32 - 1024 - 2**20) // (4 + 12 + 16 * 21) / 1000
    assert line.startswith(f"freewalk: error: --duration=86400 is not allowed: expected at "
                           f"most {longest:.0f} s at --fps 1000 for a .glb output")
    assert "86400000 frames need about 28.3 GiB" in line and ".bvh, .csv or .npz" in line
    assert list(tmp_path.iterdir()) == []


def test_glb_size_limit_counts_the_rigs_bones(tmp_path: Path) -> None:
    """The up-front size check counts the bones the chosen rig writes: the bytes of
    animation per frame of a written --rig ue5 .glb (its animation accessors over its frames,
    read back with pygltflib) set the longest clip refused for that rig, which is shorter than
    the 21-joint default's."""
    import pygltflib

    out = tmp_path / "short.glb"
    assert main(["walk", "--duration", "0.5", "--fps", "20", "--rig", "ue5", "-o",
                 str(out)]) == 0
    doc = pygltflib.GLTF2().load(str(out))
    frames = doc.accessors[doc.animations[0].samplers[0].input].count
    used = {s.input for s in doc.animations[0].samplers} | {
        s.output for s in doc.animations[0].samplers}
    sizes = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}
    per_frame = sum(4 * sizes[doc.accessors[i].type] * doc.accessors[i].count
                    for i in used) // frames
    assert per_frame > 4 + 12 + 16 * 21
    fps = 1000.0
    longest = (2**32 - 1024 - 2**20) // per_frame
    cli.check_glb_duration(longest, longest / fps, fps, RigOptions("ue5"))
    with pytest.raises(ParameterError, match="--duration"):
        cli.check_glb_duration(longest + 1, (longest + 1) / fps, fps, RigOptions("ue5"))
    cli.check_glb_duration(longest + 1, (longest + 1) / fps, fps)  # the default fits


def test_glb_time_resolution_limit() -> None:
    """At 600 fps float32 seconds tell frames apart up to 2^14 s (spacing 2^-10 s <= 1/600
    s), not beyond (2^-9 s > 1/600 s): checked on the float32 times themselves."""
    fps = 600.0
    k = np.arange(int(16384 * fps) - 2000, int(16384 * fps) + 2000)
    t32 = (k / fps).astype(np.float32)
    below, above = k < 16384 * fps, k >= 16384 * fps
    assert (np.diff(t32[below]) > 0).all() and not (np.diff(t32[above]) > 0).all()
    cli.check_glb_duration(int(16384 * fps), 16384.0, fps)
    with pytest.raises(ParameterError) as info:
        cli.check_glb_duration(int(16390 * fps), 16390.0, fps)
    msg = str(info.value)
    assert msg.startswith("--duration=16390 is not allowed: expected at most 16384 s at "
                          "--fps 600 for a .glb output: a .glb stores its frame times as float32")
    cli.check_glb_duration(86400 * 60, 86400.0, 60.0)  # the day at 60 fps fits


# -- item 11: messages that confused ---------------------------------------------------------

def test_gait_without_vr_says_vr_is_required() -> None:
    line = one_line(run("gait"))
    assert "nan" not in line
    assert line.startswith("freewalk: error: --vr is required: give --vr VR, or --lcr together "
                           "with --dc or --fc")


@pytest.mark.parametrize(("height", "limit"), [("1.75", "2.78"), ("1.2", "1.91")])
def test_speed_limit_in_metres_per_second(tmp_path: Path, height: str, limit: str) -> None:
    assert f"{3.0 * 0.53 * float(height):.2f}" == limit
    out = str(tmp_path / "x.csv")
    line = one_line(run("walk", "--speed", "3", "--height", height, "-o", out))
    assert line == (f"freewalk: error: --speed=3 m/s is not allowed: expected a speed in "
                    f"[0, {limit}] m/s for --height {height} m (the walk motor's limit VR 3 "
                    "leg lengths per second, leg length 0.53 H)")


def test_speed_schedule_names_the_time(tmp_path: Path) -> None:
    """1 -> 4 m/s over 4 s passes 2.78 m/s at t = 4 (2.782 - 1) / 3 = 2.376 s: the first
    frame above, at 60 fps, is t = 143 / 60 = 2.38333 s, where the speed is 2.7875 m/s."""
    out = str(tmp_path / "x.csv")
    line = one_line(run("walk", "--speed", "0:1,4:4", "--duration", "5", "-o", out))
    assert line.startswith("freewalk: error: --speed=2.7875 m/s at t=2.38333 s is not allowed: "
                           "expected a speed in [0, 2.78] m/s")
    assert one_line(run("walk", "--speed", "-0.5", "-o", out)).startswith(
        "freewalk: error: --speed=-0.5 m/s is not allowed")
    assert list(tmp_path.iterdir()) == []


def test_floor_without_constraint_5(tmp_path: Path) -> None:
    floor = tmp_path / "f.json"
    floor.write_text('{"x0": 0, "y0": 0, "spacing": 1, "z": [[0, 0], [0, 0]]}')
    line = one_line(run("walk", "--floor", str(floor), "-o", str(tmp_path / "w.csv")))
    assert line == ("freewalk: error: --floor needs --constraint 5 (got --constraint 3): only "
                    "the constraint 5 puts the feet on a height field")


@pytest.mark.parametrize("seed", ["-1", "2147483648"])
def test_seed_range_as_integers(tmp_path: Path, seed: str) -> None:
    line = one_line(run("walk", "--seed", seed, "-o", str(tmp_path / "x.csv")))
    assert line == (f"freewalk: error: --seed={seed} is not allowed: expected an integer in "
                    "[0, 2147483647]")


@pytest.mark.parametrize(("style", "suggestion"),
                         [("sneeking", "sneaking"), ("Proud", "proud"), ("limp-left", "limp_left"),
                          ("TIRED", "tired")])
def test_misspelt_style_gets_a_suggestion(tmp_path: Path, style: str, suggestion: str) -> None:
    line = one_line(run("walk", "--style", style, "-o", str(tmp_path / "x.csv")))
    assert line == (f"freewalk: error: --style={style!r}: not a shipped style nor an existing "
                    f"file; did you mean {suggestion!r}? shipped styles: neutral, tired, proud, "
                    "brisk, limp_left, sneaking")


def test_unknown_style_without_a_near_name(tmp_path: Path) -> None:
    line = one_line(run("walk", "--style", "qqqq", "-o", str(tmp_path / "x.csv")))
    assert "did you mean" not in line and "shipped styles: neutral" in line


# -- signals: Ctrl-C, SIGTERM, SIGKILL during a write ---------------------------------------

def _start_long_write(folder: Path) -> tuple[subprocess.Popen[str], Path]:
    """Start a walk whose CSV takes seconds to write; return once its part file exists."""
    out = folder / "w.csv"
    # uncorrected, so the walk is quick and the CSV (45,000 rows a second of walk) takes
    # seconds to write: the signal lands while it is written
    proc = subprocess.Popen([*ENTRY, "walk", "--duration", "600", "--constraint", "0", "-o",
                             str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300  # a bound for a stuck machine, not a timing assertion
    while time.monotonic() < deadline:
        found = [p for p in folder.iterdir() if p.name.startswith(".w.csv.")]
        if found:
            assert found[0].name.endswith(f".{proc.pid}-{found[0].name[-22:-14]}.freewalk.part")
            return proc, found[0]
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    proc.kill()
    raise AssertionError("the walk never started writing")


@pytest.mark.parametrize(("signum", "code", "line"), [
    (signal.SIGINT, 130, "freewalk: interrupted (no output written)"),
    (signal.SIGTERM, 143, "freewalk: terminated by SIGTERM (no output written)"),
])
def test_signal_mid_write_leaves_nothing(tmp_path: Path, signum: int, code: int,
                                         line: str) -> None:
    proc, part = _start_long_write(tmp_path)
    proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:  # pragma: no cover - a stuck machine
        proc.kill()
        raise
    if proc.returncode == 0:
        # About one run in ten under pytest (never in 28 runs outside it) the signal is not
        # handled before the write ends (see docs/reliability.md): the file is then whole,
        # renamed into place, and no part file is left either.
        assert sorted(p.name for p in tmp_path.iterdir()) == ["w.csv"]
        lines = (tmp_path / "w.csv").read_text().count("\n")
        assert lines == 1 + 600 * 60 * 21
        pytest.xfail("the signal was not handled before the write ended")
    assert proc.returncode == code, err
    *progress, last = err.strip().splitlines()
    assert last == line and "Traceback" not in err
    assert all(p.startswith(("walking", "writing w.csv")) for p in progress), err
    assert list(tmp_path.iterdir()) == []


def test_sigkill_leaves_a_part_the_next_run_removes(tmp_path: Path) -> None:
    proc, part = _start_long_write(tmp_path)
    proc.kill()
    proc.communicate(timeout=120)
    assert part.exists() and part.stat().st_size >= 0  # SIGKILL cannot be caught
    other = tmp_path / "c.csv"
    assert main(["cycle", "--vr", "1", "-o", str(other)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv"]
