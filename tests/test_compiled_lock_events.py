"""The LLVM lock's events suspended while cached kernels load (freewalk.compiled): llvmlite's
calls broadcast no ``"numba:llvm_lock"`` event inside the block, numba's callbacks are back
afterwards (also after an error), and a cached kernel loaded that way in the command's
process computes what NumPy's formatting gives."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import llvmlite.binding as llvm
import pytest
from llvmlite.binding import ffi
from numba.core import event

from freewalk.compiled import llvm_lock_events_suspended

ROOT = Path(__file__).resolve().parents[1]
KIND = "numba:llvm_lock"


def _events_of_one_llvm_call() -> int:
    """How many ``numba:llvm_lock`` events asking LLVM for the process's triple broadcasts
    now (two calls through the lock: the query, then freeing its string)."""
    with event.install_recorder(KIND) as rec:
        llvm.get_process_triple()
    return len(rec.buffer)


def test_no_lock_event_inside_and_numbas_callbacks_back_after() -> None:
    before = list(ffi.lib._lock._cblist)
    assert before  # numba registered its pair when it was imported
    assert _events_of_one_llvm_call() == 4  # each call's start and end
    with llvm_lock_events_suspended() as suspended:
        assert suspended
        assert _events_of_one_llvm_call() == 0
    assert ffi.lib._lock._cblist == before
    assert _events_of_one_llvm_call() == 4


def test_callbacks_back_after_an_error() -> None:
    before = list(ffi.lib._lock._cblist)
    with pytest.raises(RuntimeError), llvm_lock_events_suspended():
        raise RuntimeError("a load that failed")
    assert ffi.lib._lock._cblist == before
    assert _events_of_one_llvm_call() == 4


def test_command_process_loads_without_lock_events() -> None:
    # The command's process: its cached loads broadcast no lock event (the recorder hears
    # only the calls outside them), the kernel formats as Python's "%.6f" does, and the
    # callbacks are numba's again afterwards.
    code = (
        "from freewalk.startup import skip_start_probes\n"
        "skip_start_probes()\n"
        "import numpy as np\n"
        "from numba.core import event\n"
        "from llvmlite.binding import ffi\n"
        "import freewalk.compiled\n"
        "from numba.core import caching\n"
        "inside = []\n"
        "load = caching.Cache._load_overload\n"
        "def counted(self, sig, ctx):\n"
        "    with event.install_recorder('numba:llvm_lock') as rec:\n"
        "        out = load(self, sig, ctx)\n"
        "    inside.append(len(rec.buffer))\n"
        "    return out\n"
        "caching.Cache._load_overload = counted\n"
        "from freewalk.io.fixed_text import format_rows\n"
        "x = np.array([[0.5, -2.0, 1.0 / 3.0]])\n"
        "print(format_rows(x) == ' '.join('%.6f' % v for v in x[0]) + '\\n')\n"
        "print(len(inside) > 0, sum(inside))\n"
        "print(len(ffi.lib._lock._cblist))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "src")}, check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "True", "0", "1"]
