"""The kernels' warm-up (scripts/compile_kernels.py, run by ``make test`` beside the lint) and
its check that no kernel is missed: every ``*kernel.py`` module is found from the package's
files, every dispatcher it defines is listed, and a dispatcher with no machine code in the
on-disk cache is named (freewalk.compiled)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

from freewalk.compiled import PACKAGE, dispatchers, kernel_modules, uncached
from freewalk.threads import get_threads, max_threads

ROOT = Path(__file__).resolve().parents[1]
TWO = "from freewalk.compiled import jit\n\n\n@jit\ndef used(x):\n    return x + 1\n\n\n" \
      "@jit\ndef unused(x):\n    return x - 1\n\n\ndef plain(x):\n    return x\n"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("compile_kernels",
                                                  ROOT / "scripts" / "compile_kernels.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_kernel_file_is_a_module_with_its_dispatchers() -> None:
    files = sorted(PACKAGE.rglob("*kernel.py"))
    modules = kernel_modules()
    assert [Path(str(m.__file__)) for m in modules] == files and len(files) >= 16
    for m in modules:
        found = dispatchers(m)
        assert found, m.__name__
        # each is the module's own (an imported row of another module is that module's)
        assert all(d.py_func.__module__ == m.__name__ for d in found)
    fused = {d.__name__ for d in dispatchers(sys.modules["freewalk.model.fused_kernel"])}
    assert "_pass_serial" in fused and "placed_fk_row" not in fused  # (imported from fk_kernel)


def test_a_kernel_never_called_is_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                        ) -> None:
    (tmp_path / "two_kernel.py").write_text(TWO)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    import two_kernel

    assert [d.__name__ for d in dispatchers(two_kernel)] == ["unused", "used"]
    assert uncached([two_kernel]) == ["two_kernel.unused", "two_kernel.used"]
    assert two_kernel.used(1) == 2  # compiled: its index is written beside the module
    assert list((tmp_path / "__pycache__").glob("two_kernel.used-*.nbi"))
    assert uncached([two_kernel]) == ["two_kernel.unused"]


@pytest.mark.skipif(max_threads() < 2, reason="the parallel pass needs two threads")
def test_the_parallel_pass_lowers_every_threshold_and_restores_it() -> None:
    script = _script()
    modules = kernel_modules()
    before = {(m.__name__, k): v for m in modules for k, v in vars(m).items()
              if k.endswith("PARALLEL_ROWS")}
    assert ("freewalk.walking.ik_kernel", "SOLVE_PARALLEL_ROWS") in before
    threads = get_threads()
    with script.parallel_everywhere(modules):
        assert all(getattr(sys.modules[m], k) == 1 for m, k in before)
    assert {(m, k): getattr(sys.modules[m], k) for m, k in before} == before
    assert get_threads() == threads
