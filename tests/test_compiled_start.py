"""freewalk.compiled's start: in the command line's process numba's BLAS probe finds no SciPy,
every other import does; a library process is left alone."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(code: str) -> list[str]:
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "src")}, check=False)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_a_kernel_runs_without_scipy_linalg_and_scipy_still_imports() -> None:
    out = _run(
        "import sys\n"
        "import numpy as np, numba\n"
        "from freewalk.compiled import skip_blas_probe\n"
        "skip_blas_probe()\n"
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
        "from freewalk.compiled import skip_blas_probe\n"
        "skip_blas_probe()\n"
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
        "from freewalk.compiled import _NoBlasProbe\n"
        "print(am._HAVE_BLAS, any(isinstance(f, _NoBlasProbe) for f in sys.meta_path))\n"
    )
    assert out == ["True", "False"]


def test_the_command_lines_process_skips_it(tmp_path: Path) -> None:
    out = _run(
        "import sys\n"
        f"sys.argv = ['freewalk', 'walk', '--duration', '0.5', '-o', {str(tmp_path / 'a.bvh')!r}]\n"
        "from freewalk import cli\n"
        "try:\n"
        "    cli.run()\n"
        "except SystemExit as e:\n"
        "    print(e.code, 'scipy.linalg' in sys.modules)\n"
    )
    assert out[-2:] == ["0", "False"]
