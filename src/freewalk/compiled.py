"""How freewalk compiles its kernels (numba), and the one guard its on-disk cache needs.

Every compiled kernel (``*_kernel.py`` modules, :mod:`freewalk.model.trajectories.kernel`)
is decorated by :func:`jit` or :func:`parallel_jit`: numba's ``njit`` with the cache on disk
(``__pycache__`` beside the module, or ``NUMBA_CACHE_DIR``), so that a new process loads the
machine code instead of compiling it again (issue 12's cold start), and NumPy's float
semantics (no exception on a division by zero).

The guard. numba keys a cached kernel on the source file the kernel itself lives in (its
modification time and size). A kernel that calls compiled functions of *other* modules (the
fused prediction pass calls the rows of ``pose_kernel``, ``fk_kernel``, ``personify_kernel``
and the trajectories' kernel; the IK solve calls ``fk_kernel``) keeps its cached machine code
when only one of those modules changes: it would run the old rows. Importing this module
therefore drops every cache index of freewalk's kernels older than the newest kernel source
(:func:`drop_stale_caches`): after an edit, the kernels compile once again, and otherwise
nothing is removed. Installs are safe either way: numba also drops an index whose own source
changed, and a read-only install's files are left alone.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])

PACKAGE = Path(__file__).resolve().parent
"""The package's folder, where the kernel sources and their ``__pycache__`` folders are."""


def kernel_sources(root: Path) -> list[Path]:
    """The source files of compiled kernels under ``root``: the modules whose name ends in
    ``kernel.py``."""
    return sorted(p for p in root.rglob("*kernel.py") if "__pycache__" not in p.parts)


def drop_stale_caches(root: Path = PACKAGE) -> list[Path]:
    """Remove the numba cache files (index ``.nbi`` and data ``.nbc``) in the ``__pycache__``
    folders under ``root`` whose index is older than the newest kernel source there (module
    docstring); returns the removed indices. Files that cannot be removed (a read-only
    install) are left; a ``NUMBA_CACHE_DIR`` elsewhere is numba's own to keep."""
    sources = kernel_sources(root)
    if not sources:
        return []
    newest = max(p.stat().st_mtime for p in sources)
    dropped = []
    for index in root.rglob("__pycache__/*.nbi"):
        try:
            if index.stat().st_mtime >= newest:
                continue
            stem = index.name.removesuffix(".nbi")
            for data in index.parent.glob(f"{stem}.*.nbc"):
                data.unlink(missing_ok=True)
            index.unlink(missing_ok=True)
        except OSError:
            continue
        dropped.append(index)
    return dropped


def jit(f: F) -> F:
    """numba's ``njit`` with the on-disk cache and NumPy's float semantics, keeping ``f``'s
    signature for the type checker (numba has no type stubs)."""
    return cast(F, numba.njit(cache=True, error_model="numpy")(f))


def nogil_jit(f: F) -> F:
    """:func:`jit` releasing the GIL while it runs: for kernels called from a worker thread
    (the exports' conversion, :mod:`freewalk.io.overlap`), so that they run beside the
    caller's thread."""
    return cast(F, numba.njit(cache=True, error_model="numpy", nogil=True)(f))


def parallel_jit(f: F) -> F:
    """:func:`jit` with numba's parallel loops: ``numba.prange`` in ``f`` splits its
    iterations between threads."""
    return cast(F, numba.njit(cache=True, error_model="numpy", parallel=True)(f))


class _NoBlasProbe(importlib.abc.MetaPathFinder):
    """Refuses SciPy to numba's BLAS probe, and to nothing else.

    When numba loads its implementations (on the first kernel, cached or not),
    ``numba.np.arraymath`` asks at import whether BLAS is there (``_check_blas``, which
    imports ``scipy.linalg.cython_blas`` and with it all of ``scipy.linalg``: 0.12-0.13 s of
    CPU, about a tenth of ``freewalk walk``'s 10-minute BVH). The answer only chooses how
    kernels compiled in this process compute ``np.convolve`` and ``np.correlate`` (BLAS's dot
    or a loop); freewalk's kernels use neither. This finder makes that one probe find no
    SciPy (so numba takes the loop), recognised by the probe's own frame on the stack; every
    other import of SciPy, including numba's own for ``np.dot`` or ``np.linalg`` in a kernel,
    goes on as usual. If numba renames its probe, nothing is refused any more."""

    NAMES = frozenset({"scipy", "scipy.linalg", "scipy.linalg.cython_blas"})

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname in self.NAMES and _in_blas_probe():
            raise ImportError(f"{fullname} not imported for numba's BLAS probe "
                              "(freewalk.compiled)")
        return None


def _in_blas_probe() -> bool:
    """Whether numba's ``numba.np.arraymath._check_blas`` is on the calling stack."""
    frame = sys._getframe(1)
    while frame is not None:
        code = frame.f_code
        if code.co_name == "_check_blas" and code.co_filename.endswith("arraymath.py"):
            return True
        frame = frame.f_back  # type: ignore[assignment]
    return False


def skip_blas_probe() -> None:
    """Install :class:`_NoBlasProbe` (once; nothing if numba's implementations are loaded
    already). Only the command line's own process does (:func:`freewalk.cli.run`): a
    library does not change how a third party's imports go in its caller's process."""
    if "numba.np.arraymath" not in sys.modules and not any(
            isinstance(f, _NoBlasProbe) for f in sys.meta_path):
        sys.meta_path.insert(0, _NoBlasProbe())


drop_stale_caches()
