"""The command line: its contracts (commands, CSV columns, joint names; docs/formats.md,
docs/conventions.md) and one-line typed errors."""

import csv
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from freewalk.checks import BoolArray
from freewalk.cli import main

SCHWARTZ_CSV = Path(__file__).resolve().parents[1] / "src/freewalk/data/schwartz2008_kinematics.csv"

GAIT_KEYS = {"vr", "lcr", "lcr_width", "foot_angle_deg", "dc_s", "ds_s", "db_s", "dds_s",
             "fc_hz", "stance_fraction", "speed_m_s", "stride_m", "cadence_steps_min",
             "leg_length_m"}
CYCLE_COLUMNS = ["cycle", "pelvis_tilt", "pelvis_obliquity", "pelvis_rotation", "hip_flexion",
                 "knee_flexion", "ankle_dorsiflexion", "foot_progression", "thorax_rotation",
                 "shoulder_flexion", "elbow_flexion"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "freewalk", *args], capture_output=True,
                          text=True, check=False)


def test_gait_json_contract(tmp_path: Path) -> None:
    r = run("gait", "--vr", "1.2", "--height", "1.6", "--json", "--model", "boulic1990")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) == GAIT_KEYS
    assert d["lcr"] == pytest.approx(1.346 * np.sqrt(1.2))  # the paper's law (3.2)
    assert d["speed_m_s"] == pytest.approx(1.2 * 0.53 * 1.6)
    assert d["dc_s"] == pytest.approx(d["lcr"] / 1.2)
    # a table fitted with the measured step lengths walks them: at VR 1.2, between Schwartz's
    # slow (VR 0.94, step 0.640 Tj) and free (VR 1.40, 0.760 Tj) groups
    table = tmp_path / "measured.json"
    assert main(["fit", str(SCHWARTZ_CSV), "-o", str(table), "--step-length",
                 "very_slow=0.5099,slow=0.64,free=0.7596,fast=0.8497,very_fast=0.922"]) == 0
    r = run("gait", "--vr", "1.2", "--height", "1.6", "--json", "--model", str(table))
    d = json.loads(r.stdout)
    step = np.interp(np.log(1.2), np.log([0.944, 1.397]), [0.640, 0.760])
    assert d["lcr"] / 2.0 == pytest.approx(step, rel=0.01)
    assert d["dc_s"] == pytest.approx(d["lcr"] / 1.2)


