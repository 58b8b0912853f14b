"""numba's start (freewalk.startup): in the command line's process numba's start-up probes find
no SciPy and no PyYAML (every other import does, a configuration file is still read) and no
extension entry point is looked for; a library process is left alone."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(code: str, cwd: Path | None = None, path: str = "") -> list[str]:
    python_path = os.pathsep.join(p for p in (str(ROOT / "src"), path) if p)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd,
                       env={**os.environ, "PYTHONPATH": python_path}, check=False)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_a_kernel_runs_without_scipy_linalg_and_scipy_still_imports() -> None:
    out = _run(
        "import sys\n"
        "import numpy as np, numba\n"
        "from freewalk.startup import skip_probes\n"
        "skip_probes()\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "assert format_rows(np.array([[0.5, -2.0]])) == '0.500000 -2.000000\\n'\n"
        "import numba.np.arraymath as am\n"
        "print('scipy.linalg' in sys.modules, am._HAVE_BLAS)\n"
        "@numba.njit\n"
        "def dot(a, b):\n"
        "    return np.dot(a, b)\n"  # numba's own import of SciPy's BLAS: not refused
        "print(dot(np.eye(2), np.array([3.0, 4.0])).tolist() == [3.0, 4.0])\n"
        "import scipy.linalg\n"
        "print(scipy.linalg.norm([3.0, 4.0]))\n"
    )
    assert out == ["False", "False", "True", "5.0"]


def test_scipy_imported_first_is_left_alone() -> None:
    # SciPy's linear algebra already there: numba's probe finds it (nothing is refused
    # that is already imported), and the kernels run.
    out = _run(
        "import scipy.linalg\n"
        "import numpy as np\n"
        "from freewalk.startup import skip_probes\n"
        "skip_probes()\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "print(format_rows(np.array([[1.0]])).strip())\n"
        "import numba.np.arraymath as am\n"
        "print(am._HAVE_BLAS)\n"
    )
    assert out == ["1.000000", "True"]


def test_a_library_process_keeps_numbas_probe() -> None:
    out = _run(
        "import sys\n"
        "import numpy as np\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "format_rows(np.array([[1.0]]))\n"
        "import numba.np.arraymath as am\n"
        "from freewalk.startup import _NoProbes\n"
        "print(am._HAVE_BLAS, any(isinstance(f, _NoProbes) for f in sys.meta_path))\n"
    )
    assert out == ["True", "False"]


def test_the_command_lines_process_skips_it(tmp_path: Path) -> None:
    out = _run(_walk(tmp_path / "a.bvh", "print('scipy.linalg' in sys.modules)\n"))
    assert out[-1:] == ["False"]


def _walk(out: Path, then: str) -> str:
    """Code that runs ``freewalk walk`` in its own process's way (cli.run), then ``then``
    (lines of code) in an ``atexit`` function: cli.run ends the process itself."""
    return (
        "import atexit, sys\n"
        "def report():\n"
        + "".join(f"    {line}\n" for line in then.splitlines()) +
        "atexit.register(report)\n"
        f"sys.argv = ['freewalk', 'walk', '--duration', '0.5', '-o', {str(out)!r}]\n"
        "from freewalk import cli\n"
        "cli.run()\n"
    )


def test_the_command_lines_process_imports_neither_yaml_nor_scipy_nor_metadata(
        tmp_path: Path) -> None:
    out = _run(_walk(tmp_path / "a.bvh", "print(*(m in sys.modules for m in ("
                     "'scipy', 'yaml', 'importlib.metadata')))\n"), cwd=tmp_path)
    assert out[-3:] == ["False", "False", "False"]
    assert (tmp_path / "a.bvh").read_text().startswith("HIERARCHY")


def test_a_numba_configuration_file_is_still_read(tmp_path: Path) -> None:
    # numba reads .numba_config.yaml from the current folder with PyYAML: with the file
    # there, PyYAML is not refused and its setting (NUMBA_OPT = 2; numba's default is 3)
    # holds in the command's process.
    (tmp_path / ".numba_config.yaml").write_text("opt: '2'\n")
    out = _run(_walk(tmp_path / "a.bvh", "import numba\n"
                     "print(int(numba.config.OPT), 'yaml' in sys.modules)\n"), cwd=tmp_path)
    assert out[-2:] == ["2", "True"]


def _extension(root: Path) -> str:
    """An installed numba extension (a distribution whose ``numba_extensions`` entry point
    ``init`` prints a line), in the folder ``root``; returns that folder for sys.path."""
    (root / "fake_numba_ext.py").write_text("def init():\n    print('extension-init')\n")
    info = root / "fake_numba_ext-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-numba-ext\n"
                                   "Version: 1.0\n")
    (info / "entry_points.txt").write_text("[numba_extensions]\ninit = fake_numba_ext:init\n")
    return str(root)


def test_a_library_process_runs_numbas_extensions(tmp_path: Path) -> None:
    out = _run(
        "import numpy as np\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "print(format_rows(np.array([[1.0]])).strip())\n",
        path=_extension(tmp_path))
    assert out == ["extension-init", "1.000000"]


def test_the_command_lines_process_runs_no_extension(tmp_path: Path) -> None:
    (tmp_path / "ext").mkdir()
    path = _extension(tmp_path / "ext")
    out = _run(_walk(tmp_path / "a.bvh", "import numba.core.entrypoints as ep\n"
                     "print(ep._already_initialized)\n"), path=path)
    assert "extension-init" not in out
    assert out[-1:] == ["True"]


def test_the_commands_cached_loads_skip_the_registries_and_compiling_still_works(
        tmp_path: Path) -> None:
    # In the command's process a cached kernel loads without numba's implementations
    # (numba.cpython.charseq is one of the modules only the registries' refresh imports),
    # gives the formatter's characters; a kernel compiled afterwards (a new module: in no
    # cache yet), allocating its array in NRT, runs as NumPy computes.
    (tmp_path / "late_kernel.py").write_text(
        "import numpy as np\n"
        "from freewalk.compiled import jit\n\n\n"
        "@jit\n"
        "def late(x):\n"
        "    out = np.empty(x.shape[0])\n"
        "    for i in range(x.shape[0]):\n"
        "        out[i] = np.sin(x[i]) * 2.0\n"
        "    return out\n")
    out = _run(
        "import sys\n"
        "from freewalk.startup import skip_start_probes\n"
        "skip_start_probes()\n"
        "import numpy as np\n"
        "from freewalk.compiled import load_cached_without_registries\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "print(load_cached_without_registries())\n"
        "assert format_rows(np.array([[0.5, -2.0]])) == '0.500000 -2.000000\\n'\n"
        "print('numba.cpython.charseq' in sys.modules)\n"
        "from freewalk.compiled import check_cache_folders_once\n"
        "print(check_cache_folders_once())\n"
        "from late_kernel import late\n"
        "x = np.linspace(0.0, 3.0, 7)\n"
        "print(np.array_equal(late(x), np.sin(x) * 2.0))\n",
        path=str(tmp_path))
    assert out == ["True", "False", "True", "True"]
    # (its folder, new to the process, checked and written as numba does)
    assert list((tmp_path / "__pycache__").glob("late_kernel.late-*.nbi"))


def test_a_library_process_keeps_numbas_cached_loads() -> None:
    out = _run(
        "import numpy as np\n"
        "from freewalk.compiled import load_cached_without_registries\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "format_rows(np.array([[1.0]]))\n"
        "import sys\n"
        "from freewalk.compiled import check_cache_folders_once\n"
        "print(load_cached_without_registries(), 'numba.cpython.charseq' in sys.modules,\n"
        "      check_cache_folders_once())\n")
    assert out == ["False", "True", "False"]
