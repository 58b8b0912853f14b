"""The guard of numba's on-disk cache (freewalk.compiled): a kernel that calls another
module's compiled function is compiled again once that module changes, which numba alone
does not do (it checks only the kernel's own source file)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from freewalk.compiled import drop_stale_caches

ROWS = "from freewalk.compiled import jit\n\n\n@jit\ndef row(x):\n    return x + {add}\n"
PASS = textwrap.dedent("""\
    from freewalk.compiled import jit
    from rows_kernel import row


    @jit
    def whole(x):
        return row(x) * 10
    """)


def _run(folder: Path, guard: bool) -> int:
    """A new process: (the guard over ``folder``,) then the composed kernel's value at 1."""
    code = textwrap.dedent(f"""\
        import sys
        sys.path.insert(0, {str(folder)!r})
        from freewalk.compiled import drop_stale_caches
        from pathlib import Path
        if {guard!r}:
            drop_stale_caches(Path({str(folder)!r}))
        from pass_kernel import whole
        print(whole(1))
        """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={k: v for k, v in os.environ.items()
                                                   if k != "NUMBA_CACHE_DIR"})
    return int(out.stdout.split()[-1])


def _edit_rows(folder: Path, add: int) -> None:
    (folder / "rows_kernel.py").write_text(ROWS.format(add=add))
    later = time.time() + 2.0  # (a file system's coarse clock: surely newer than the caches)
    os.utime(folder / "rows_kernel.py", (later, later))


def test_a_changed_row_compiles_the_kernel_that_calls_it_again(tmp_path: Path) -> None:
    for guard in (False, True):
        folder = tmp_path / f"guard_{guard}"
        folder.mkdir()
        (folder / "pass_kernel.py").write_text(PASS)
        _edit_rows(folder, 1)
        assert _run(folder, guard) == 20  # compiled, and cached on disk
        assert list((folder / "__pycache__").glob("pass_kernel.whole-*.nbi"))
        _edit_rows(folder, 2)  # only the row's module changes
        # numba alone runs the cached machine code with the old row in it; the guard drops
        # that cache and the kernel is compiled with the new row
        assert _run(folder, guard) == (30 if guard else 20)


def test_only_caches_older_than_the_newest_kernel_source_are_dropped(tmp_path: Path) -> None:
    cache = tmp_path / "sub" / "__pycache__"
    cache.mkdir(parents=True)
    source = tmp_path / "sub" / "a_kernel.py"
    source.write_text("")
    (tmp_path / "plain.py").write_text("")  # not a kernel: its age does not count
    old, new = cache / "a_kernel.f-3.py311.nbi", cache / "a_kernel.g-9.py311.nbi"
    files = [old, cache / "a_kernel.f-3.py311.1.nbc", cache / "a_kernel.f-3.py311.2.nbc",
             new, cache / "a_kernel.g-9.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"x")
    now = time.time()
    for f in files[:3]:
        os.utime(f, (now - 100, now - 100))
    os.utime(source, (now - 50, now - 50))
    os.utime(tmp_path / "plain.py", (now + 100, now + 100))
    assert drop_stale_caches(tmp_path) == [old]
    assert sorted(p.name for p in cache.iterdir()) == sorted(f.name for f in files[3:])
    assert drop_stale_caches(tmp_path) == []  # nothing stale is left
    assert drop_stale_caches(tmp_path / "nothing here") == []


def test_kernel_sources_are_the_kernel_modules_outside_the_caches(tmp_path: Path) -> None:
    from freewalk.compiled import kernel_sources

    for name in ("a_kernel.py", "sub/b_kernel.py", "sub/deep/c_kernel.py", "plain.py",
                 "sub/__pycache__/d_kernel.py", "sub/kernel.txt", "sub/lanes.py"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("")
    # (the lanes' intrinsics are compiled into kernels: an edit of them must drop the caches)
    assert kernel_sources(tmp_path) == [tmp_path / "a_kernel.py", tmp_path / "sub/b_kernel.py",
                                        tmp_path / "sub/deep/c_kernel.py",
                                        tmp_path / "sub/lanes.py"]


def test_the_package_s_lanes_module_counts_as_a_kernel_source() -> None:
    from freewalk.compiled import PACKAGE, kernel_sources

    assert PACKAGE / "model" / "lanes.py" in kernel_sources(PACKAGE)


def test_the_package_s_compile_options_count_as_a_kernel_source() -> None:
    # (numba keys a cached kernel on its own source, not on the options it was compiled with:
    # an edit of freewalk.compiled's jit, e.g. its nogil, must drop the caches too)
    from freewalk.compiled import PACKAGE, kernel_sources

    assert PACKAGE / "compiled.py" in kernel_sources(PACKAGE)