def test_gait_entry_points(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gait", "--vr", "1.0", "--lcr", "1.8", "--json", "--model", "boulic1990"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["lcr"] == pytest.approx(1.8)
    assert d["dc_s"] == pytest.approx(1.346)  # Dc of the free gait at VR 1 held
    assert main(["gait", "--vr", "1.0", "--fc", "0", "--json", "--model", "boulic1990"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["vr"] == 0 and d["dc_s"] is None and d["lcr"] == pytest.approx(1.346)


@pytest.mark.parametrize("model", ["calibrated", "boulic1990"])
def test_cycle_csv_contract(tmp_path: Path, model: str) -> None:
    out = tmp_path / "c.csv"
    assert main(["cycle", "--vr", "1.4", "--model", model, "--points", "51", "-o", str(out)]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0] == CYCLE_COLUMNS
    assert len(rows) == 52
    data = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(data[:, 0], np.linspace(0, 1, 51))
    assert 40 < data[:, 5].max() < 80  # knee flexes in swing


def test_report_png(tmp_path: Path) -> None:
    """The gait report is a 2 x 5 grid of panels (17 x 7 in at 90 dpi): each panel holds the
    curves of the two default tables (calibrated #c0392b, boulic1990 #2c3e50 drawn over it)
    and, where Schwartz 2008 measured the angle, the normal band (grey 0.82); the shoulder and
    elbow panels (last two) have no band."""
    import matplotlib.image

    out = tmp_path / "r.png"
    assert main(["report", "--vr", "1.0", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rgb = np.round(matplotlib.image.imread(out)[..., :3] * 255.0).astype(int)
    assert rgb.shape == (7 * 90, 17 * 90, 3)
    assert (rgb.min(axis=-1) < 250).mean() > 0.05  # not blank

    def colour(hex_rgb: str, tol: int) -> BoolArray:
        want = np.array([int(hex_rgb[k:k + 2], 16) for k in (0, 2, 4)])
        return np.asarray(np.abs(rgb - want).max(axis=-1) <= tol)

    calibrated, paper, band = colour("c0392b", 10), colour("2c3e50", 10), colour("d1d1d1", 3)
    assert calibrated.sum() > 2000 and paper.sum() > 2000
    h, w = rgb.shape[0] // 2, rgb.shape[1] // 5
    for k in range(10):
        cell = (slice(h * (k // 5), h * (k // 5 + 1)), slice(w * (k % 5), w * (k % 5 + 1)))
        curves = (calibrated | paper)[cell]
        assert curves.sum() > 300, k  # a curve drawn across the panel
        assert np.ptp(np.nonzero(curves)[1]) > 0.6 * w, k  # ... over the whole cycle
        if k < 8:
            assert band[cell].sum() > 5000, k
        else:
            assert band[cell].sum() < 1000, k
    # the knee (panel 5) flexes by about 60 degrees in swing: its curve spans the axis
    knee = calibrated[:h, 4 * w:]
    assert np.ptp(np.nonzero(knee)[0]) > 0.25 * h


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["gait", "--vr", "nan", "--json"], "VR=nan"),
        (["gait", "--vr", "-1", "--json"], "VR=-1"),
        (["gait", "--vr", "3.2", "--json"], "[0, 3]"),
        (["gait", "--vr", "1", "--height", "3", "--json"], "height=3"),
        (["gait", "--vr", "1", "--lcr", "inf", "--json"], "LcR=inf"),
        (["gait", "--vr", "1", "--dc", "-2", "--json"], "Dc=-2"),
        (["gait", "--vr", "1", "--model", "nosuch", "--json"], "model="),
        (["cycle", "--vr", "5", "-o", "OUT"], "VR=5"),
        (["cycle", "--vr", "1", "-o", "OUT.txt"], "extension"),
    ],
)
def test_bad_input_one_line_nonzero_no_file(tmp_path: Path, args: list[str], needle: str) -> None:
    args = [a.replace("OUT", str(tmp_path / "out")) for a in args]
    r = run(*args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []


def test_malformed_table_file(tmp_path: Path) -> None:
    bad = tmp_path / "t.json"
    bad.write_text('{"vr_knots": [0, 1], "curves": {}}')
    r = run("gait", "--vr", "1", "--model", str(bad), "--json")
    assert r.returncode == 2 and "vr_knots" in r.stderr
    bad.write_text("{not json")
    r = run("cycle", "--vr", "1", "--model", str(bad), "-o", str(tmp_path / "x.csv"))
    assert r.returncode == 2 and "JSON" in r.stderr
    assert not (tmp_path / "x.csv").exists()


ROOT = Path(__file__).resolve().parents[1]


def readme_commands() -> list[str]:
    """The ``freewalk`` command lines of the README's sh code blocks (comments removed), but
    ``freewalk design`` (a server that runs until stopped)."""
    text = (ROOT / "README.md").read_text()
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.DOTALL):
        for line in block.splitlines():
            words = shlex.split(line, comments=True)
            if words and words[0] == "freewalk" and words[1:2] != ["design"]:
                lines.append(shlex.join(words))
    return lines


def test_readme_has_the_examples() -> None:
    cmds = readme_commands()
    assert len(cmds) >= 10
    assert any("--floor examples/ground.npz" in c for c in cmds)
    assert any(c.startswith("freewalk fit examples/my_curves.csv") for c in cmds)


def readme_waits(cmds: list[list[str]]) -> list[set[int]]:
    """For each command's words, the earlier commands it waits for: those whose ``-o`` output
    it names among its words (``fit ... -o my_table.json`` before ``gait --model
    my_table.json``; a later command writing the same file waits too)."""
    outputs = [words[words.index("-o") + 1] if "-o" in words else None for words in cmds]
    return [{j for j in range(i) if outputs[j] is not None and outputs[j] in words}
            for i, words in enumerate(cmds)]


def test_readme_waits_follow_the_outputs_named() -> None:
    cmds = [["freewalk", "fit", "c.csv", "-o", "t.json"], ["freewalk", "gait", "--json"],
            ["freewalk", "gait", "--model", "t.json"], ["freewalk", "walk", "-o", "t.json"]]
    assert readme_waits(cmds) == [set(), set(), {0}, {0}]
    readme = readme_commands()
    fit = [i for i, c in enumerate(readme) if c.startswith("freewalk fit ")]
    model = [i for i, c in enumerate(readme) if "--model my_table.json" in c]
    waits = readme_waits([shlex.split(c) for c in readme])
    assert len(fit) == len(model) == 1 and waits[model[0]] == set(fit)


def test_readme_commands_run(tmp_path: Path) -> None:
    """Every README command line, in a fresh folder holding a copy of examples/ (the README's
    commands run from the repository root): each succeeds and writes what its -o names. Two
    run at a time, in order, a command starting only once every earlier command whose output
    it names (readme_waits) has finished."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    cmds = [shlex.split(cmd) for cmd in readme_commands()]
    done: list[Future[tuple[subprocess.CompletedProcess[str], bool]]] = []

    def run_after(words: list[str], waits: set[int]
                  ) -> tuple[subprocess.CompletedProcess[str], bool]:
        """The command's process once those it waits for have finished, and whether its -o
        file is there and not empty when it ends (before any later command may write it)."""
        for j in waits:
            done[j].result()  # (earlier: submitted, so started or finished, before this one)
        r = subprocess.run([sys.executable, "-m", "freewalk", *words[1:]], cwd=tmp_path,
                           env=env, capture_output=True, text=True, check=False)
        out = tmp_path / words[words.index("-o") + 1] if "-o" in words else None
        return r, out is None or (out.is_file() and out.stat().st_size > 0)

    with ThreadPoolExecutor(max_workers=2) as pool:
        for words, waits in zip(cmds, readme_waits(cmds), strict=True):
            done.append(pool.submit(run_after, words, waits))
    for words, future in zip(cmds, done, strict=True):
        r, written = future.result()
        assert r.returncode == 0, f"{shlex.join(words)}: {r.stderr}"
        assert written, shlex.join(words)
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")] == []


def test_make_test_installs_chromium() -> None:
    """``make test`` (the README's test command) depends on the chromium install, through
    sudo unless root; a dry run with chromium absent shows the apt-get commands first."""
    if shutil.which("make") is None:  # (the README's two commands are make targets)
        pytest.fail("make is not installed: the README's `make run` and `make test` need it",
                    pytrace=False)
    r = subprocess.run(["make", "-n", "test", "CHROMIUM=/nonexistent/chromium"], cwd=ROOT,
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    install = next(i for i, x in enumerate(lines) if "apt-get install -y -q chromium" in x)
    assert any("apt-get update" in x for x in lines[:install])
    pytest_line = next(i for i, x in enumerate(lines) if x.startswith(".venv/bin/pytest"))
    assert install < pytest_line
    sudo = os.getuid() != 0
    assert lines[install].startswith("sudo ") == sudo
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci and "apt-get" not in ci


def test_walk_loads_only_what_it_needs(tmp_path: Path) -> None:
    # `freewalk walk` parses without the other modules' subcommands and without the Crowd
    # and Take the package names lazily; those commands still parse in the same process.
    out = tmp_path / "a.bvh"
    code = (
        "import sys\n"
        "from freewalk.cli import main\n"
        f"assert main(['walk', '--duration', '0.5', '-o', {str(out)!r}]) == 0\n"
        "print(sorted(m for m in ('freewalk.fitting', 'freewalk.datasets', 'freewalk.designer',"
        " 'freewalk.sensing', 'freewalk.walking.crowd', 'freewalk.walking.take')"
        " if m in sys.modules))\n"
        "try:\n"
        "    main(['fit', '--help'])\n"
        "except SystemExit as exc:\n"
        "    print(exc.code)\n"
        "import freewalk\n"
        "print(freewalk.Crowd.__name__, freewalk.load_take.__name__)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "src")}, check=False)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0] == str(out) and lines[1] == "[]"  # walk prints the path it wrote
    assert "usage: freewalk fit" in r.stdout and lines[-2] == "0"
    assert lines[-1] == "Crowd load_take"
    assert out.read_text().startswith("HIERARCHY")


def _collector_states(tmp_path: Path, *argv: str) -> list[str]:
    """Run ``freewalk.cli.run()`` (the console script's entry) on ``argv`` in a subprocess
    and print: the collector's state when the walk's export or gait's command starts, at
    each block of rows written, and at the exit with whether objects are frozen."""
    code = (
        "import atexit, gc, sys\n"
        "from freewalk import cli\n"
        "def spy(name):\n"
        "    f = getattr(cli, name)\n"
        "    def wrapped(*a, **k):\n"
        "        print(name, gc.isenabled())\n"
        "        return f(*a, **k)\n"
        "    setattr(cli, name, wrapped)\n"
        "spy('cmd_gait'); spy('export_motion')\n"
        "import freewalk.io.bvh as bvh\n"
        "orig = bvh.format_rows\n"
        "def rows(*a, **k):\n"
        "    print('writing', gc.isenabled())\n"
        "    return orig(*a, **k)\n"
        "bvh.format_rows = rows\n"
        "atexit.register(lambda: print('exit', gc.isenabled(), gc.get_freeze_count() > 1000))\n"
        f"sys.argv = ['freewalk', *{list(argv)!r}]\n"
        "cli.run()\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
                       check=False)
    assert r.returncode == 0, r.stderr
    return [line for line in r.stdout.splitlines() if line.split()[0] in
            ("cmd_gait", "export_motion", "writing", "exit")]


def test_the_collector_waits_for_the_walks_first_chunk(tmp_path: Path) -> None:
    # In the command's own process the garbage collector is off until the walk's first chunk
    # has been written (its kernels loaded), then on again with the objects alive frozen;
    # every other command has it on from its start; in-process callers keep theirs.
    walk = _collector_states(tmp_path, "walk", "--duration", "150", "-o", "a.bvh")
    writing = [line == "writing True" for line in walk[1:-1]]
    assert walk[0] == "export_motion False" and walk[-1] == "exit True True"
    assert not writing[0] and writing[-1] and writing == sorted(writing)  # off, then on
    gait = _collector_states(tmp_path, "gait", "--vr", "1.2")
    assert gait == ["cmd_gait True", "exit True True"]
    import gc

    frozen = gc.get_freeze_count()
    assert main(["gait", "--vr", "1.2"]) == 0
    assert gc.isenabled() and gc.get_freeze_count() == frozen


def _leaving(tmp_path: Path, before: str, vr: str = "1.2") -> subprocess.CompletedProcess[str]:
    """``freewalk gait --vr VR`` through ``cli.run()`` in a subprocess, after ``before``; an
    ``atexit`` function prints a line and leaves an object whose ``__del__`` prints
    ``finalized`` when the interpreter's finalization clears the builtins."""
    code = (
        "import atexit, builtins, os, sys, threading, time\n"
        "class Noisy:\n"
        "    def __del__(self):\n"
        "        os.write(1, b'finalized\\n')\n"
        "def at_exit():\n"
        "    print('atexit')\n"
        "    builtins.KEEP = Noisy()\n"
        "atexit.register(at_exit)\n"
        + before +
        f"sys.argv = ['freewalk', 'gait', '--vr', {vr!r}]\n"
        "from freewalk import cli\n"
        "cli.run()\n"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
                          check=False)


def test_the_command_leaves_without_the_interpreters_finalization(tmp_path: Path) -> None:
    # cli.run: the atexit functions run and the output is flushed, the status kept; the
    # module teardown (where Noisy's __del__ would print) is skipped.
    r = _leaving(tmp_path, "")
    lines = r.stdout.splitlines()
    assert r.returncode == 0, r.stderr
    assert lines[0].split() == ["vr", "1.2000"] and lines[-1] == "atexit"
    assert "finalized" not in lines
    bad = _leaving(tmp_path, "", vr="9")
    assert bad.returncode == 2 and bad.stderr.startswith("freewalk: error: VR=9")
    assert bad.stdout.splitlines() == ["atexit"]


def test_another_thread_alive_gets_the_usual_exit(tmp_path: Path) -> None:
    # A thread still running when the command ends: the interpreter waits for it (its line
    # is printed) and finalizes as usual.
    r = _leaving(tmp_path, "def late():\n"
                 "    while not getattr(sys.modules.get('freewalk.cli'), '_OWN_PROCESS', 0):\n"
                 "        time.sleep(0.01)\n"
                 "    time.sleep(0.5)\n"  # (the command is done by then)
                 "    print('thread done', flush=True)\n"
                 "threading.Thread(target=late).start()\n")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split() == ["vr", "1.2000"]
    assert lines[-3:] == ["thread done", "atexit", "finalized"]


_BAR_CODE = (
    "import sys\n"
    "from freewalk.cli import main\n"
    "code = main(sys.argv[1:])\n"
    "print('rich' in sys.modules, code)\n"
)
"""``freewalk walk`` in-process in a subprocess, then whether rich was imported."""


def _walk_with_stderr(tmp_path: Path, stderr: int, env: dict[str, str]
                      ) -> subprocess.Popen[str]:
    argv = ["walk", "--duration", "25", "-o", str(tmp_path / "a.bvh")]  # 1,500 frames
    return subprocess.Popen([sys.executable, "-c", _BAR_CODE, *argv], stdout=subprocess.PIPE,
                            stderr=stderr, text=True, cwd=tmp_path,
                            env={**os.environ, "PYTHONPATH": str(ROOT / "src"), **env})


def test_the_progress_bar_shows_on_a_terminal(tmp_path: Path) -> None:
    # stderr on a pseudo-terminal: rich's bar is drawn there, labelled, up to 100 %.
    import pty
    import threading

    master, slave = pty.openpty()
    got: list[bytes] = []

    def drain() -> None:
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # (EIO once the last writer has closed the terminal)
                return
            if not data:
                return
            got.append(data)

    reader = threading.Thread(target=drain)
    reader.start()
    env = {"TERM": "xterm", "COLUMNS": "100"}
    with _walk_with_stderr(tmp_path, slave, env) as proc:
        os.close(slave)
        out, _ = proc.communicate(timeout=300)
    reader.join(timeout=10)
    os.close(master)
    text = b"".join(got).decode("utf-8", "replace")
    assert proc.returncode == 0 and out.split()[-2:] == ["True", "0"]
    assert "walking to a.bvh" in text and "100%" in text


def test_no_bar_and_no_rich_off_a_terminal(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                           ) -> None:
    # stderr a pipe: nothing on it, rich not imported; FORCE_COLOR (rich's own override)
    # still gets rich's output.
    for name in ("TTY_COMPATIBLE", "FORCE_COLOR"):
        monkeypatch.delenv(name, raising=False)
    with _walk_with_stderr(tmp_path, subprocess.PIPE, {}) as proc:
        out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0 and out.split()[-2:] == ["False", "0"] and err == ""
    with _walk_with_stderr(tmp_path, subprocess.PIPE, {"FORCE_COLOR": "1"}) as proc:
        out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0 and out.split()[-2:] == ["True", "0"]
    assert "walking to a.bvh" in err


@pytest.mark.parametrize(("env", "tty", "expected"), [
    ({}, False, False), ({}, True, True), ({"TTY_COMPATIBLE": "0"}, True, False),
    ({"TTY_COMPATIBLE": "1"}, False, True), ({"FORCE_COLOR": "1"}, False, True),
    ({"FORCE_COLOR": ""}, True, False), ({"TTY_COMPATIBLE": "0", "FORCE_COLOR": "1"}, True,
                                         False)])
def test_may_be_terminal_agrees_with_rich(env: dict[str, str], tty: bool, expected: bool,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    from rich.console import Console

    from freewalk.cli import may_be_terminal

    class Stream:
        def isatty(self) -> bool:
            return tty

        def write(self, text: str) -> int:
            return len(text)

        def flush(self) -> None:
            pass

    for name in ("TTY_COMPATIBLE", "FORCE_COLOR", "JUPYTER_COLUMNS", "JUPYTER_LINES"):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    stream = Stream()
    assert may_be_terminal(stream) is expected
    assert Console(file=stream).is_terminal is expected  # type: ignore[arg-type]
