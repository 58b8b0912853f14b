"""How the command's process loads cached kernels (freewalk.compiled).

The LLVM lock's events suspended: llvmlite's calls broadcast no ``"numba:llvm_lock"`` event
inside the block, numba's callbacks are back afterwards (also after an error), and a cached
kernel loaded that way computes what Python's formatting gives. The bitcode left unparsed:
the names read from the object file are the module's exported definitions, and a kernel
compiled in the command's process links a cached one (its bitcode parsed then) and computes
what the formula gives."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import llvmlite.binding as llvm
import numba
import pytest
from llvmlite.binding import ffi
from numba.core import event

from freewalk.compiled import exported_symbols, llvm_lock_events_suspended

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


def test_exported_symbols_are_the_modules_exported_definitions() -> None:
    # A kernel compiled here (a library process: numba's own loading), its library as
    # numba caches it: the object file's global and weak names against its LLVM module's
    # definitions that are not internal (read from the bitcode by llvmlite).
    def double(x: float) -> float:
        return 2.0 * x

    twice: Any = numba.njit(double)
    assert twice(1.5) == 3.0
    (result,) = twice.overloads.values()
    _, kind, (obj, bitcode) = result.library.serialize_using_object_code()
    assert kind == "object"
    module = llvm.parse_bitcode(bitcode)
    defined = {g.name for group in (module.functions, module.global_variables)
               for g in group if not g.is_declaration
               and g.linkage not in (llvm.Linkage.internal, llvm.Linkage.private)}
    names = exported_symbols(obj)
    assert names == defined
    assert result.fndesc.llvm_func_name in names
    assert result.fndesc.llvm_cpython_wrapper_name in names
    assert exported_symbols(b"not an object file") is None
    assert exported_symbols(obj[:40]) is None


def test_command_process_links_a_kernel_loaded_without_its_bitcode(tmp_path: Path) -> None:
    # fk_kernel._block, loaded from the cache with its bitcode left unparsed, then called by
    # a kernel new to the cache (compiled here): linking parses the bitcode, and both give
    # the formula's rows.
    (tmp_path / "late_caller.py").write_text(
        "from freewalk.compiled import jit\n"
        "from freewalk.model.fk_kernel import _block\n\n\n"
        "@jit\n"
        "def spans(blocks, n):\n"
        "    total = 0\n"
        "    for b in range(blocks):\n"
        "        lo, hi = _block(b, blocks, n)\n"
        "        total += (hi - lo) * (b + 1)\n"
        "    return total\n")
    code = (
        "from freewalk.startup import skip_start_probes\n"
        "skip_start_probes()\n"
        "from freewalk.compiled import unserialize_without_bitcode\n"
        "print(unserialize_without_bitcode())\n"
        "from freewalk.model.fk_kernel import _block\n"
        "print(_block(2, 3, 10) == (2 * 10 // 3, 3 * 10 // 3))\n"
        "(lib,) = [r.library for r in _block.overloads.values()]\n"
        "print('_freewalk_bitcode' in lib.__dict__, lib._shared_module is None)\n"
        "from late_caller import spans\n"
        "print(spans(4, 10) == sum((( b + 1) * 10 // 4 - b * 10 // 4) * (b + 1)"
        " for b in range(4)))\n"
        "print('_freewalk_bitcode' in lib.__dict__, lib._shared_module is None)\n")
    path = os.pathsep.join((str(ROOT / "src"), str(tmp_path)))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": path}, check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "True", "True", "True", "True", "False", "False"]
